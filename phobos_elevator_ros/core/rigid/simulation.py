"""What every run shares, whichever tether it runs: the rigid model's make and the run's parts.

The scenario's `Elevator` and its reel law (`build_elevator`, `with_reel`), the rigid model's
start and tolerances, the time series' COLUMNS and their rows, the prescribed run's schedule
(`schedule`), the release and the probe's flight (`release_state`, `fly_probe`), the hovering
envelope, and the `SimulationResult` a run returns, whose `summary` is what `summary.json`
holds. The rigid model as a plant is `plant.RigidPlant`; `core.run` runs a scenario.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from . import adiabatic
from .dynamics import Elevator, evaluate, length_error, sampled_columns
from .integrator import RunLog, SolverOptions
from ..control.reel_law import ComplementLength, ConstantLength, ThreePhaseReel
from ..environment.orbit import MarsPhobosOrbit
from ..errors import IntegrationError
from ..probe.propagator import (
    ProbeFlight,
    ProbeOptions,
    propagate,
    rebase,
    rest_release_state,
    shortest_landing_release_length,
    shortest_release_length,
)
from ..scenario import Scenario

COLUMNS = ('t_s', 'f_rad', 'theta1_rad', 'theta2_rad', 'theta1_rate_radps', 'theta2_rate_radps',
           'l1_m', 'l1_rate_mps', 'l2_m', 'l2_rate_mps', 'tension1_N', 'tension2_N',
           'x1_m', 'y1_m', 'x2_m', 'y2_m')


def build_elevator(s: Scenario) -> tuple[Elevator, ThreePhaseReel]:
    """Return the model of a scenario, and its reel law (l1's classical, l2's hovering)."""
    law = ThreePhaseReel(s.reel_start_m, s.reel_target_m, s.reel_speed_mps, s.ramp_time_s,
                         s.start_time_s)
    if s.configuration == 'classical':
        law1, law2 = law, ComplementLength(s.total_length_m, law)
    else:
        law1, law2 = ConstantLength(s.l1_m), law
    return Elevator(s.orbit, s.anchor_radius_m, s.m1_kg, s.m2_kg, law1, law2), law


def with_reel(el: Elevator, s: Scenario, law) -> Elevator:
    """Return the elevator with the reeled segment following `law` (classical: l2 = L - l1)."""
    if s.configuration == 'classical':
        return replace(el, law1=law, law2=ComplementLength(s.total_length_m, law))
    return replace(el, law2=law)


def initial_state(s: Scenario) -> np.ndarray:
    return np.array((s.initial_true_anomaly_rad, s.theta1_rad, s.theta2_rad,
                     s.theta1_rate_radps, s.theta2_rate_radps))


def solver_options(s: Scenario) -> SolverOptions:
    return SolverOptions(rtol=s.rtol, atol=s.atol, on_slack=s.on_slack,
                         max_swing=s.max_swing_rad)


def probe_options(s: Scenario) -> ProbeOptions:
    return ProbeOptions(mars_radius=s.mars_radius_m,
                        entry_interface_altitude=s.entry_interface_altitude_m,
                        max_time=s.probe_max_time_s,
                        atmosphere=s.mars_atmosphere == 'exponential',
                        surface_density=s.mars_surface_density_kg_per_m3 * s.mars_density_scale,
                        scale_height=s.mars_scale_height_m,
                        rotation_rate=s.mars_rotation_rate_radps,
                        ballistic_coefficient=s.probe_ballistic_coefficient_kg_per_m2,
                        lift_to_drag=s.probe_lift_to_drag, nose_radius=s.probe_nose_radius_m,
                        j2=s.mars_j2, j2_radius=s.mars_radius_m)


@dataclass
class SimulationResult:
    scenario: Scenario
    series: dict                  # column name -> array, see COLUMNS
    log: RunLog
    summary: dict
    probe: ProbeFlight | None = None
    envelope: dict = field(default_factory=dict)   # hovering: t, l, numeric and A(l)
    nodes: dict = field(default_factory=dict)      # lumped tether: the node table per sample


def sampled_rows(el: Elevator, t, y) -> np.ndarray:
    """Return the rows of COLUMNS from states y (N, 5) at times t; both lengths must be > 0."""
    t = np.ascontiguousarray(t, dtype=float)
    y = np.ascontiguousarray(np.reshape(y, (-1, 5)), dtype=float)
    data, shortest = sampled_columns(t, y, *el.packed)
    if len(t) and not shortest > 0.0:
        raise IntegrationError(length_error(shortest, float(t[-1])))
    return data


def time_series(el: Elevator, t, y) -> dict:
    """Return the sampled columns of COLUMNS from states y (N, 5) at times t."""
    data = sampled_rows(el, t, y)
    return {name: data[:, i] for i, name in enumerate(COLUMNS)}


def probe_orbit(s: Scenario) -> MarsPhobosOrbit:
    """Return the restricted problem the probe flies in: the elliptic one or its circular limit."""
    if s.probe_model == 'elliptic':
        return s.orbit
    return MarsPhobosOrbit(s.gm_mars_m3ps2, s.gm_phobos_m3ps2, s.semi_major_axis_m, 0.0)


def flight_state(s: Scenario, source: MarsPhobosOrbit, target: MarsPhobosOrbit, z):
    """Return a release state z of the elevator's orbit model carried into the flight's.

    The same place relative to Phobos; for the rest release (eq. 36) at rest in the flight's frame,
    else with the same velocity relative to Phobos.
    """
    moved = rebase(source, target, z)
    if s.probe_release_velocity == 'rotating_rest':
        moved[3:] = 0.0
    return moved


def release_state(s: Scenario, el: Elevator, t: float, y) -> np.ndarray:
    """Return the probe's state (f, x, y, vx, vy) at release, in the elevator's orbit model."""
    if s.probe_release_velocity == 'rotating_rest':
        return rest_release_state(el.orbit, y[0], el.anchor_radius,
                                  el.law1(t)[0] + el.law2(t)[0])
    k = evaluate(t, y, el)[4]
    return np.array((y[0], k.x2, k.y2, k.vx2, k.vy2))


def shortest_releases(s: Scenario, orbit: MarsPhobosOrbit) -> dict:
    """Shortest release lengths l2 (km) reaching the surface and the entry interface.

    Each for a rest release, found by root-finding on the first periapsis (eq. 36 release,
    f = 0).
    """
    options = probe_options(s)
    high = 0.99 * (orbit.semi_major_axis * (1.0 - orbit.eccentricity) - s.anchor_radius_m
                   - s.l1_m - s.mars_radius_m)
    found = {}
    for key, radius in (('shortest_release_to_surface_km', s.mars_radius_m),
                        ('shortest_release_to_entry_interface_km',
                         s.mars_radius_m + s.entry_interface_altitude_m)):
        found[key] = shortest_release_length(orbit, s.anchor_radius_m, s.l1_m, radius,
                                             1e3, high, options) / 1e3
    if options.atmosphere:
        # with the air, reaching the surface means landing: between the two roots above
        low = 1e3 * found['shortest_release_to_entry_interface_km']
        high = 1e3 * found['shortest_release_to_surface_km']
        found['shortest_release_to_surface_km'] = shortest_landing_release_length(
            orbit, s.anchor_radius_m, s.l1_m, low, high, options) / 1e3
    return found


def hovering_envelope(s: Scenario, log: RunLog) -> dict:
    """Numerical envelope of th2 against A(l) of eq. (71), C from the initial swing."""
    orbit = MarsPhobosOrbit(s.gm_mars_m3ps2, s.gm_phobos_m3ps2, s.semi_major_axis_m, 0.0)
    b = orbit.nu * orbit.semi_major_axis - s.anchor_radius_m - s.l1_m
    t, length, amp = adiabatic.envelope(log.extrema[1])
    constant = adiabatic.invariant_constant(orbit, b, s.reel_start_m, abs(s.theta2_rad))
    model = np.array([adiabatic.amplitude(orbit, b, li, constant) for li in length])
    return {'t_s': t, 'l2_m': length, 'numeric_rad': amp, 'adiabatic_rad': model,
            'constant': constant, 'b_m': b}


def sample_instants(period_ns: int, t_end: float) -> list[float]:
    """K * period for k >= 1 up to t_end, from whole nanoseconds as the graph stamps them."""
    count = int(t_end * 1e9 // period_ns)
    return [k * period_ns / 1e9 for k in range(1, count + 1)]


def schedule(s: Scenario, law: ThreePhaseReel, sample_times=None) -> tuple:
    """(t_end, release instant or None, instants to integrate to, sample times) of a run.

    For a prescribed-law run: the law's phase boundaries (where l'' jumps), every 1/200 of the
    run (for progress) and, unless `sample_times` are given, the telemetry instants.
    """
    t_end = law.t_end + s.hold_time_s
    release_t = law.time_at_length(s.release_length_m) if s.release_length_m > 0.0 else None
    if release_t is not None:
        t_end = release_t
    stops = sorted({b for b in law.phase_boundaries if 0.0 < b < t_end} | {t_end})
    chunk = max(s.telemetry_period_ns / 1e9, t_end / 200.0)
    marks = sorted(set(stops) | set(np.arange(chunk, t_end, chunk).tolist()))
    if sample_times is None:
        sample_times = sample_instants(s.telemetry_period_ns, t_end) + stops
    samples = sorted({t for t in sample_times if 0.0 < t <= t_end})
    return t_end, release_t, marks, samples


def fly_probe(s: Scenario, source: MarsPhobosOrbit, z) -> tuple[ProbeFlight, dict]:
    """Return the released probe's flight from state z of the elevator's orbit model.

    And its summary with the shortest release lengths.
    """
    flight_orbit = probe_orbit(s)
    probe = propagate(flight_orbit, flight_state(s, source, flight_orbit, z), probe_options(s))
    summary = probe.summary()
    summary.update(shortest_releases(s, flight_orbit))
    return probe, summary
