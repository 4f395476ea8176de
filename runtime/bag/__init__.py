"""Flight recording as ROS 2 bags (rosbags), reading them back as Ticks, recovery, info and ROS 1 export."""

from runtime.bag.errors import BagError
from runtime.bag.export import export_ros1
from runtime.bag.info import bag_info
from runtime.bag.reader import DEFAULT_TOPICS, MAVROS_REALSENSE, Flight, TopicMap, read_flight
from runtime.bag.recorder import TOPICS, Recorder
from runtime.bag.recovery import Recovered, recover
from runtime.bag.types import typestore

__all__ = [
    'DEFAULT_TOPICS',
    'MAVROS_REALSENSE',
    'TOPICS',
    'BagError',
    'Flight',
    'Recorder',
    'Recovered',
    'TopicMap',
    'bag_info',
    'export_ros1',
    'read_flight',
    'recover',
    'typestore',
]
