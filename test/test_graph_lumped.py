"""The lumped-mass tether through the ROS graph (`launch --set tether_model=lumped`).

Real nodes and DDS: the joint states keep the topic contract and equal the core's lumped run, the
tether's shape (/elevator/tether/nodes, /elevator/tether/elements) is recorded at every sample, the
scene's markers follow the nodes, and a release leaves the tether in place.
"""

from graph_helpers import launch, SHORT_CLASSICAL
import numpy as np
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import read_run
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
from phobos_elevator_ros.nodes import markers
import pytest

LUMPED = ['--set', 'tether_model=lumped']
ELEMENTS = ['--set', 'tether_max_element_m=20000.0']      # five elements in segment 2
RELEASE = ['--set', 'reel_speed_mps=10.0', '--set', 'ramp_time_s=5000.0',
           '--set', 'reel_target_m=200000.0', '--set', 'release_length_m=200000.0',
           '--set', 'probe_release_velocity=tether', '--set', 'probe_max_time_s=20000.0']


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _topics(bag, *topics) -> dict:
    """{topic: {stamp_ns: message}} of a bag."""
    found = {topic: {} for topic in topics}
    for topic, _, _, _, msg in read_messages(bag, topics):
        found[topic][_stamp(msg) if topic != '/elevator/markers' else
                     _stamp(msg.markers[0])] = msg
    return found


@pytest.fixture(scope='module')
def classical(tmp_path_factory):
    bag = tmp_path_factory.mktemp('lumped') / 'bag'
    done = launch(bag, 'classical-ascent', *SHORT_CLASSICAL, *LUMPED, *ELEMENTS)
    return done, bag


@pytest.fixture(scope='module')
def release(tmp_path_factory):
    bag = tmp_path_factory.mktemp('lumped-release') / 'bag'
    done = launch(bag, 'probe-release', *RELEASE, *LUMPED, timeout=300)
    return done, bag


def test_the_joint_states_equal_the_core_lumped_run(classical):
    done, bag = classical
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(bag)
    assert run['termination']['reason'] == 'completed'
    series = run['series']
    s = scenario.load('classical-ascent', {'reel_target_m': 3000.0, 'tether_model': 'lumped',
                                           'tether_max_element_m': 20000.0})
    core = simulate(s, sample_times=series['t_s'][1:]).series
    # the core ends with the law (5998.2 s), the graph at the next control instant
    n = int(np.sum(series['t_s'] < core['t_s'][-1]))
    assert n == 100
    np.testing.assert_allclose(series['t_s'][:n], core['t_s'][:n], rtol=0, atol=1e-9)
    # the graph follows the controller's quintic commands, the core the three-phase law:
    # they agree at the command points to the law's rounding
    for name in ('theta1_rad', 'theta2_rad'):
        np.testing.assert_allclose(series[name][:n], core[name][:n], rtol=0, atol=1e-6)
    for name in ('tension1_N', 'tension2_N'):
        np.testing.assert_allclose(series[name][:n], core[name][:n], rtol=1e-4)
    # the run's in-step extremes reach the bag: the largest element tension
    term = run['termination']
    assert float(term['element_tension_max_N']) >= float(term['tension1_max_N'])
    assert int(term['nodes']) == 6


