"""The dynamics node's stepping protocol (`nodes/lockstep.py`) without DDS.

Events in any order of arrival, stale, early and duplicate messages, the timeouts on an injected
clock, free run.
"""

from itertools import permutations

from package_helpers import run_without_rclpy
from phobos_elevator_ros.nodes.lockstep import (
    Advance,
    Detach,
    Finish,
    Phase,
    PROBE_CLOCK_REPEAT_S,
    Reject,
    RepublishClock,
    Stepping,
)
import pytest

CONTROL = 60 * 10**9
TELEMETRY = 20 * 10**9
TIMEOUT_S = 10.0


class FakeClock:
    """Wall seconds, moved by hand."""

    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def points(t_ns: int, length: float = 10.0) -> list:
    return [(t_ns / 1e9, length, 0.0, 0.0), (t_ns / 1e9 + 60.0, length, 0.0, 0.0)]


def check(stamp_ns: int, result=None, error: str | None = None):
    """Return a command's check as the node's `check_command` makes it.

    A stamp other than the expected one is refused, then `error` (if any), else the points.
    """
    def run(expected_ns, held):
        if expected_ns is not None and stamp_ns != expected_ns:
            raise ValueError(f'stamp {stamp_ns} ns: expected {expected_ns} ns')
        if error is not None:
            raise ValueError(error)
        return points(stamp_ns) if result is None else result
    return run


def machine(release_configured=False, lockstep=True, started=True):
    clock = FakeClock()
    m = Stepping(CONTROL, TELEMETRY, release_configured, lockstep, clock)
    if started:
        assert m.start() == []
    return m, clock


def command(m, stamp_ns, **kw):
    return m.command(stamp_ns, check(stamp_ns, **kw))


def advances(actions) -> list:
    return [a for a in actions if isinstance(a, Advance)]


# -- the lockstep handshake ---------------------------------------------------------------
def test_a_command_before_the_start_is_taken_at_the_start():
    m, _ = machine(started=False)
    assert command(m, 0) == []
    assert m.phase is Phase.STARTING
    assert m.start() == [Advance(points(0), CONTROL)]
    assert m.start() == []


@pytest.mark.parametrize('order', list(permutations(('command', 'separation'))))
def test_an_attached_period_waits_for_the_command_and_the_verdict_in_either_order(order):
    m, _ = machine(release_configured=True)
    events = {'command': lambda: command(m, 0), 'separation': lambda: m.separation(0, False)}
    assert events[order[0]]() == []
    assert m.waiting_for() == ('separation status' if order[0] == 'command' else
                               'reel command')
    assert events[order[1]]() == [Advance(points(0), CONTROL)]
    assert m.reached(CONTROL) == []
    assert m.waiting_for() == 'reel command'


@pytest.mark.parametrize('order', list(permutations(('command', 'separation', 'probe'))))
def test_a_release_then_a_period_that_waits_for_the_probe_in_any_order(order):
    m, _ = machine(release_configured=True)
    command(m, 0)
    assert m.separation(0, True) == [Detach(0), Advance(points(0), CONTROL)]
    assert m.reached(CONTROL) == []
    # after the release: the command and the probe's odometry; a verdict is no longer awaited
    events = {'command': lambda: command(m, CONTROL),
              'separation': lambda: m.separation(CONTROL, True),
              'probe': lambda: m.probe(CONTROL)}
    seen = [events[name]() for name in order]
    needed = [i for i, name in enumerate(order) if name != 'separation']
    assert all(actions == [] for i, actions in enumerate(seen) if i != max(needed))
    assert seen[max(needed)] == [Advance(points(CONTROL), 2 * CONTROL)]   # no second Detach


def test_the_probe_odometry_must_reach_the_instant_and_its_outcome_ends_the_wait():
    m, _ = machine(release_configured=True)
    command(m, 0)
    m.separation(0, True)
    m.reached(CONTROL)
    assert m.probe(CONTROL - 1) == []          # behind the instant
    assert command(m, CONTROL) == []
    assert m.waiting_for() == 'probe odometry'
    assert m.probe(CONTROL + TELEMETRY) == [Advance(points(CONTROL), 2 * CONTROL)]  # ahead
    m.reached(2 * CONTROL)
    assert command(m, 2 * CONTROL) == []
    assert m.probe_outcome() == [Advance(points(2 * CONTROL), 3 * CONTROL)]
    m.reached(3 * CONTROL)
    assert command(m, 3 * CONTROL) == [Advance(points(3 * CONTROL), 4 * CONTROL)]


