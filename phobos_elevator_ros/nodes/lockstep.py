"""The dynamics node's stepping protocol as a state machine, with no ROS in it.

Lockstep. At a control instant t_k the node has published the state at t_k and waits for the
answers stamped t_k: the reel command; while the end-mass is attached and a release length is
configured, the separation node's verdict; after a release, until the probe's outcome is known,
the probe propagator's odometry up to t_k. With all of them in it advances one control period.
Free run: a wall timer advances one telemetry period at a time with the newest valid command.

The events are the methods (`start`, `command`, `separation`, `probe`, `probe_outcome`,
`maneuver_complete`, `reached`, `tick`, `free_run_tick`, `stop`); each returns the actions the
node carries out, in order:

- `Reject(stamp_ns, reason)`: a reel command refused;
- `Detach(t_ns)`: release the end-mass now, before the next period;
- `Advance(points, t_stop_ns)`: integrate to t_stop_ns with the reel points (t, l, l', l'')
  (None: the law in force), then report the instant reached with `reached`;
- `RepublishClock(t_ns)`: /clock again for a probe propagator that missed it;
- `Finish(reason, level, message, t_ns)`: the run ends (level 'OK', 'WARN' or 'ERROR').

Wall time is read from the injected `clock` (seconds, any monotonic origin), so the timeouts
are tested without waiting. The module is beside the node it serves and imports no rclpy.
"""

from dataclasses import dataclass
from enum import Enum
from typing import Callable

PROBE_CLOCK_REPEAT_S = 0.5      # wall seconds without progress before /clock is sent again


class Phase(Enum):
    STARTING = 'starting'       # waiting for the graph's readers
    RUNNING = 'running'
    FINISHED = 'finished'


@dataclass(frozen=True)
class Reject:
    stamp_ns: int
    reason: str


@dataclass(frozen=True)
class Detach:
    t_ns: int


@dataclass(frozen=True)
class Advance:
    points: list | None
    t_stop_ns: int


@dataclass(frozen=True)
class RepublishClock:
    t_ns: int


@dataclass(frozen=True)
class Finish:
    reason: str
    level: str
    message: str
    t_ns: int


