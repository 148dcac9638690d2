"""`phobos-elevator simulate`: run a scenario through the core (no ROS) and write its outputs.

DIR receives summary.json, timeseries.csv (one header line; `numpy.genfromtxt(path,
delimiter=',', names=True)` or `pandas.read_csv(path)` loads it), for a lumped tether
tether_nodes.csv (every node at every sample, lumped_simulation.NODE_COLUMNS), for a release
probe_trajectory.csv (the flight in the rotating and the Mars-centred inertial frame), and the
PNG figures. The
files are written into DIR.partial and moved to DIR only when all are complete.
"""

from datetime import datetime, timezone
import json
from pathlib import Path
import shutil
import sys

import numpy as np
from tqdm import tqdm

from . import add_scenario_arguments
from ..core import scenario
from ..core.simulation import COLUMNS, SimulationResult, run

FIG7_RELEASE_LENGTHS_M = (500e3, 1000e3, 1400e3)
# the probe's flight: time since release, rotating barycentric frame, Mars-centred inertial axes
PROBE_COLUMNS = ('t_s', 'x_rot_m', 'y_rot_m', 'vx_rot_mps', 'vy_rot_mps',
                 'x_mars_inertial_m', 'y_mars_inertial_m', 'vx_mars_inertial_mps',
                 'vy_mars_inertial_mps')


def prepare_output(out: Path | None, name: str, force: bool = False) -> Path:
    """The output folder: refused if it exists with files in it (unless `force`) or cannot be
    written; the default is runs/<scenario>-<UTC time>."""
    from ..core.errors import ConfigurationError
    if out is None:
        stamp = datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%SZ')
        out = Path('runs') / f'{name}-{stamp}'
    if out.exists() and any(out.iterdir()) and not force:
        raise ConfigurationError('--out', str(out), 'exists and is not empty (use --force)')
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = parent / f'.{out.name}.write-test'
        probe.write_text('')
        probe.unlink()
    except OSError as exc:
        raise ConfigurationError('--out', str(out), f'cannot be written: {exc.strerror}') from None
    return out


def write_outputs(result: SimulationResult, out: Path) -> Path:
    """Write summary.json, timeseries.csv and the figures into `out` (atomically)."""
    from .. import plotting
    partial = out.with_name(out.name + '.partial')
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    text = json.dumps(result.summary, indent=2, allow_nan=False)
    (partial / 'summary.json').write_text(text + '\n')
    table = np.column_stack([result.series[c] for c in COLUMNS])
    np.savetxt(partial / 'timeseries.csv', table, delimiter=',', header=','.join(COLUMNS),
               comments='', fmt='%.12g')
    if result.nodes:
        from ..core.lumped_simulation import NODE_COLUMNS
        np.savetxt(partial / 'tether_nodes.csv',
                   np.column_stack([result.nodes[c] for c in NODE_COLUMNS]), delimiter=',',
                   header=','.join(NODE_COLUMNS), comments='', fmt='%.12g')
    plotting.write_figures(result, partial)
    if result.probe is not None:
        fl = result.probe
        np.savetxt(partial / 'probe_trajectory.csv', np.column_stack((fl.t, fl.rotating,
                                                                      fl.inertial)),
                   delimiter=',', header=','.join(PROBE_COLUMNS), comments='', fmt='%.12g')
        plotting.plot_probe_trajectories(
            probe_family(result), partial / 'probe_family.png', result.scenario.mars_radius_m,
            result.scenario.semi_major_axis_m, 'Probe trajectories by release length l2')
    if out.exists():
        shutil.rmtree(out)
    partial.rename(out)
    return out


