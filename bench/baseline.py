"""The reference a scientist would write in an afternoon: plain `solve_ivp(method='DOP853')`.

Same equations as `phobos_elevator_ros/core/rigid/dynamics.py` (docs/model.md), written the
obvious way: NumPy 2-vectors for the positions, velocities and unit vectors, and
`np.linalg.solve` of the 4x4 linear system in (th1'', th2'', T1, T2) at every call, instead of
the core's closed-form projection. Only the reel law is imported from the core
(`ThreePhaseReel`, the law is not what is measured). The run is integrated in segments between
the law's phase boundaries (where l'' jumps), as the core does, with the same tolerances
(rtol 1e-10, atol 1e-10 on f and the angles, 1e-13 on the rates), and sampled with `t_eval`
at the telemetry instants plus the phase boundaries. No event scanning (slack, swing
extrema, swing limit): the baseline does less work than the core per step.

The mathematics, with e_i = (-cos th_i, -sin th_i), n_i = (sin th_i, -cos th_i):
    P1 = A + l1 e1, P2 = P1 + l2 e2, A = (nu r - R_A, 0)
    P1'' = A'' + (l1'' - l1 th1'^2) e1 + (l1 th1'' + 2 l1' th1') n1
    P2'' = P1'' + (l2'' - l2 th2'^2) e2 + (l2 th2'' + 2 l2' th2') n2
    m1 (P1'' + C1) = m1 g1 - T1 e1 + T2 e2,   m2 (P2'' + C2) = m2 g2 - T2 e2
Moving the unknowns to the left:
    m1 l1 n1 th1''                  + T1 e1 - T2 e2 = m1 (g1 - C1 - A'' - a1 e1 - b1 n1)
    m2 l1 n1 th1'' + m2 l2 n2 th2''         + T2 e2 = m2 (g2 - C2 - A'' - a1 e1 - b1 n1
                                                          - a2 e2 - b2 n2)
with a_i = l_i'' - l_i th_i'^2, b_i = 2 l_i' th_i'.
"""

import time

import numpy as np
from phobos_elevator_ros.core.control.reel_law import ThreePhaseReel
from scipy.integrate import solve_ivp


def make_model(s):
    """(rhs, accelerations, law, t_end) for a `Scenario` s."""
    gm1, gm2 = s.gm_mars_m3ps2, s.gm_phobos_m3ps2
    gm = gm1 + gm2
    mu, nu = gm2 / gm, gm1 / gm
    e = s.eccentricity
    p = s.semi_major_axis_m * (1.0 - e * e)
    ra = s.anchor_radius_m
    m1, m2 = s.m1_kg, s.m2_kg
    law = ThreePhaseReel(s.reel_start_m, s.reel_target_m, s.reel_speed_mps, s.ramp_time_s,
                         s.start_time_s)
    if s.configuration == 'classical':
        total = s.total_length_m

        def lengths(t):
            l, ld, ldd = law(t)  # noqa: E741 (l: a length, the paper's symbol)
            return (l, ld, ldd), (total - l, -ld, -ldd)
    else:
        fixed = (s.l1_m, 0.0, 0.0)

        def lengths(t):
            return fixed, law(t)

    def gravity(P, r):
        d1 = P - np.array([-mu * r, 0.0])
        d2 = P - np.array([nu * r, 0.0])
        return -gm1 * d1 / np.linalg.norm(d1) ** 3 - gm2 * d2 / np.linalg.norm(d2) ** 3

    def frame(P, V, fdot, fddot):
        return np.array([-fdot ** 2 * P[0] - 2.0 * fdot * V[1] - fddot * P[1],
                         -fdot ** 2 * P[1] + 2.0 * fdot * V[0] + fddot * P[0]])

    def accelerations(t, y):
        """(th1'', th2'', T1, T2) from the 4x4 linear system."""
        f, th1, th2, w1, w2 = y
        r = p / (1.0 + e * np.cos(f))
        fdot = np.sqrt(gm * p) / r ** 2
        rdot = e * np.sin(f) * np.sqrt(gm / p)
        rddot = r * fdot ** 2 - gm / r ** 2
        fddot = -2.0 * rdot * fdot / r
        (l1, l1d, l1dd), (l2, l2d, l2dd) = lengths(t)
        e1 = np.array([-np.cos(th1), -np.sin(th1)])
        n1 = np.array([np.sin(th1), -np.cos(th1)])
        e2 = np.array([-np.cos(th2), -np.sin(th2)])
        n2 = np.array([np.sin(th2), -np.cos(th2)])
        A = np.array([nu * r - ra, 0.0])
        Ad = np.array([nu * rdot, 0.0])
        Add = np.array([nu * rddot, 0.0])
        P1 = A + l1 * e1
        V1 = Ad + l1d * e1 + l1 * w1 * n1
        P2 = P1 + l2 * e2
        V2 = V1 + l2d * e2 + l2 * w2 * n2
        known1 = Add + (l1dd - l1 * w1 ** 2) * e1 + 2.0 * l1d * w1 * n1
        known2 = known1 + (l2dd - l2 * w2 ** 2) * e2 + 2.0 * l2d * w2 * n2
        rhs1 = m1 * (gravity(P1, r) - frame(P1, V1, fdot, fddot) - known1)
        rhs2 = m2 * (gravity(P2, r) - frame(P2, V2, fdot, fddot) - known2)
        M = np.zeros((4, 4))
        M[0:2, 0] = m1 * l1 * n1
        M[0:2, 2] = e1
        M[0:2, 3] = -e2
        M[2:4, 0] = m2 * l1 * n1
        M[2:4, 1] = m2 * l2 * n2
        M[2:4, 3] = e2
        x = np.linalg.solve(M, np.concatenate((rhs1, rhs2)))
        return x, fdot

    def rhs(t, y):
        x, fdot = accelerations(t, y)
        return np.array([fdot, y[3], y[4], x[0], x[1]])

    return rhs, accelerations, law, law.t_end + s.hold_time_s


