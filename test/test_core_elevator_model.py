"""The graph's model interface (core/elevator_model.py) against the runs it wraps.

Stepped as the dynamics node steps it, each model gives the samples of `simulate`, and a release
takes the end-mass out of the model.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.elevator_model import elevator_model, LumpedElevator, RigidElevator
from phobos_elevator_ros.core.lumped import simulation as lumped_simulation
from phobos_elevator_ros.core.lumped.tether import node_masses
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
import pytest

SHORT = {'reel_target_m': 3000.0}


def stepped(model, s, law):
    """Advance control period by control period, as the node does, with `law` throughout."""
    model.set_reeled_law(law)
    period, tel = s.control_period_ns, s.telemetry_period_ns
    end_ns = round((law.t_end + s.hold_time_s) * 1e9) // period * period
    samples, t_ns = [model.now()], 0
    while t_ns < end_ns:
        stop = t_ns + period
        got, events, end = model.advance(stop / 1e9, [ns / 1e9 for ns in
                                                      range(t_ns + tel, stop + 1, tel)])
        assert end is None
        samples += got
        t_ns = stop
    return samples


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_stepping_by_control_periods_gives_the_samples_of_simulate(model_name):
    s = scenario.load('classical-ascent', {**SHORT, 'tether_model': model_name})
    law = simulation.build_elevator(s)[1]
    model = elevator_model(s, law)
    assert isinstance(model, RigidElevator if model_name == 'rigid' else LumpedElevator)
    samples = stepped(model, s, law)
    times = [x.t for x in samples]
    result = simulate(s, sample_times=times[1:])
    keep = result.series['t_s'] <= times[-1]     # simulate goes on to the law's end
    series = {name: column[keep] for name, column in result.series.items()}
    np.testing.assert_allclose(times, series['t_s'], rtol=0, atol=1e-9)
    for i, name in enumerate(('theta1_rad', 'theta2_rad')):
        np.testing.assert_allclose([x.theta[i] for x in samples], series[name], rtol=0,
                                   atol=1e-7)
    for i, name in enumerate(('tension1_N', 'tension2_N')):
        np.testing.assert_allclose([x.tensions[i] for x in samples], series[name], rtol=1e-6)
    np.testing.assert_allclose([x.lengths[0][0] for x in samples], series['l1_m'], rtol=1e-12)
    # the masses' rows of the polyline are the series' positions, carried to phobos_fixed
    orbit = s.orbit
    for x, x1, y1, x2, y2 in zip(samples, series['x1_m'], series['y1_m'], series['x2_m'],
                                 series['y2_m']):
        phobos = orbit.nu * orbit.kinematics(x.f)[0]
        np.testing.assert_allclose(x.points[list(x.masses)][:, :2],
                                   [[x1 - phobos, y1], [x2 - phobos, y2]], rtol=0, atol=1e-3)
        np.testing.assert_allclose(x.points[0], [-s.anchor_radius_m, 0.0, 0.0])
        # the top element of each segment carries the published tension
        assert x.element_tensions[0] == x.tensions[0]
        assert x.element_tensions[x.first_of_segment2] == x.tensions[1]
    assert model.extremes()['rhs_evals'] > 0


def test_rigid_sample_is_the_two_segment_polyline():
    s = scenario.load('classical-ascent', SHORT)
    model = RigidElevator(s, simulation.build_elevator(s)[1])
    x = model.now()
    assert x.points.shape == (3, 3) and x.masses == (1, 2) and x.first_of_segment2 == 1
    np.testing.assert_allclose(x.element_lengths,
                               (s.reel_start_m, s.total_length_m - s.reel_start_m))
    np.testing.assert_allclose(np.linalg.norm(np.diff(x.points, axis=0), axis=1),
                               x.element_lengths, rtol=0, atol=1e-6)   # m, at 9e6 m


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_a_release_takes_the_end_mass_out(model_name):
    s = scenario.load('hovering-ascent', {'tether_model': model_name,
                                          'probe_release_velocity': 'tether'})
    law = simulation.build_elevator(s)[1]
    model = elevator_model(s, law)
    model.advance(600.0, [600.0])
    before = model.now()
    if model_name == 'lumped':
        integ = model.integrator
        mass_before = node_masses(integ.t, integ.model).sum()
        expected = lumped_simulation.chain_release_state(s, integ, model.elevator)
    else:
        expected = simulation.release_state(s, model.elevator, model.t, model.integrator.y)
    z = model.release()
    np.testing.assert_array_equal(z, expected)
    # the release state is the end-mass's: its place relative to Phobos
    phobos = s.orbit.nu * s.orbit.kinematics(z[0])[0]
    np.testing.assert_allclose((z[1] - phobos, z[2]), before.points[before.masses[1], :2],
                               rtol=0, atol=1e-6)
    after = model.now()
    assert after.masses == before.masses[:1]
    if model_name == 'lumped':
        integ = model.integrator
        assert node_masses(integ.t, integ.model).sum() == pytest.approx(mass_before - s.m2_kg,
                                                                        rel=1e-12)
        assert after.points.shape == before.points.shape     # the tether stays
        samples, _, end = model.advance(1200.0, [1200.0])
        assert end is None and np.isfinite(samples[-1].points).all()
    else:
        assert after.points.shape == (2, 3)
        assert model.elevator.m2 == 0.0


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_released_segment_is_not_checked_for_slack(model_name):
    # issue 19: `launch probe-release` reported "slack segment 2" after the release, a second
    # slack event that `simulate` (which ends at the release) does not have
    s = scenario.load('hovering-ascent', {'tether_model': model_name, 'on_slack': 'continue'})
    law = simulation.build_elevator(s)[1]
    model = elevator_model(s, law)
    model.advance(600.0, [600.0])
    before = model.extremes()['slack_events']
    model.release()
    samples, events, end = model.advance(1800.0, [1200.0, 1800.0])
    assert end is None and len(samples) == 2
    assert [e.message for e in events if 'slack' in e.message] == []
    assert model.extremes()['slack_events'] == before
