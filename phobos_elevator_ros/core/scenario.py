"""Scenario parameters: their names, types, defaults, ranges and the rules that span several.

A scenario is a ROS 2 parameters YAML file whose `/**: ros__parameters:` block holds the names
below, so that one file describes a run for the core and for every node. Node-specific blocks
(`phobos_elevator_dynamics: ros__parameters: ...`) are left to the nodes. Every value is
validated here: a bad value raises ConfigurationError naming the parameter, the value and what
is allowed.
"""

from dataclasses import dataclass, fields, make_dataclass
import math
import os
from pathlib import Path
import re
import sys

import yaml

from .control.reel_law import ramps_fit
from .environment import constants
from .environment.orbit import MarsPhobosOrbit
from .errors import ConfigurationError
from .probe import atmosphere as mars_atmosphere
from .rigid.libration import l1_height_above_anchor

INF = math.inf
# the default tether (docs/model.md): Zylon AS (PBO) fibre, 1560 kg/m^3, E = 180 GPa,
# strength 5.8 GPa (Toyobo, "PBO fiber ZYLON", technical information 2005), 6e-9 m^2
TETHER_AREA = 6e-9
TETHER_LINEAR_DENSITY = 1560.0 * TETHER_AREA      # kg/m
TETHER_AXIAL_STIFFNESS = 180e9 * TETHER_AREA      # N
TETHER_STRENGTH = 5.8e9                           # Pa
MAX_SAMPLES = 1e7     # telemetry samples of one run: beyond, memory and time run out
MAX_FILE_BYTES = 1024 * 1024     # a scenario file (the built-ins are about 2 KiB)
MAX_TEXT_CHARS = 256             # a text parameter's value


@dataclass(frozen=True)
class ParameterSpec:
    """One scenario parameter: type, default, range (inclusive unless `open_low`) or choices."""

    name: str
    kind: type
    default: object
    description: str
    low: float = -INF
    high: float = INF
    open_low: bool = False
    choices: tuple = ()


def _f(name, default, description, low=-INF, high=INF, open_low=False):
    return ParameterSpec(name, float, default, description, low, high, open_low)


def _s(name, default, description, choices):
    return ParameterSpec(name, str, default, description, choices=tuple(choices))


