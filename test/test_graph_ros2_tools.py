"""The package with the real ROS 2 tools: `ros2 launch`, `ros2 node/topic/param/service/pkg`.

The tools are the wheels of the shared ros2-tools folder (its README), installed into the
venv running the tests when it lacks them; the tests skip, with the reason, where that folder is
absent. Three shortened runs through `ros2 launch phobos_elevator_ros elevator.launch.py`, each
on a spare domain of the worker (conftest.worker_domain 1, 2, 3), run at once while the checks
use a hovering free run on the test domain (one graph shared by those checks, ended by a
Ctrl-C); a run failing at start-up follows the classical one on its domain. Every `ros2` verb
here runs with the daemon, which is stopped at the end on each domain used.
"""

import math
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from conftest import worker_domain
from graph_helpers import EXAMPLES, raw_messages, wait_for
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import bag_summary, read_run
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
import pytest
from ros2_helpers import (
    ended_cleanly,
    PKG,
    ROOT,
    ROS2,
    Ros2Launch,
    SKIP_WITHOUT_TOOLS,
    tools_environment,
)

pytestmark = SKIP_WITHOUT_TOOLS
NODE_EXECUTABLES = {'elevator_dynamics', 'climber_controller', 'separation', 'probe_propagator',
                    'recorder'}
SHORT_CLASSICAL = 'reel_target_m=3000.0'
SHORT_RELEASE = ('reel_speed_mps=10.0 ramp_time_s=5000.0 reel_target_m=1450000.0 '
                 'release_length_m=1450000.0 command_timeout_s=60.0')
# the live graph: a hovering ascent in free run, 400 times faster than real time, a joint
# state every 60 s of sim time: 6.7 a second; 5 km reeled out, then held: 275 s of wall time
# (swings within 0.2 rad, whatever the commands' lag) to its end, which the checks (the
# release, a call, last) come before; then a SIGINT ends it
LIVE = {'stepping': 'free_run', 'real_time_factor': 400.0, 'telemetry_rate_hz': 1.0 / 60.0,
        'reel_target_m': 5000.0, 'hold_time_s': 100000.0, 'probe_max_time_s': 2000.0}
ORBIT = MarsPhobosOrbit()


def domain(offset: int) -> str:
    """Return the test domain (offset 0) or a spare one of the worker (conftest.worker_domain)."""
    return worker_domain(offset)


@pytest.fixture(scope='module')
def tools():
    """Return the environment of the venv's ros2 tools; stop their daemons at the end."""
    env = tools_environment()
    yield env
    for offset in range(4):
        subprocess.run([str(ROS2), 'daemon', 'stop'], env={**env, 'ROS_DOMAIN_ID': domain(offset)},
                       capture_output=True, timeout=60)


def ros2(env, *args, offset=0, timeout=60.0) -> subprocess.CompletedProcess:
    """`ros2 ARGS` on the test domain + offset, to its end."""
    return subprocess.run([str(ROS2), *args], env={**env, 'ROS_DOMAIN_ID': domain(offset)},
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope='module')
def runs(tools, tmp_path_factory):
    """Start the three shortened runs at once, on domains + 1, + 2, + 3.

    {name: (Ros2Launch, its bag)}, and 'controller': the external controller's Popen.
    """
    root = tmp_path_factory.mktemp('ros2_launch')
    controller_log = open(root / 'controller.log', 'w')
    controller = subprocess.Popen(
        [sys.executable, str(EXAMPLES / 'external_controller.py'), '--scenario',
         'classical-ascent', '--set', SHORT_CLASSICAL], cwd=ROOT, stdout=controller_log,
        stderr=subprocess.STDOUT, env={**tools, 'ROS_DOMAIN_ID': domain(3)})
    started = {}
    for offset, (name, scenario_name, extra) in enumerate(
            (('classical', 'classical-ascent', {'set': SHORT_CLASSICAL}),
             ('release', 'probe-release', {'set': SHORT_RELEASE}),
             ('external', 'classical-ascent', {'set': SHORT_CLASSICAL,
                                               'controller': 'false'})), start=1):
        bag = root / f'{name}-bag'
        started[name] = (Ros2Launch(tools, root / f'{name}.log', offset, scenario=scenario_name,
                                    bag=bag, **extra), bag)
    yield {**started, 'controller': controller}
    for run, _ in started.values():
        run.close()
    if controller.poll() is None:
        controller.kill()
        controller.wait()
    controller_log.close()


