"""Integration of the lumped-mass tether with the compiled DOP853, and its split/merge rules.

`ChainIntegrator.advance` integrates between topology changes. A variable element (the two
that meet at m1) longer than the longest element is split at its middle; one shorter than a
quarter of it is merged with its neighbour in the same segment (and split again at the middle
if the merged element is too long). The instants are roots of the length laws, known before
the integration, so a change falls between two integration segments, as the reel law's phase
boundaries do in the rigid model. Both changes conserve mass and momentum:
- split of element (a, b) of length L (`split_chain`): a new node at the material midpoint takes
  rho L / 2, which a and b each give up by rho L / 4. Its position and velocity are those of the
  tether there: on the quadratic through m1, the element's material end o and o's next node
  (by unstretched arc; the chord's midpoint where o has no smooth neighbour), with m1's velocity
  replaced by the material's there, v_m1 - L' (u_m1 - u_o) / L (tether passes m1 at L'); the
  pair a, b then moves by a common velocity that keeps the chain's momentum unchanged;
- merge at node j (between a and b, elements L_a = (a, j) and L_b = (j, b)): j's tether mass
  rho (L_a + L_b) / 2 goes to a (rho L_b / 2) and b (rho L_a / 2), each taking it with j's
  velocity: v_a <- (m_a v_a + rho L_b / 2 v_j) / (m_a + rho L_b / 2), likewise b.
After every accepted step the loop logs, at the step's end and middle, the largest element
tension (where along the tether), the segments' top tensions, the out-of-plane angles of
the chords, per segment the slack intervals (some element at zero tension) with the first
tension peak after the segment is taut again (the snap), and the swing extrema of the chords'
in-plane angles (where their rate changes sign, at the vertex of the parabola through the
two observations' rates), as the rigid integrator keeps them for the summary.
"""

from contextlib import nullcontext
from dataclasses import dataclass, field
import math
from typing import NamedTuple

from numba import types
from numba.extending import overload
from numba.typed import List
import numpy as np
from scipy.optimize import brentq

from .tether import (
    Chain,
    chain_forces,
    ChainStart,
    CM_PARAMS,
    CM_POINT_MASS,
    CM_WORK,
    CP_BREAK,
    CP_I1,
    CP_R_A,
    node_mass,
    NODE_SIZE,
    pack,
    TetherProperties,
)
from ..errors import IntegrationError
from ..integration.dop853 import dense, integrate, observe_step, records_array
from ..integration.kernel_cache import njit
from ..interrupts import deferred_signals
from ..status import (
    EventKind,
    PHOBOS_IMPACT,
    SLACK_START,
    SNAP,
    Status,
    STOPPED,
    SWING,
    TAUT_AGAIN,
    TETHER_BREAK,
)

_EVENT = types.UniTuple(types.float64, 4)      # (kind, t, segment, value or arc position)
_NOTHING = -1.0                                # what `_observe` returns when nothing ends
# the running record `stats`; a field marked "per segment" takes two places, k = 0, 1
ST_TMAX, ST_TMAX_T, ST_TMAX_S = 0, 1, 2   # largest element tension (N), its t (s), arc (m)
ST_SLACK = 3                 # per segment: 1 while some element is slack, else 0
ST_WATCH = 5                 # per segment: 1 while watching for the snap after TAUT_AGAIN
ST_LAST = 7                  # per segment: the last top tension while watching, N
ST_TOP_MIN = 9               # per segment: the smallest top-element tension, N
ST_TOP_MAX = 11              # per segment: the largest top-element tension, N
ST_PHI = 13                  # per segment: the largest |out-of-plane angle| of the chord, rad
ST_TMIN = 15                 # the smallest element tension, N
ST_LAST_T = 16               # per segment: the time of ST_LAST, s
ST_TMAX_SEG = 18             # the segment (1 or 2) of ST_TMAX
ST_RATE = 19                 # per segment: the chord's in-plane angle rate, rad/s
ST_OBS_T = 21                # the time of the last observation, s
ST_PREV, ST_PREV_T = 22, 24  # per segment: the top tension (N) and time (s) before ST_LAST
N_STATS = 26
CHUNK_WORK = 200_000         # node-steps of one call of the compiled loop (about 0.1-0.5 s)