def test_the_tether_shape_is_recorded_at_every_sample(classical):
    _, bag = classical
    found = _topics(bag, '/elevator/joint_states', '/elevator/positions',
                    '/elevator/tether/nodes', '/elevator/tether/elements')
    states = found['/elevator/joint_states']
    assert len(states) == 101
    for topic in ('/elevator/positions', '/elevator/tether/nodes', '/elevator/tether/elements'):
        assert set(found[topic]) == set(states), topic
    s = scenario.load('classical-ascent')
    anchor = np.array((-s.anchor_radius_m, 0.0, 0.0))
    for stamp, state in states.items():
        nodes = np.array([(p.position.x, p.position.y, p.position.z)
                          for p in found['/elevator/tether/nodes'][stamp].poses])
        masses = np.array([(p.position.x, p.position.y, p.position.z)
                           for p in found['/elevator/positions'][stamp].poses])
        elements = found['/elevator/tether/elements'][stamp]
        assert found['/elevator/tether/nodes'][stamp].header.frame_id == 'phobos_fixed'
        assert len(elements.name) == len(nodes)
        np.testing.assert_array_equal(nodes[-1], masses[1])          # the end-mass
        split = sum(name.startswith('tether1_') for name in elements.name)
        np.testing.assert_array_equal(nodes[split - 1], masses[0])   # the climber
        # stretched lengths are the distances between consecutive points from the anchor
        chord = np.linalg.norm(np.diff(np.vstack((anchor, nodes)), axis=0), axis=1)
        np.testing.assert_allclose(elements.position, chord, rtol=0, atol=1e-6)
        # the joint states' tensions are the top elements' of the segments
        assert elements.effort[0] == state.effort[2] and elements.effort[split] == state.effort[3]
        # the chord angles are those of the masses' positions
        th1 = np.arctan2(-(masses[0, 1] - anchor[1]), -(masses[0, 0] - anchor[0]))
        assert state.position[0] == pytest.approx(th1, abs=1e-9)
        # segment 1 is its unstretched length l1 stretched by about T / EA
        strain = sum(elements.position[:split]) / state.position[2] - 1.0
        assert 0.0 < strain < 2.0 * max(elements.effort[:split]) / s.tether_axial_stiffness_N


def test_the_markers_follow_the_nodes_and_their_tensions(classical):
    _, bag = classical
    found = _topics(bag, '/elevator/markers', '/elevator/tether/nodes',
                    '/elevator/tether/elements')
    s = scenario.load('classical-ascent')
    assert len(found['/elevator/markers']) == 101
    for stamp, array in found['/elevator/markers'].items():
        scene = {(m.ns, m.id): m for m in array.markers}
        assert {m.header.frame_id for m in array.markers} == {'phobos_fixed'}
        nodes = [(p.position.x, p.position.y, p.position.z)
                 for p in found['/elevator/tether/nodes'][stamp].poses]
        tensions = found['/elevator/tether/elements'][stamp].effort
        one, two = scene[('tether', 1)], scene[('tether', 2)]
        strip = [(p.x, p.y, p.z) for p in one.points + two.points[1:]]
        assert strip == [(-s.anchor_radius_m, 0.0, 0.0)] + nodes
        colours = [(c.r, c.g, c.b) for c in one.colors + two.colors[1:]]
        expected = [tensions[0], *tensions]
        np.testing.assert_allclose(colours, [markers.tension_color(
            t, s.tether_breaking_load_N) for t in expected], rtol=0, atol=1e-6)   # float32
        for k, end in ((1, one.points[-1]), (2, two.points[-1])):
            sphere = scene[('masses', k)].pose.position
            assert (sphere.x, sphere.y, sphere.z) == (end.x, end.y, end.z)