def probe_family(result: SimulationResult) -> list:
    """The run's probe with rest releases at a few other lengths (paper Fig. 7)."""
    from ..core.orbit import MarsPhobosOrbit
    from ..core.probe_propagator import propagate, rest_release_state
    from ..core.simulation import probe_options
    s = result.scenario
    orbit = MarsPhobosOrbit(s.gm_mars_m3ps2, s.gm_phobos_m3ps2, s.semi_major_axis_m, 0.0)
    flights = []
    for length in FIG7_RELEASE_LENGTHS_M:
        z0 = rest_release_state(orbit, 0.0, s.anchor_radius_m, s.l1_m + length)
        flights.append((f'l2 = {length / 1e3:.0f} km', propagate(orbit, z0, probe_options(s))))
    flights.append((f'l2 = {s.release_length_m / 1e3:.0f} km (this run)', result.probe))
    return flights


def format_summary(summary: dict) -> str:
    """A few human lines of the summary."""
    term = summary['termination']
    lines = [
        f"scenario {summary['scenario']} ({summary['configuration']}): {term['reason']} at "
        f"t = {term['t_s']:.1f} s ({term['t_s'] / 86400.0:.2f} d), "
        f"l1 = {term['l1_m'] / 1e3:.3f} km, l2 = {term['l2_m'] / 1e3:.3f} km",
        f"  theta1 [{summary['theta1_rad']['min']:+.4f}, {summary['theta1_rad']['max']:+.4f}] "
        f"rad, theta2 [{summary['theta2_rad']['min']:+.4f}, {summary['theta2_rad']['max']:+.4f}]"
        ' rad',
        f"  T1 [{summary['tension1_N']['min']:.4f}, {summary['tension1_N']['max']:.4f}] N, "
        f"T2 [{summary['tension2_N']['min']:.4f}, {summary['tension2_N']['max']:.4f}] N, "
        f"slack events {summary['slack_events']}",
        f"  L1 lies {summary['l1_point_above_anchor_m']:.1f} m above the anchor",
    ]
    if summary['adiabatic']:
        a = summary['adiabatic']
        lines.append(f"  theta2 envelope vs A(l) (eq. 71): largest relative difference "
                     f"{a['max_relative_difference']:.3g}, median "
                     f"{a['median_relative_difference']:.3g} over {a['cycles']} half-cycles")
    if summary['probe']:
        p = summary['probe']
        line = (f"  probe: {p['outcome']} after {p['time_of_flight_s']:.0f} s, periapsis "
                f"altitude {p['periapsis_altitude_km']:.1f} km")
        if 'shortest_release_to_surface_km' in p:
            line += (f"; shortest release to the surface {p['shortest_release_to_surface_km']:.1f}"
                     f" km, to the entry interface "
                     f"{p['shortest_release_to_entry_interface_km']:.1f} km")
        lines.append(line)
    solver = summary['solver']
    lines.append(f"  solver {solver['method']} rtol {solver['rtol']:g}: {solver['rhs_evals']} "
                 f"right-hand-side evaluations, {solver['wall_s']:.2f} s wall")
    return '\n'.join(lines)


def handle(args) -> int:
    overrides = dict(scenario.parse_override(item) for item in args.set)
    sc = scenario.load(args.scenario, overrides)
    out = prepare_output(args.out, sc.scenario, args.force)
    with tqdm(total=100.0, delay=2.0, file=sys.stderr, disable=None,
              bar_format='{l_bar}{bar}| sim time {n:.0f}% [{elapsed}<{remaining}]') as bar:
        def progress(t, t_end):
            bar.update(100.0 * min(1.0, t / t_end) - bar.n)
        result = run(sc, progress)
    write_outputs(result, out)
    print(format_summary(result.summary))
    print(f'outputs in {out}')
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        'simulate', help='run a scenario through the physics core (no ROS)',
        description='Run a built-in scenario or a scenario file through the core and write '
                    'summary.json, timeseries.csv and PNG figures to --out.')
    add_scenario_arguments(parser)
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='output folder (default runs/<scenario>-<UTC time>)')
    parser.add_argument('--force', action='store_true',
                        help='replace the files of an existing, non-empty --out')
    parser.set_defaults(func=handle)
