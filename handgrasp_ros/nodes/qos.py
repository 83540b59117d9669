"""QoS profiles of the suite's topics."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Streams: reliable, keep the last 100 (joint states at up to 1 kHz must not drop).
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
