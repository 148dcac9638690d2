"""Scenario parameters on a live node.

Fixed ones are read-only, live ones are validated like the file and take effect; `use_sim_time`
cannot turn the /clock owner onto its own clock.
"""

from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.nodes import conversions as conv
from phobos_elevator_ros.nodes.climber_controller import ClimberController
from phobos_elevator_ros.nodes.dynamics_node import ElevatorDynamics
import rclpy
import rclpy.context
from rclpy.parameter import Parameter


def _with_node(node_class, check):
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = node_class(context=context)
        try:
            check(node)
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_fixed_scenario_parameters_are_read_only_with_the_reason():
    def check(node):
        descriptor = node.describe_parameter('m1_kg')
        assert 'kg' in descriptor.description and descriptor.read_only
        assert descriptor.additional_constraints.startswith('(0')
        for name, value in (('telemetry_rate_hz', 0.02), ('m2_kg', 12), ('m1_kg', -1.0)):
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful and 'read-only' in result.reason and name in result.reason
        assert node.get_parameter('m2_kg').value == 100.0 and node.scenario.m2_kg == 100.0
        assert node.get_parameter('telemetry_rate_hz').value == 1.0 / 60.0
    _with_node(ClimberController, check)
    _with_node(ElevatorDynamics, check)


def test_live_parameters_are_validated_and_take_effect():
    def check(node):
        refused = node.set_parameters([Parameter('max_reel_speed_mps', value=0.1)])[0]
        assert not refused.successful and 'reel_speed_mps' in refused.reason
        assert node.scenario.max_reel_speed_mps == 10.0
        # a whole number stays a double
        whole = node.set_parameters([Parameter('command_timeout_s', value=12)])[0]
        assert whole.successful and node.get_parameter('command_timeout_s').value == 12.0
        assert node.get_parameter('command_timeout_s').type_ == Parameter.Type.DOUBLE
        assert node.scenario.command_timeout_s == 12.0
        # a command at 3 m/s passes a 10 m/s limit, not the 2 m/s one set live
        command = conv.reel_command_cdr(0, 'tether1_length', [(0.0, 10.0, 0.0, 0.0),
                                                              (60.0, 100.0, 3.0, 0.0)])
        node.command_callback(command)
        accepted = node.stepping.pending
        assert node.rejected == 0 and accepted[-1] == (60.0, 100.0, 3.0, 0.0)
        assert node.set_parameters([Parameter('max_reel_speed_mps', value=2.0)])[0].successful
        node.command_callback(command)
        assert node.rejected == 1            # the period goes on with the last valid command
        assert node.stepping.pending is accepted
    _with_node(ElevatorDynamics, check)


def test_the_clock_owner_refuses_sim_time():
    def check(node):
        result = node.set_parameters([Parameter('use_sim_time', value=True)])[0]
        assert not result.successful and 'use_sim_time' in result.reason
        assert node.get_parameter('use_sim_time').value is False
        assert not node.get_clock().ros_time_is_active
    _with_node(ElevatorDynamics, check)


def test_parameter_service_of_a_running_node_refuses_fixed_values():
    """As `ros2 param set` does: the parameter service of a node in another process."""
    import os
    import subprocess
    import sys

    from graph_helpers import UserTool
    from rclpy.parameter_client import AsyncParameterClient
    # a lone node ends its run (and exits) when no command comes: not within this test
    proc = subprocess.Popen([sys.executable, '-m', 'phobos_elevator_ros.nodes.dynamics_node',
                             '--ros-args', '-p', 'command_timeout_s:=3600.0'],
                            env=os.environ.copy(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        with UserTool('param_tool') as tool:
            client = AsyncParameterClient(tool.node, ifc.DYNAMICS_NODE)
            assert client.wait_for_services(timeout_sec=20.0)
            refused = tool.call(client.set_parameters([Parameter('ramp_time_s', value=30.0)]))
            assert not refused.results[0].successful
            assert 'read-only' in refused.results[0].reason
            assert 'ramp_time_s' in refused.results[0].reason
            kept = tool.call(client.get_parameters(['ramp_time_s']))
            assert kept.values[0].double_value == 25.0
            accepted = tool.call(client.set_parameters([Parameter('max_reel_accel_mps2',
                                                                  value=0.5)]))
            assert accepted.results[0].successful
            now = tool.call(client.get_parameters(['max_reel_accel_mps2']))
            assert now.values[0].double_value == 0.5
            assert proc.poll() is None                       # still running
    finally:
        proc.terminate()
        proc.wait(10)
