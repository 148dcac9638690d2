r"""The whole elevator graph, one process per node, run to its end; then the launch ends.

    ros2 launch phobos_elevator_ros elevator.launch.py scenario:=classical-ascent \\
        bag:=runs/my-bag controller:=true set:="reel_target_m=3000.0"

The arguments, the start-up checks and the end: phobos_elevator_ros/nodes/launch_file.py
(docs/ros2-tools.md).
"""

from phobos_elevator_ros.nodes.launch_file import generate_launch_description

__all__ = ['generate_launch_description']
