"""ROS-free physics core of phobos_elevator_ros.

Everything here takes and returns plain SI floats and NumPy arrays (metres, seconds,
kilograms, radians, newtons) and never imports rclpy; the ROS nodes are thin adapters over it.
Its kernels are made with `integration.kernel_cache.njit`, which keeps Numba's cache of them
consistent with the sources.
"""
