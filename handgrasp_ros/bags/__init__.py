"""rosbag2 bags (MCAP, metadata version 9) without rclpy: write, read, salvage a crashed recording.

``BagWriter`` writes what ``ros2 bag play`` reads; ``BagReader`` reads MCAP and sqlite3 bags;
``salvage_mcap`` reads a recording that was killed before it was finalised. Every failure is a
:class:`handgrasp_ros.exceptions.BagError` with a one-line message.
"""

from handgrasp_ros.bags.qos import default_qos, is_latched, make_qos
from handgrasp_ros.bags.reader import BagMessage, BagReader, BagTopic
from handgrasp_ros.bags.salvage import salvage_mcap
from handgrasp_ros.bags.typedefs import message_definition
from handgrasp_ros.bags.writer import BagWriter

__all__ = [
    "BagMessage", "BagReader", "BagTopic", "BagWriter",
    "default_qos", "is_latched", "make_qos", "message_definition", "salvage_mcap",
]
