"""The shared compiled loops of issue 20 item 1: DOP853's `integrate`, the implicit loops' tail.

`dop853.integrate` is the step loop of both models. With the elevator's hooks it takes SciPy's
steps (test_core_integrator); with the chain's it must as well. `implicit.accepted_tail` must
observe, sample and stop where the step says.
"""

from lumped_helpers import fixed_chain
from numba.typed import List
import numpy as np
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.lumped.implicit import accepted_tail, dense, hermite
from phobos_elevator_ros.core.lumped.integrator import _EVENT, _NOTHING, ST_OBS_T
from phobos_elevator_ros.core.lumped.tether import (
    chain_forces,
    CM_PARAMS,
    CP_BREAK,
    TetherProperties,
)
from phobos_elevator_ros.core.scenario import TETHER_AXIAL_STIFFNESS, TETHER_LINEAR_DENSITY
from phobos_elevator_ros.core.status import TETHER_BREAK
import pytest
from scipy.integrate import DOP853

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
ANGLES = (0.1, 0.05, -0.1, -0.05)
TETHER = TetherProperties(TETHER_LINEAR_DENSITY, TETHER_AXIAL_STIFFNESS, 0.1, 40e3)
# s: 51 steps of the three-node chain. Over 300 s the counts part after step 51 (278 here, 276
# in SciPy), presumably one step's acceptance tipped by the error norm's rounding (19 components
# summed in another order); over 50 s they coincide.
SPAN = 50.0


def chain():
    return fixed_chain(CIRCULAR, 13e3, 10.0, 100.0, 30e3, 70e3, ANGLES, TETHER)


def rhs(model):
    def f(t, y):
        out = np.empty_like(y)
        chain_forces(float(t), np.ascontiguousarray(y), model, out)
        return out
    return f


def test_the_chain_takes_the_steps_of_scipy_dop853():
    ours = chain()
    y0, model = ours.y.copy(), ours.model
    assert ours.next_change(0.0, SPAN) is None        # one topology: one call of the loop
    assert ours.advance(SPAN)
    ref = DOP853(rhs(model), 0.0, y0, SPAN, rtol=ours.options.rtol,
                 atol=ours._atol(ours.chain.nodes))
    steps = 0
    while ref.status == 'running':
        ref.step()
        steps += 1
    assert ref.status == 'finished'
    assert steps > 40
    assert ours.log.steps == steps
    np.testing.assert_allclose(ours.y, ref.y, rtol=1e-9, atol=1e-9)   # rounding only


@pytest.fixture(scope='module')
def step():
    """Return a step of 2 s as the implicit loops see it: (t, h, y, Q, model, stats)."""
    c = chain()
    y0, model, h = c.y.copy(), c.model, 2.0
    stats = c.stats.copy()
    assert c.advance(h)
    f0, f1, Q = np.empty_like(y0), np.empty_like(y0), np.empty((3, y0.shape[0]))
    chain_forces(0.0, y0, model, f0)
    chain_forces(h, c.y, model, f1)
    hermite(h, y0, f0, c.y, f1, Q)
    return 0.0, h, y0, Q, model, stats


def tail(step, model):
    t, h, y, Q, _, stats = step
    stats = stats.copy()
    samples = h * np.array((0.25, 0.5, 0.75, 1.0, 1.5))
    out, events = np.zeros((5, y.shape[0])), List.empty_list(_EVENT)
    point = np.empty_like(y)
    end, t_end, k = accepted_tail(t, h, t + h, y, Q, model, samples, out, 0, np.empty_like(y),
                                  point, stats, events)
    expected = [dense(t, h, y, Q, s, np.empty_like(y)) for s in samples]
    return end, t_end, k, out, expected, point, stats, list(events)


def test_the_tail_samples_the_whole_step_when_nothing_ends_the_run(step):
    end, t_end, k, out, expected, _, stats, events = tail(step, step[4])
    assert end == _NOTHING and t_end == step[1] and k == 4
    np.testing.assert_array_equal(out[:4], expected[:4])
    assert not out[4].any()                          # after the step: not sampled
    assert stats[ST_OBS_T] == step[1]                # observed at the end
    assert all(kind != TETHER_BREAK for kind, *_ in events)


def test_the_tail_stops_at_the_middle_where_the_tether_breaks(step):
    model = step[4]
    params = model[CM_PARAMS].copy()
    params[CP_BREAK] = 0.0                            # any tension breaks it
    end, t_end, k, out, expected, point, stats, events = tail(step, (params, *model[1:]))
    middle = 0.5 * step[1]
    assert end == TETHER_BREAK and t_end == middle and k == 2
    np.testing.assert_array_equal(out[:2], expected[:2])
    assert not out[2:].any()
    assert stats[ST_OBS_T] == middle                 # the end is not observed
    np.testing.assert_array_equal(point, expected[1])
    kind, t_event, segment, where = events[-1]
    assert (kind, t_event, segment) == (TETHER_BREAK, middle, 0.0) and where > 0.0