@pytest.fixture(scope='module')
def live(tools, runs, tmp_path_factory):
    """Start a hovering free run on the test domain: its Ros2Launch, running while checked."""
    bag = tmp_path_factory.mktemp('ros2_live') / 'bag'
    graph = Ros2Launch(tools, bag.parent / 'live.log', 0, scenario='hovering-ascent', bag=bag,
                       set=' '.join(f'{name}={value}' for name, value in LIVE.items()))
    # the first joint state: the graph has started
    graph.first_state = ros2(tools, 'topic', 'echo', '--once', '--timeout', '150',
                             ifc.JOINT_STATES, 'sensor_msgs/msg/JointState', timeout=180).stdout
    assert graph.first_state and graph.process.poll() is None, graph.output()[-3000:]
    graph.bag = bag
    yield graph
    graph.close()


def wait_for_output(check, what, timeout=60.0):
    """Repeat a ros2 verb (`check()` -> CompletedProcess or None) until it returns one."""
    found = []
    wait_for(lambda: found.append(check()) or found[-1] is not None, timeout, what, poll_s=0.5)
    return found[-1]


# -- the live graph ------------------------------------------------------------------------
def test_pkg_executables_lists_the_five_nodes(tools):
    done = ros2(tools, 'pkg', 'executables', PKG)
    assert done.returncode == 0, done.stderr
    listed = {line.split()[1] for line in done.stdout.splitlines() if line.startswith(PKG)}
    assert NODE_EXECUTABLES <= listed, done.stdout


def test_node_list_shows_the_phobos_nodes(tools, live):
    wanted = {ifc.RECORDER_NODE, ifc.DYNAMICS_NODE, ifc.CONTROLLER_NODE, ifc.SEPARATION_NODE}

    def listed():
        done = ros2(tools, 'node', 'list')
        names = {line.strip().lstrip('/') for line in done.stdout.splitlines()}
        return done if wanted <= names else None
    done = wait_for_output(listed, f'ros2 node list to show {sorted(wanted)}')
    assert all(name.startswith('/phobos_') or name.startswith('/launch_ros')
               for name in done.stdout.split()), done.stdout


def test_topic_echo_once_gets_a_joint_state_and_a_marker_array(tools, live):
    state = live.first_state                 # the fixture's `ros2 topic echo --once`
    assert f'frame_id: {ifc.PHOBOS_FIXED}' in state
    assert all(f'- {joint}' in state for joint in ifc.JOINTS), state
    done = ros2(tools, 'topic', 'echo', '--once', '--timeout', '30', '--no-arr', ifc.MARKERS,
                'visualization_msgs/msg/MarkerArray')
    assert done.returncode == 0, done.stderr
    # the array's markers, one line: '<sequence type: visualization_msgs/msg/Marker, length: N>'
    assert re.match(r"markers: '<sequence type: visualization_msgs/msg/Marker, length: [1-9]",
                    done.stdout), done.stdout[:500]


def test_topic_echo_once_gets_the_tf_frames(tools, live):
    done = ros2(tools, 'topic', 'echo', '--once', '--timeout', '30', ifc.TF,
                'tf2_msgs/msg/TFMessage')
    assert done.returncode == 0, done.stderr
    frames = re.findall(r'frame_id: (\w+)\n\s+child_frame_id: (\w+)', done.stdout)
    assert frames == [(ifc.MARS_INERTIAL, ifc.PHOBOS_FIXED),
                      *((ifc.PHOBOS_FIXED, frame) for frame in ifc.MASS_FRAMES)], done.stdout
    # Phobos from Mars: between the orbit's periapsis and apoapsis
    x, y = (float(v) for v in re.search(r'translation:\n\s+x: (\S+)\n\s+y: (\S+)',
                                        done.stdout).groups())
    a, e = ORBIT.semi_major_axis, ORBIT.eccentricity
    assert a * (1 - e) <= math.hypot(x, y) <= a * (1 + e), (x, y)


def test_topic_hz_of_the_joint_states_is_the_free_run_rate(tools, live):
    rate = LIVE['real_time_factor'] * LIVE['telemetry_rate_hz']        # 6.7 Hz
    hz = subprocess.Popen([str(ROS2), 'topic', 'hz', '--window', '15', ifc.JOINT_STATES],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          env={**tools, 'ROS_DOMAIN_ID': domain(0)})
    rates = []
    try:
        deadline = time.monotonic() + 60.0
        for line in hz.stdout:           # one line per second once messages come
            found = re.match(r'average rate: ([\d.]+)', line.strip())
            if found:
                rates.append(float(found[1]))
            if len(rates) >= 4 or time.monotonic() > deadline:
                break
    finally:
        hz.send_signal(signal.SIGINT)
        hz.wait(30)
    assert len(rates) >= 4, rates
    assert rates[-1] == pytest.approx(rate, rel=0.1), rates   # over the last 15 states


