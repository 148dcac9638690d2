"""Radau IIA for the chain (`lumped_integrator: radau`, core/lumped_radau.py).

Its complex block Thomas solve and its complex chain system against dense numpy solves, and the
scheme's order 5 and collocation polynomial on a linear problem, from the module's own constants
(the transformation T, T^-1 and the eigenvalues of Hairer and Wanner's eq. IV.8.15), and its
runs independent of the compiled loop's chunks (the polynomial and the controller's memory
carried over); the agreement with DOP853 is in test_core_lumped_implicit.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.integration import block_tridiagonal
from phobos_elevator_ros.core.lumped import (
    implicit as lumped_implicit,
    integrator as lumped_integrator,
    radau as rd,
)
from phobos_elevator_ros.core.lumped.tether import NODE_SIZE
from phobos_elevator_ros.core.run import run_prescribed


def _dense(lower, diag, upper):
    n = diag.shape[0]
    out = np.zeros((3 * n, 3 * n), dtype=diag.dtype)
    for j in range(n):
        out[3 * j:3 * j + 3, 3 * j:3 * j + 3] = diag[j]
        if j > 0:
            out[3 * j:3 * j + 3, 3 * j - 3:3 * j] = lower[j]
        if j + 1 < n:
            out[3 * j:3 * j + 3, 3 * j + 3:3 * j + 6] = upper[j]
    return out


def test_complex_block_thomas_solves_as_a_dense_solve():
    rng = np.random.default_rng(5)
    n = 30

    def blocks():
        return rng.normal(size=(n, 3, 3)) + 1j * rng.normal(size=(n, 3, 3))
    lower, diag, upper = blocks(), blocks() + 8.0 * np.eye(3), blocks()
    rhs = rng.normal(size=(n, 3)) + 1j * rng.normal(size=(n, 3))
    expected = np.linalg.solve(_dense(lower, diag, upper), rhs.ravel())
    inverse, reduced = np.empty_like(diag), np.empty_like(diag)
    quality = block_tridiagonal.factor(lower, diag.copy(), upper, inverse, reduced)
    block_tridiagonal.solve(lower, inverse, reduced, rhs)
    assert quality > 1e-3
    assert np.abs(rhs.ravel() - expected).max() < 1e-12 * np.abs(expected).max()


def test_the_complex_chain_system_solves_as_a_dense_one():
    """(mu_c / h I - J) z = r, J = [[0, I], [Ku, Kv]] of random element blocks K, D."""
    rng = np.random.default_rng(7)
    nodes, h = 12, 3.0
    K, D = rng.normal(size=(nodes, 3, 3)), rng.normal(size=(nodes, 3, 3))
    mass = rng.uniform(0.5, 2.0, nodes)
    n = 1 + NODE_SIZE * nodes
    J = np.zeros((n, n))
    for j in range(nodes):
        b = 1 + NODE_SIZE * j
        J[b:b + 3, b + 3:b + 6] = np.eye(3)
        for other, sign, e in ((j, -1.0, j), (j - 1, 1.0, j), (j, -1.0, j + 1),
                               (j + 1, 1.0, j + 1)):
            if 0 <= other < nodes and e < nodes:
                o = 1 + NODE_SIZE * other
                J[b + 3:b + 6, o:o + 3] += sign * K[e] / mass[j]
                J[b + 3:b + 6, o + 3:o + 6] += sign * D[e] / mass[j]
    r = rng.normal(size=n) + 1j * rng.normal(size=n)
    expected = np.linalg.solve(rd.MU_COMPLEX / h * np.eye(n) - J, r)
    hg = h / rd.MU_COMPLEX
    lower, diag, upper = (np.empty((nodes, 3, 3), dtype=complex) for _ in range(3))
    inverse, reduced = np.empty_like(diag), np.empty_like(diag)
    lumped_implicit.assemble(hg, K, D, mass, lower, diag, upper)
    assert block_tridiagonal.factor(lower, diag, upper, inverse, reduced) > 0.0
    z = hg * r
    lumped_implicit._linear_solve(hg, K, mass, lower, inverse, reduced, z,
                                  np.empty((nodes, 3), dtype=complex))
    assert np.abs(z - expected).max() < 1e-10 * np.abs(expected).max()


def _radau_step(A, g, t, y, h):
    """One step of the transformed simplified Newton iteration for y' = A y + g(t), exact J."""
    n = y.size
    real = np.linalg.inv(rd.MU_REAL / h * np.eye(n) - A)
    cplx = np.linalg.inv(rd.MU_COMPLEX / h * np.eye(n) - A)
    Z = np.zeros((3, n))
    for _ in range(2):           # exact for a linear problem after one iteration
        W = rd.TI @ Z
        F = np.array([A @ (y + Z[i]) + g(t + rd.C[i] * h) for i in range(3)])
        d_real = real @ (rd.TI[0] @ F - rd.MU_REAL / h * W[0])
        d_cplx = cplx @ (rd.TI_COMPLEX @ F - rd.MU_COMPLEX / h * (W[1] + 1j * W[2]))
        Z = rd.T @ (W + np.array((d_real, d_cplx.real, d_cplx.imag)))
    return Z


def test_radau_iia_has_order_five_and_collocates():
    A = np.array(((0.0, 1.0), (-1.0, -0.1)))

    def g(t):
        return np.array((0.0, np.cos(3.0 * t)))

    def integrate(steps):
        h, y, t = 2.0 / steps, np.array((1.0, 0.0)), 0.0
        for _ in range(steps):
            Z = _radau_step(A, g, t, y, h)
            Q = rd.P.T @ Z                   # the collocation polynomial, y + sum Q_k x^(k+1)
            for i in range(3):               # through the stages, at c_i
                at = lumped_implicit.dense(0.0, 1.0, y, Q, rd.C[i], np.empty(2))
                assert np.abs(at - y - Z[i]).max() < 1e-12
            y, t = y + Z[2], t + h
        return y

    y = [integrate(n) for n in (10, 20, 40)]
    ratio = np.linalg.norm(y[0] - y[1]) / np.linalg.norm(y[1] - y[2])
    assert 4.7 < np.log2(ratio) < 5.3


def test_chunks_of_any_size_give_the_same_radau_run(monkeypatch):
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'lumped_integrator': 'radau',
                                          'reel_target_m': 3000.0})
    runs = []
    for chunk_work in (10 ** 12, 20):        # one call per topology; 10 steps a call
        monkeypatch.setattr(lumped_integrator, 'CHUNK_WORK', chunk_work)
        runs.append(run_prescribed(s))
    whole, chunked = runs
    assert whole.log.steps > 100
    for name, column in whole.series.items():
        np.testing.assert_array_equal(chunked.series[name], column, err_msg=name)
    assert chunked.summary['solver']['rhs_evals'] == whole.summary['solver']['rhs_evals']
    assert chunked.summary['lumped'] == whole.summary['lumped']
