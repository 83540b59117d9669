"""Every input answered or counted, at 300 Hz with bag_recorder attached (issue 29 item 4).

cable_node -> contact_node -> grasp_node, bag_recorder on every suite topic and a deep client
(this test, /grasp/verdict): 3 s of distinct wrist angles at 300 Hz. Each stage's summary at
exit accounts for what it received (processed, skipped as stale, dropped with a reason), and
the chain adds up: every joint state cable_node published reached contact_node, every contact
set contact_node published reached grasp_node, and each of those has a verdict or is in a
counter: inputs = verdicts + counted skips. The stages are stopped in pipeline order; each
takes what is still queued for it before it stops (``drain``) and waits for its readers'
acknowledgments.
"""

from __future__ import annotations

import re
import time

import yaml
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64

from handgrasp_ros import topics
from handgrasp_ros.hand.cable import CableModel
from tests.integration.test_parameters import get_params

RATE_HZ = 300.0
SECONDS = 3.0


def _number(pattern: str, log: str) -> int:
    m = re.search(pattern, log)
    assert m, f"{pattern!r} not in:\n{log[-3000:]}"
    return int(m.group(1))


def _drops(pattern: str, log: str) -> int:
    m = re.search(pattern, log)
    assert m, f"{pattern!r} not in:\n{log[-3000:]}"
    return sum(int(n) for n in re.findall(r": (\d+)", m.group(1)))


def test_at_300_hz_under_recording_every_input_is_answered_or_counted(start_node, listener, hand_config, repo,
                                                                        tmp_path):
    shared = repo / "config" / "handgrasp.yaml"
    cable = start_node("cable_node", "rate_hz:=0.01", params_file=shared)  # a joint state per input only
    contact = start_node("contact_node", params_file=shared)
    grasp = start_node("grasp_node", params_file=shared)
    bag = tmp_path / "bag"
    recorder = start_node("bag_recorder", f"output:={bag}", params_file=shared)
    procs = [cable, contact, grasp, recorder]
    listener.subscribe(topics.VERDICT, DiagnosticArray, depth=10000)
    wrist = listener.publisher(topics.WRIST_ANGLE, Float64)
    listener.wait_for_subscribers(topics.WRIST_ANGLE)
    listener.wait_for_publishers(topics.VERDICT)
    deadline = time.monotonic() + 60
    while not all(re.search(rf"matched [1-9]\d* publisher\(s\) on {re.escape(t)}$", recorder.log(), re.M)
                  for t in (topics.JOINT_STATES, topics.CONTACTS, topics.VERDICT, topics.MARKERS)):
        assert time.monotonic() < deadline and recorder.alive(), recorder.log()[-2000:]
        time.sleep(0.05)
    # ... and grasp_node has found contact_node: it has read the owner's object (its service),
    # so the two have discovered each other. Without this wait the first 0.1-0.2 s of contact
    # sets could go out before contact_node's writer had matched grasp_node's reader (67 of 900
    # in one run: grasp_node read the owner 0.3 s after the inputs began).
    identity = ("object_revision", "object_id")
    while get_params(listener, "grasp_node", *identity) != get_params(listener, "contact_node", *identity):
        assert time.monotonic() < deadline and grasp.alive(), grasp.log()[-2000:]
        time.sleep(0.05)
    time.sleep(0.5)

    # A sweep open -> closed -> open every 2 s, each value distinct: contact sets change as the
    # fingers close and open (fresh analyses), and repeat while they hold (republished).
    cable_model = CableModel(hand_config)
    n = int(RATE_HZ * SECONDS)
    half = int(RATE_HZ)
    folds = [0.002 + 0.996 * (k / half if k < half else (2 * half - k - 0.5) / half)
             for k in (i % (2 * half) for i in range(n))]
    angles = [cable_model.wrist_angle_for_fold(s + 1e-7 * i) for i, s in enumerate(folds)]
    start = time.perf_counter()
    for i, a in enumerate(angles):
        while time.perf_counter() < start + i / RATE_HZ:
            time.sleep(0.0002)
        wrist.publish(Float64(data=a))
    quiet = time.monotonic()
    count = -1
    while time.monotonic() - quiet < 2.0:  # until no verdict has arrived for 2 s
        time.sleep(0.1)
        if len(listener.get(topics.VERDICT)) != count:
            count, quiet = len(listener.get(topics.VERDICT)), time.monotonic()
    # Stopped upstream first, each stage once the one before it has exited: a stage's last
    # answers (its drained backlog) reach the next before that one is asked to stop. Stopped
    # side by side, a contact set contact_node published while stopping found grasp_node gone
    # (1 of 900 in one overloaded run, in no counter).
    for p in procs:
        p.interrupt()
        assert p.stop(60) == 0, f"{p.name}:\n{p.log()[-3000:]}"

    published = _number(r"published (\d+) joint states", cable.log())
    c_log, g_log = contact.log(), grasp.log()
    c_received = _number(r"received (\d+); published", c_log)
    c_processed = _number(r"processed (\d+) joint states", c_log)
    c_skipped = _number(r"skipped stale joint states (\d+)", c_log)
    c_dropped = _drops(r"processed \d+ joint states; dropped \{(.*?)\}", c_log)
    c_published = _number(r"published (\d+) contact sets", c_log)
    g_received = _number(r"received (\d+) contact clouds", g_log)
    g_answered = _number(r"answered (\d+)", g_log)
    g_skipped = _number(r"skipped stale contact clouds (\d+)", g_log)
    g_dropped = _drops(r"contact sets; dropped \{(.*?)\}", g_log)
    verdicts = len(listener.get(topics.VERDICT))
    # a string: pytest shows it whole (a dict is cut short), so a failure says which stage lost what
    report = " ".join(f"{k}={v}" for k, v in dict(
        inputs=n, published=published, c_received=c_received, c_processed=c_processed, c_skipped=c_skipped,
        c_dropped=c_dropped, c_published=c_published, g_received=g_received, g_answered=g_answered,
        g_skipped=g_skipped, g_dropped=g_dropped, verdicts=verdicts).items())
    assert published == n, report  # one per input
    # no joint state and no contact set lost between the stages (nothing in no counter) ...
    assert c_received == published, report
    assert g_received == c_published, report
    # ... each stage accounts for every input it received ...
    assert c_received == c_processed + c_skipped and c_processed == c_published + c_dropped, report
    assert g_received == g_answered + g_skipped + g_dropped, report
    # ... and the deep client got every verdict: inputs = verdicts + counted skips.
    assert verdicts == g_answered, report
    assert published == verdicts + c_skipped + c_dropped + g_skipped + g_dropped, report
    # the recorder kept every verdict too
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    in_bag = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert in_bag.get(topics.VERDICT) == verdicts, (in_bag, report)
    # the run is not vacuous. How many inputs get a verdict rather than a counted skip is the
    # machine's speed (on 2 cores: 0.37 to 0.8 of them, depending on the rest of the load), not
    # a property of the nodes: a tenth is far below any run seen.
    assert verdicts > 0.1 * n, report