def test_without_a_release_length_no_verdict_is_awaited_and_a_manual_one_counts_next():
    m, _ = machine(release_configured=False)
    assert command(m, 0) == [Advance(points(0), CONTROL)]
    assert m.separation(0, True) == []          # seen after the step at 0 ...
    m.reached(CONTROL)
    # ... takes effect at the next control instant; then the probe is awaited
    assert command(m, CONTROL) == [Detach(CONTROL), Advance(points(CONTROL), 2 * CONTROL)]
    m.reached(2 * CONTROL)
    assert command(m, 2 * CONTROL) == []
    assert m.waiting_for() == 'probe odometry'


def test_without_a_release_length_a_manual_verdict_for_this_instant_counts_now():
    m, _ = machine(release_configured=False)
    assert m.separation(0, True) == []
    assert command(m, 0) == [Detach(0), Advance(points(0), CONTROL)]


def test_a_stale_command_is_rejected_and_the_wait_goes_on():
    m, _ = machine()
    command(m, 0)
    m.reached(CONTROL)
    assert command(m, 0) == [Reject(0, f'stale command: stamp 0 ns, expected {CONTROL} ns')]
    assert m.waiting_for() == 'reel command'
    assert command(m, CONTROL) == [Advance(points(CONTROL), 2 * CONTROL)]


def test_an_early_command_is_rejected_not_kept_for_later():
    m, _ = machine()
    assert command(m, CONTROL) == [Reject(CONTROL, f'stamp {CONTROL} ns: expected 0 ns')]
    assert command(m, 0) == [Advance(points(0), CONTROL)]
    assert m.reached(CONTROL) == []              # the early one was not kept


def test_the_real_command_check_refuses_an_early_stamp():
    from phobos_elevator_ros.core.control.reel_law import ThreePhaseReel
    from phobos_elevator_ros.core.scenario import from_parameters
    from phobos_elevator_ros.nodes import conversions as conv
    from phobos_elevator_ros.nodes.dynamics_node import check_command
    law = ThreePhaseReel(10.0, 5000.0, 0.5, 25.0)
    command = conv.trajectory(conv.reel_command_cdr(CONTROL, 'tether1_length',
                                                    law.command_points(60.0, 120.0)))

    def real(expected_ns, held):
        return check_command(command, 'tether1_length', expected_ns, from_parameters({}), law)
    m, _ = machine()
    assert m.command(CONTROL, real) == [Reject(CONTROL, f'stamp {CONTROL} ns: expected 0 ns')]


def test_a_duplicate_command_replaces_the_one_waiting_and_is_stale_after_the_step():
    m, _ = machine(release_configured=True)
    assert command(m, 0) == []
    assert command(m, 0, result=points(0, 11.0)) == []
    assert m.separation(0, False) == [Advance(points(0, 11.0), CONTROL)]
    m.reached(CONTROL)
    assert command(m, 0) == [Reject(0, f'stale command: stamp 0 ns, expected {CONTROL} ns')]


def test_verdicts_stale_early_and_duplicate():
    m, _ = machine(release_configured=True)
    assert m.separation(CONTROL, True) == []       # early: kept for its instant
    assert m.separation(0, True) == []
    assert m.separation(0, False) == []            # a duplicate: the newest counts
    assert command(m, 0) == [Advance(points(0), CONTROL)]
    m.reached(CONTROL)
    assert m.separation(0, True) == []             # stale: an instant already integrated
    assert command(m, CONTROL) == [Detach(CONTROL), Advance(points(CONTROL), 2 * CONTROL)]


def test_a_refused_command_holds_the_last_valid_one():
    m, _ = machine()
    command(m, 0)
    m.reached(CONTROL)
    assert command(m, CONTROL, error='point 1: non-finite value') == [
        Reject(CONTROL, 'point 1: non-finite value'), Advance(points(0), 2 * CONTROL)]


def test_a_refused_first_command_leaves_the_run_waiting_for_a_valid_one():
    m, _ = machine()
    assert command(m, 0, error='no points') == [Reject(0, 'no points')]
    assert m.waiting_for() == 'reel command'
    assert command(m, 0) == [Advance(points(0), CONTROL)]


def test_a_refused_early_command_does_not_step_with_the_held_one():
    m, _ = machine()
    command(m, 0)
    m.reached(CONTROL)
    assert command(m, 2 * CONTROL) == [Reject(2 * CONTROL,
                                              f'stamp {2 * CONTROL} ns: expected {CONTROL} ns')]


