"""QoS profiles of the suite's topics."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Streams: reliable, keep the last 100 (joint states at up to 1 kHz must not drop).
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
