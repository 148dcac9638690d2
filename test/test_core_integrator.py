"""The compiled DOP853 loop against SciPy's own DOP853 and its event location, on one model.

The compiled loop claims SciPy's scheme and step-size control: from the same start it must
take the same steps to the same state, and the instants and extremes it logs must be those of
SciPy's solution (solve_ivp's event location, and a fine sampling of its dense output).
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid.dynamics import rhs, tensions
from phobos_elevator_ros.core.rigid.integrator import ElevatorIntegrator
from phobos_elevator_ros.core.rigid.simulation import build_elevator, initial_state, solver_options
import pytest
from scipy.integrate import DOP853, solve_ivp

WINDOW = 60000.0     # s: hovering-descent through its first ramp: 16 and 7 swing extrema


@pytest.fixture(scope='module')
def case():
    s = scenario.load('hovering-descent')
    el, _ = build_elevator(s)
    ours = ElevatorIntegrator(el, 0.0, initial_state(s), solver_options(s))
    assert ours.advance(WINDOW)
    return s, el, ours


def test_same_steps_and_state_as_scipy_dop853(case):
    s, el, ours = case
    ref = DOP853(lambda t, y: rhs(t, y, el), 0.0, initial_state(s), WINDOW, rtol=s.rtol,
                 atol=ours._atol)
    steps = 0
    while ref.status == 'running':
        ref.step()
        steps += 1
    assert ref.status == 'finished'
    assert ours.log.steps == steps
    np.testing.assert_allclose(ours.y, ref.y, rtol=1e-11, atol=1e-14)   # rounding only


def test_swing_extrema_where_solve_ivp_finds_them(case):
    s, el, ours = case
    events = [lambda t, y, i=i: y[3 + i] for i in (0, 1)]
    sol = solve_ivp(lambda t, y: rhs(t, y, el), (0.0, WINDOW), initial_state(s),
                    method='DOP853', rtol=s.rtol, atol=ours._atol, events=events)
    for i in (0, 1):
        found = np.array([e[0] for e in ours.log.extrema[i]])
        later = sol.t_events[i] > 0.0          # the start from rest is not a swing extremum
        expected = sol.t_events[i][later]
        assert len(expected) >= 7
        assert found.shape == expected.shape
        np.testing.assert_allclose(found, expected, rtol=0.0, atol=1e-6)
        np.testing.assert_allclose([e[1] for e in ours.log.extrema[i]],
                                   sol.y_events[i][later, 1 + i], rtol=1e-9)


def test_tension_extremes_are_those_of_the_solution(case):
    s, el, ours = case
    sol = solve_ivp(lambda t, y: rhs(t, y, el), (0.0, WINDOW), initial_state(s),
                    method='DOP853', rtol=s.rtol, atol=ours._atol, dense_output=True)

    def sample(ts):
        return np.array([tensions(t, y, el) for t, y in zip(ts, sol.sol(ts).T)])

    ts = np.linspace(0.0, WINDOW, 60001)           # 1 s apart, then 1 ms around the extreme
    values = sample(ts)
    for i in (0, 1):
        for sign, found in ((1.0, ours.log.tension_max[i]), (-1.0, ours.log.tension_min[i])):
            k = int(np.argmax(sign * values[:, i]))
            fine = sample(np.linspace(ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)], 2001))
            sampled = sign * (sign * fine[:, i]).max()
            assert found == pytest.approx(sampled, rel=1e-10, abs=1e-13)
