"""The compiled references of row 2.

bench/rhs.c built with the system gcc and loaded by ctypes, and the core's own Numba kernel looped
inside compiled code.

The shared library goes to bench/results/build/ (git-ignored) and is rebuilt when rhs.c is newer.
"""

import ctypes
from pathlib import Path
import shutil
import subprocess

from numba import njit
import numpy as np
from phobos_elevator_ros.core.control.reel_law import ThreePhaseReel
from phobos_elevator_ros.core.integration.dop853 import derivative
from phobos_elevator_ros.core.rigid.dynamics import Y_W1  # and registers its derivative

HERE = Path(__file__).resolve().parent
SOURCE = HERE / 'rhs.c'
BUILD = HERE / 'results' / 'build'
LIBRARY = BUILD / 'librhs.so'
CFLAGS = ['-O2', '-shared', '-fPIC', '-std=c11', '-D_DEFAULT_SOURCE']

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def build() -> Path:
    """Compile rhs.c (if needed); returns the library's path. Raises RuntimeError without gcc."""
    gcc = shutil.which('gcc')
    if gcc is None:
        raise RuntimeError('gcc not found: the compiled reference needs the system gcc')
    BUILD.mkdir(parents=True, exist_ok=True)
    if not LIBRARY.exists() or LIBRARY.stat().st_mtime < SOURCE.stat().st_mtime:
        subprocess.run([gcc, *CFLAGS, '-o', str(LIBRARY), str(SOURCE), '-lm'], check=True,
                       capture_output=True, text=True)
    return LIBRARY


def compiler_version() -> str:
    gcc = shutil.which('gcc')
    if gcc is None:
        return 'none'
    return subprocess.run([gcc, '--version'], capture_output=True, text=True).stdout.split('\n')[0]


def parameters(s) -> np.ndarray:
    """Return the parameter vector p[] of rhs.c for a Scenario."""
    law = ThreePhaseReel(s.reel_start_m, s.reel_target_m, s.reel_speed_mps, s.ramp_time_s,
                         s.start_time_s)
    hovering = s.configuration == 'hovering'
    semi = s.semi_major_axis_m * (1.0 - s.eccentricity ** 2)
    return np.array([s.gm_mars_m3ps2, s.gm_phobos_m3ps2, semi, s.eccentricity,
                     s.anchor_radius_m, s.m1_kg, s.m2_kg, 1.0 if hovering else 0.0,
                     s.l1_m if hovering else s.total_length_m, law.start, law.target,
                     law.velocity, law.ramp_time, law.t0, law.t_end], dtype=float)


class CompiledRhs:
    """ctypes handle on the library for one scenario: `rhs(t, y)` like the core's."""

    def __init__(self, s):
        lib = ctypes.CDLL(str(build()))
        lib.elevator_rhs.restype = ctypes.c_int
        lib.elevator_rhs.argtypes = [ctypes.c_double, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P]
        lib.elevator_rhs_loop.restype = ctypes.c_double
        lib.elevator_rhs_loop.argtypes = [ctypes.c_long, ctypes.c_double, ctypes.c_double,
                                          _DOUBLE_P, _DOUBLE_P, _DOUBLE_P]
        self.lib = lib
        self.p = parameters(s)
        self._p_ptr = self.p.ctypes.data_as(_DOUBLE_P)
        self._y = np.zeros(5)
        self._y_ptr = self._y.ctypes.data_as(_DOUBLE_P)
        self._tens = np.zeros(2)
        self._tens_ptr = self._tens.ctypes.data_as(_DOUBLE_P)

    def rhs(self, t, y) -> np.ndarray:
        """dy/dt as a new array (what an integrator's callback has to return)."""
        self._y[:] = y
        out = np.empty(5)
        if self.lib.elevator_rhs(t, self._y_ptr, self._p_ptr, out.ctypes.data_as(_DOUBLE_P),
                                 self._tens_ptr) != 0:
            raise ValueError(f'segment length <= 0 at t = {t}')
        return out

    def tensions(self, t, y):
        self.rhs(t, y)
        return float(self._tens[0]), float(self._tens[1])

    def loop_seconds_per_eval(self, n, t0, dt, y) -> float:
        """Seconds per evaluation of n evaluations looped inside C (no Python in between)."""
        import time
        y = np.ascontiguousarray(y, dtype=float)
        out = np.empty(5)
        args = (n, t0, dt, y.ctypes.data_as(_DOUBLE_P), self._p_ptr,
                out.ctypes.data_as(_DOUBLE_P))
        start = time.perf_counter()
        self.lib.elevator_rhs_loop(*args)
        return (time.perf_counter() - start) / n


@njit
def _core_loop(n, t0, dt, y, model):
    out = np.empty(5)
    acc = 0.0
    for i in range(n):
        derivative(t0 + i * dt, y, model, out)
        acc += out[Y_W1]
    return acc


def core_loop_seconds_per_eval(el, n, t0, dt, y) -> float:
    """Seconds per evaluation of the core's compiled right-hand side.

    N evaluations looped in compiled code as its integrator calls it (the same loop as
    `elevator_rhs_loop`).
    """
    import time
    y = np.ascontiguousarray(y, dtype=float)
    _core_loop(10, t0, dt, y, el.packed)              # compiled outside the timing
    start = time.perf_counter()
    _core_loop(n, t0, dt, y, el.packed)
    return (time.perf_counter() - start) / n
