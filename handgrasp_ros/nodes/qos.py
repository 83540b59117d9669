"""QoS profiles of the suite's topics, and the subscription depths of every node (issue 18).

Publishers keep a reliable history of 100 (:data:`STREAM`), so a recorder or a test client
with a deep queue of its own receives every message. What a *node* takes is bounded by its
subscription: ``KEEP_LAST`` with the depth in :data:`INPUT_DEPTH`. contact_node and
grasp_node also work off their stream on a thread with a queue of the same depth
(:class:`~handgrasp_ros.nodes.input_queue.InputQueue`): a stage that cannot keep up
processes the newest inputs and drops the stale ones (counted, logged once, in the node's
summary at exit); no backlog grows, so the lag stays bounded by ``depth x`` the stage's
time per message.

==============================  =====================  =====  =============================================
topic                           subscriber             depth  why
==============================  =====================  =====  =============================================
``/hand/wrist_angle``,          cable_node             10     ~0.1 ms per message: 10 absorbs a burst
``/hand/cable_excursion``
``/hand/joint_states``          contact_node           20     ~1 ms per message, each yields a verdict:
                                                              0.2 s of a 100 Hz stream rides out a load
                                                              spike on a shared machine (a replayed bag
                                                              keeps every verdict); lag bounded ~20 ms
``/hand/joint_states``,         kinematics_node        10     FK ~0.2 ms per message
``/grasp/joint_states``
``/grasp/contacts``             grasp_node             20     ~1-4 ms analysis per cloud; as above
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

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from handgrasp_ros import topics

#: Publishers of streams: reliable, a history of 100 for readers that want every message.
STREAM = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)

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
    ("cable_node", topics.WRIST_ANGLE): 10,
    ("cable_node", topics.CABLE_EXCURSION): 10,
    ("contact_node", topics.JOINT_STATES): 20,
    ("kinematics_node", topics.JOINT_STATES): 10,
    ("kinematics_node", topics.GRASP_JOINT_STATES): 10,
    ("grasp_node", topics.CONTACTS): 20,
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