class ChainEvent(NamedTuple):
    """An event of the chain's loop, with its value.

    SLACK_START, TAUT_AGAIN and SNAP carry a top tension (N), TETHER_BREAK and PHOBOS_IMPACT
    the arc position (m) from the anchor (segment 0).
    """

    kind: EventKind
    t: float
    segment: int
    value: float


def new_stats() -> np.ndarray:
    s = np.zeros(N_STATS)
    s[ST_TMAX] = -math.inf
    s[ST_TOP_MIN:ST_TOP_MIN + 2] = math.inf
    s[ST_TOP_MAX:ST_TOP_MAX + 2] = -math.inf
    s[ST_TMIN] = math.inf
    return s


@njit(cache=True)
def _vertex(ta, xa, tb, xb, tc, xc):
    """(t, x) at the vertex of the parabola through three observations, xb the largest.

    (tb, xb) itself when the three do not span an interval on both sides of tb.
    """
    if not (ta < tb < tc):
        return tb, xb
    sa, sc = (xb - xa) / (tb - ta), (xc - xb) / (tc - tb)     # divided differences
    curvature = (sc - sa) / (tc - ta)
    if not curvature < 0.0:
        return tb, xb
    slope_b = sa + curvature * (tb - ta)        # the parabola's slope at tb
    lag = -slope_b / (2.0 * curvature)
    return tb + lag, xb + 0.5 * slope_b * lag


@njit(cache=True)
def _observe(t, y, model, scratch, stats, events):
    """Update `stats` and `events` with the chain's state (t, y); return what ends the run there.

    _NOTHING, TETHER_BREAK (an element beyond the breaking load) or PHOBOS_IMPACT (a node
    inside the sphere of radius R_A about Phobos's centre), with the arc position (m) of the
    element or node.
    """
    chain_forces(t, y, model, scratch)
    params, point_mass, work = model[CM_PARAMS], model[CM_POINT_MASS], model[CM_WORK]
    n = point_mass.shape[0]
    i1 = int(params[CP_I1])
    radius, breaking = params[CP_R_A], params[CP_BREAK]
    tension = work[:n]
    length = work[3 * n:]
    s = 0.0
    end, where = _NOTHING, 0.0
    for e in range(n):
        if tension[e] > stats[ST_TMAX]:
            stats[ST_TMAX], stats[ST_TMAX_T], stats[ST_TMAX_S] = tension[e], t, s + 0.5 * length[e]
            stats[ST_TMAX_SEG] = 1.0 if e <= i1 else 2.0
        stats[ST_TMIN] = min(stats[ST_TMIN], tension[e])
        if end == _NOTHING and tension[e] > breaking:
            end, where = float(TETHER_BREAK), s + 0.5 * length[e]
        s += length[e]
        b = 1 + NODE_SIZE * e
        dx = y[b] - radius
        if end == _NOTHING and dx * dx + y[b + 1] ** 2 + y[b + 2] ** 2 < radius * radius:
            end, where = float(PHOBOS_IMPACT), s
    for k in range(2):
        first = 0 if k == 0 else i1 + 1
        last = i1 if k == 0 else n - 1
        top = tension[first]
        stats[ST_TOP_MIN + k] = min(stats[ST_TOP_MIN + k], top)
        stats[ST_TOP_MAX + k] = max(stats[ST_TOP_MAX + k], top)
        slack = False
        for e in range(first, last + 1):
            if tension[e] <= 0.0:
                slack = True
        ob = 1 + NODE_SIZE * last
        dx, dy, dz = y[ob], y[ob + 1], y[ob + 2]
        wx, wy = y[ob + 3], y[ob + 4]
        if k == 1:
            ib = 1 + NODE_SIZE * i1
            dx, dy, dz = dx - y[ib], dy - y[ib + 1], dz - y[ib + 2]
            wx, wy = wx - y[ib + 3], wy - y[ib + 4]
        phi = math.asin(dz / math.sqrt(dx * dx + dy * dy + dz * dz))
        stats[ST_PHI + k] = max(stats[ST_PHI + k], abs(phi))
        rate = (dx * wy - dy * wx) / (dx * dx + dy * dy)     # of theta = atan2(-dy, -dx)
        before = stats[ST_RATE + k]
        if before * rate < 0.0:          # a swing extremum: the parabola's vertex through
            lag = rate * (t - stats[ST_OBS_T]) / (rate - before)     # both rates
            events.append((float(SWING), t - lag, float(k + 1),
                           math.atan2(-dy, -dx) - 0.5 * rate * lag))
        stats[ST_RATE + k] = rate
        if slack and stats[ST_SLACK + k] == 0.0:
            stats[ST_SLACK + k] = 1.0
            stats[ST_WATCH + k] = 0.0
            events.append((float(SLACK_START), t, float(k + 1), 0.0))
        elif not slack and stats[ST_SLACK + k] == 1.0:
            stats[ST_SLACK + k] = 0.0
            stats[ST_WATCH + k] = 1.0
            stats[ST_LAST + k], stats[ST_LAST_T + k] = top, t
            stats[ST_PREV + k], stats[ST_PREV_T + k] = top, t
            events.append((float(TAUT_AGAIN), t, float(k + 1), top))
        elif stats[ST_WATCH + k] == 1.0:
            if top < stats[ST_LAST + k]:
                stats[ST_WATCH + k] = 0.0
                peak_t, peak = _vertex(stats[ST_PREV_T + k], stats[ST_PREV + k],
                                       stats[ST_LAST_T + k], stats[ST_LAST + k], t, top)
                events.append((float(SNAP), peak_t, float(k + 1), peak))
            else:
                stats[ST_PREV + k] = stats[ST_LAST + k]
                stats[ST_PREV_T + k] = stats[ST_LAST_T + k]
                stats[ST_LAST + k], stats[ST_LAST_T + k] = top, t
    stats[ST_OBS_T] = t
    return end, where


