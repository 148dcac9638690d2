"""Row 7: the lumped-mass tether (issue 12). The 35-day hovering ascent with the default
tether (target < 60 s), its cost against the number of elements (tether_max_element_m 500 km
down to 25 km), and the stiff, light limit on the full classical ascent against the rigid
model (too long for CI, where test_core_lumped_rigid_limit runs a 20 km climb)."""

import sys
import time
from pathlib import Path

import numpy as np

from phobos_elevator_ros.core import scenario as scenario_mod
from phobos_elevator_ros.core import simulation

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test'))
from lumped_helpers import rigid_and_lumped, stiff_light  # noqa: E402

TARGET_S = 60.0
ELEMENTS_M = (500e3, 250e3, 100e3, 50e3, 25e3)


def _run(sc):
    t0 = time.perf_counter()
    result = simulation.run(sc)
    return time.perf_counter() - t0, result


def row7(suite):
    """Adds row 7's lines and target to `suite` (a bench.suite.Suite)."""
    raw = {'hovering_ascent': {}, 'elements': {}, 'rigid_limit': {}}
    base = scenario_mod.load('hovering-ascent', {'tether_model': 'lumped'})
    _run(base.with_values(reel_target_m=2e3))       # loads the compiled kernels: untimed
    walls = []
    for _ in range(suite.args.reps):
        wall, result = _run(base)
        walls.append(wall)
    lumped = result.summary['lumped']
    wall = float(np.median(walls))
    raw['hovering_ascent'] = {'wall_s': walls, 'nfev': result.summary['solver']['rhs_evals'],
                              'steps': result.log.steps, 'summary': lumped}
    suite.add(7, 'hovering ascent 35 d, lumped default tether', 'core wall',
              {'wall s': wall, 'nfev': result.summary['solver']['rhs_evals'],
               'steps': result.log.steps, 'nodes': lumped['nodes_final'],
               'largest T N': lumped['largest_element_tension']['tension_N']})
    suite.target('lumped_hovering_ascent', '35-day hovering ascent, lumped default tether',
                 wall, TARGET_S, wall < TARGET_S, 's')
    first = None
    for length in ELEMENTS_M:
        wall, result = _run(base.with_values(tether_max_element_m=length))
        lumped = result.summary['lumped']
        entry = {'max_element_m': length, 'wall_s': wall, 'nodes': lumped['nodes_final'],
                 'nfev': result.summary['solver']['rhs_evals'], 'steps': result.log.steps,
                 'largest_tension_N': lumped['largest_element_tension']['tension_N'],
                 'final_theta2_rad': float(result.series['theta2_rad'][-1])}
        raw['elements'][str(length)] = entry
        first = first or entry
        suite.add(7, f'hovering ascent 35 d, elements <= {length / 1e3:.0f} km',
                  'cost vs elements',
                  {'nodes': entry['nodes'], 'wall s': wall, 'steps': entry['steps'],
                   'nfev': entry['nfev'], 'largest T N': entry['largest_tension_N'],
                   'th2 end rad': entry['final_theta2_rad']},
                  wall / first['wall_s'], 'wall / wall(500 km)')
    sc = stiff_light('classical-ascent', tether_axial_stiffness_N=1e7)
    t0 = time.perf_counter()
    rows, _ = rigid_and_lumped(sc, simulation.build_elevator(sc)[1].t_end, count=2000)
    wall = time.perf_counter() - t0
    angle = np.abs(rows[:, 5:7] - rows[:, 1:3]).max(axis=1)
    tension = np.abs(rows[:, 7:9] / rows[:, 3:5] - 1.0).max(axis=1)
    long = rows[:, 10] >= 100.0                        # segment 2 longer than 100 m
    raw['rigid_limit'] = {'wall_s': wall, 'samples': len(rows)}
    suite.add(7, 'classical ascent, EA 1e7 N, 1e-9 kg/m vs rigid', 'stiff light limit',
              {'wall s': wall, 'max dth rad (l2 >= 100 m)': angle[long].max(),
               'max dT rel (l2 >= 100 m)': tension[long].max(),
               'max dth rad (all)': angle.max(), 'max dT rel (all)': tension.max()})
    suite.raw['7'] = raw
