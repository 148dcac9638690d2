"""phobos_elevator_ros: ROS 2 Jazzy simulation and telemetry stack for a Phobos space elevator."""

__version__ = '0.1.0'