# -- completion ---------------------------------------------------------------------------
def test_the_run_completes_when_the_controller_says_so_and_not_when_it_says_false():
    m, _ = machine()
    command(m, 0)
    m.reached(CONTROL)
    assert m.maneuver_complete(False) == []
    assert m.maneuver_complete(True) == [Finish('completed', 'OK', 'manoeuvre complete',
                                                CONTROL)]
    assert m.phase is Phase.FINISHED


@pytest.mark.parametrize('order', list(permutations(('complete', 'outcome'))))
def test_with_a_release_configured_completion_also_waits_for_the_probes_outcome(order):
    m, _ = machine(release_configured=True)
    events = {'complete': lambda: m.maneuver_complete(True), 'outcome': m.probe_outcome}
    assert events[order[0]]() == []
    assert events[order[1]]() == [Finish('completed', 'OK', 'manoeuvre complete', 0)]


def test_a_completion_before_the_start_ends_the_run_at_the_start():
    m, _ = machine(started=False)
    m.maneuver_complete(True)
    assert m.start() == [Finish('completed', 'OK', 'manoeuvre complete', 0)]


def test_after_the_end_every_event_is_ignored_and_only_the_first_end_counts():
    m, clock = machine()
    assert m.stop('interrupted', 'WARN', 'stopped') == [Finish('interrupted', 'WARN', 'stopped',
                                                               0)]
    clock.t += 100.0
    assert command(m, 0) == [] and m.separation(0, True) == [] and m.probe(0) == []
    assert m.maneuver_complete(True) == [] and m.probe_outcome() == []
    assert m.tick(TIMEOUT_S) == [] and m.reached(CONTROL) == []
    assert m.stop('command_timeout', 'ERROR', 'late') == []


def test_an_end_from_outside_carries_its_instant():
    m, _ = machine()
    command(m, 0)
    assert m.stop('slack_segment', 'ERROR', 'slack', t_ns=12_345) == [
        Finish('slack_segment', 'ERROR', 'slack', 12_345)]


def test_an_end_before_the_start_is_at_zero_and_the_start_then_does_nothing():
    m, _ = machine(started=False)
    assert m.stop('startup_timeout', 'ERROR', 'no readers') == [
        Finish('startup_timeout', 'ERROR', 'no readers', 0)]
    assert m.start() == [] and m.phase is Phase.FINISHED


# -- timeouts on wall time ----------------------------------------------------------------
@pytest.mark.parametrize('setup, missing', [
    (lambda m: None, 'reel command'),
    (lambda m: command(m, 0), 'separation status'),
])
def test_a_missing_answer_times_out_naming_it(setup, missing):
    m, clock = machine(release_configured=True)
    setup(m)
    clock.t += TIMEOUT_S
    assert m.tick(TIMEOUT_S) == []
    clock.t += 1e-3
    assert m.tick(TIMEOUT_S) == [Finish('command_timeout', 'ERROR',
                                        f'no {missing} for t = 0.000 s within 10 s of wall time',
                                        0)]


def test_a_late_probe_gets_the_clock_again_then_times_out():
    m, clock = machine(release_configured=True)
    command(m, 0)
    m.separation(0, True)
    clock.t += 5.0                   # the integration of a period does not count as idle
    m.reached(CONTROL)
    command(m, CONTROL)
    clock.t += PROBE_CLOCK_REPEAT_S - 0.1
    assert m.tick(TIMEOUT_S) == []
    clock.t += 0.2
    assert m.tick(TIMEOUT_S) == [RepublishClock(CONTROL)]
    clock.t += TIMEOUT_S
    assert m.tick(TIMEOUT_S) == [RepublishClock(CONTROL), Finish(
        'command_timeout', 'ERROR', 'no probe odometry for t = 60.000 s within 10 s of wall '
        'time', CONTROL)]


def test_a_probe_propagator_starting_slower_than_the_command_timeout_gets_the_startup_one():
    # seen: probe-landing under `ros2 launch` on 2 loaded cores, its spawned process (rclpy,
    # Numba, the flight) first heard from 11 s after the release: command_timeout at 10 s
    startup_s = 6 * TIMEOUT_S
    m, clock = machine(release_configured=True)
    command(m, 0)
    m.separation(0, True)
    m.reached(CONTROL)
    command(m, CONTROL)
    clock.t += startup_s
    assert m.tick(TIMEOUT_S, startup_s) == [RepublishClock(CONTROL)]
    clock.t += 1e-3
    assert m.tick(TIMEOUT_S, startup_s)[-1] == Finish(
        'command_timeout', 'ERROR', 'no probe odometry for t = 60.000 s within 60 s of wall '
        "time (startup_timeout_s: the probe propagator's start)", CONTROL)