@overload(observe_step)
def _observe_step(t, h, t_new, y, y_new, F, model, watch):
    """dop853's hook for the chain's model = `pack(...)`: `_observe` at the step's middle and end.

    The end only if nothing ended the run at the middle; what ended it goes into the events.
    watch = (stats, events, scratch, mid).
    """
    if not (isinstance(model, types.BaseTuple) and len(model) == 6):
        return None

    def implementation(t, h, t_new, y, y_new, F, model, watch):
        stats, events, scratch, mid = watch
        dense(t, h, y, F, t + 0.5 * h, mid)
        end, where = _observe(t + 0.5 * h, mid, model, scratch, stats, events)
        t_end = t + 0.5 * h
        if end == _NOTHING:
            end, where = _observe(t_new, y_new, model, scratch, stats, events)
            t_end = t_new
        if end == _NOTHING:
            return t_end, False, y_new, 2
        events.append((end, t_end, 0.0, where))
        return t_end, True, mid if t_end < t_new else y_new, 2
    return implementation


@njit(cache=True)
def _run(t, y0, t_stop, h_abs, model, rtol, atol, max_step, samples, stats, K, resume,
         max_steps):
    """Integrate from (t, y0) towards t_stop, at most `max_steps` steps (dop853's `integrate`).

    Returns (status, t, y, next step size, evaluations, steps, sampled states, their count, events,
    detail): the detail is the guard for GUARD, the step size for STEP_TOO_SMALL, the event kind
    for STOPPED (the last event's). DONE with t < t_stop after `max_steps` steps: a call with
    `resume` continues from there, K[0] still holding f(t, y).
    """
    n = y0.shape[0]
    out = np.empty((samples.shape[0], n))
    events = List.empty_list(_EVENT)
    watch = (stats, events, np.empty(n), np.empty(n))
    status, t, y, h_next, nfev, steps, k, detail = integrate(
        t, y0, t_stop, h_abs, model, rtol, atol, max_step, K, samples, out, watch, resume,
        max_steps)
    if status == STOPPED:
        detail = events[len(events) - 1][0]
    return status, t, y, h_next, nfev, steps, out, k, records_array(events, 4), detail


