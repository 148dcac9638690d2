"""The plant: one interface over the tether models, as every run drives it.

A plant is a tether model (the rigid two-segment one, `rigid.plant.RigidPlant`, or the lumped
chain, `lumped.plant.LumpedPlant`) from its scenario's start, on the reeled segment's length
law (`set_reeled_law`; the other segment's follows: constant, or the classical complement).
`advance` integrates to a stop time, sampling at given instants; the runs drive it so:
- the prescribed run (`core.run`) advances across the reel law's phase boundaries, then sums
  the samples up (`result`);
- the feedback run (`control.controlled_run`) reads the `measurement` at each control instant
  and sets the law its command makes for the period;
- the dynamics node takes the `samples` and `events` of each period as it publishes them, and
  may `release` the end-mass.
`core.run.build_plant` is the one place that picks the model. Positions are in the Phobos-fixed
frame: origin Phobos's centre, x from Mars towards Phobos, z along the orbit normal.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass
import math

import numpy as np

from .rigid.simulation import build_elevator, with_reel
from .scenario import Scenario


@dataclass(frozen=True)
class Sample:
    """One instant of the run as published.

    The true anomaly f of Phobos's orbit; chord angles (rad) and rates (rad/s) of both segments,
    their lengths (m) and rates (m/s), the top element's tension of each (N); the tether's polyline
    `points` (anchor first, then every node, m) with the tension (N) and stretched length (m) of
    the element ending at each point; `masses` the rows of `points` that are the climber/station
    and the end-mass (while attached).
    """

    t: float
    f: float
    theta: tuple
    theta_rate: tuple
    lengths: tuple          # ((l1, l1'), (l2, l2'))
    tensions: tuple         # (T1, T2)
    points: np.ndarray      # (n + 1, 3)
    element_tensions: np.ndarray   # (n,)
    element_lengths: np.ndarray    # (n,)
    masses: tuple           # indices into points
    first_of_segment2: int  # index of segment 2's first element


@dataclass(frozen=True)
class TetherEvent:
    """Something the run met inside a step: diagnostics level name, message, key values."""

    t: float
    level: str              # 'WARN' or 'ERROR'
    message: str
    values: dict


def anchor_point(s: Scenario) -> np.ndarray:
    """Return the anchor in the Phobos-fixed frame, m."""
    return np.array((-s.anchor_radius_m, 0.0, 0.0))


class Plant(ABC):
    """A tether model under a length law, advanced to stop times (see the module's text).

    `elevator` is the scenario's `Elevator` with the laws in force; `attached` is False once
    the end-mass is released.
    """

    def __init__(self, s: Scenario, reeled_law):
        self.scenario = s
        self.elevator = with_reel(build_elevator(s)[0], s, reeled_law)
        self.attached = True
        self.theta_range = [[math.inf, -math.inf], [math.inf, -math.inf]]
        self._extrema_seen = [0, 0]

    # -- the laws ---------------------------------------------------------------------------
    def reeled_law(self):
        """Return the reeled segment's length law in force."""
        el = self.elevator
        return el.law1 if self.scenario.reeled_segment == 1 else el.law2

    def set_reeled_law(self, law):
        """Move the reeled segment by `law` from now on (classical: l2 = L - l1)."""
        self._set_elevator(with_reel(self.elevator, self.scenario, law))

    @abstractmethod
    def _set_elevator(self, el):
        """Make `el` the `elevator` in force, and hand its laws to the integrator."""

    def watch(self, progress):
        """Call progress(t) between the chunks of one `advance`, if the model has chunks."""

    # -- integration ------------------------------------------------------------------------
    @property
    @abstractmethod
    def t(self) -> float:
        """The time reached, s."""

    @abstractmethod
    def advance(self, t_stop: float, stamps) -> bool:
        """Integrate to t_stop, sampling at `stamps` (ascending).

        False when a stopping event ended the run at `t` (see `end`); an `ElevatorError` for a
        failed integration.
        """

    @abstractmethod
    def end(self) -> tuple[str, str] | None:
        """Return (summary's termination reason, message) once a stopping event ended the run."""

    @abstractmethod
    def warm_up(self):
        """Compile (or load) the model's kernels now, not inside the first advance."""

    # -- what the runs read -----------------------------------------------------------------
    @abstractmethod
    def measurement(self):
        """Return the `Measurement` the feedback law reads now (what the joint states carry)."""

    @abstractmethod
    def now(self) -> Sample:
        """Return the sample at the time reached."""

    @abstractmethod
    def samples(self) -> list[Sample]:
        """Return the samples logged since the last call (the start first); they leave the log.

        The graph publishes them as they come; a run that sums up its samples (`result`) does
        not take them.
        """

    @abstractmethod
    def events(self) -> list[TetherEvent]:
        """Return what the integration met since the last call, as diagnostics report it."""

    @abstractmethod
    def slack_segments(self, sample: Sample) -> list[int]:
        """Return the attached segments (1, 2) that are slack at `sample`, the latest one."""

    @abstractmethod
    def extremes(self) -> dict:
        """Return the run's counts and extremes so far, found inside the integrator's steps."""

    def _track_extrema(self, extrema):
        """Widen the chord angles' ranges by the swing extrema per segment not seen yet."""
        for i in (0, 1):
            for _, theta, _ in extrema[i][self._extrema_seen[i]:]:
                self._track_angle(i, theta)
            self._extrema_seen[i] = len(extrema[i])

    def _track_angle(self, i: int, theta: float):
        """Widen segment i's (0 or 1) range of chord angles to include theta."""
        low, high = self.theta_range[i]
        self.theta_range[i] = [min(low, theta), max(high, theta)]

    def _theta_extremes(self) -> dict:
        return {'theta1_min_rad': self.theta_range[0][0],
                'theta1_max_rad': self.theta_range[0][1],
                'theta2_min_rad': self.theta_range[1][0],
                'theta2_max_rad': self.theta_range[1][1]}

    # -- the end-mass and the end -----------------------------------------------------------
    @abstractmethod
    def end_mass_state(self) -> np.ndarray:
        """Return the state (f, x, y, vx, vy) the end-mass would leave with now.

        In the elevator's orbit model: at rest in the rotating frame for a rest release
        (`probe_release_velocity: rotating_rest`, eq. 36), else the end-mass's own.
        """

    @abstractmethod
    def release(self) -> np.ndarray:
        """Release the end-mass now: it leaves the model. Return `end_mass_state()`."""

    @abstractmethod
    def result(self, reason: str, wall0: float, probe=None, probe_summary=None):
        """Return the run's `SimulationResult` from the samples logged, the end included.

        `reason` is the termination's, `wall0` the run's start (`time.perf_counter`), `probe`
        and `probe_summary` the released probe's flight and its summary.
        """
