"""The scene's markers (nodes/markers.py) from model samples.

The tether strips run through the sample's polyline, colours follow the tensions, Phobos, Mars and
L1 sit to scale.
"""

import math

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import build_plant
from phobos_elevator_ros.nodes import markers
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CompressedImage
from visualization_msgs.msg import Marker, MarkerArray, MeshFile


def _by_key(serialized: bytes):
    """Return the markers of a serialized MarkerArray, decoded by rclpy, by (namespace, id)."""
    return {(m.ns, m.id): m for m in deserialize_message(serialized, MarkerArray).markers}


@pytest.mark.parametrize('fraction, rgb', [(0.0, markers.SLACK_COLOR), (1.0, (1.0, 0.0, 0.0)),
                                           (1 / 16, (0.0, 1.0, 1.0)), (0.25, (0.0, 1.0, 0.0)),
                                           (9 / 16, (1.0, 1.0, 0.0)),
                                           (1.5, markers.OVERLOAD_COLOR)])
def test_tension_colours_at_the_ramp_stops(fraction, rgb):
    assert markers.tension_color(fraction * 34.8, 34.8) == pytest.approx(rgb, abs=1e-12)


def test_colours_run_from_blue_to_red_as_the_tension_grows():
    colours = [markers.tension_color(t, 10.0) for t in np.linspace(0.01, 10.0, 200)]
    reds = [c[0] for c in colours]
    blues = [c[2] for c in colours]
    assert reds == sorted(reds) and blues == sorted(blues, reverse=True)
    assert markers.tension_color(-1e-3, 10.0) == markers.SLACK_COLOR


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_scene_follows_the_sample(model_name):
    s = scenario.load('hovering-ascent', {'tether_model': model_name,
                                          'tether_max_element_m': 20e3})
    model = build_plant(s, simulation.build_elevator(s)[1])
    model.advance(3000.0, [3000.0])
    sample = model.samples()[-1]
    r = s.orbit.kinematics(sample.f)[0]
    scene = markers.Scene(s.tether_breaking_load_N, s.mars_radius_m, 6e6)
    found = _by_key(scene.update(3_000_000_000_000, sample, r))
    assert {m.header.frame_id for m in found.values()} == {'phobos_fixed'}
    pts = sample.points
    one, two = found[('tether', 1)], found[('tether', 2)]
    strip = np.array([[p.x, p.y, p.z] for p in one.points + two.points[1:]])
    np.testing.assert_allclose(strip, pts)                  # anchor, every node, end-mass
    np.testing.assert_allclose([one.points[0].x, one.points[0].y], (-s.anchor_radius_m, 0.0))
    for k, mass in enumerate(sample.masses):
        sphere = found[('masses', k + 1)].pose.position
        np.testing.assert_allclose((sphere.x, sphere.y, sphere.z), pts[mass])
    end1, end2 = one.points[-1], two.points[-1]
    np.testing.assert_allclose((end1.x, end1.y), pts[sample.masses[0], :2])
    np.testing.assert_allclose((end2.x, end2.y), pts[sample.masses[1], :2])
    colours = [(c.r, c.g, c.b) for c in one.colors + two.colors[1:]]
    expected = [sample.element_tensions[0]] + list(sample.element_tensions)
    for got, tension in zip(colours, expected):
        assert got == pytest.approx(markers.tension_color(tension, s.tether_breaking_load_N))
    phobos = found[('phobos', 0)]
    assert (phobos.scale.x, phobos.scale.y, phobos.scale.z) == (26e3, 22.8e3, 18.2e3)
    mars = found[('mars', 0)]
    assert mars.pose.position.x == pytest.approx(-r) and mars.scale.x == 2 * s.mars_radius_m
    assert f'{r / 1e3:,.1f} km' in found[('mars', 1)].text
    assert found[('l1', 0)].pose.position.x == -6e6
    assert ('probe', 0) not in found


