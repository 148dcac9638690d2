"""scene.png from a bag's /elevator/markers: what is drawn is where the bag puts the masses.

The bag is written here as the dynamics node writes it (markers.Scene, conversions.positions,
through the package's rosbag2 writer) from the core's samples of a hovering ascent; the
picture's coordinates (scene_plot.figure_scene returns them, km) are held to the recorded
/elevator/positions, which the plot does not read: each strip ends at its mass, segment 1
starts at the anchor, segment 2 at the climber; the lumped tether gets the out-of-plane view.
"""

import numpy as np
from phobos_elevator_ros import interfaces as ifc, scene_plot
from phobos_elevator_ros.bag import read_messages, Rosbag2McapWriter
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import build_plant
from phobos_elevator_ros.nodes import conversions as conv, markers
import pytest

TELEMETRY_S = 600.0
SAMPLES = 12


def write_bag(bag, model_name: str):
    """Write SAMPLES scenes and mass positions of a hovering ascent; return the scenario."""
    s = scenario.load('hovering-ascent', {'tether_model': model_name,
                                          'tether_max_element_m': 2500.0})
    model = build_plant(s, simulation.build_elevator(s)[1])
    times = [TELEMETRY_S * k for k in range(1, SAMPLES + 1)]
    scene = markers.Scene(s.tether_breaking_load_N, s.mars_radius_m, 6e6)
    with Rosbag2McapWriter(bag) as writer:
        writer.add_topic(ifc.MARKERS, ifc.TOPICS[ifc.MARKERS].type)
        writer.add_topic(ifc.POSITIONS, ifc.TOPICS[ifc.POSITIONS].type)
        model.advance(times[-1], times)
        for sample in model.samples()[1:]:             # after the start
            t_ns = round(sample.t * 1e9)
            r = s.orbit.kinematics(sample.f)[0]
            writer.write(ifc.MARKERS, scene.update(t_ns, sample, r), t_ns)
            writer.write(ifc.POSITIONS, conv.positions(t_ns, sample.points[list(sample.masses)]),
                         t_ns)
    return s


def recorded_positions(bag) -> dict:
    """{t_s: (masses, 3) array} of the bag's /elevator/positions."""
    found = {}
    for _, _, _, _, msg in read_messages(bag, [ifc.POSITIONS]):
        t_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        found[t_s] = np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses])
    return found


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_drawn_strips_end_at_the_recorded_masses(tmp_path, model_name):
    bag = tmp_path / 'bag'
    s = write_bag(bag, model_name)
    path, drawn = scene_plot.plot_scene(bag, tmp_path / 'scene.png')
    assert path.stat().st_size > 10_000
    positions = recorded_positions(bag)
    planes = {'xy': 1} if model_name == 'rigid' else {'xy': 1, 'xz': 2}
    assert {key[0] for key in drawn} == set(planes)
    instants = sorted({key[3] for key in drawn})
    # the run's first and last recorded scenes and three between, all recorded instants
    assert len(instants) == scene_plot.INSTANTS
    assert instants[0] == min(positions) and instants[-1] == max(positions)
    assert set(instants) <= set(positions)
    anchor = np.array([-s.anchor_radius_m, 0.0, 0.0])
    for plane, j in planes.items():
        for t_s in instants:
            masses = positions[t_s][:, [0, j]] / 1e3
            one, two = drawn[(plane, 'tether', 1, t_s)], drawn[(plane, 'tether', 2, t_s)]
            np.testing.assert_allclose(one[0], anchor[[0, j]] / 1e3, atol=1e-9)
            np.testing.assert_allclose(one[-1], masses[0], atol=1e-9)    # the station
            np.testing.assert_allclose(two[0], masses[0], atol=1e-9)
            np.testing.assert_allclose(two[-1], masses[1], atol=1e-9)    # the end-mass
            for k in (1, 2):
                np.testing.assert_allclose(drawn[(plane, 'mass', k, t_s)][0], masses[k - 1],
                                           atol=1e-9)
            if model_name == 'lumped':       # segment 1 passes through the tether's nodes
                assert len(one) > 2
    # to scale: the figure's axes are equal, the station 10 km above the anchor
    fig, _ = scene_plot.figure_scene(scene_plot.scene_instants(bag), 'x')
    for ax in fig.axes:
        assert ax.get_aspect() == 1.0
    first = drawn[('xy', 'mass', 1, instants[0])][0]
    assert np.hypot(*(first - anchor[:2] / 1e3)) == pytest.approx(s.l1_m / 1e3, rel=1e-2)
