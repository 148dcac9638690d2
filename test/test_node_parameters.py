"""Scenario parameters on a live node: declared with descriptors, refused when invalid."""

import rclpy
import rclpy.context
from rclpy.parameter import Parameter

from phobos_elevator_ros.nodes.climber_controller import ClimberController


def test_live_parameter_sets_are_validated_like_the_file():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = ClimberController(context=context)
        descriptor = node.describe_parameter('m1_kg')
        assert 'kg' in descriptor.description
        assert descriptor.additional_constraints.startswith('(0')
        bad = node.set_parameters([Parameter('m1_kg', value=-1.0)])[0]
        assert not bad.successful and 'm1_kg' in bad.reason
        assert node.get_parameter('m1_kg').value == 10.0           # old value kept
        cross = node.set_parameters([Parameter('reel_target_m', value=2e5)])[0]
        assert not cross.successful and 'total_length_m' in cross.reason
        good = node.set_parameters([Parameter('command_timeout_s', value=3.0)])[0]
        assert good.successful and node.scenario.command_timeout_s == 3.0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
