#!/usr/bin/env python3
"""Build and spin the elevator graph from a plain rclpy script (no launcher).

    python examples/run_graph_from_script.py                       # classical ascent to 3 km
    python examples/run_graph_from_script.py hovering-ascent --set reel_target_m=2000 --bag b

The dynamics, the built-in climber controller and the bag recorder run in one
SingleThreadedExecutor; the script waits for the dynamics' latched /elevator/termination,
then destroys the nodes (the recorder last, which closes the bag).
"""

import argparse
from pathlib import Path
import time

from diagnostic_msgs.msg import DiagnosticStatus
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.nodes.climber_controller import ClimberController
from phobos_elevator_ros.nodes.dynamics_node import ElevatorDynamics
from phobos_elevator_ros.nodes.qos import known_topics, qos_profile
from phobos_elevator_ros.nodes.recorder import BagRecorder
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('scenario', nargs='?', default='classical-ascent',
                        metavar='SCENARIO_OR_FILE')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE')
    parser.add_argument('--bag', type=Path, default=None, metavar='DIR')
    parser.add_argument('--max-wall', type=float, default=600.0, metavar='S')
    args = parser.parse_args()
    overrides = {'reel_target_m': 3000.0} if args.scenario == 'classical-ascent' else {}
    overrides.update(scenario.parse_override(item) for item in args.set)
    s = scenario.load(args.scenario, overrides)
    bag = args.bag or Path('runs') / f'{s.scenario}-script-bag'

    params = [Parameter(name, value=value) for name, value in s.as_parameters().items()]
    sim_time = [Parameter('use_sim_time', value=True)]

    rclpy.init()
    # joint-state readers the dynamics waits for: the recorder, the controller, this script
    dynamics = ElevatorDynamics(parameter_overrides=params + [
        Parameter('wait_for_subscribers', value=3)])
    controller = ClimberController(parameter_overrides=params + sim_time)
    recorder = BagRecorder(topics=known_topics(), parameter_overrides=params + sim_time + [
        Parameter('bag_path', value=str(bag))])

    # the script's own node: the last state and the run's end
    monitor = rclpy.create_node('run_graph_from_script')
    seen = {}
    monitor.create_subscription(JointState, ifc.JOINT_STATES,
                                lambda msg: seen.update(state=msg), qos_profile(ifc.RELIABLE))
    monitor.create_subscription(DiagnosticStatus, ifc.TERMINATION,
                                lambda msg: seen.update(end=msg), qos_profile(ifc.LATCHED))

    executor = SingleThreadedExecutor()
    for node in (recorder, dynamics, controller, monitor):
        executor.add_node(node)
    deadline = time.monotonic() + args.max_wall
    while 'end' not in seen and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    drain = time.monotonic() + 0.5          # let the recorder take the last messages
    while time.monotonic() < drain:
        executor.spin_once(timeout_sec=0.02)

    for node in (monitor, controller, dynamics, recorder):     # the recorder last
        executor.remove_node(node)
        node.destroy_node()
    rclpy.shutdown()

    end, state = seen.get('end'), seen.get('state')
    if end is None:
        print(f'no termination within {args.max_wall:g} s of wall time')
        return 1
    values = {kv.key: kv.value for kv in end.values}
    print(f'{s.scenario}: {end.message} at t = {float(values["t_s"]):.1f} s '
          f'({values["detail"]})')
    if state is not None:
        for name, pos, vel, effort in zip(state.name, state.position, state.velocity,
                                          state.effort):
            unit = ('rad', 'rad/s') if name.endswith('angle') else ('m', 'm/s')
            extra = f', tension {effort:.4f} N' if name.endswith('length') else ''
            print(f'  {name:15s} {pos:+.6f} {unit[0]}, {vel:+.6f} {unit[1]}{extra}')
    print(f'bag: {bag}')
    return 0 if end.message == 'completed' else 1


if __name__ == '__main__':
    raise SystemExit(main())