def test_once_the_probe_propagator_is_heard_from_the_command_timeout_holds_again():
    m, clock = machine(release_configured=True)
    command(m, 0)
    m.separation(0, True)
    m.reached(CONTROL)
    m.probe(CONTROL)
    command(m, CONTROL)
    m.reached(2 * CONTROL)
    command(m, 2 * CONTROL)
    clock.t += TIMEOUT_S + 1e-3
    assert m.tick(TIMEOUT_S, 6 * TIMEOUT_S)[-1].reason == 'command_timeout'


def test_no_clock_is_repeated_while_the_probe_keeps_up():
    m, clock = machine(release_configured=True)
    command(m, 0)
    m.separation(0, True)
    m.reached(CONTROL)
    m.probe(CONTROL)
    clock.t += 2 * PROBE_CLOCK_REPEAT_S
    assert m.tick(TIMEOUT_S) == []


def test_each_answer_completed_period_restarts_the_timeout_and_a_live_timeout_is_read():
    m, clock = machine()
    for k in range(5):
        clock.t += 0.75 * TIMEOUT_S
        assert m.tick(TIMEOUT_S) == []
        assert advances(command(m, k * CONTROL))
        m.reached((k + 1) * CONTROL)
    clock.t += 0.75 * TIMEOUT_S
    assert m.tick(2 * TIMEOUT_S) == []               # the timeout set longer in between
    assert m.tick(0.5 * TIMEOUT_S)[0].reason == 'command_timeout'


def test_no_timeout_before_the_start():
    m, clock = machine(started=False)
    clock.t += 10 * TIMEOUT_S
    assert m.tick(TIMEOUT_S) == []
    assert m.start() == []
    assert m.tick(TIMEOUT_S) == []                   # the wait starts with the run


# -- free run -----------------------------------------------------------------------------
def test_free_run_advances_by_telemetry_periods_with_the_newest_command():
    m, _ = machine(lockstep=False)
    assert m.free_run_tick() == [Advance(None, TELEMETRY)]     # no command yet: the law held
    m.reached(TELEMETRY)
    assert command(m, 5 * CONTROL) == []                      # any stamp is taken
    assert command(m, CONTROL, result=points(0, 11.0)) == []  # an older one: not the law
    assert m.free_run_tick() == [Advance(points(5 * CONTROL), 2 * TELEMETRY)]


def test_free_run_refuses_a_bad_command_and_keeps_the_last_one():
    m, _ = machine(lockstep=False)
    command(m, 0)
    assert command(m, CONTROL, error='no points') == [Reject(CONTROL, 'no points')]
    assert m.free_run_tick() == [Advance(points(0), TELEMETRY)]


def test_free_run_releases_and_completes_only_at_control_instants():
    m, clock = machine(lockstep=False)
    m.free_run_tick()
    m.reached(TELEMETRY)
    assert m.separation(0, True) == []
    assert m.free_run_tick() == [Advance(None, 2 * TELEMETRY)]     # mid-period: no release
    m.reached(2 * TELEMETRY)
    m.free_run_tick()
    assert m.reached(CONTROL) == []
    assert m.free_run_tick() == [Detach(CONTROL), Advance(None, CONTROL + TELEMETRY)]
    m.reached(CONTROL + TELEMETRY)
    assert m.maneuver_complete(True) == [] and m.probe_outcome() == []
    m.free_run_tick()
    assert m.reached(CONTROL + 2 * TELEMETRY) == []       # complete, but mid-period
    clock.t += 10 * TIMEOUT_S
    assert m.tick(TIMEOUT_S) == []                        # no lockstep timeout in free run
    m.free_run_tick()
    assert m.reached(2 * CONTROL) == [Finish('completed', 'OK', 'manoeuvre complete',
                                             2 * CONTROL)]
    assert m.free_run_tick() == []


def test_the_protocol_imports_without_rclpy():
    code = ('from phobos_elevator_ros.nodes import lockstep\n'
            'print(sorted(m for m in sys.modules if m.startswith(("rclpy", "rosidl")) '
            'and sys.modules[m] is not None))\n')
    out = run_without_rclpy(code, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == '[]'
