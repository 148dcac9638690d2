"""Wall times of the built-in scenarios: machine figures, measured by `make validation` only."""

from functools import cache
import json
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate


@cache
def fresh_simulate(name: str) -> dict:
    """`phobos-elevator simulate NAME` in a fresh process.

    Its summary's core wall (solver.wall_s, loading the compiled kernels included) and the
    process's own wall (with the CSV files and the figures), s.
    """
    with tempfile.TemporaryDirectory(prefix='phobos-validation-') as folder:
        out = Path(folder) / name
        start = time.perf_counter()
        subprocess.run([sys.executable, '-m', 'phobos_elevator_ros.cli', 'simulate', name,
                        '--out', str(out)], check=True, capture_output=True, timeout=600)
        process = time.perf_counter() - start
        core = json.loads((out / 'summary.json').read_text())['solver']['wall_s']
    return {'core': core, 'process': process}


@cache
def in_process(name: str, repeats: int = 3) -> float:
    """Median wall of `repeats` runs of the core in this process, after one untimed run, s."""
    s = scenario.load(name)
    simulate(s)
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        simulate(s)
        walls.append(time.perf_counter() - start)
    return statistics.median(walls)
