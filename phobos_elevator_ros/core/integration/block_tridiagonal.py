"""Block tridiagonal systems in 3 x 3 blocks: the block Thomas algorithm, compiled.

For the system  A_j x_{j-1} + B_j x_j + C_j x_{j+1} = r_j  (j = 0..N-1, A_0 = C_{N-1} = 0),
`factor` computes  D_0 = B_0,  D_j = B_j - A_j D_{j-1}^-1 C_{j-1}  and keeps D_j^-1 and
E_j = D_j^-1 C_j; `solve` then runs  z_j = D_j^-1 (r_j - A_j z_{j-1})  forward and
x_j = z_j - E_j x_{j+1}  backward (Golub and Van Loan, Matrix Computations, sec. 4.5.1): O(N)
work and memory. Without pivoting between blocks, as suits the diagonally dominant (or, scaled by
the node masses, symmetric positive definite) matrices of the implicit chain step.
"""

from .kernel_cache import njit


@njit(cache=True, inline='always')
def _invert(m, out):
    """Invert the 3 x 3 block m into out by its cofactors; return the determinant."""
    a, b, c = m[0, 0], m[0, 1], m[0, 2]
    d, e, f = m[1, 0], m[1, 1], m[1, 2]
    g, h, k = m[2, 0], m[2, 1], m[2, 2]
    c00, c01, c02 = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * c00 + b * c01 + c * c02
    s = 1.0 / det
    out[0, 0], out[0, 1], out[0, 2] = c00 * s, (c * h - b * k) * s, (b * f - c * e) * s
    out[1, 0], out[1, 1], out[1, 2] = c01 * s, (a * k - c * g) * s, (c * d - a * f) * s
    out[2, 0], out[2, 1], out[2, 2] = c02 * s, (b * g - a * h) * s, (a * e - b * d) * s
    return det


@njit(cache=True)
def factor(lower, diag, upper, inverse, reduced):
    """Factor the system (blocks lower A_j, diag B_j, upper C_j, each N x 3 x 3).

    Into inverse (D_j^-1) and reduced (E_j = D_j^-1 C_j); `diag` is overwritten with D_j.
    Returns the smallest |det D_j| relative to the largest |B_j| entry cubed (0: singular).
    """
    n = diag.shape[0]
    worst = 1.0
    for j in range(n):
        if j > 0:
            for p in range(3):
                for q in range(3):
                    acc = 0.0
                    for r in range(3):
                        acc += lower[j, p, r] * reduced[j - 1, r, q]
                    diag[j, p, q] -= acc
        scale = 0.0
        for p in range(3):
            for q in range(3):
                scale = max(scale, abs(diag[j, p, q]))
        det = _invert(diag[j], inverse[j])
        worst = min(worst, abs(det) / scale ** 3 if scale > 0.0 else 0.0)
        if j + 1 < n:
            for p in range(3):
                for q in range(3):
                    acc = 0.0
                    for r in range(3):
                        acc += inverse[j, p, r] * upper[j, r, q]
                    reduced[j, p, q] = acc
    return worst


@njit(cache=True)
def solve(lower, inverse, reduced, rhs):
    """Solve with `factor`'s blocks for the right-hand side rhs (N x 3), in place."""
    n = rhs.shape[0]
    z0, z1, z2 = 0.0, 0.0, 0.0
    for j in range(n):
        r0, r1, r2 = rhs[j, 0], rhs[j, 1], rhs[j, 2]
        if j > 0:
            r0 -= lower[j, 0, 0] * z0 + lower[j, 0, 1] * z1 + lower[j, 0, 2] * z2
            r1 -= lower[j, 1, 0] * z0 + lower[j, 1, 1] * z1 + lower[j, 1, 2] * z2
            r2 -= lower[j, 2, 0] * z0 + lower[j, 2, 1] * z1 + lower[j, 2, 2] * z2
        m = inverse[j]
        z0 = m[0, 0] * r0 + m[0, 1] * r1 + m[0, 2] * r2
        z1 = m[1, 0] * r0 + m[1, 1] * r1 + m[1, 2] * r2
        z2 = m[2, 0] * r0 + m[2, 1] * r1 + m[2, 2] * r2
        rhs[j, 0], rhs[j, 1], rhs[j, 2] = z0, z1, z2
    for j in range(n - 2, -1, -1):
        e = reduced[j]
        x0, x1, x2 = rhs[j + 1, 0], rhs[j + 1, 1], rhs[j + 1, 2]
        rhs[j, 0] -= e[0, 0] * x0 + e[0, 1] * x1 + e[0, 2] * x2
        rhs[j, 1] -= e[1, 0] * x0 + e[1, 1] * x1 + e[1, 2] * x2
        rhs[j, 2] -= e[2, 0] * x0 + e[2, 1] * x1 + e[2, 2] * x2
