"""rosbag2-compatible MCAP bags: a writer (what `ros2 bag record -s mcap` writes) and a reader."""

from .reader import read_messages, topic_counts
from .writer import RecordingError, Rosbag2McapWriter

__all__ = ['RecordingError', 'Rosbag2McapWriter', 'read_messages', 'topic_counts']
