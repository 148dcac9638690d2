"""`python -m phobos_elevator_ros.core.warm_up`: compile every kernel family into Numba's cache.

Short runs of the rigid and the lumped model, the probe's flight in vacuum and through the
atmosphere, and a feedback law, so that no later process (a node starting a graph, a test, a
timed run) compiles them itself. `make install` runs it after installing; a later change of a
kernel's source is compiled again on first use (`kernel_cache`). From the command line the
lumped model's runs compile in a second process beside the others (two cores: 108 s become
about 65 s); Numba writes each cache file whole, so two processes may share the cache.
"""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import sys
import time

from . import scenario
from .run import simulate

# (scenario, overrides) whose runs reach every compiled kernel, each in a few seconds of sim
WARM_RUNS = (('hovering-ascent', {'reel_target_m': 2e3}),
             ('hovering-ascent', {'reel_target_m': 2e3, 'tether_model': 'lumped'}),
             ('hovering-ascent', {'reel_target_m': 2e3, 'tether_model': 'lumped',
                                  'lumped_integrator': 'implicit'}),
             ('hovering-ascent', {'reel_target_m': 2e3, 'tether_model': 'lumped',
                                  'lumped_integrator': 'radau'}),
             ('probe-release', {'reel_target_m': 2e3, 'release_length_m': 2e3}),
             ('probe-landing', {}),                # the whole run: its flight lands
             ('hovering-retrieval-controlled', {'reel_start_m': 2e3}))


def warm_up(runs=WARM_RUNS) -> None:
    """Run each of `runs` once (their results are not kept)."""
    for name, values in runs:
        simulate(scenario.load(name, values))


def main() -> int:
    start = time.perf_counter()
    lumped = [run for run in WARM_RUNS if run[1].get('tether_model') == 'lumped']
    others = [run for run in WARM_RUNS if run not in lumped]
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn')) as beside:
        compiled = beside.submit(warm_up, lumped)
        warm_up(others)
        compiled.result()
    print(f'phobos_elevator_ros kernels ready in {time.perf_counter() - start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