PARAMETERS = (
    _s('scenario', 'custom', 'Name of the scenario, reported in summaries.', ()),
    _s('configuration', 'classical',
       'classical: a climber m1 moves between Phobos and the station m2 (l1 + l2 constant); '
       'hovering: the station m1 sits at a fixed l1 and the end-mass m2 is reeled (l2 varies).',
       ('classical', 'hovering')),
    _f('m1_kg', 10.0, 'Mass at the end of segment 1 (climber or station), kg.', 0.0, 1e9, True),
    _f('m2_kg', 100.0, 'Mass at the end of segment 2 (station or end-mass), kg.', 0.0, 1e9, True),
    _f('total_length_m', 100e3, 'classical: total tether length L = l1 + l2, m.', 0.0, 6e6, True),
    _f('l1_m', 10e3, 'hovering: fixed length of segment 1 (station height above the anchor), m.',
       0.0, 6e6, True),
    _f('reel_start_m', 10.0, 'Length of the reeled segment (l1 classical, l2 hovering) at the '
       "start, m (the paper's l0).", 0.0, 6e6, True),
    _f('reel_target_m', 99990.0, 'Length of the reeled segment at the end of the manoeuvre, m.',
       0.0, 6e6, True),
    _f('reel_speed_mps', 0.5, 'Speed V of the constant-speed phase (magnitude; the direction '
       'follows from start and target), m/s.', 0.0, 1e3, True),
    _f('ramp_time_s', 25.0, 'Duration t_v of the acceleration and braking phases, s.',
       0.0, 1e8, True),
    _f('start_time_s', 0.0, 'Sim time t0 at which the manoeuvre starts, s.', 0.0, 1e9),
    _f('hold_time_s', 0.0, 'Sim time to keep integrating after the manoeuvre ends, s.', 0.0, 1e9),
    _f('theta1_rad', 0.1, 'Initial angle of segment 1 from the primary line, rad.', -1.5, 1.5),
    _f('theta2_rad', -0.1, 'Initial angle of segment 2 from the primary line, rad.', -1.5, 1.5),
    _f('theta1_rate_radps', 0.0, 'Initial rate of theta1, rad/s.', -1.0, 1.0),
    _f('theta2_rate_radps', 0.0, 'Initial rate of theta2, rad/s.', -1.0, 1.0),
    _f('gm_mars_m3ps2', constants.GM_MARS, 'GM of Mars, m^3/s^2.', 0.0, INF, True),
    _f('gm_phobos_m3ps2', constants.GM_PHOBOS, 'GM of Phobos, m^3/s^2.', 0.0, INF, True),
    _f('semi_major_axis_m', constants.PHOBOS_SEMI_MAJOR_AXIS, 'Semi-major axis of Phobos, m.',
       1e6, 1e9),
    _f('eccentricity', constants.PHOBOS_ECCENTRICITY, "Eccentricity of Phobos's orbit "
       '(0: circular restricted problem).', 0.0, 0.5),
    _f('initial_true_anomaly_rad', 0.0, 'True anomaly f of Phobos at t = 0 (0: periapsis), rad.',
       -2.0 * math.pi, 2.0 * math.pi),
    _f('anchor_radius_m', constants.PHOBOS_LONG_SEMI_AXIS, 'Distance R_A of the anchor from '
       "Phobos's centre along the primary line, m.", 1e3, 1e5),
    _f('mars_radius_m', constants.MARS_EQUATORIAL_RADIUS, "Radius of Mars's surface in the "
       'orbital plane, m (equatorial: Phobos orbits near the equator).', 1e6, 1e7),
    _f('rtol', 1e-10, 'Relative tolerance of the integrator.', 1e-14, 1e-3),
    _f('atol', 1e-10, 'Absolute tolerance on angles (rad); rates get atol * 1e-3 s^-1.',
       1e-16, 1e-3),
    _f('telemetry_rate_hz', 1.0 / 60.0, 'Sim-time rate of the time series and of the '
       'published state, Hz (sample instants are whole nanoseconds).', 1e-7, 1e3, True),
    _f('control_rate_hz', 1.0 / 60.0, 'Sim-time rate of the reel commands and of the lockstep '
       'handshake, Hz; telemetry_rate_hz must be a whole multiple of it.', 1e-7, 1e3, True),
    _f('diagnostics_rate_hz', 1.0 / 600.0, 'Sim-time rate of /diagnostics (published at the '
       'first control instant of each period, and at every event), Hz.', 1e-9, 1e3, True),
    _s('stepping', 'lockstep', 'lockstep: the dynamics node advances one control period when '
       'its command has arrived; free_run: it follows wall time, holding the last command.',
       ('lockstep', 'free_run')),
    _f('real_time_factor', 1.0, 'free_run: sim seconds per wall second.', 0.0, 1e9, True),
    _f('max_reel_speed_mps', 10.0, 'Largest |dl/dt| a reel command may ask for, m/s; the '
       'dynamics node rejects commands beyond it.', 0.0, 1e4, True),
    _f('max_reel_accel_mps2', 1.0, 'Largest |d2l/dt2| a reel command may ask for, m/s^2.',
       0.0, 1e4, True),
    _f('command_timeout_s', 10.0, 'lockstep: wall seconds to wait for a command before the '
       'run stops with an error.', 0.0, 3600.0, True),
    _f('startup_timeout_s', 60.0, 'Wall seconds the graph may wait at start-up for its readers '
       '(the recorder, the controller, your tools) before the run ends with startup_timeout.',
       0.0, 3600.0, True),
    _s('on_slack', 'stop', 'What a slack segment (tension <= 0) does to the run.',
       ('stop', 'continue')),
    _f('max_swing_rad', math.pi / 2.0, 'The run ends when |theta1| or |theta2| reaches this; '
       'past pi/2 the segment folds back and the model no longer holds, rad.', 0.0, math.pi,
       True),
    _f('release_length_m', 0.0, 'hovering: release the end-mass as a free probe when l2 '
       'reaches this length, m (0: no release).', 0.0, 6e6),
    _s('probe_release_velocity', 'rotating_rest', 'rotating_rest: on the primary line at rest '
       "in the rotating frame (paper eq. 36); tether: the end-mass's actual state.",
       ('rotating_rest', 'tether')),
    _s('probe_model', 'circular', 'Restricted problem for the free flight.',
       ('circular', 'elliptic')),
    _f('entry_interface_altitude_m', constants.ENTRY_INTERFACE_ALTITUDE,
       'Altitude of the entry interface above mars_radius_m, m.', 0.0, 1e6),
    _f('probe_max_time_s', 2.0 * 86400.0, 'Longest free flight propagated, s.', 0.0, 1e9, True),
    _s('mars_atmosphere', 'none', "none: the paper's vacuum; exponential: the probe flies "
       'through mars_surface_density_kg_per_m3 exp(-h / mars_scale_height_m) below the entry '
       'interface, rotating with Mars (core/probe/atmosphere.py).', ('none', 'exponential')),
    _f('mars_surface_density_kg_per_m3', mars_atmosphere.SURFACE_DENSITY,
       "Density of Mars's atmosphere at mars_radius_m, kg/m^3.", 0.0, 10.0, True),
    _f('mars_scale_height_m', mars_atmosphere.SCALE_HEIGHT, 'Scale height of the exponential '
       'atmosphere, m.', 1.0, 1e9),
    _f('mars_rotation_rate_radps', mars_atmosphere.ROTATION_RATE, 'Rotation rate of Mars and '
       'its atmosphere about the orbit normal, rad/s (default: the sidereal day).', -1e-2, 1e-2),
    _f('mars_density_scale', 1.0, 'Factor on the density (for dispersions).', 0.0, 100.0, True),
    _f('probe_ballistic_coefficient_kg_per_m2', 100.0, "The probe's ballistic coefficient "
       'm / (C_D A), kg/m^2.', 0.0, 1e6, True),
    _f('probe_lift_to_drag', 0.0, "The probe's lift-to-drag ratio (lift in the orbit plane, "
       'upwards).', -2.0, 2.0),
    _f('probe_nose_radius_m', 0.5, "The probe's nose radius, for the Sutton-Graves stagnation "
       'heat flux, m.', 0.0, 100.0, True),
    _f('mars_j2', 0.0, "Mars's oblateness J2 with mars_radius_m, in the orbit plane (0: a point "
       'mass; 1.96045e-3 with the equatorial radius).', -0.1, 0.1),
    _s('reel_law', 'three_phase', "three_phase: the paper's prescribed law (reel_speed_mps, "
       'ramp_time_s); libration_damping: a sampled feedback law that reels towards '
       'reel_target_m and damps the swing through the Coriolis force of reeling '
       '(core/control/libration_damping.py).', ('three_phase', 'libration_damping')),
    _f('damping_gain', 1.0, 'libration_damping: gain kappa of the reel rate on the transverse '
       'speed of the swinging mass relative to its pivot, dimensionless (0: no damping).',
       0.0, 1e3),
    _f('reel_rate_per_s', 1e-4, 'libration_damping: nominal reel rate per metre still to go, '
       '|dl/dt| = min(reel_speed_mps, lambda |l_target - l| + end_speed_mps), 1/s.',
       0.0, 1.0, True),
    _f('end_speed_mps', 0.01, 'libration_damping: nominal reel speed left at the target, m/s '
       '(the final approach is a quintic to rest).', 0.0, 1e3, True),
    _f('pull_fraction', 0.5, 'libration_damping, hovering: the outward reel acceleration is at '
       'most this fraction of the net pull on the end-mass at its length, so T2 stays > 0.',
       0.0, 1.0, True),
    _f('lean_angle_rad', 0.05, 'libration_damping, hovering: the reel speed is at most '
       'th_L P(l) / (2 n), at which the Coriolis force of reeling leans segment 2 by th_L '
       'against its restoring pull P(l), rad.', 0.0, 1.5, True),
    _f('max_duration_s', 30.0 * 86400.0, 'libration_damping: the run ends (termination '
       'time_limit) if the target is not reached within this sim time after start_time_s, s.',
       0.0, 1e9, True),
    _s('tether_model', 'rigid', "rigid: two massless rigid planar segments (the paper's); "
       'lumped: elastic chains of point masses in 3D that go slack (docs/model.md).',
       ('rigid', 'lumped')),
    _f('tether_linear_density_kg_per_m', TETHER_LINEAR_DENSITY, 'lumped: mass per unstretched '
       'metre of tether, kg/m (default: Zylon AS, 6e-9 m^2).', 0.0, 10.0),
    _f('tether_axial_stiffness_N', TETHER_AXIAL_STIFFNESS, 'lumped: axial stiffness EA of the '
       'tether, N.', 0.0, 1e9, True),
    _f('tether_damping_ratio', 0.1, "lumped: damping ratio of each element's axial mode.",
       0.0, 10.0),
    _f('tether_max_element_m', 100e3, 'lumped: longest unstretched element, m (longer ones '
       'are split; variable ones below a quarter of it are merged).', 1.0, 6e6),
    _f('theta1_out_of_plane_rad', 0.0, 'lumped: initial angle of segment 1 out of the orbit '
       'plane (towards +z), rad.', -1.5, 1.5),
    _f('theta2_out_of_plane_rad', 0.0, 'lumped: initial angle of segment 2 out of the orbit '
       'plane (towards +z), rad.', -1.5, 1.5),
    _f('tether_breaking_load_N', TETHER_STRENGTH * TETHER_AREA, 'lumped: the run ends '
       "(tether_break) when an element's tension exceeds this, N.", 0.0, INF, True),
    _s('lumped_integrator', 'explicit', 'lumped: explicit: DOP853, its step bound by the axial '
       'wave across the shortest element; implicit: the W-method ROS34PW2 with a block '
       'tridiagonal solve, cost linear in the node count; radau: Radau IIA of order 5 on the '
       'same solve (docs/model.md).',
       ('explicit', 'implicit', 'radau')),
)
SPECS = {spec.name: spec for spec in PARAMETERS}


