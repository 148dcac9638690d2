"""One scenario run of the core: the one place that picks the tether model, and the runs.

`build_plant` makes the scenario's plant (`core.plant.Plant`): the rigid tether or the lumped
chain (`tether_model`). `simulate` drives it under the scenario's reel law: the prescribed
three-phase law here (`run_prescribed`), a feedback law period by period in
`control.controlled_run`. Each returns a `SimulationResult`.
"""

import time

from .control.controlled_run import run_controlled
from .control.reel_law import SampledLengthLaw
from .lumped.plant import LumpedPlant
from .plant import Plant
from .rigid.plant import RigidPlant
from .rigid.simulation import build_elevator, fly_probe, schedule, SimulationResult
from .scenario import Scenario


def build_plant(s: Scenario, reeled_law=None, defer_signals: bool = False) -> Plant:
    """Return the tether model of `s` at its start, the reeled segment on `reeled_law`.

    By default the reeled length held at `reel_start_m` (what a feedback law and the graph start
    from). `defer_signals` holds SIGINT/SIGTERM back while the chain's compiled loop runs (for a
    command's own process, not a ROS node's; the rigid model's advance is one compiled call).
    """
    if reeled_law is None:
        reeled_law = SampledLengthLaw((0.0,), (s.reel_start_m,), (0.0,), (0.0,))
    if s.tether_model == 'lumped':
        return LumpedPlant(s, reeled_law, defer_signals)
    return RigidPlant(s, reeled_law)


def run_prescribed(s: Scenario, progress=None, sample_times=None) -> SimulationResult:
    """Integrate the scenario under its prescribed three-phase reel law, then fly the probe.

    Across the law's phase boundaries and `schedule`'s marks, `progress(t, t_end)` after each;
    the end-mass is released at `release_length_m` if it is set.
    """
    wall0 = time.perf_counter()
    law = build_elevator(s)[1]
    t_end, release_t, marks, samples = schedule(s, law, sample_times)
    plant = build_plant(s, law, defer_signals=True)
    if progress is not None:
        plant.watch(lambda t: progress(t, t_end))
    for mark in marks:
        if not plant.advance(mark, samples):
            break
        if progress is not None:
            progress(plant.t, t_end)
    end = plant.end()
    if end is not None:
        return plant.result(end[0], wall0)
    if release_t is not None:
        return plant.result('released', wall0, *fly_probe(s, s.orbit, plant.end_mass_state()))
    return plant.result('completed', wall0)


def simulate(s: Scenario, progress=None, sample_times=None) -> SimulationResult:
    """Integrate the scenario; `progress(t, t_end)` is called after each phase segment.

    The time series is sampled at the telemetry instants, the phase boundaries and the end, or
    at `sample_times` when given (to compare with a recorded run).
    """
    if s.reel_law == 'three_phase':
        return run_prescribed(s, progress, sample_times)
    wall0 = time.perf_counter()
    return run_controlled(build_plant(s, defer_signals=True), progress, sample_times, wall0)