def run(s):
    """Integrate scenario s; returns a dict with t, y (N, 5), tensions (N, 2), nfev, wall_s."""
    wall0 = time.perf_counter()
    rhs, accelerations, law, t_end = make_model(s)
    y0 = np.array([s.initial_true_anomaly_rad, s.theta1_rad, s.theta2_rad,
                   s.theta1_rate_radps, s.theta2_rate_radps])
    atol = np.array([s.atol, s.atol, s.atol, s.atol * 1e-3, s.atol * 1e-3])
    stops = sorted({b for b in law.phase_boundaries if 0.0 < b < t_end} | {t_end})
    period_ns = round(1e9 / s.telemetry_rate_hz)
    count = int(t_end * 1e9 // period_ns)
    samples = np.array(sorted({k * period_ns / 1e9 for k in range(1, count + 1)} | set(stops)))
    ts, ys = [0.0], [y0]
    nfev, t0, y = 0, 0.0, y0
    for t1 in stops:
        inside = samples[(samples > t0) & (samples <= t1)]
        sol = solve_ivp(rhs, (t0, t1), y, method='DOP853', rtol=s.rtol, atol=atol,
                        t_eval=inside)
        if not sol.success:
            raise RuntimeError(f'solve_ivp failed at t = {sol.t[-1]}: {sol.message}')
        nfev += sol.nfev
        ts.extend(sol.t)
        ys.extend(sol.y.T)
        t0, y = t1, sol.y[:, -1]
    t = np.array(ts)
    y = np.array(ys)
    tensions = np.array([accelerations(ti, yi)[0][2:4] for ti, yi in zip(t, y)])
    return {'t': t, 'y': y, 'tensions': tensions, 'nfev': nfev,
            'wall_s': time.perf_counter() - wall0}


def rhs_function(s):
    """Return the baseline's right-hand side rhs(t, y) for scenario s (for per-call timing)."""
    return make_model(s)[0]


if __name__ == '__main__':   # quick check: python -m bench.baseline
    from phobos_elevator_ros.core import scenario
    out = run(scenario.load('classical-ascent'))
    print(out['nfev'], out['wall_s'], out['y'][-1], out['tensions'].max(axis=0))
