"""`phobos-elevator sweep`: the core run over a grid of parameter values, in parallel.

`--vary name=start:stop:count` (repeatable) gives `count` values from start to stop inclusive;
every combination of them (the cartesian product) is one run of `core.run.simulate`, validated as
`--set` is. DIR receives sweep.csv (one row per combination, in their order), sweep.json (the
scenario's parameters, the --set overrides, the varied values, package version and git revision)
and sweep.png, written as `outputs.OutputFolder` says. At most `sweep.MAX_RUNS` combinations.
A combination that is refused or whose run fails is a row with its message in `error`; the
command still exits 0. A run whose estimated memory exceeds its share of
`outputs.SIZE_LIMIT_BYTES` (the limit over the workers running at once) is refused so, unless
`--allow-large`. Unknown or malformed `--vary` / `--set` specs exit 2. The logic lives in
`phobos_elevator_ros.parameter_sweep`, with how a sweep stops: SIGINT/SIGTERM end it (no worker
left, no DIR.partial, exit 130/143); on a Dask cluster (`--scheduler`) a lost worker's runs go to
another worker, and while there is none a line says so; after `--worker-timeout` seconds
(default 60) without any worker the runs not done are error rows (none done and no worker ever
seen: refused, one line, exit 2).
"""

from pathlib import Path
import sys

from tqdm import tqdm

from . import add_scenario_arguments, bounded
from .. import parameter_sweep
from ..core import scenario
from ..core.errors import ConfigurationError
from ..outputs import default_folder, OutputFolder, SIZE_LIMIT_BYTES


def handle(args) -> int:
    varied = [parameter_sweep.parse_vary(item) for item in args.vary]
    samples = [parameter_sweep.parse_sample(item) for item in args.sample]
    if not varied and not samples:
        raise ConfigurationError('--vary', None, 'give at least one name=start:stop:count (or '
                                 '--sample)')
    fixed = dict(scenario.parse_override(item) for item in args.set)
    parameters = parameter_sweep.scenario_parameters(args.scenario)
    parameter_sweep.check_fixed(fixed,
                                varied + [parameter_sweep.Vary(d.name, ()) for d in samples])
    runs, seed = args.runs, args.seed
    seed = parameter_sweep.check_sampling(varied, samples, runs, seed)
    total = parameter_sweep.check_run_count(varied) * (runs if samples else 1)
    name = parameter_sweep.scenario_name(parameters, fixed, Path(args.scenario).stem)
    out = args.out or default_folder(f'sweep-{name}')
    with OutputFolder(out, parameter_sweep.OUTPUT_NAMES, args.force) as folder:
        with tqdm(total=total, file=sys.stderr, disable=None, unit='run', desc='sweep') as bar:
            def progress(done, total, row):
                bar.update(done - bar.n)
                if row['error']:
                    bar.set_postfix_str('failures in sweep.csv', refresh=False)
            result = parameter_sweep.run_sweep(
                args.scenario, fixed, varied, workers=args.workers, scheduler=args.scheduler,
                progress=progress, worker_timeout=args.worker_timeout,
                notify=lambda text: bar.write(text, file=sys.stderr),
                size_limit=None if args.allow_large else SIZE_LIMIT_BYTES,
                samples=samples, runs=runs, seed=seed)
        parameter_sweep.write_files(result, folder.work)
    print(parameter_sweep.format_table(result))
    print(f'outputs in {out}')
    return 0


def register(parser) -> None:
    parser.description = (
        'Run the core for every combination of the --vary values (local processes or a Dask '
        'cluster) and write sweep.csv and sweep.png to --out. A refused or failed combination is '
        'a row with its error; the exit status is still 0.')
    add_scenario_arguments(parser, 'override a scenario parameter for every run (repeatable)')
    parser.add_argument('--vary', action='append', default=[], metavar='NAME=START:STOP:COUNT',
                        help='vary a numeric parameter over COUNT values from START to STOP '
                             'inclusive (repeatable: all combinations are run)')
    parser.add_argument('--sample', action='append', default=[],
                        metavar='NAME=normal:MEAN:SD|NAME=uniform:LOW:HIGH',
                        help='draw a numeric parameter at random for each of --runs runs '
                             '(repeatable; with --vary, every combination runs them all)')
    parser.add_argument('--runs', type=bounded(int, 1, parameter_sweep.MAX_RUNS), default=100,
                        metavar='N', help='runs of the --sample draws, in [1, '
                                          f'{parameter_sweep.MAX_RUNS}] (default 100)')
    parser.add_argument('--seed', type=bounded(int, 0, 2 ** 63 - 1), default=None, metavar='S',
                        help='seed of the draws (default: a fresh one, recorded in sweep.json); '
                             'the same seed gives the same draws and rows')
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='output folder (default runs/sweep-<scenario>-<UTC time>-<random '
                             'suffix>)')
    parser.add_argument('--force', action='store_true',
                        help='write into an existing, non-empty --out: replace the files this '
                             'command writes, keep every other file')
    parser.add_argument('--workers', type=bounded(int, 1, parameter_sweep.MAX_WORKERS),
                        default=None, metavar='N',
                        help=f'local worker processes, 1 to {parameter_sweep.MAX_WORKERS} '
                             '(default: the number of CPUs); ignored with --scheduler')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run on an existing Dask distributed cluster, e.g. '
                             'tcp://127.0.0.1:8786, instead of local processes')
    parser.add_argument('--worker-timeout', type=bounded(float, 0.0, 86400.0, True),
                        default=parameter_sweep.WORKER_TIMEOUT_S, metavar='S',
                        help='with --scheduler: seconds the cluster may have no worker before '
                             'the runs not done become error rows, in (0, 86400] (default '
                             f'{parameter_sweep.WORKER_TIMEOUT_S:g})')
    parser.add_argument('--allow-large', action='store_true',
                        help='run every combination even if the estimated memory of the runs '
                             f'at once exceeds {SIZE_LIMIT_BYTES / 1024 ** 3:g} GiB (refused '
                             'runs are rows with their error otherwise)')
    parser.set_defaults(func=handle)
