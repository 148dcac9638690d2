"""ROS-free physics core of phobos_elevator_ros.

Everything here takes and returns plain SI floats and NumPy arrays (metres, seconds,
kilograms, radians, newtons) and never imports rclpy; the ROS nodes are thin adapters over it.
"""

from .integration import kernel_cache

kernel_cache.refresh()