def test_param_set_takes_a_live_parameter_and_refuses_a_fixed_one(tools, live):
    node = f'/{ifc.DYNAMICS_NODE}'

    def param(*args):
        done = ros2(tools, 'param', *args)
        return done.stdout + done.stderr
    assert 'Set parameter successful' in param('set', node, 'command_timeout_s', '45.0')
    assert 'value is: 45.0' in param('get', node, 'command_timeout_s')
    # fixed at start: refused with the reason, the value kept
    refused = param('set', node, 'm1_kg', '50.0')
    assert 'Setting parameter failed' in refused and 'read-only' in refused, refused
    assert 'value is: 100.0' in param('get', node, 'm1_kg')


def test_a_second_launch_on_the_domain_is_refused(tools, live, tmp_path):
    done = subprocess.run([str(ROS2), 'launch', PKG, 'elevator.launch.py',
                           f'bag:={tmp_path / "bag"}', f'set:={SHORT_CLASSICAL}'],
                          env={**tools, 'ROS_DOMAIN_ID': domain(0)}, capture_output=True,
                          text=True, timeout=120)
    output = done.stdout + done.stderr
    assert done.returncode == 1, output
    assert 'another elevator graph is on this domain' in output, output
    assert 'process started' not in output and not (tmp_path / 'bag').exists()


def test_service_call_releases_the_end_mass(tools, live):
    done = ros2(tools, 'service', 'call', ifc.RELEASE_SERVICE, 'std_srvs/srv/Trigger')
    assert done.returncode == 0, done.stderr
    assert 'success=True' in done.stdout, done.stdout
    # the end-mass's state at the release, latched (a late reader gets it when reliable)
    done = ros2(tools, 'topic', 'echo', '--once', '--timeout', '60', '--qos-durability',
                'transient_local', '--qos-reliability', 'reliable', ifc.RELEASE_STATE,
                'nav_msgs/msg/Odometry', timeout=90)
    assert f'child_frame_id: {ifc.MASS_FRAMES[1]}' in done.stdout, (done.stdout, done.stderr)
    wait_for(lambda: 'probe propagator spawned (process)' in live.output(), 60.0,
             'the probe propagator')
    # Ctrl-C in a terminal (SIGINT to its process group) ends the run; the bag is closed
    os.killpg(live.process.pid, signal.SIGINT)
    _, output = live.finish(60.0)
    assert (live.bag / 'metadata.yaml').is_file(), output[-3000:]
    assert not list(live.bag.parent.glob('.*.params.yaml'))
    assert len(raw_messages(live.bag, ifc.RELEASE_STATE)) == 1


# -- whole runs through ros2 launch --------------------------------------------------------
def test_launch_runs_the_classical_ascent_to_its_end_by_itself(runs):
    launch, bag = runs['classical']
    status, output = launch.finish()
    assert status == 0, output[-3000:]
    ended_cleanly(output, ('recorder', 'elevator_dynamics', 'climber_controller'))
    assert 'bag closed' in output and 'completed at t = 6000.0 s' in output
    assert (bag / 'metadata.yaml').is_file() and (bag / 'summary.json').is_file()
    s = scenario.load('classical-ascent', dict([scenario.parse_override(SHORT_CLASSICAL)]))
    t = read_run(bag)['series']['t_s']
    _, law = simulation.build_elevator(s)
    core = simulate(s.with_values(hold_time_s=float(t[-1]) - law.t_end),
                          sample_times=list(t[1:])).summary
    recorded = bag_summary(bag)
    assert recorded['termination']['reason'] == 'completed'
    assert recorded['t_end_s'] == core['t_end_s'] and recorded['l1_m'] == core['l1_m']
    for key in ('theta1_rad', 'theta2_rad', 'tension1_N', 'tension2_N'):
        for stat in ('min', 'max', 'final'):
            assert recorded[key][stat] == pytest.approx(core[key][stat], abs=1e-7), key
    # the dynamics counted what it published: the bag holds every joint state
    term = read_run(bag)['termination']
    assert len(raw_messages(bag, ifc.JOINT_STATES)) == int(term['joint_states'])


