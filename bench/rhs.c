/* The core's closed-form right-hand side (phobos_elevator_ros/core/elevator_dynamics.py),
 * transcribed to C for the compiled reference of the benchmark (row 2). Built by bench with
 * `gcc -O2 -shared -fPIC` and loaded with ctypes; nothing of the package uses it.
 *
 * Parameters p[] (see bench/compiled.py, PARAM_NAMES):
 *  0 gm_mars  1 gm_phobos  2 p (semilatus rectum)  3 e  4 R_A  5 m1  6 m2
 *  7 configuration (0 classical: l1 = reel, l2 = total - reel; 1 hovering: l1 fixed, l2 = reel)
 *  8 total_length (classical) or l1 (hovering)
 *  9 reel start  10 reel target  11 velocity (signed)  12 ramp time  13 t0  14 t_end
 */
#include <math.h>

static void reel(const double *p, double t, double *l, double *ld, double *ldd)
{
    const double start = p[9], target = p[10], v = p[11], tv = p[12], t0 = p[13], tf = p[14];
    if (t <= t0) { *l = start; *ld = 0.0; *ldd = 0.0; return; }
    if (t >= tf) { *l = target; *ld = 0.0; *ldd = 0.0; return; }
    const double tau = t - t0;
    if (tau < tv) {
        double s = sin(M_PI * tau / (4.0 * tv));
        *l = start + 4.0 * v * tv / M_PI * s * s;
        *ld = v * sin(M_PI * tau / (2.0 * tv));
        *ldd = M_PI * v / (2.0 * tv) * cos(M_PI * tau / (2.0 * tv));
        return;
    }
    const double rest = tf - t;
    if (rest < tv) {
        double s = sin(M_PI * rest / (4.0 * tv));
        *l = target - 4.0 * v * tv / M_PI * s * s;
        *ld = v * sin(M_PI * rest / (2.0 * tv));
        *ldd = -M_PI * v / (2.0 * tv) * cos(M_PI * rest / (2.0 * tv));
        return;
    }
    *l = start + v * (tau - tv * (1.0 - 2.0 / M_PI));
    *ld = v;
    *ldd = 0.0;
}

/* out = (df/dt, th1', th2', th1'', th2''); tens = (T1, T2) if not NULL. Returns 0, or -1 when
 * a length is not > 0 (the core raises IntegrationError there). */
int elevator_rhs(double t, const double *y, const double *p, double *out, double *tens)
{
    const double gm1 = p[0], gm2 = p[1], semi = p[2], ecc = p[3], ra = p[4];
    const double m1 = p[5], m2 = p[6];
    const double gm = gm1 + gm2, mu = gm2 / gm, nu = gm1 / gm;
    const double f = y[0], th1 = y[1], th2 = y[2], w1 = y[3], w2 = y[4];
    /* orbit kinematics */
    const double k = 1.0 + ecc * cos(f);
    const double r = semi / k;
    const double fdot = sqrt(gm * semi) / (r * r);
    const double rdot = ecc * sin(f) * sqrt(gm / semi);
    const double rddot = r * fdot * fdot - gm / (r * r);
    const double fddot = -2.0 * rdot * fdot / r;
    /* lengths */
    double l1, l1d, l1dd, l2, l2d, l2dd;
    if (p[7] == 0.0) {
        reel(p, t, &l1, &l1d, &l1dd);
        l2 = p[8] - l1; l2d = -l1d; l2dd = -l1dd;
    } else {
        l1 = p[8]; l1d = 0.0; l1dd = 0.0;
        reel(p, t, &l2, &l2d, &l2dd);
    }
    if (!(l1 > 0.0 && l2 > 0.0))
        return -1;
    const double c1 = cos(th1), s1 = sin(th1), c2 = cos(th2), s2 = sin(th2);
    const double ax = nu * r - ra;
    const double x1 = ax - l1 * c1, y1 = -l1 * s1;
    const double vx1 = nu * rdot - l1d * c1 + l1 * w1 * s1, vy1 = -l1d * s1 - l1 * w1 * c1;
    const double x2 = x1 - l2 * c2, y2 = y1 - l2 * s2;
    const double vx2 = vx1 - l2d * c2 + l2 * w2 * s2, vy2 = vy1 - l2d * s2 - l2 * w2 * c2;
    /* gravity of both primaries */
    double g1x, g1y, g2x, g2y;
    {
        double dxa = x1 + mu * r, dxb = x1 - nu * r, yy = y1 * y1;
        double da = dxa * dxa + yy, db = dxb * dxb + yy;
        double ka = gm1 / (da * sqrt(da)), kb = gm2 / (db * sqrt(db));
        g1x = -ka * dxa - kb * dxb; g1y = -(ka + kb) * y1;
    }
    {
        double dxa = x2 + mu * r, dxb = x2 - nu * r, yy = y2 * y2;
        double da = dxa * dxa + yy, db = dxb * dxb + yy;
        double ka = gm1 / (da * sqrt(da)), kb = gm2 / (db * sqrt(db));
        g2x = -ka * dxa - kb * dxb; g2y = -(ka + kb) * y2;
    }
    /* frame terms */
    const double fw2 = fdot * fdot;
    const double k1x = -fw2 * x1 - 2.0 * fdot * vy1 - fddot * y1;
    const double k1y = -fw2 * y1 + 2.0 * fdot * vx1 + fddot * x1;
    const double k2x = -fw2 * x2 - 2.0 * fdot * vy2 - fddot * y2;
    const double k2y = -fw2 * y2 + 2.0 * fdot * vx2 + fddot * x2;
    const double q1x = g1x - k1x, q1y = g1y - k1y;
    const double a1 = l1dd - l1 * w1 * w1, b1 = 2.0 * l1d * w1;
    const double r1x = q1x - nu * rddot + a1 * c1 - b1 * s1;
    const double r1y = q1y + a1 * s1 + b1 * c1;
    const double a2 = l2dd - l2 * w2 * w2, b2 = 2.0 * l2d * w2;
    const double dx = g2x - k2x - q1x + a2 * c2 - b2 * s2;
    const double dy = g2y - k2y - q1y + a2 * s2 + b2 * c2;
    const double r1_e1 = -(r1x * c1 + r1y * s1), r1_n1 = r1x * s1 - r1y * c1;
    const double d_e2 = -(dx * c2 + dy * s2), d_n2 = dx * s2 - dy * c2;
    const double c12 = cos(th1 - th2), s12 = sin(th1 - th2);
    const double t2 = m1 * m2 * (d_e2 + c12 * r1_e1) / (m1 + m2 * s12 * s12);
    const double t1 = m1 * r1_e1 + c12 * t2;
    out[0] = fdot;
    out[1] = w1;
    out[2] = w2;
    out[3] = (r1_n1 - s12 * t2 / m1) / l1;
    out[4] = (d_n2 + s12 * t1 / m1) / l2;
    if (tens) { tens[0] = t1; tens[1] = t2; }
    return 0;
}

/* n evaluations at t0, t0 + dt, ... from the same state (the loop stays in C: the cost of the
 * arithmetic alone, without the Python call). Returns a checksum so nothing is optimised out. */
double elevator_rhs_loop(long n, double t0, double dt, const double *y, const double *p,
                         double *out)
{
    double sum = 0.0;
    for (long i = 0; i < n; ++i) {
        elevator_rhs(t0 + dt * (double)i, y, p, out, 0);
        sum += out[3] + out[4];
    }
    return sum;
}
