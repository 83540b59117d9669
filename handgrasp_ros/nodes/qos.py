"""QoS profiles of the suite's topics, and the subscription depths of every node (issue 18).

Publishers keep a reliable history of 1,000 (:data:`STREAM`), so a recorder or a test client
with a deep queue of its own receives every message: a sample the transport failed to deliver
to one reader (its receive thread not scheduled in time on a loaded machine) is sent again when
the writer learns of the gap, which can be a few hundred ms later; with 100, a 300 Hz pipeline
had overwritten it by then (bag_recorder lost 8-1,265 of ~25,000 messages per 10 s run at
load ~10, none with 1,000; ``python -m bench.bench_bags --pipeline-only``). What a *node* takes is bounded by its
subscription: ``KEEP_LAST`` with the depth in :data:`INPUT_DEPTH`. contact_node and
grasp_node also work off their stream on a thread
(:class:`~handgrasp_ros.nodes.input_queue.InputQueue`, :data:`STAGE_MAX_AGE_S`,
:data:`STAGE_QUEUE_DEPTH`): their callbacks only queue (microseconds; their subscriptions are
1,000 deep so that an executor kept from the GIL for seconds on an overloaded machine still
finds every input there), and a stage that cannot keep up skips the inputs that waited longer than
:data:`STAGE_MAX_AGE_S` (counted, logged once, in the node's summary at exit): no backlog
grows, the lag stays bounded by that age plus one input's time, and a short burst of fresh
inputs (a bag player catching up) is worked off whole. A queue depth of 20 cut such bursts
to their tail: 23 of a replay's 201 verdicts were lost on this 2-core machine.

==============================  =====================  =====  =============================================
topic                           subscriber             depth  why
==============================  =====================  =====  =============================================
``/hand/wrist_angle``,          cable_node             1000   ~0.1 ms per message: absorbs a stall
``/hand/cable_excursion``
``/hand/joint_states``          contact_node           1000   the callback only queues; the stage skips
                                                              inputs older than STAGE_MAX_AGE_S (0.5 s)
``/hand/joint_states``,         kinematics_node        1000   FK ~0.2 ms per message: a burst after an
``/grasp/joint_states``                                       upstream stall (0.25 s seen) is taken whole
``/grasp/contacts``             grasp_node             1000   ~1-5 ms analysis per cloud; as contact_node
``/grasp/joint_states``         grasp_node             1000   cheap (kept to pair a cloud with the joint
                                                              state of its stamp)
``/grasp/object``,              contact_node,          1      a state, not a stream: only the latest
``/grasp/object_pose``          grasp_node, rerun_node        object / pose matters
every topic                     rerun_node             10     callbacks only keep the latest message; the
                                                              recording is written off the callback path
``/robot_description``,         any                    1      latched (:data:`LATCHED`)
``/grasp/force_closure``
==============================  =====================  =====  =============================================

Every stream subscription is 1,000 deep (3.3 s at 300 Hz; it was 100): on a machine busier than
its cores a node's executor thread can wait for the GIL or the CPU past 0.33 s, and a KEEP_LAST
reader overwrites what it has not taken with no count anywhere (in a full test run beside other
work, 74 of 900 contact sets never reached grasp_node's callback, 7 of 900 wrist angles
cable_node's).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from handgrasp_ros import topics

#: Publishers of streams: reliable, a history of 1,000 for readers that want every message
#: (3.3 s at 300 Hz: time for a reader to get a sample the transport dropped sent again).
STREAM = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)

#: Latched: a late subscriber gets the latest message only (depth 1), never a stale history
#: (/robot_description, /grasp/force_closure). A recorder that must keep every result subscribes
#: /grasp/verdict (a stream; its force_closure key carries the same value with the stamp).
LATCHED = QoSProfile(
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
)

#: (node, topic) -> KEEP_LAST depth of that node's subscription (table in the module doc).
INPUT_DEPTH: dict[tuple[str, str], int] = {
    ("cable_node", topics.WRIST_ANGLE): 1000,
    ("cable_node", topics.CABLE_EXCURSION): 1000,
    ("contact_node", topics.JOINT_STATES): 1000,
    ("kinematics_node", topics.JOINT_STATES): 1000,
    ("kinematics_node", topics.GRASP_JOINT_STATES): 1000,
    ("grasp_node", topics.CONTACTS): 1000,
    ("grasp_node", topics.GRASP_JOINT_STATES): 1000,
}
#: contact_node's and grasp_node's work queues: inputs older than this are skipped, s.
STAGE_MAX_AGE_S = 0.5
#: ... and at most this many wait (a memory bound: 5 s at 200 Hz).
STAGE_QUEUE_DEPTH = 1000
#: Depth of the object topics for every node (a state: the latest wins).
OBJECT_DEPTH = 1
#: Depth of every rerun_node subscription.
RERUN_DEPTH = 10


def input_qos(node: str, topic: str) -> QoSProfile:
    """The reliable KEEP_LAST profile of ``node``'s subscription to ``topic`` (see :data:`INPUT_DEPTH`)."""
    if topic in (topics.OBJECT_MESH, topics.OBJECT_POSE):
        depth = OBJECT_DEPTH
    elif node == "rerun_node":
        depth = RERUN_DEPTH
    else:
        depth = INPUT_DEPTH.get((node, topic), 10)
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