def test_a_release_through_the_graph_leaves_the_tether_and_draws_the_probe(release):
    done, bag = release
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(bag)
    assert run['termination']['reason'] == 'completed' and run['probe'] is not None
    found = _topics(bag, '/elevator/release_state', '/elevator/markers',
                    '/elevator/tether/nodes', '/elevator/positions')
    (release_ns, odom), = found['/elevator/release_state'].items()
    # released with the end node's own state: its place is the end node's at that instant
    nodes = found['/elevator/tether/nodes']
    end_node = nodes[release_ns].poses[-1].position
    assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == pytest.approx(
        (end_node.x, end_node.y), abs=1e-6)
    after = sorted(t for t in nodes if t > release_ns)
    assert after
    # the tether stays, the end-mass goes from the positions and the scene
    assert len(nodes[after[-1]].poses) == len(nodes[release_ns].poses)
    assert len(found['/elevator/positions'][after[-1]].poses) == 1
    last = {(m.ns, m.id): m for m in found['/elevator/markers'][after[-1]].markers}
    assert last[('masses', 2)].action == 2                  # visualization_msgs DELETE
    assert last[('tether', 2)].action == 0 and len(last[('tether', 2)].points) >= 2
    probe = last[('probe', 0)].points
    assert len(probe) >= 10
    # the path is the core's flight from the recorded release state, in phobos_fixed
    sc = scenario.load('probe-release', {'tether_model': 'lumped', 'reel_speed_mps': 10.0,
                                         'ramp_time_s': 5000.0, 'reel_target_m': 200000.0,
                                         'release_length_m': 200000.0,
                                         'probe_release_velocity': 'tether',
                                         'probe_max_time_s': 20000.0})
    orbit = sc.orbit
    f0 = orbit.true_anomaly_at(release_ns / 1e9, sc.initial_true_anomaly_rad)
    r, rdot = orbit.kinematics(f0)[:2]
    p, v = odom.pose.pose.position, odom.twist.twist.linear
    z = np.array((f0, p.x + orbit.nu * r, p.y, v.x + orbit.nu * rdot, v.y))
    flight, _ = simulation.fly_probe(sc, orbit, z)
    flown = simulation.probe_orbit(sc)
    odometry = sorted(_stamp(m) for *_, m in read_messages(bag, ['/probe/odometry']))
    for stamp, point in zip(odometry, probe):
        tau = (stamp - release_ns) / 1e9
        f = flown.true_anomaly_at(tau, f0)
        x = np.interp(tau, flight.t, flight.rotating[:, 0]) - flown.nu * flown.kinematics(f)[0]
        y = np.interp(tau, flight.t, flight.rotating[:, 1])
        assert (point.x, point.y) == pytest.approx((x, y), abs=50.0)      # m


def test_the_bag_summary_reports_the_slack_start_and_its_snap_as_the_core_does(tmp_path):
    """The paper's hovering ascent starts with segment 2 slack.

    The graph runs through it and the bag's summary.json holds the slack interval, its snap and the
    largest tension.
    """
    overrides = {'reel_target_m': 20000.0, 'tether_model': 'lumped'}
    done = launch(tmp_path / 'bag', 'hovering-ascent',
                  *[a for k, v in overrides.items() for a in ('--set', f'{k}={v}')])
    assert done.returncode == 0, done.stderr[-3000:]
    import json
    graph = json.loads((tmp_path / 'bag' / 'summary.json').read_text())['lumped']
    core = simulate(scenario.load('hovering-ascent', overrides)).summary['lumped']
    assert core['slack_intervals'], 'the core run has no slack at the start'
    # the chain bounces: slack, snap, slack again (11 intervals in the first 830 s)
    assert len(graph['slack_intervals']) == len(core['slack_intervals']) >= 3
    # the loop looks at the chain at each step's end and middle, and the graph's steps differ
    # from the core's (it restarts every control period, on the controller's quintic law):
    # instants agree to a fraction of a step, the snap's peak to its sampling
    for g, c in zip(graph['slack_intervals'], core['slack_intervals']):
        assert g['segment'] == c['segment'] == 2
        assert g['start_s'] == pytest.approx(c['start_s'], abs=0.05)
        assert g['end_s'] == pytest.approx(c['end_s'], abs=0.05)
        assert g['snap_t_s'] == pytest.approx(c['snap_t_s'], abs=1.0)
        assert g['snap_tension_N'] == pytest.approx(c['snap_tension_N'], rel=0.02)
    assert graph['largest_element_tension']['tension_N'] == pytest.approx(
        core['largest_element_tension']['tension_N'], rel=0.02)
    assert graph['nodes_final'] == core['nodes_final']


def test_plot_draws_the_recorded_tether_shape(classical, tmp_path):
    import subprocess

    from graph_helpers import TOOL
    _, bag = classical
    done = subprocess.run([*TOOL, 'plot', str(bag), '--out', str(tmp_path / 'fig')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    drawn = {line.rsplit('/', 1)[-1] for line in done.stdout.split()}
    assert {'angles.png', 'tether_shape.png', 'tether_tension.png'} <= drawn
    nodes = read_run(bag)['nodes']
    # relative to the anchor, the end-mass hangs towards Mars (-x) at about the whole length
    last = nodes['t_s'] == nodes['t_s'].max()
    assert -nodes['dx_m'][last][-1] == pytest.approx(100e3, rel=0.01)
    assert nodes['arc_m'][last][-1] == pytest.approx(100e3, rel=0.01)