def test_launch_records_the_probe_s_flight(runs):
    launch, bag = runs['release']
    status, output = launch.finish()
    assert status == 0, output[-3000:]
    ended_cleanly(output, ('recorder', 'elevator_dynamics', 'climber_controller', 'separation'))
    assert 'probe propagator spawned (process)' in output
    probe = read_run(bag)['probe']
    values = dict(scenario.parse_override(item) for item in SHORT_RELEASE.split())
    core = simulate(scenario.load('probe-release', values)).summary['probe']
    assert probe['outcome'] == core['outcome'] == 'mars_impact'
    assert probe['time_of_flight_s'] == pytest.approx(core['time_of_flight_s'], rel=1e-6)
    assert len(raw_messages(bag, ifc.PROBE_ODOMETRY)) > 5 and raw_messages(bag, ifc.PROBE_PATH)


def test_launch_without_the_controller_completes_with_the_external_one(runs):
    launch, bag = runs['external']
    status, output = launch.finish()
    assert status == 0, output[-3000:]
    assert runs['controller'].wait(60) == 0     # it exits on /elevator/termination
    assert 'climber_controller' not in output
    summary = bag_summary(bag)
    assert summary['termination']['reason'] == 'completed'
    assert summary['l1_m']['final'] == pytest.approx(3000.0, abs=1e-6)
    commands = [msg for _, _, _, _, msg in read_messages(bag, [ifc.REEL_COMMAND])]
    assert commands and {c.header.frame_id for c in commands} == {'external_controller'}


def test_a_failed_run_ends_the_launch_with_its_reason(tools, runs, tmp_path):
    runs['classical'][0].finish()            # its domain is free again
    # no controller and none external: the dynamics waits for a reader that never comes
    launch = Ros2Launch(tools, tmp_path / 'failed.log', 1, bag=tmp_path / 'bag',
                        controller='false', set=f'{SHORT_CLASSICAL} startup_timeout_s=5.0')
    try:
        status, output = launch.finish()
    finally:
        launch.close()
    assert status == 1, output[-3000:]
    last = output.rstrip().splitlines()[-1]
    assert 'run failed: startup_timeout' in last and str(tmp_path / 'bag') in last, last
    ended_cleanly(output, ('recorder',))
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_a_bad_argument_is_refused_before_anything_starts(tools, tmp_path):
    done = ros2(tools, 'launch', PKG, 'elevator.launch.py', f'bag:={tmp_path / "bag"}',
                'set:=m1_kg=-5', offset=0, timeout=120)
    output = done.stdout + done.stderr
    assert done.returncode == 1, output
    assert 'm1_kg' in output and 'process started' not in output, output
    assert not (tmp_path / 'bag').exists()


def test_launch_arguments_are_checked_as_launch_checks_them(tools, tmp_path, monkeypatch):
    from phobos_elevator_ros.core.errors import ConfigurationError
    from phobos_elevator_ros.nodes.launch_file import read_arguments
    monkeypatch.chdir(tmp_path)
    defaults = {'scenario': 'classical-ascent', 'bag': '', 'controller': 'true', 'set': ''}
    sc, bag, controller = read_arguments(defaults)
    assert (sc.scenario, bag, controller) == ('classical-ascent',
                                              Path('runs/classical-ascent-bag'), True)
    sc, _, controller = read_arguments({**defaults, 'controller': 'False',
                                        'set': 'm1_kg=50.0 tether_model=lumped'})
    assert (sc.m1_kg, sc.tether_model, controller) == (50.0, 'lumped', False)
    for name, value, named in (('controller', 'maybe', 'controller'),
                               ('set', 'm1_kg=-5', 'm1_kg'), ('set', 'colour=red', 'colour'),
                               ('scenario', 'no-such-scenario', 'no-such-scenario')):
        with pytest.raises(ConfigurationError, match=named):
            read_arguments({**defaults, name: value})
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('')
    with pytest.raises(ConfigurationError, match='--bag'):
        read_arguments({**defaults, 'bag': str(tmp_path / 'full')})


def test_a_launched_node_has_time_to_stop_its_probe_process_before_sigterm(tools):
    # seen: probe-landing's separation node, asked to stop (SIGINT) while its probe process
    # was busy, waited the 5 s it gives that process; launch's SIGTERM came at 5 s: exit -15
    from launch.utilities import perform_substitutions
    from phobos_elevator_ros.nodes import launch_file, separation

    from launch import LaunchContext
    node = launch_file.node_action(ifc.SEPARATION_NODE, 'params.yaml')
    sigterm_s = float(perform_substitutions(LaunchContext(), node.sigterm_timeout))
    assert sigterm_s >= separation.PROBE_STOP_TIMEOUT_S + 5.0
