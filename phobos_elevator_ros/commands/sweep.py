"""`phobos-elevator sweep`: the core run over a grid of parameter values, in parallel.

`--vary name=start:stop:count` (repeatable) gives `count` values from start to stop inclusive;
every combination of them (the cartesian product) is one run of `simulation.run`, validated as
`--set` is. DIR receives sweep.csv (one row per combination, in their order), sweep.json (the
scenario's parameters, the --set overrides, the varied values, package version and git revision)
and sweep.png, written as `outputs.OutputFolder` says. At most `sweep.MAX_RUNS` combinations.
A combination that is refused or whose run fails is a row with its message in `error`; the
command still exits 0. Unknown or malformed `--vary` / `--set` specs exit 2. The logic lives in
`phobos_elevator_ros.sweep`.
"""

from pathlib import Path
import sys

from tqdm import tqdm

from . import add_scenario_arguments
from .. import sweep
from ..core import scenario
from ..core.errors import ConfigurationError
from ..outputs import default_folder, OutputFolder


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 1 <= value <= sweep.MAX_WORKERS:
        raise ConfigurationError('--workers', text,
                                 f'must be a whole number in [1, {sweep.MAX_WORKERS}]')
    return value


def _whole(text, option: str) -> int | None:
    try:
        return None if text is None else int(text)
    except ValueError:
        raise ConfigurationError(option, text, 'must be a whole number') from None


def handle(args) -> int:
    varied = [sweep.parse_vary(item) for item in args.vary]
    samples = [sweep.parse_sample(item) for item in args.sample]
    if not varied and not samples:
        raise ConfigurationError('--vary', None, 'give at least one name=start:stop:count (or '
                                 '--sample)')
    fixed = dict(scenario.parse_override(item) for item in args.set)
    workers = None if args.workers is None else _workers(args.workers)
    parameters = sweep.scenario_parameters(args.scenario)
    sweep.check_fixed(fixed, varied + [sweep.Vary(d.name, ()) for d in samples])
    runs, seed = _whole(args.runs, '--runs'), _whole(args.seed, '--seed')
    seed = sweep.check_sampling(varied, samples, runs, seed)
    total = sweep.check_run_count(varied) * (runs if samples else 1)
    name = sweep.scenario_name(parameters, fixed, Path(args.scenario).stem)
    out = args.out or default_folder(f'sweep-{name}')
    with OutputFolder(out, sweep.OUTPUT_NAMES, args.force) as folder:
        with tqdm(total=total, file=sys.stderr, disable=None, unit='run', desc='sweep') as bar:
            def progress(done, total, row):
                bar.update(done - bar.n)
                if row['error']:
                    bar.set_postfix_str('failures in sweep.csv', refresh=False)
            result = sweep.run_sweep(args.scenario, fixed, varied, workers=workers,
                                     scheduler=args.scheduler, progress=progress,
                                     samples=samples, runs=runs, seed=seed)
        sweep.write_files(result, folder.work)
    print(sweep.format_table(result))
    print(f'outputs in {out}')
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        'sweep', help='run a scenario over a grid of parameter values, in parallel',
        description='Run the core for every combination of the --vary values (local processes '
                    'or a Dask cluster) and write sweep.csv and sweep.png to --out. A refused '
                    'or failed combination is a row with its error; the exit status is still 0.')
    add_scenario_arguments(parser, 'override a scenario parameter for every run (repeatable)')
    parser.add_argument('--vary', action='append', default=[], metavar='NAME=START:STOP:COUNT',
                        help='vary a numeric parameter over COUNT values from START to STOP '
                             'inclusive (repeatable: all combinations are run)')
    parser.add_argument('--sample', action='append', default=[],
                        metavar='NAME=normal:MEAN:SD|NAME=uniform:LOW:HIGH',
                        help='draw a numeric parameter at random for each of --runs runs '
                             '(repeatable; with --vary, every combination runs them all)')
    parser.add_argument('--runs', default='100', metavar='N',
                        help='runs of the --sample draws (default 100)')
    parser.add_argument('--seed', default=None, metavar='S',
                        help='seed of the draws (default: a fresh one, recorded in sweep.json); '
                             'the same seed gives the same draws and rows')
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='output folder (default runs/sweep-<scenario>-<UTC time>-<random '
                             'suffix>)')
    parser.add_argument('--force', action='store_true',
                        help='write into an existing, non-empty --out: replace the files this '
                             'command writes, keep every other file')
    parser.add_argument('--workers', default=None, metavar='N',
                        help='local worker processes (default: the number of CPUs); '
                             'ignored with --scheduler')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run on an existing Dask distributed cluster, e.g. '
                             'tcp://127.0.0.1:8786, instead of local processes')
    parser.set_defaults(func=handle)
