"""ROS 2 nodes of phobos_elevator_ros."""