def split_chain(nodes, chain: Chain, L, which: int, rate: float, rho: float):
    """Return (nodes, chain) with variable element `which` (lengths L now, L' = rate) halved.

    The new node sits at the element's material midpoint with the tether's velocity there (the
    module's docstring): a uniformly stretched element whose material end o is fixed has its
    material at v(s) = v_o + (s / L) (w_m1 - v_o), s from o and w_m1 = v_m1 - rate (u_m1 - u_o)
    / L; the quadratic through o's next node adds the string's curvature. A node on the chord
    with the nodes' mean velocity is off the material by rate / 2 along the chord (0.25 m/s
    for the 0.5 m/s reel) and by the bow of a swinging string across it: a kink that rings in
    the undamped transverse modes (docs/model.md, Radau IIA).
    """
    e = chain.i1 + which                      # the element's index (its outer node)
    o = e if which == 1 else e - 1            # its material end (-1: the anchor)
    beyond = o + 1 if which == 1 else o - 1   # o's next node away from m1 (-1: the anchor)
    anchor = np.zeros(NODE_SIZE)
    m1 = nodes[chain.i1].copy()
    end = nodes[o] if o >= 0 else anchor
    m1[3:] -= rate / L[e] * (m1[:3] - end[:3])
    new = 0.5 * (m1 + end)
    if o >= 0 and -1 <= beyond < chain.nodes and chain.point_mass[o] == 0.0:
        far = nodes[beyond] if beyond >= 0 else anchor
        s2 = L[e] + (L[beyond] if which == 1 else L[o])
        second = ((far - end) / (s2 - L[e]) - (end - m1) / L[e]) / s2
        new -= 0.25 * L[e] ** 2 * second
    lengths = np.insert(L, e, 0.5 * L[e])
    lengths[e + 1] = 0.5 * L[e]
    masses = np.insert(chain.point_mass, e, 0.0)
    split = Chain(masses, lengths, chain.i1 + 1 if which == 0 else chain.i1)
    out = np.insert(nodes, e, new, axis=0)
    lost = (node_mass(chain.point_mass, L, rho) @ nodes[:, 3:]
            - node_mass(masses, lengths, rho) @ out[:, 3:])
    pair = [q for q in (e - 1, e + 1) if q >= 0]
    out[pair, 3:] += lost / node_mass(masses, lengths, rho)[pair].sum()
    return out, split


@dataclass
class ChainLog:
    """What the chain's integration saw.

    Samples (t, state, model at that time), events (`ChainEvent`s), and per segment the swing
    extrema (t, theta, l).
    """

    t: list = field(default_factory=list)
    y: list = field(default_factory=list)
    models: list = field(default_factory=list)
    events: list = field(default_factory=list)
    extrema: tuple = field(default_factory=lambda: ([], []))
    splits: int = 0
    merges: int = 0
    nfev: int = 0
    steps: int = 0


@dataclass(frozen=True)
class ChainOptions:
    """DOP853's tolerances: rtol, and atol in metres on positions.

    atol * rate_scale applies on velocities.
    """

    rtol: float = 1e-10
    atol: float = 1e-6
    rate_scale: float = 1e-3
    max_step: float = math.inf


