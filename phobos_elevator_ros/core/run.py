"""One scenario run of the core, whichever model it asks for: the one place that chooses.

A feedback reel law (`reel_law` other than three_phase) runs in `control.controlled_run` (rigid
or lumped tether), a lumped tether under the prescribed law in `lumped.simulation`, the rigid
tether under the prescribed law in `rigid.simulation`. Each returns a `SimulationResult`.
"""

from .control.controlled_run import run_controlled
from .lumped import simulation as lumped
from .rigid import simulation as rigid
from .rigid.simulation import SimulationResult
from .scenario import Scenario


def simulate(s: Scenario, progress=None, sample_times=None) -> SimulationResult:
    """Integrate the scenario; `progress(t, t_end)` is called after each phase segment.

    The time series is sampled at the telemetry instants, the phase boundaries and the end, or
    at `sample_times` when given (to compare with a recorded run).
    """
    if s.reel_law != 'three_phase':
        return run_controlled(s, progress, sample_times)
    if s.tether_model == 'lumped':
        return lumped.run(s, progress, sample_times)
    return rigid.run(s, progress, sample_times)