class _ScenarioViews:
    """What a scenario derives from its parameters (the fields come from PARAMETERS)."""

    @property
    def orbit(self) -> MarsPhobosOrbit:
        return MarsPhobosOrbit(self.gm_mars_m3ps2, self.gm_phobos_m3ps2,
                               self.semi_major_axis_m, self.eccentricity)

    @property
    def telemetry_period_ns(self) -> int:
        return round(1e9 / self.telemetry_rate_hz)

    @property
    def control_period_ns(self) -> int:
        return self.telemetry_period_ns * round(self.telemetry_rate_hz / self.control_rate_hz)

    @property
    def reeled_segment(self) -> int:
        """1 in the classical configuration, 2 in the hovering one."""
        return 1 if self.configuration == 'classical' else 2

    def as_parameters(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def with_values(self, **values) -> 'Scenario':
        """Return a copy with some parameters changed, validated as a whole again."""
        return from_parameters({**self.as_parameters(), **values})


# the parameters are written once, in PARAMETERS: the dataclass takes its fields from there
Scenario = make_dataclass('Scenario', [(spec.name, spec.kind) for spec in PARAMETERS],
                          bases=(_ScenarioViews,), frozen=True)
Scenario.__module__ = __name__          # picklable (sweep workers) as core.scenario.Scenario
Scenario.__doc__ = 'A validated scenario; build it with `from_parameters` or `load`.'


def validate_value(name: str, value):
    """Check one parameter on its own; return it converted to its type."""
    spec = SPECS.get(name)
    if spec is None:
        raise ConfigurationError(name, value, 'unknown parameter; known: ' + ', '.join(SPECS))
    if spec.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigurationError(name, value, 'must be a number')
        try:
            value = float(value)
        except OverflowError:
            raise ConfigurationError(name, f'{str(value)[:12]}...', 'must be finite') from None
        if not math.isfinite(value):
            raise ConfigurationError(name, value, 'must be finite')
        low_ok = value > spec.low if spec.open_low else value >= spec.low
        if not (low_ok and value <= spec.high):
            bracket = '(' if spec.open_low else '['
            raise ConfigurationError(name, value, f'allowed range {bracket}{spec.low:g}, '
                                     f'{spec.high:g}]')
        return value
    if not isinstance(value, str):
        raise ConfigurationError(name, value, 'must be a string')
    if len(value) > MAX_TEXT_CHARS:
        raise ConfigurationError(name, value, f'a text of {len(value)} characters; allowed at '
                                 f'most {MAX_TEXT_CHARS}')
    if spec.choices and value not in spec.choices:
        raise ConfigurationError(name, value, 'must be one of ' + ', '.join(spec.choices))
    return value


def from_parameters(values: dict) -> Scenario:
    """Validate a mapping of parameters (missing ones take their defaults) into a Scenario."""
    checked = {spec.name: spec.default for spec in PARAMETERS}
    for name, value in values.items():
        checked[name] = validate_value(name, value)
    scenario = Scenario(**checked)
    _check_geometry(scenario)
    return scenario


def _reach(s: Scenario) -> float:
    """Distance from the anchor to Mars's surface along the primary line at periapsis, m."""
    return (s.orbit.semi_major_axis * (1.0 - s.orbit.eccentricity) - s.anchor_radius_m
            - s.mars_radius_m)


def reel_length_bounds(s: Scenario) -> tuple[float, float, str]:
    """(low, high, rule): the open interval the reeled segment's length must stay in, and why.

    classical, both segments longer than zero within total_length_m; hovering, the end-mass short
    of Mars's surface at periapsis (the same rules `_check_geometry` applies).
    """
    if s.configuration == 'classical':
        return 0.0, s.total_length_m, f'0 < l1 < total_length_m = {s.total_length_m:g} m'
    reach = _reach(s)
    return 0.0, reach - s.l1_m, (f"l1 + l2 below {reach:.0f} m, Mars's surface at "
                                 'periapsis')


def _check_geometry(s: Scenario) -> None:
    """Rules spanning several parameters.

    The tether stays between Phobos and Mars, the station lies beyond L1, the probe is released
    inside the reel travel.
    """
    ratio = s.gm_phobos_m3ps2 / s.gm_mars_m3ps2
    if not 1e-15 <= ratio <= 0.1:
        raise ConfigurationError('gm_phobos_m3ps2', s.gm_phobos_m3ps2,
                                 f'gm_phobos / gm_mars = {ratio:.3g} must lie in [1e-15, 0.1] '
                                 '(a moon much lighter than its planet)')
    for name in ('theta1_rad', 'theta2_rad'):
        if abs(getattr(s, name)) >= s.max_swing_rad:
            raise ConfigurationError(name, getattr(s, name),
                                     f'|angle| must be below max_swing_rad = {s.max_swing_rad:g}')
    orbit = s.orbit
    l1_height = l1_height_above_anchor(orbit, s.anchor_radius_m)
    reach = _reach(s)
    if s.configuration == 'classical':
        total = s.total_length_m
        for name in ('reel_start_m', 'reel_target_m'):
            if getattr(s, name) >= total:
                raise ConfigurationError(name, getattr(s, name),
                                         f'must be below total_length_m = {total:g} m')
        if total <= l1_height:
            raise ConfigurationError('total_length_m', total,
                                     f'the station must lie beyond L1, {l1_height:.1f} m above '
                                     'the anchor, or the tether goes slack')
        if s.release_length_m != 0.0:
            raise ConfigurationError('release_length_m', s.release_length_m,
                                     'a probe is released only in the hovering configuration')
    else:
        total = s.l1_m + max(s.reel_start_m, s.reel_target_m)
        if s.l1_m <= l1_height:
            raise ConfigurationError('l1_m', s.l1_m,
                                     f'the station must lie beyond L1, {l1_height:.1f} m above '
                                     'the anchor, or the tether goes slack')
        if s.release_length_m != 0.0:
            low, high = sorted((s.reel_start_m, s.reel_target_m))
            if not low < s.release_length_m <= high:
                raise ConfigurationError('release_length_m', s.release_length_m,
                                         f'must lie in ({low:g}, {high:g}] m, the reel travel')
    if total >= reach:
        if s.configuration == 'classical':
            name = 'total_length_m'
        else:
            name = 'reel_start_m' if s.reel_start_m > s.reel_target_m else 'reel_target_m'
        raise ConfigurationError(name, getattr(s, name),
                                 f"the tether would reach past Mars's surface: l1 + l2 = "
                                 f'{total:.0f} m must stay below {reach:.0f} m at periapsis')
    if s.reel_start_m == s.reel_target_m:
        raise ConfigurationError('reel_target_m', s.reel_target_m, 'must differ from '
                                 'reel_start_m')
    if s.reel_speed_mps > s.max_reel_speed_mps:
        raise ConfigurationError('reel_speed_mps', s.reel_speed_mps,
                                 f'exceeds max_reel_speed_mps = {s.max_reel_speed_mps:g}')
    ramp_accel = math.pi * s.reel_speed_mps / (2.0 * s.ramp_time_s)
    if ramp_accel > s.max_reel_accel_mps2:
        raise ConfigurationError('ramp_time_s', s.ramp_time_s,
                                 f'the ramps accelerate at pi V / (2 t_v) = {ramp_accel:g} m/s^2,'
                                 f' above max_reel_accel_mps2 = {s.max_reel_accel_mps2:g}')
    ratio = s.telemetry_rate_hz / s.control_rate_hz
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise ConfigurationError('control_rate_hz', s.control_rate_hz,
                                 f'telemetry_rate_hz = {s.telemetry_rate_hz:g} must be a whole '
                                 'multiple of it')
    travel = abs(s.reel_target_m - s.reel_start_m)
    if not ramps_fit(travel, s.reel_speed_mps, s.ramp_time_s):
        longest_ramp = math.pi * travel / (4.0 * s.reel_speed_mps)
        raise ConfigurationError('ramp_time_s', s.ramp_time_s,
                                 f'the two ramps do not fit the travel of {travel:g} m at '
                                 f'{s.reel_speed_mps:g} m/s: allowed (0, {longest_ramp:g}] s')
    if s.reel_law != 'three_phase':
        _check_feedback(s)
        return
    t_end = planned_duration_s(s)
    samples = t_end * s.telemetry_rate_hz
    if not samples <= MAX_SAMPLES:
        raise ConfigurationError('telemetry_rate_hz', s.telemetry_rate_hz,
                                 f'the run lasts {t_end:.3g} s of sim time: at this rate that is '
                                 f'{samples:.3g} samples, more than {MAX_SAMPLES:.0e}; lower the '
                                 'rate or shorten the run (reel_speed_mps, hold_time_s)')


def _check_feedback(s: Scenario) -> None:
    """Rules of the feedback laws.

    No release (its instant is the prescribed law's), a run short enough to sample.
    """
    if s.release_length_m != 0.0:
        raise ConfigurationError('release_length_m', s.release_length_m,
                                 f'must be 0 with reel_law = {s.reel_law} (a release needs the '
                                 'three_phase law)')
    samples = planned_duration_s(s) * s.telemetry_rate_hz
    if not samples <= MAX_SAMPLES:
        raise ConfigurationError('max_duration_s', s.max_duration_s,
                                 f'at telemetry_rate_hz = {s.telemetry_rate_hz:g} that is '
                                 f'{samples:.3g} samples, more than {MAX_SAMPLES:.0e}')


def planned_duration_s(s: Scenario) -> float:
    """Sim time from 0 to the end of the manoeuvre and the hold.

    A release may end it earlier; a feedback law ends at the latest max_duration_s after
    start_time_s.
    """
    if s.reel_law != 'three_phase':
        return s.start_time_s + s.max_duration_s + s.hold_time_s
    travel = abs(s.reel_target_m - s.reel_start_m)
    return (s.start_time_s + travel / s.reel_speed_mps
            + 2.0 * s.ramp_time_s * (1.0 - 2.0 / math.pi) + s.hold_time_s)


MAX_YAML_DEPTH = 32     # nested collections in a scenario file (the built-ins nest 3 deep)


class _Refused(yaml.composer.ComposerError):
    """A scenario file's YAML that is well formed but not read (`problem` says why)."""


class _Loader(yaml.SafeLoader):
    """YAML as ROS 2's parameter parser (rcl_yaml_param_parser) reads it, in bounded work.

    YAML 1.2 floats: 1.5e6 is a number, not text. No aliases (`*name`, which rcl refuses too: a
    file of nested aliases expands exponentially), at most MAX_YAML_DEPTH nested collections (the
    composer recurses per level), integers of at most `sys.get_int_max_str_digits()` digits.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(None, None, f'an alias (*{event.anchor}); ROS 2 parameter files have '
                           'none', event.start_mark)
        if self._depth >= MAX_YAML_DEPTH:
            raise _Refused(None, None, f'collections nested more than {MAX_YAML_DEPTH} deep',
                           event.start_mark)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_int(self, node):
        try:
            return super().construct_yaml_int(node)
        except ValueError:          # past the int/str conversion limit (CPython 3.11+)
            raise _Refused(None, None, f'an integer of more than {sys.get_int_max_str_digits()} '
                           'digits', node.start_mark) from None


_Loader.add_constructor('tag:yaml.org,2002:int', _Loader.construct_yaml_int)
_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list('-+0123456789.'))


def _yaml(text: str):
    return yaml.load(text, Loader=_Loader)


def _parse_yaml(text: str, source: str) -> dict:
    try:
        document = _yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark is not None else ''
        reason = (f'refused: YAML{where} has {exc.problem}' if isinstance(exc, _Refused)
                  else f'malformed YAML{where}')
        raise ConfigurationError('scenario file', source, reason) from None
    block = document.get('/**') if isinstance(document, dict) else None
    params = block.get('ros__parameters') if isinstance(block, dict) else None
    if not isinstance(params, dict):
        raise ConfigurationError('scenario file', source,
                                 'must be a ROS 2 parameters YAML with a "/**: ros__parameters:" '
                                 'mapping')
    return params


def builtin_dir() -> Path:
    """Return the folder of the built-in scenario files.

    It is config/ of the source tree (an editable or a colcon symlink install), else
    share/phobos_elevator_ros/config of the prefix the package is installed in
    (<prefix>/lib/pythonX.Y/site-packages/phobos_elevator_ros, as pip and colcon lay it out),
    else of sys.prefix.
    """
    package = Path(__file__).resolve().parents[1]
    if (package.parent / 'package.xml').is_file() and (package.parent / 'config').is_dir():
        return package.parent / 'config'
    installed = [prefix / 'share' / package.name / 'config'
                 for prefix in (package.parents[3], Path(sys.prefix))]
    return next((path for path in installed if path.is_dir()), installed[-1])


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob('*.yaml'))


def resolve(name_or_path: str) -> Path:
    """Return a built-in scenario name or a path to a scenario file."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        if not path.is_file():
            raise ConfigurationError('scenario', name_or_path, 'no such file')
        return path
    candidate = builtin_dir() / f'{name_or_path}.yaml'
    if not candidate.is_file():
        raise ConfigurationError('scenario', name_or_path,
                                 'unknown scenario; built-in: ' + ', '.join(builtin_names()))
    return candidate


def parse_override(text: str) -> tuple[str, object]:
    """`name=value` from the command line; the value is read as YAML (1.5, true, hovering)."""
    name, sep, raw = text.partition('=')
    if not sep or not name:
        raise ConfigurationError('--set', text, 'must look like name=value')
    try:
        value = _yaml(raw)
    except yaml.YAMLError:
        value = raw
    return name.strip(), value


def read_parameters(name_or_path: str) -> dict:
    """Return the parameters of a built-in scenario or a scenario file, not yet validated.

    A file larger than MAX_FILE_BYTES is refused before it is read.
    """
    path = resolve(name_or_path)
    try:
        with path.open('rb') as stream:
            size = os.fstat(stream.fileno()).st_size
            data = stream.read(MAX_FILE_BYTES + 1) if size <= MAX_FILE_BYTES else b''
        size = max(size, len(data))
        if size > MAX_FILE_BYTES:
            raise ConfigurationError('scenario file', str(path), f'is {size} bytes; allowed at '
                                     f'most {MAX_FILE_BYTES} (1 MiB)')
        text = data.decode('utf-8')
    except UnicodeDecodeError:
        raise ConfigurationError('scenario file', str(path), 'is not UTF-8 text') from None
    except OSError as exc:
        raise ConfigurationError('scenario file', str(path), exc.strerror) from None
    return _parse_yaml(text, str(path))


def load(name_or_path: str, overrides: dict | None = None) -> Scenario:
    """Read a scenario file (or built-in name), apply overrides, validate everything."""
    params = read_parameters(name_or_path)
    params.update(overrides or {})
    return from_parameters(params)