class ChainIntegrator:
    """Advances the lumped-mass tether across topology changes.

    `kernel` integrates between them (here DOP853's `_run`; `implicit` has another with
    the same interface). `progress(t)`, if set, is called between chunks of the compiled loop;
    `defer_signals` holds SIGINT/SIGTERM back while it runs (for a command's process, not a ROS
    node's).
    """

    kernel = staticmethod(_run)

    def __init__(self, orbit_packed, anchor_radius: float, tether: TetherProperties,
                 law1, law2, start: ChainStart, options: ChainOptions = ChainOptions(),
                 defer_signals: bool = False):
        self.orbit_packed = np.asarray(orbit_packed, dtype=float)
        self.anchor_radius = float(anchor_radius)
        self.tether = tether
        self.laws = (law1, law2)
        self.options = options
        self.chain = start.chain
        self.t = 0.0
        self.y = start.state()
        self.model = self._pack()
        self.stats = new_stats()
        self.log = ChainLog()
        self.ended: ChainEvent | None = None     # what ended the run
        self._step = 0.0
        self.defer_signals = defer_signals
        self.progress = None
        events = List.empty_list(_EVENT)             # the start counts for the extremes too
        _observe(self.t, self.y, self.model, np.empty_like(self.y), self.stats, events)
        self._log_events(events)

    def _pack(self):
        return pack(self.orbit_packed, self.anchor_radius, self.tether, self.chain,
                    self.laws[0].spec, self.laws[1].spec)

    def set_laws(self, law1, law2):
        """Set new length laws from now on (a reel command): they must continue the old ones."""
        self.laws = (law1, law2)
        self.model = self._pack()

    def release_end_mass(self):
        """Let the end mass leave: the end node keeps its share of tether mass and its velocity.

        Segment 2 is no longer checked for slack (its free end carries no tension): a flag
        neither 0 nor 1 starts no slack interval and ends none.
        """
        self.stats[ST_SLACK + 1], self.stats[ST_WATCH + 1] = -1.0, 0.0
        masses = self.chain.point_mass.copy()
        masses[-1] = 0.0
        self.chain = Chain(masses, self.chain.lengths, self.chain.i1)
        self.model = self._pack()

    def _atol(self, n: int) -> np.ndarray:
        o = self.options
        atol = np.tile(np.repeat((o.atol, o.atol * o.rate_scale), 3), n)
        return np.concatenate(([1e-12], atol))

    # -- topology --------------------------------------------------------------------------
    def variable_length(self, which: int, t: float) -> float:
        """Return the unstretched length at t of variable element `which`.

        `which` is 0 for the one at m1 in segment 1, 1 for segment 2's.
        """
        off = self.chain.offsets()[which]
        return self.laws[which](t)[0] - off

    def _neighbour(self, which: int):
        """Return the fixed element next to variable element `which` in its segment, or None."""
        i1, n = self.chain.i1, self.chain.nodes
        e = i1 - 1 if which == 0 else i1 + 2
        return e if 0 <= e < n else None

    def next_change(self, t_a: float, t_b: float):
        """(t, which, 'split' or 'merge') of the first topology change in (t_a, t_b]."""
        best = None
        lmax, lmin = self.tether.max_element, self.tether.min_element
        for which in (0, 1):
            for kind, level in (('split', lmax), ('merge', lmin)):
                if kind == 'merge' and self._neighbour(which) is None:
                    continue

                def g(t, which=which, level=level):
                    return self.variable_length(which, t) - level
                ga = g(t_a)
                if (kind == 'split' and ga > 0.0) or (kind == 'merge' and ga < 0.0):
                    tc = t_a               # already past: change at once
                else:
                    grid = np.linspace(t_a, t_b, 65)
                    values = [g(tt) for tt in grid]
                    tc = None
                    for q in range(1, len(grid)):
                        crossed = values[q] > 0.0 if kind == 'split' else values[q] < 0.0
                        if crossed:
                            tc = brentq(g, grid[q - 1], grid[q], xtol=1e-9)
                            break
                if tc is not None and (best is None or tc < best[0]):
                    best = (tc, which, kind)
        return best

    def _nodes(self):
        return np.reshape(self.y[1:], (-1, NODE_SIZE)).copy()

    def _set_nodes(self, nodes, chain: Chain):
        self.chain = chain
        self.y = np.concatenate(([self.y[0]], nodes.ravel()))
        self.model = self._pack()

    def _lengths_now(self) -> np.ndarray:
        L = self.chain.lengths.copy()
        i1 = self.chain.i1
        L[i1] = self.variable_length(0, self.t)
        L[i1 + 1] = self.variable_length(1, self.t)
        return L

    def split(self, which: int):
        """Split the variable element `which` at its middle (`split_chain`).

        The outer half keeps or becomes fixed, the half at m1 stays variable.
        """
        c = self.chain
        nodes, chain = split_chain(self._nodes(), c, self._lengths_now(), which,
                                   self.laws[which](self.t)[1], self.tether.linear_density)
        self._set_nodes(nodes, chain)
        self.log.splits += 1

    def merge(self, which: int):
        """Merge the variable element `which` with its fixed neighbour.

        The node between them goes, its tether mass to its two neighbours at its velocity.
        """
        c = self.chain
        L = self._lengths_now()
        nodes = self._nodes()
        rho = self.tether.linear_density
        j = c.i1 - 1 if which == 0 else c.i1 + 1   # the node that goes (between L[j], L[j+1])
        masses_before = node_mass(c.point_mass, L, rho)
        give_up, give_down = 0.5 * rho * L[j + 1], 0.5 * rho * L[j]
        if j > 0:
            a = j - 1
            nodes[a, 3:] = ((masses_before[a] * nodes[a, 3:] + give_up * nodes[j, 3:])
                            / (masses_before[a] + give_up))
        b = j + 1
        nodes[b, 3:] = ((masses_before[b] * nodes[b, 3:] + give_down * nodes[j, 3:])
                        / (masses_before[b] + give_down))
        lengths = np.delete(L, j + 1)
        lengths[j] = L[j] + L[j + 1]
        nodes = np.delete(nodes, j, axis=0)
        masses = np.delete(c.point_mass, j)
        i1 = c.i1 - 1 if which == 0 else c.i1
        self._set_nodes(nodes, Chain(masses, lengths, i1))
        self.log.merges += 1
        if lengths[i1 + which] > self.tether.max_element:
            self.split(which)

    # -- integration -----------------------------------------------------------------------
    def _log_events(self, events):
        """Copy the compiled loop's events into the log.

        Swing extrema get the segment's length (from the laws of the interval just integrated),
        the others go as `ChainEvent`s.
        """
        for kind, t, segment, value in events:
            if kind == SWING:
                k = int(segment) - 1
                self.log.extrema[k].append((t, value, self.laws[k](t)[0]))
            else:
                self.log.events.append(ChainEvent(EventKind(int(kind)), t, int(segment),
                                                  value))

    def advance(self, t_stop: float, sample_times=()) -> bool:
        """Integrate to t_stop, sampling at `sample_times` (ascending) into the log.

        False when the tether broke or hit Phobos (see `ended`).
        """
        times = np.asarray(sample_times, dtype=float)
        while self.t < t_stop and self.ended is None:
            change = self.next_change(self.t, t_stop)
            t_seg = t_stop if change is None else max(change[0], self.t)
            if t_seg > self.t:
                self._integrate(t_seg, times)
            if change is not None and self.ended is None:
                (self.split if change[2] == 'split' else self.merge)(change[1])
                self._step = 0.0 if self._step == 0.0 else 0.5 * self._step
        return self.ended is None

    def _integrate(self, t_stop: float, times: np.ndarray):
        """Integrate on one topology to t_stop, in chunks of about CHUNK_WORK node-steps.

        Between chunks `progress(t)` is called and a signal is answered (`deferred_signals`
        while the compiled loop runs, if `defer_signals`); the chunks join exactly (the step
        size and f(t, y) carry over), so the result does not depend on them.
        """
        o = self.options
        K = np.zeros((16, self.y.shape[0]))
        atol = self._atol(self.chain.nodes)
        max_steps = max(1, CHUNK_WORK // self.chain.nodes)
        resume = False
        while self.t < t_stop and self.ended is None:
            first, last = np.searchsorted(times, (self.t, t_stop), side='right')
            with deferred_signals() if self.defer_signals else nullcontext():
                done = self.kernel(self.t, self.y, float(t_stop), self._step, self.model,
                                   o.rtol, atol, o.max_step, times[first:last], self.stats, K,
                                   resume, max_steps)
            self._take(done, times[first:last])
            resume = True
            if self.progress is not None:
                self.progress(self.t)

    def _take(self, done, samples):
        """Log what one call of the kernel returned; raise IntegrationError for a failure."""
        status, t, y, h_next, nfev, steps, out, k, events, detail = done
        log = self.log
        log.nfev += nfev
        log.steps += steps
        for q in range(k):
            log.t.append(float(samples[q]))
            log.y.append(out[q].copy())
            log.models.append(self.model)
        self._log_events(events.tolist())
        status = Status(status)
        if status == Status.GUARD:
            raise IntegrationError(f"an element's unstretched length reached {detail:.6g} m "
                                   f'at t = {t:.6g} s')
        if status == Status.STEP_TOO_SMALL:
            raise IntegrationError(f'the integration failed at t = {t:.6g} s: step size '
                                   f'{detail:.3g} s')
        if status == Status.NON_FINITE:
            raise IntegrationError(f'non-finite state at t = {t:.6g} s')
        self.t, self.y, self._step = float(t), y, h_next
        if status == Status.STOPPED:
            self.ended = self.log.events[-1]
