"""`python -m phobos_elevator_ros.core.warm_up`: compile every kernel family into Numba's cache.

Short runs of the rigid and the lumped model, the probe's flight in vacuum and through the
atmosphere, and a feedback law, so that no later process (a node starting a graph, a test, a
timed run) compiles them itself. `make install` runs it after installing; a later change of a
kernel's source is compiled again on first use (`kernel_cache`).
"""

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


def warm_up() -> None:
    """Run each of WARM_RUNS once (their results are not kept)."""
    for name, values in WARM_RUNS:
        simulate(scenario.load(name, values))


def main() -> int:
    start = time.perf_counter()
    warm_up()
    print(f'phobos_elevator_ros kernels ready in {time.perf_counter() - start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
