"""The Jacobi-type energy integral of the tethered system in the circular problem.

In the frame rotating uniformly at n, with the anchor fixed and the lengths constant, the
constraint forces do no work and the Coriolis force none either, so
    H = sum_i m_i (|v_i|^2 / 2 - n^2 |P_i|^2 / 2 - GM1 / |P_i - P_Mars| - GM2 / |P_i - P_Phobos|)
is conserved. With moving lengths dH/dt = -T1 l1' - T2 l2' (the reel's work).
"""

import math

from .dynamics import Elevator, evaluate


def jacobi_energy(el: Elevator, t: float, y) -> float:
    """H (J) at (t, y); meaningful as an integral only for eccentricity 0."""
    orbit = el.orbit
    r = orbit.kinematics(y[0])[0]
    n2 = orbit.kinematics(y[0])[3] ** 2
    kin = evaluate(t, y, el)[4]
    total = 0.0
    for m, x, yy, vx, vy in ((el.m1, kin.x1, kin.y1, kin.vx1, kin.vy1),
                             (el.m2, kin.x2, kin.y2, kin.vx2, kin.vy2)):
        d1 = math.hypot(x + orbit.mu * r, yy)
        d2 = math.hypot(x - orbit.nu * r, yy)
        total += m * (0.5 * (vx * vx + vy * vy) - 0.5 * n2 * (x * x + yy * yy)
                      - orbit.gm_mars / d1 - orbit.gm_phobos / d2)
    return total
