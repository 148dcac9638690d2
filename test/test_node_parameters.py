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


def test_parameter_service_of_a_running_node_refuses_bad_values(tmp_path):
    """As `ros2 param set` does: the parameter service of a node in another process."""
    import os
    import subprocess
    import sys
    import time
    import rclpy.executors
    from rclpy.parameter_client import AsyncParameterClient
    proc = subprocess.Popen([sys.executable, '-m', 'phobos_elevator_ros.nodes.climber_controller',
                             '--ros-args', '-p', 'use_sim_time:=true'], env=os.environ.copy(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('param_tool', context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        client = AsyncParameterClient(node, 'climber_controller')
        assert client.wait_for_services(timeout_sec=20.0)

        def call(future):
            deadline = time.monotonic() + 10.0
            while not future.done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            return future.result()

        refused = call(client.set_parameters([Parameter('ramp_time_s', value=1e7)]))
        assert not refused.results[0].successful
        assert 'ramp_time_s' in refused.results[0].reason
        kept = call(client.get_parameters(['ramp_time_s']))
        assert kept.values[0].double_value == 25.0
        accepted = call(client.set_parameters([Parameter('ramp_time_s', value=30.0)]))
        assert accepted.results[0].successful
        assert proc.poll() is None                       # still running
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
        proc.terminate()
        proc.wait(10)
