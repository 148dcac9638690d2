"""Every built-in scenario through `ros2 launch phobos_elevator_ros elevator.launch.py`, whole.

    make launch-check          # pytest -m launch_all: setup.cfg's addopts leaves it out otherwise

Each run to its natural end with the real `ros2 launch` (test/ros2_helpers.py), as a user starts
it: exit status 0, every launched node finished cleanly, the termination the scenario ends with,
the bag closed and complete (every file whole, metadata.yaml's counts, every state the dynamics
counted), and its summary that of `simulate` (the core) for the same scenario. About 10 minutes of
wall time on 2 shared cores, two runs at a time of one to three minutes each (docs/ros2-tools.md),
so it is not in `make test` nor in CI.

The graph and the core agree to 1e-9 where both follow the same reel law (libration_damping's
sampled command, the controlled retrieval); under the three-phase law the graph's reel follows
the controller's command, a quintic Hermite through 8 points a ramp
(`reel_law.ThreePhaseReel.command_points`), where the core follows the cosine ramps: over a whole
run the tensions' extremes then differ by up to 1.2e-4 of their value and the angles by 1e-6 rad
(measured, classical-descent and classical-ascent). A slack event's tension minimum is where the
graph's control step lands past the crossing, the core's where it finds the event: 5e-4 N apart
(hovering-descent).
"""

import json
import time

from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.layout import open_bag
from phobos_elevator_ros.bag.summary import bag_summary, read_run
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate
from phobos_elevator_ros.nodes.graph import node_names
import pytest
from ros2_helpers import ended_cleanly, Ros2Launch, SKIP_WITHOUT_TOOLS, tools_environment

pytestmark = [SKIP_WITHOUT_TOOLS, pytest.mark.launch_all]
# how each built-in scenario ends (its file's purpose, docs/scenarios): the descent's end-mass
# goes slack on the way in (paper section 5.4); the probes' flights end on Mars
ENDS = {'classical-ascent': 'completed', 'classical-ascent-shaped': 'completed',
        'classical-descent': 'completed', 'hovering-ascent': 'completed',
        'hovering-ascent-taut': 'completed', 'hovering-descent': 'slack_segment',
        'hovering-retrieval-controlled': 'completed', 'probe-landing': 'completed',
        'probe-release': 'completed'}
LAUNCH_TIMEOUT_S = 900.0
ANGLE_TOL_RAD = 1e-5
TENSION_TOL = 1e-3             # of the run's largest tension
LENGTH_TOL_M = 1e-4


@pytest.fixture(scope='module')
def tools():
    return tools_environment()


def test_every_built_in_scenario_is_checked():
    assert sorted(ENDS) == scenario.builtin_names()


def core_summary(name: str, t_end_s: float) -> dict:
    """Return `simulate`'s summary of the scenario, held to the graph's end if that is later.

    The graph ends at the telemetry instant after the law's end and hold (reel_law's t_end is
    not one): the core then holds as long.
    """
    s = scenario.load(name)
    core = simulate(s).summary
    if t_end_s > core['t_end_s']:
        core = simulate(s.with_values(
            hold_time_s=s.hold_time_s + t_end_s - core['t_end_s'])).summary
    return core


@pytest.mark.parametrize('name', sorted(ENDS))
def test_ros2_launch_runs_the_scenario_to_its_end(tools, name, tmp_path):
    bag = tmp_path / 'bag'
    start = time.monotonic()
    launch = Ros2Launch(tools, tmp_path / 'launch.log', 0, scenario=name, bag=bag)
    try:
        status, output = launch.finish(LAUNCH_TIMEOUT_S)
    finally:
        launch.close()
    wall = time.monotonic() - start
    print(f'{name}: ros2 launch ended by itself after {wall:.0f} s of wall time')
    assert status == 0, output[-3000:]
    s = scenario.load(name)
    from phobos_elevator_ros.nodes.launch_file import EXECUTABLES  # ros2 launch's `launch`

    ended_cleanly(output, [EXECUTABLES[n] for n in node_names(s, True)])
    assert 'bag closed' in output and 'run failed' not in output
    # closed and complete: every file whole, metadata.yaml's counts those of the files
    counts = open_bag(bag).counts()
    recorded = bag_summary(bag)
    assert json.loads((bag / 'summary.json').read_text()) == recorded
    assert not list(tmp_path.glob('.*.params.yaml'))
    term = recorded['termination']
    assert term['reason'] == ENDS[name], term
    # every state the dynamics counted, and a /tf with each
    states = int(read_run(bag)['termination']['joint_states'])
    assert counts[ifc.JOINT_STATES] == counts[ifc.TF] == states
    core = core_summary(name, recorded['t_end_s'])
    compared = {'theta1_rad': ANGLE_TOL_RAD, 'theta2_rad': ANGLE_TOL_RAD, 'l1_m': LENGTH_TOL_M,
                'l2_m': LENGTH_TOL_M}
    largest = max(core['tension1_N']['max'], core['tension2_N']['max'])
    compared.update(dict.fromkeys(('tension1_N', 'tension2_N'), TENSION_TOL * largest))
    skipped = set()
    if core['termination']['reason'] == 'released':
        # the core ends at the release; the graph releases at the control instant after the
        # length is reached and ends once the probe's outcome is in: 'completed', a control
        # period later, the station alone meanwhile (its final values and tether 1's least
        # tension are after the release)
        assert 0.0 <= recorded['t_end_s'] - core['t_end_s'] <= s.control_period_ns / 1e9
        skipped = {('tension1_N', 'min')} | {(key, 'final') for key in compared}
    else:
        assert core['termination']['reason'] == term['reason']
        assert recorded['t_end_s'] == pytest.approx(core['t_end_s'], abs=1e-3)
    assert recorded['slack_events'] == core['slack_events']
    for key, tol in compared.items():
        for stat, value in core[key].items():
            if (key, stat) not in skipped:
                assert recorded[key][stat] == pytest.approx(value, abs=tol), (key, stat)
    if core['probe'] is not None:
        probe = recorded['probe']
        assert probe['outcome'] == core['probe']['outcome']
        for key in ('time_of_flight_s', 'periapsis_altitude_km'):
            assert probe[key] == pytest.approx(core['probe'][key], rel=1e-6), key
