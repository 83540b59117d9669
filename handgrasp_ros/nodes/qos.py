"""QoS profiles of the suite's topics, and the subscription depths of every node (issue 18).

Publishers keep a reliable history of 100 (:data:`STREAM`), so a recorder or a test client
with a deep queue of its own receives every message. What a *node* takes is bounded by its
subscription: ``KEEP_LAST`` with the depth in :data:`INPUT_DEPTH`. A stage that cannot keep
up therefore processes the newest inputs and the reader's queue overwrites the stale ones
(counted by :class:`SkipCounter`, logged once, in the node's summary at exit); no backlog
grows, so the lag stays bounded by ``depth x`` the stage's time per message.

==============================  =====================  =====  =============================================
topic                           subscriber             depth  why
==============================  =====================  =====  =============================================
``/hand/wrist_angle``,          cable_node             10     ~0.1 ms per message: 10 absorbs a burst
``/hand/cable_excursion``
``/hand/joint_states``          contact_node           5      ~1 ms per message, each yields a verdict:
                                                              at most 5 stale inputs ahead of the newest
``/hand/joint_states``,         kinematics_node        10     FK ~0.2 ms per message
``/grasp/joint_states``
``/grasp/contacts``             grasp_node             5      ~1-4 ms analysis per cloud; newest wins
``/grasp/joint_states``         grasp_node             50     cheap (kept to pair a cloud with the joint
                                                              state of its stamp), so pairing survives
                                                              a burst
``/grasp/object``,              contact_node,          1      a state, not a stream: only the latest
``/grasp/object_pose``          grasp_node, rerun_node        object / pose matters
every topic                     rerun_node             10     callbacks only keep the latest message; the
                                                              recording is written off the callback path
``/robot_description``,         any                    1      latched (:data:`LATCHED`)
``/grasp/force_closure``
==============================  =====================  =====  =============================================
"""

from __future__ import annotations

from collections import Counter

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from handgrasp_ros import topics

#: Publishers of streams: reliable, a history of 100 for readers that want every message.
STREAM = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)

#: Latched: a late subscriber still gets the last message (/robot_description, /grasp/force_closure).
LATCHED = QoSProfile(
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
)

#: Latched stream (/grasp/force_closure): transient local, but a history of 100 so that a slow
#: reliable reader does not lose results overwritten before they were acknowledged (seen with
#: depth 1 while recording under load); a late subscriber still gets the latest.
LATCHED_STREAM = QoSProfile(
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
)

#: (node, topic) -> KEEP_LAST depth of that node's subscription (table in the module doc).
INPUT_DEPTH: dict[tuple[str, str], int] = {
    ("cable_node", topics.WRIST_ANGLE): 10,
    ("cable_node", topics.CABLE_EXCURSION): 10,
    ("contact_node", topics.JOINT_STATES): 5,
    ("kinematics_node", topics.JOINT_STATES): 10,
    ("kinematics_node", topics.GRASP_JOINT_STATES): 10,
    ("grasp_node", topics.CONTACTS): 5,
    ("grasp_node", topics.GRASP_JOINT_STATES): 50,
}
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


class SkipCounter:
    """Counts the inputs a KEEP_LAST queue overwrote before the node took them.

    Call :meth:`seen` with each message's info (the second argument rclpy passes to a
    subscription callback taking two): a jump in the publication sequence number of more
    than one is that many skipped messages. A sequence number that goes back means another
    publisher (or a restarted one): the count restarts from it, so with several publishers
    on one topic the count is a lower bound.
    """

    #: ``rmw``'s value for an unsupported sequence number.
    UNSUPPORTED = 2**64 - 1

    def __init__(self, bad=None) -> None:
        self.skipped: Counter[str] = Counter()
        self._last: dict[str, int] = {}
        self._bad = bad

    def seen(self, topic: str, info) -> int:
        """Record one taken message of ``topic``; returns how many were skipped before it."""
        try:
            seq = int(info["publication_sequence_number"])
        except (TypeError, KeyError, ValueError):
            return 0
        if seq in (0, self.UNSUPPORTED):
            return 0
        last = self._last.get(topic)
        self._last[topic] = seq
        if last is None or seq <= last:
            return 0
        n = seq - last - 1
        if n > 0:
            self.skipped[topic] += n
            if self._bad is not None:
                self._bad.warn_once(f"skipped stale {topic}",
                                    f"this node fell behind and skipped {n} stale {topic} message(s) to take the newest")
        return n

    @property
    def total(self) -> int:
        return sum(self.skipped.values())