def test_after_a_release_the_end_mass_goes_and_the_probe_path_appears():
    s = scenario.load('hovering-ascent')
    model = build_plant(s, simulation.build_elevator(s)[1])
    model.advance(600.0, [600.0])
    before = model.now()
    model.release()
    sample = model.now()
    path = [(-5e6, 1e5, 0.0), (-5.1e6, 2e5, 0.0)]
    scene = markers.Scene(34.8, 3.39e6, 6e6)
    assert ('probe', 0) not in _by_key(scene.update(0, before, 9.4e6))
    for p in path:
        scene.add_probe_point(p)
    found = _by_key(scene.update(1, sample, 9.4e6))
    assert found[('masses', 2)].action == Marker.DELETE
    assert found[('tether', 2)].action == Marker.DELETE     # the rigid segment 2 is gone
    assert found[('masses', 1)].action == Marker.ADD
    probe = found[('probe', 0)]
    assert probe.type == Marker.LINE_STRIP
    assert [(p.x, p.y, p.z) for p in probe.points] == path
    assert math.isfinite(found[('tether', 1)].points[-1].x)


@pytest.mark.parametrize('texts', [('', 'a'), ('ab', 'abc'), ('abcd', 'Mars: 9,376.2 km')])
def test_a_marker_written_by_hand_decodes_to_its_fields(texts):
    """The hand-written CDR (markers._Marker.write) against rclpy's decoder.

    Every field, with points or none, and texts of every length modulo 4 shifting the next marker's
    alignment.
    """
    from phobos_elevator_ros.nodes import cdr
    expected, w = [], cdr.Writer()
    w.u32(2 * len(texts))
    stamp_ns = 1_234 * 10**9 + 5678
    for k, text in enumerate(texts):
        for n in (0, 3):
            m = markers._Marker(f'ns{k}{text}', 7 * k + n, Marker.LINE_STRIP, (0.1, 0.2, 0.3),
                                (1.5, 2.5, 3.5), (-1e6, 2.0, 3.0))
            m.text = cdr.string(text)
            m.action = Marker.DELETE if n else Marker.ADD
            pts = np.arange(3.0 * n).reshape(n, 3) * 1e5
            rgb = np.linspace(0.0, 1.0, 3 * n).reshape(n, 3)
            m.set_points(pts)
            m.set_colors(rgb.tolist())
            rgba = np.hstack((rgb, np.ones((n, 1)))).astype(np.float32)
            m.write(w, cdr.stamp(stamp_ns))
            expected.append((f'ns{k}{text}', 7 * k + n, m.action, text, pts, rgba))
    decoded = deserialize_message(w.value(), MarkerArray).markers
    assert len(decoded) == len(expected)
    for got, (ns, marker_id, action, text, pts, rgba) in zip(decoded, expected):
        assert (got.ns, got.id, got.type, got.action, got.text) == (
            ns, marker_id, Marker.LINE_STRIP, action, text)
        assert got.header.frame_id == 'phobos_fixed'
        assert got.header.stamp.sec * 10**9 + got.header.stamp.nanosec == stamp_ns
        p, q = got.pose.position, got.pose.orientation
        assert (p.x, p.y, p.z, q.x, q.y, q.z, q.w) == (-1e6, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0)
        assert (got.scale.x, got.scale.y, got.scale.z) == (1.5, 2.5, 3.5)
        assert (got.color.r, got.color.g, got.color.b, got.color.a) == pytest.approx(
            (0.1, 0.2, 0.3, 1.0), abs=1e-7)
        assert [(v.x, v.y, v.z) for v in got.points] == [tuple(r) for r in pts]
        assert np.array([(c.r, c.g, c.b, c.a) for c in got.colors]).reshape(-1, 4).tolist() \
            == rgba.tolist()
        assert (got.lifetime.sec, got.lifetime.nanosec, got.frame_locked) == (0, 0, False)
        assert got.texture == CompressedImage() and got.mesh_file == MeshFile()
        assert (got.texture_resource, got.mesh_resource, list(got.uv_coordinates),
                got.mesh_use_embedded_materials) == ('', '', [], False)
