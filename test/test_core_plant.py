"""The plant (core/plant.py): one interface over both tether models, as every run drives it.

`build_plant` picks the model by `tether_model`; each plant starts at the scenario's state
(its first measurement the rigid model's eqs. 21-22 at t = 0), hands its samples out once,
stepped as the dynamics node steps it gives the samples of `simulate`, and a release takes the
end-mass out of the model.
"""

import inspect

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.lumped.plant import LumpedPlant
from phobos_elevator_ros.core.lumped.tether import node_masses
from phobos_elevator_ros.core.plant import Plant
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.rigid.dynamics import tensions
from phobos_elevator_ros.core.rigid.plant import RigidPlant
from phobos_elevator_ros.core.run import build_plant, simulate
import pytest

SHORT = {'reel_target_m': 3000.0}
PLANTS = {'rigid': RigidPlant, 'lumped': LumpedPlant}


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_chooser_picks_the_plant_by_tether_model(model_name):
    s = scenario.load('hovering-retrieval-controlled', {'tether_model': model_name})
    plant = build_plant(s)
    assert type(plant) is PLANTS[model_name] and isinstance(plant, Plant)
    # every method of the interface is the model's own, none left abstract
    assert not inspect.isabstract(type(plant))
    # by default the reeled length is held at its start (what a feedback law starts from)
    assert tuple(plant.reeled_law()(1e4)[:2]) == (s.reel_start_m, 0.0)


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_first_measurement_is_the_scenario_s_start(model_name):
    s = scenario.load('hovering-retrieval-controlled', {'tether_model': model_name})
    plant = build_plant(s)
    m = plant.measurement()
    # the rigid model's tensions at t = 0 (eqs. 21-22); the chain starts straight, each segment
    # stretched by them, so its top elements carry them too
    t1, t2 = tensions(0.0, simulation.initial_state(s), plant.elevator)
    assert (m.tension1, m.tension2) == pytest.approx((t1, t2), rel=1e-9)
    assert (m.theta1, m.theta2) == pytest.approx((s.theta1_rad, s.theta2_rad), abs=1e-15)
    assert (m.theta1_rate, m.theta2_rate) == pytest.approx((0.0, 0.0), abs=1e-15)
    assert (m.l1, m.l2, m.l1_rate, m.l2_rate) == (s.l1_m, s.reel_start_m, 0.0, 0.0)
    assert t2 > 0.0


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_samples_are_handed_out_once_the_start_first(model_name):
    s = scenario.load('classical-ascent', {**SHORT, 'tether_model': model_name})
    plant = build_plant(s, simulation.build_elevator(s)[1])
    start = plant.now()
    (first,) = plant.samples()
    assert first.t == 0.0 and first.theta == start.theta and first.tensions == start.tensions
    assert plant.advance(120.0, [60.0, 120.0])
    assert [x.t for x in plant.samples()] == [60.0, 120.0]
    assert plant.samples() == [] and plant.end() is None and plant.t == 120.0


def stepped(model, s, law):
    """Advance control period by control period, as the node does, with `law` throughout."""
    model.set_reeled_law(law)
    period, tel = s.control_period_ns, s.telemetry_period_ns
    end_ns = round((law.t_end + s.hold_time_s) * 1e9) // period * period
    samples, t_ns = model.samples(), 0
    while t_ns < end_ns:
        stop = t_ns + period
        assert model.advance(stop / 1e9, [ns / 1e9 for ns in range(t_ns + tel, stop + 1, tel)])
        samples += model.samples()
        t_ns = stop
    return samples


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_stepping_by_control_periods_gives_the_samples_of_simulate(model_name):
    s = scenario.load('classical-ascent', {**SHORT, 'tether_model': model_name})
    law = simulation.build_elevator(s)[1]
    model = build_plant(s)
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
    model = build_plant(s, simulation.build_elevator(s)[1])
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
    model = build_plant(s, simulation.build_elevator(s)[1])
    model.advance(600.0, [600.0])
    before = model.now()
    expected = model.end_mass_state()
    if model_name == 'lumped':
        integ = model.integrator
        mass_before = node_masses(integ.t, integ.model).sum()
    z = model.release()
    np.testing.assert_array_equal(z, expected)
    # the release state is the end-mass's: its place relative to Phobos
    phobos = s.orbit.nu * s.orbit.kinematics(z[0])[0]
    np.testing.assert_allclose((z[1] - phobos, z[2]), before.points[before.masses[1], :2],
                               rtol=0, atol=1e-6)
    after = model.now()
    assert after.masses == before.masses[:1] and not model.attached
    if model_name == 'lumped':
        integ = model.integrator
        assert node_masses(integ.t, integ.model).sum() == pytest.approx(mass_before - s.m2_kg,
                                                                        rel=1e-12)
        assert after.points.shape == before.points.shape     # the tether stays
        assert model.advance(1200.0, [1200.0])
        assert np.isfinite(model.samples()[-1].points).all()
    else:
        assert after.points.shape == (2, 3)
        assert model.elevator.m2 == 0.0


@pytest.mark.parametrize('model_name', ['rigid', 'lumped'])
def test_the_released_segment_is_not_checked_for_slack(model_name):
    # issue 19: `launch probe-release` reported "slack segment 2" after the release, a second
    # slack event that `simulate` (which ends at the release) does not have
    s = scenario.load('hovering-ascent', {'tether_model': model_name, 'on_slack': 'continue'})
    model = build_plant(s, simulation.build_elevator(s)[1])
    model.advance(600.0, [600.0])
    model.events()
    before = model.extremes()['slack_events']
    model.release()
    model.samples()
    assert model.advance(1800.0, [1200.0, 1800.0])
    assert len(model.samples()) == 2
    assert [e.message for e in model.events() if 'slack' in e.message] == []
    assert model.extremes()['slack_events'] == before
