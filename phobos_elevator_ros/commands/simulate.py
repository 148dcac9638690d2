"""`phobos-elevator simulate`: run a scenario through the core (no ROS) and write its outputs.

DIR receives summary.json, timeseries.csv (one header line; `numpy.genfromtxt(path,
delimiter=',', names=True)` or `pandas.read_csv(path)` loads it), for a lumped tether
tether_nodes.csv (every node at every sample, lumped_simulation.NODE_COLUMNS), for a release
probe_trajectory.csv (the flight in the rotating and the Mars-centred inertial frame), and the
PNG figures, written as `outputs.OutputFolder` says (DIR.partial, moved to DIR when complete).
summary.json also records what made it (`outputs.provenance`): the resolved `parameters`, the
`--set` `overrides`, `package_version` and `git_revision`.

Before the run, its size is estimated (`outputs.estimate`: every file above and the memory of
the run, from its samples, the chain's nodes and the probe's flight); above
`outputs.SIZE_LIMIT_BYTES` it is refused unless `--allow-large`.
"""

import json
from pathlib import Path
import sys

import numpy as np
from tqdm import tqdm

from . import add_scenario_arguments
from ..core import scenario
from ..core.rigid.simulation import COLUMNS, SimulationResult
from ..core.run import simulate
from ..outputs import (
    check_size,
    default_folder,
    OutputFolder,
    PROBE_COLUMNS,
    provenance,
    SIZE_LIMIT_BYTES,
)
from ..report import format_summary

FIG7_RELEASE_LENGTHS_M = (500e3, 1000e3, 1400e3)
# every file `write_files` can write (`--force` replaces or removes each of them)
OUTPUT_NAMES = ('summary.json', 'timeseries.csv', 'tether_nodes.csv', 'probe_trajectory.csv',
                'angles.png', 'tensions.png', 'lengths.png', 'tether_shape.png',
                'tether_tension.png', 'probe.png', 'probe_family.png')
# of the flight's table (core.probe.propagator.TABLE_COLUMNS), after the frames' columns
PROBE_TABLE_COLUMNS = PROBE_COLUMNS[PROBE_COLUMNS.index('altitude_m'):]


def write_files(result: SimulationResult, folder: Path) -> None:
    """Write summary.json, timeseries.csv, the figures and any probe files into `folder`."""
    from .. import plotting
    text = json.dumps(result.summary, indent=2, allow_nan=False)
    (folder / 'summary.json').write_text(text + '\n')
    table = np.column_stack([result.series[c] for c in COLUMNS])
    np.savetxt(folder / 'timeseries.csv', table, delimiter=',', header=','.join(COLUMNS),
               comments='', fmt='%.12g')
    if result.nodes:
        write_nodes(result.nodes, folder / 'tether_nodes.csv')
    plotting.write_figures(result, folder)
    if result.probe is not None:
        from ..core.probe.propagator import TABLE_COLUMNS
        fl = result.probe
        extra = fl.table[:, [TABLE_COLUMNS.index(c) for c in PROBE_TABLE_COLUMNS]]
        np.savetxt(folder / 'probe_trajectory.csv', np.column_stack((fl.t, fl.rotating,
                                                                     fl.inertial, extra)),
                   delimiter=',', header=','.join(PROBE_COLUMNS), comments='', fmt='%.12g')
        plotting.plot_probe_trajectories(
            probe_family(result), folder / 'probe_family.png', result.scenario.mars_radius_m,
            result.scenario.semi_major_axis_m, 'Probe trajectories by release length l2')


def write_nodes(nodes: dict, path: Path, rows: int = 65536) -> None:
    """tether_nodes.csv (lumped_simulation.NODE_COLUMNS), `rows` rows at a time."""
    from ..core.lumped.simulation import NODE_COLUMNS
    with path.open('w') as handle:
        handle.write(','.join(NODE_COLUMNS) + '\n')
        for k in range(0, len(nodes['t_s']), rows):
            np.savetxt(handle, np.column_stack([nodes[c][k:k + rows] for c in NODE_COLUMNS]),
                       delimiter=',', fmt='%.12g')


def probe_family(result: SimulationResult) -> list:
    """Return the run's probe with rest releases at a few other lengths (paper Fig. 7)."""
    from ..core.environment.orbit import MarsPhobosOrbit
    from ..core.probe.propagator import propagate, rest_release_state
    from ..core.rigid.simulation import probe_options
    s = result.scenario
    orbit = MarsPhobosOrbit(s.gm_mars_m3ps2, s.gm_phobos_m3ps2, s.semi_major_axis_m, 0.0)
    flights = []
    for length in FIG7_RELEASE_LENGTHS_M:
        z0 = rest_release_state(orbit, 0.0, s.anchor_radius_m, s.l1_m + length)
        flights.append((f'l2 = {length / 1e3:.0f} km', propagate(orbit, z0, probe_options(s))))
    flights.append((f'l2 = {s.release_length_m / 1e3:.0f} km (this run)', result.probe))
    return flights


def handle(args) -> int:
    overrides = dict(scenario.parse_override(item) for item in args.set)
    sc = scenario.load(args.scenario, overrides)
    if not args.allow_large:
        check_size(sc)
    out = args.out or default_folder(sc.scenario)
    with OutputFolder(out, OUTPUT_NAMES, args.force) as folder:
        with tqdm(total=100.0, delay=2.0, file=sys.stderr, disable=None,
                  bar_format='{l_bar}{bar}| sim time {n:.0f}% [{elapsed}<{remaining}]') as bar:
            def progress(t, t_end):
                bar.update(100.0 * min(1.0, t / t_end) - bar.n)
            result = simulate(sc, progress)
        result.summary.update(provenance(sc.as_parameters(), overrides))
        write_files(result, folder.work)
    print(format_summary(result.summary))
    print(f'outputs in {out}')
    return 0


def register(parser) -> None:
    parser.description = (
        'Run a built-in scenario or a scenario file through the core and write summary.json, '
        'timeseries.csv and PNG figures to --out.')
    add_scenario_arguments(parser)
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='output folder (default runs/<scenario>-<UTC time>-<random suffix>)')
    parser.add_argument('--force', action='store_true',
                        help='write into an existing, non-empty --out: replace the files this '
                             'command writes, keep every other file')
    parser.add_argument('--allow-large', action='store_true',
                        help='run even if the estimated files plus memory exceed '
                             f'{SIZE_LIMIT_BYTES / 1024 ** 3:g} GiB')
    parser.set_defaults(func=handle)