class Stepping:
    """The protocol's state: the instant t_ns the run is at, what has arrived for it.

    And the flags that end the run (manoeuvre complete, probe outcome known).
    """

    def __init__(self, control_ns: int, telemetry_ns: int, release_configured: bool,
                 lockstep: bool, clock: Callable[[], float]):
        self.control_ns = control_ns
        self.telemetry_ns = telemetry_ns
        self.release_configured = release_configured
        self.lockstep = lockstep
        self.clock = clock
        self.phase = Phase.STARTING
        self.t_ns = 0
        self.attached = True
        self.pending = None         # lockstep: the points accepted for t_ns
        self.last_points = None     # the newest accepted command's points
        self.last_stamp = -1
        self.verdicts = {}          # separation status: stamp -> release?
        self.probe_stamp = -1
        self.probe_done = False
        self.complete = False
        self.last_progress = clock()

    @property
    def running(self) -> bool:
        return self.phase is Phase.RUNNING

    # -- events -------------------------------------------------------------------------
    def start(self) -> list:
        """Start the run: the graph is ready and the state at t = 0 is out.

        Anything that came before counts now.
        """
        if self.phase is not Phase.STARTING:
            return []
        self.phase = Phase.RUNNING
        self.last_progress = self.clock()
        return self._step()

    def command(self, stamp_ns: int, check: Callable) -> list:
        """Take a reel command stamped stamp_ns.

        `check(expected_ns, held)` returns its points or raises ValueError with the reason; it
        refuses a stamp other than expected_ns (None: any stamp) and checks continuity with `held`
        (points; None: the law in force).

        Lockstep: a command stamped before t_ns is stale; a refused one for t_ns leaves the
        last valid command in force, held at its end. Free run: the newest valid command is the
        law from the next telemetry period on.
        """
        if self.phase is Phase.FINISHED:
            return []
        if not self.lockstep:
            try:
                points = check(None, self.last_points)
            except ValueError as exc:
                return [Reject(stamp_ns, str(exc))]
            if stamp_ns >= self.last_stamp:
                self.last_points, self.last_stamp = points, stamp_ns
            return []
        if stamp_ns < self.t_ns:
            # a missing header (stamp 0), or an answer to an instant already integrated
            return [Reject(stamp_ns, f'stale command: stamp {stamp_ns} ns, expected '
                                     f'{self.t_ns} ns')]
        try:
            points = check(self.t_ns, None)
        except ValueError as exc:
            reject = Reject(stamp_ns, str(exc))
            if stamp_ns != self.t_ns or self.last_points is None:
                return [reject]
            self.pending = self.last_points
            return [reject, *self._step()]
        self.pending = self.last_points = points
        return self._step()

    def separation(self, stamp_ns: int, release: bool) -> list:
        """Take the separation node's verdict for stamp_ns (release or stay attached)."""
        self.verdicts[stamp_ns] = release
        return self._step()

    def probe(self, stamp_ns: int) -> list:
        """Take the probe propagator's odometry stamped stamp_ns."""
        self.probe_stamp = max(self.probe_stamp, stamp_ns)
        return self._step()

    def probe_outcome(self) -> list:
        """End the wait for the probe, whose flight has ended: no more odometry is due."""
        self.probe_done = True
        return self._step()

    def maneuver_complete(self, done: bool) -> list:
        """Take the controller's report; once True it stays so."""
        self.complete = self.complete or done
        return self._step()

    def reached(self, t_ns: int) -> list:
        """Mark an `Advance` done: the run is at its stop time t_ns.

        At a control instant the wait for the next answers starts (free run: only completion is
        looked at).
        """
        self.t_ns = t_ns
        if not self.running or t_ns % self.control_ns:
            return []
        if self.lockstep:
            self.last_progress = self.clock()
            return self._step()
        return [self._finish('completed', 'OK', 'manoeuvre complete')] if self._done() else []

    def tick(self, timeout_s: float, startup_timeout_s: float | None = None) -> list:
        """Run the watchdog (lockstep).

        The run ends when no progress came within timeout_s of wall time; a probe propagator
        that is behind gets /clock again. One not heard from since the release is still starting
        (a process of its own: rclpy, the flight's kernels): it has startup_timeout_s.
        """
        if not self.running or not self.lockstep:
            return []
        idle = self.clock() - self.last_progress
        actions = []
        starting = ''
        if self._probe_behind():
            if idle > PROBE_CLOCK_REPEAT_S:
                # a probe propagator that started late may have missed this instant's /clock
                actions.append(RepublishClock(self.t_ns))
            if self.probe_stamp < 0 and startup_timeout_s is not None:
                timeout_s = max(timeout_s, startup_timeout_s)
                starting = " (startup_timeout_s: the probe propagator's start)"
        if idle > timeout_s:
            actions.append(self._finish('command_timeout', 'ERROR',
                                        f'no {self.waiting_for()} for t = {self.t_ns / 1e9:.3f} '
                                        f's within {timeout_s:g} s of wall time{starting}'))
        return actions

    def free_run_tick(self) -> list:
        """Free run's wall timer: one telemetry period, with the newest valid command.

        A release requested by then takes effect at a control instant.
        """
        if not self.running:
            return []
        actions = []
        if self.attached and self.t_ns % self.control_ns == 0 and self._release_requested():
            actions.append(self._detach())
        return [*actions, Advance(self.last_points, self.t_ns + self.telemetry_ns)]

    def stop(self, reason: str, level: str, message: str, t_ns: int | None = None) -> list:
        """End the run from outside the protocol, at t_ns when given.

        The causes: start-up timeout, another graph, a signal, the integration. Only the first
        end counts.
        """
        if self.phase is Phase.FINISHED:
            return []
        if t_ns is not None:
            self.t_ns = t_ns
        return [self._finish(reason, level, message)]

    # -- state --------------------------------------------------------------------------
    def waiting_for(self) -> str | None:
        """Return what the lockstep run waits for at t_ns, None when it has everything."""
        if self.pending is None:
            return 'reel command'
        if self.release_configured and self.attached and self.t_ns not in self.verdicts:
            return 'separation status'
        if self._probe_behind():
            return 'probe odometry'
        return None

    def _probe_behind(self) -> bool:
        return not self.attached and not self.probe_done and self.probe_stamp < self.t_ns

    def _done(self) -> bool:
        """Tell whether the controller reported the manoeuvre complete and any probe landed.

        The controller sends no command for the instant that ends the manoeuvre; a probe's
        outcome must be known.
        """
        probe_expected = self.release_configured or not self.attached
        return self.complete and (not probe_expected or self.probe_done)

    def _release_requested(self) -> bool:
        """Return the separation node's verdict for t_ns.

        Without a configured release length it answers only a manual /separation/release, at
        whatever instant it saw. Verdicts up to t_ns are used up.
        """
        if self.release_configured:
            release = self.verdicts.get(self.t_ns, False)
        else:
            release = any(v for k, v in self.verdicts.items() if k <= self.t_ns)
        self.verdicts = {k: v for k, v in self.verdicts.items() if k > self.t_ns}
        return release

    def _step(self) -> list:
        if not self.running or not self.lockstep:
            return []
        if self._done():
            return [self._finish('completed', 'OK', 'manoeuvre complete')]
        if self.waiting_for() is not None:
            return []
        actions = [self._detach()] if self.attached and self._release_requested() else []
        points, self.pending = self.pending, None
        return [*actions, Advance(points, self.t_ns + self.control_ns)]

    def _detach(self) -> Detach:
        self.attached = False
        return Detach(self.t_ns)

    def _finish(self, reason: str, level: str, message: str) -> Finish:
        self.phase = Phase.FINISHED
        return Finish(reason, level, message, self.t_ns)
