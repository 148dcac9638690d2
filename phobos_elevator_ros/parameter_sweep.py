"""Parameter sweeps: the core run for every combination of some varied parameters, in parallel.

Usable without the CLI::

    from phobos_elevator_ros import parameter_sweep
    varied = [parameter_sweep.parse_vary('release_length_m=1.3e6:1.5e6:3')]
    result = parameter_sweep.run_sweep('probe-release', {'reel_target_m': 1.5e6}, varied,
                                       workers=2)
    parameter_sweep.write_outputs(result, Path('out'))    # sweep.csv, sweep.json and sweep.png

Each combination (the cartesian product of the varied values, in the order of `itertools.product`,
the last parameter varying fastest) becomes one task for `run_case`, a module-level function so
that local worker processes and Dask workers can import it. A task validates its parameters as
`scenario.load(name, overrides)` does (the scenario file is read once, here, and its parameters
travel with the task, so remote workers need the package but not the file) and runs
`simulate`. A combination that is refused or whose run raises is a row with its message in
`error`, not a failed sweep. Rows come back in the order of the combinations. A run whose memory
(`outputs.estimate`) exceeds its share of `size_limit` (the limit over the local workers running
at once; on Dask the limit per run) is refused so, unless `size_limit` is None (--allow-large).

Execution: local processes (`concurrent.futures.ProcessPoolExecutor`, one task per combination,
collected with `as_completed`), or an existing Dask distributed cluster (`distributed.Client`,
`client.map`, collected with `distributed.wait`) when `scheduler` is given.

Stopping: the local workers ignore SIGINT (a Ctrl-C reaches the whole process group) and leave
the answer to the sweep's process; when `run_sweep` is left by an exception (KeyboardInterrupt,
the CLI's SIGTERM) it cancels the runs not started, terminates the workers and reaps them, at
most STOP_S seconds, then kills what is left: no worker outlives the sweep. On a Dask cluster
the scheduler resubmits the runs of a lost worker to another one (a run that loses
`distributed.scheduler.allowed-failures` workers is an error row, KilledWorker); while the
cluster has no worker at all, a message says so, and after `worker_timeout` seconds without one
the runs not done become error rows (none done yet, and no worker ever seen: ConfigurationError).
"""

from concurrent.futures import as_completed, ProcessPoolExecutor
import csv
from dataclasses import dataclass, field, replace
import itertools
import json
import math
import os
from pathlib import Path
import signal
import sys
import time

import numpy as np

from .core import scenario as scenario_mod
from .core.errors import ConfigurationError, ElevatorError
from .core.run import simulate
from .outputs import check_size, OutputFolder, provenance, SIZE_LIMIT_BYTES

# The summary's key figures, after the varied parameters, in this order.
SUMMARY_COLUMNS = ('termination_reason', 't_end_s', 'tension1_N_max', 'tension2_N_max',
                   'theta1_rad_min', 'theta1_rad_max', 'theta2_rad_min', 'theta2_rad_max',
                   'slack_events', 'probe_outcome', 'periapsis_altitude_km', 'time_of_flight_s',
                   'tension2_N_min', 'arrival_s', 'max_abs_swing_rad', 'final_amplitude_rad',
                   'entry_t_s', 'entry_speed_mps', 'entry_flight_path_angle_deg',
                   'entry_longitude_deg', 'impact_t_s', 'impact_speed_mps',
                   'impact_longitude_deg', 'impact_downrange_km', 'peak_deceleration_g',
                   'peak_heat_flux_W_per_m2', 'heat_load_J_per_m2')
# the probe's descent among them (core.probe.propagator.flat_descent's keys)
DESCENT_COLUMNS = SUMMARY_COLUMNS[SUMMARY_COLUMNS.index('entry_t_s'):]
QUANTILES = (0.05, 0.5, 0.95)
# a feedback run meets issue 13's retrieval targets with these bounds (rad) and no slack
CONTROL_TARGETS = {'max_abs_swing_rad': 0.15, 'final_amplitude_rad': 0.05}
TAIL_COLUMNS = ('wall_s', 'error')
PROBE_OUTCOMES = ('orbit', 'entry_interface', 'mars_impact', 'phobos_impact', 'time_limit')
MAX_RUNS = 100_000        # combinations of one sweep
MAX_WORKERS = 256         # local worker processes (each loads the compiled core)
OUTPUT_NAMES = ('sweep.csv', 'sweep.json', 'sweep.png')
WORKER_TIMEOUT_S = 60.0   # default wait for a Dask worker while the cluster has none
STOP_S = 5.0              # a terminated local worker is killed after this long
_POLL_S = 1.0             # how often a Dask sweep looks at the cluster's workers
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}
_OUTCOME_STYLE = {'orbit': ('tab:blue', 'o'), 'entry_interface': ('tab:orange', 's'),
                  'mars_impact': ('tab:red', 'v'), 'phobos_impact': ('tab:gray', 'x'),
                  'time_limit': ('tab:purple', 'D')}


@dataclass(frozen=True)
class Vary:
    """One varied parameter: its name and its values (linspace, both ends included)."""

    name: str
    values: tuple


@dataclass
class SweepResult:
    scenario: str                 # the scenario's name (its `scenario` parameter)
    varied: list                  # [Vary]
    rows: list                    # one dict per combination, keys = columns(varied)
    wall_s: float                 # wall time of the whole sweep
    workers: str                  # 'N local processes' or the scheduler address
    parameters: dict = field(default_factory=dict)   # file parameters + fixed overrides
    overrides: dict = field(default_factory=dict)    # the fixed overrides (--set)
    samples: list = field(default_factory=list)      # [Sample] drawn (--sample)
    seed: int | None = None                          # of the draws (--seed)

    @property
    def failed(self) -> list:
        return [row for row in self.rows if row['error']]


def columns(varied, samples=()) -> list[str]:
    return ([v.name for v in varied] + [d.name for d in samples] + list(SUMMARY_COLUMNS)
            + list(TAIL_COLUMNS))


def numeric_parameters() -> list[str]:
    return [spec.name for spec in scenario_mod.PARAMETERS if spec.kind is float]


def parse_vary(text: str) -> Vary:
    """`name=start:stop:count` -> Vary; `count` values from start to stop inclusive.

    Raises ConfigurationError('--vary', text, ...) for an unknown or non-numeric parameter, a
    spec that is not three numbers, a count outside [1, MAX_RUNS], or a count of 1 with
    start != stop.
    Whether a value is in range is checked per combination, like `--set`.
    """
    name, sep, spec = text.partition('=')
    name = name.strip()
    if not sep or not name:
        raise ConfigurationError('--vary', text, 'must look like name=start:stop:count')
    if name not in scenario_mod.SPECS:
        raise ConfigurationError('--vary', text, f'unknown parameter {name}; numeric '
                                 'parameters: ' + ', '.join(numeric_parameters()))
    if scenario_mod.SPECS[name].kind is not float:
        raise ConfigurationError('--vary', text, f'{name} is not numeric; numeric parameters: '
                                 + ', '.join(numeric_parameters()))
    parts = spec.split(':')
    if len(parts) != 3:
        raise ConfigurationError('--vary', text, 'must look like name=start:stop:count')
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigurationError('--vary', text, 'start and stop must be numbers') from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ConfigurationError('--vary', text, 'start and stop must be finite')
    try:
        count = int(parts[2])
    except ValueError:
        count = None
    if count is None or not 1 <= count <= MAX_RUNS:
        raise ConfigurationError('--vary', text, f'count must be a whole number in [1, {MAX_RUNS}]'
                                 ' (a sweep runs at most that many combinations)')
    if count == 1 and start != stop:
        raise ConfigurationError('--vary', text, 'count 1 needs start == stop')
    return Vary(name, tuple(float(v) for v in np.linspace(start, stop, count)))


def check_run_count(varied) -> int:
    """Return the number of combinations, from the counts; refused above MAX_RUNS."""
    total = math.prod(len(v.values) for v in varied)
    if total > MAX_RUNS:
        counts = ' x '.join(f'{v.name} {len(v.values)}' for v in varied)
        raise ConfigurationError('--vary', counts, f'{total} combinations; a sweep runs at most '
                                 f'{MAX_RUNS}')
    return total


def combinations(varied) -> list[dict]:
    """Return the cartesian product of the varied values, as override mappings."""
    names = [v.name for v in varied]
    return [dict(zip(names, values)) for values in itertools.product(*(v.values for v in varied))]


def summary_row(summary: dict) -> dict:
    """Return a run's key summary figures as SUMMARY_COLUMNS (the probe's None if no probe)."""
    probe = summary.get('probe') or {}
    control = summary.get('reel_control') or {}
    return {
        'termination_reason': summary['termination']['reason'],
        't_end_s': summary['t_end_s'],
        'tension1_N_max': summary['tension1_N']['max'],
        'tension2_N_max': summary['tension2_N']['max'],
        'theta1_rad_min': summary['theta1_rad']['min'],
        'theta1_rad_max': summary['theta1_rad']['max'],
        'theta2_rad_min': summary['theta2_rad']['min'],
        'theta2_rad_max': summary['theta2_rad']['max'],
        'slack_events': summary['slack_events'],
        'probe_outcome': probe.get('outcome'),
        'periapsis_altitude_km': probe.get('periapsis_altitude_km'),
        'time_of_flight_s': probe.get('time_of_flight_s'),
        'tension2_N_min': summary['tension2_N']['min'],
        'arrival_s': control.get('arrival_s'),
        'max_abs_swing_rad': control.get('max_abs_theta_rad'),
        'final_amplitude_rad': control.get('final_amplitude_rad'),
        **descent_row(probe),
    }


def descent_row(probe: dict) -> dict:
    """DESCENT_COLUMNS of a probe summary (None without a probe or where it did not happen)."""
    from .core.probe.propagator import flat_descent
    flat = flat_descent(probe) if probe else {}
    return {name: flat.get(name) for name in DESCENT_COLUMNS}


def run_case(task) -> dict:
    """One combination: task = (index, parameters, overrides, budget) -> {'index', 'row'}.

    `parameters` are the scenario file's, `overrides` the fixed --set values and this
    combination's; validated together as `scenario.load` does. `budget` (None: any size) is
    (bytes, ' per run (...)') the run's memory may take. Never raises: a refusal or a failed run
    gives a row with `error` set.
    """
    index, parameters, overrides, budget = task
    wall0 = time.perf_counter()
    row = dict.fromkeys(SUMMARY_COLUMNS)
    error = ''
    try:
        sc = scenario_mod.from_parameters({**parameters, **overrides})
        if budget is not None:
            check_size(sc, budget[0], files=False, per=budget[1])
        row.update(summary_row(simulate(sc).summary))
    except ElevatorError as exc:
        error = str(exc)
    except Exception as exc:        # noqa: BLE001 - any failure of one run is that row's
        error = f'{type(exc).__name__}: {exc}'
    row['wall_s'] = time.perf_counter() - wall0
    row['error'] = error
    return {'index': index, 'row': row}


_WORKER_BASE = {}


def _start_worker(base: dict, budget) -> None:
    """Pool initializer: what every task of the sweep shares, sent once per worker.

    Signals are the sweep process's to answer: SIGINT is ignored, SIGTERM (`_stop_workers`)
    ends the worker at once. The worker was forked with both blocked (`run_sweep`), so that none
    reaches it before this: a pending SIGINT is dropped, a pending SIGTERM ends it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    _WORKER_BASE.clear()
    _WORKER_BASE.update(base=base, budget=budget)


def _run_batch(batch) -> list:
    """`run_case` of each (index, overrides) in a worker, with the shared parameters."""
    base, budget = _WORKER_BASE['base'], _WORKER_BASE['budget']
    return [run_case((index, base, overrides, budget)) for index, overrides in batch]


def _budget(size_limit, workers: int | None):
    """(bytes, how they were shared) of one run: the limit over the runs at once."""
    if size_limit is None:
        return None
    gib = f'{size_limit / 1024 ** 3:.3g} GiB'
    if workers is None:
        return size_limit, f' per run of a Dask worker ({gib} each)'
    return size_limit // workers, (f' per run ({gib} over {workers} worker'
                                   f'{"s" if workers > 1 else ""} at once)')


def scenario_parameters(name_or_path: str) -> dict:
    """Return the parameters of a built-in scenario or scenario file (else ConfigurationError)."""
    return scenario_mod.read_parameters(name_or_path)


def check_fixed(fixed: dict, varied) -> dict:
    """Each --set value checked on its own (names, types, ranges).

    A parameter cannot be both set and varied, nor varied twice.
    """
    names = [v.name for v in varied]
    for name in names:
        if names.count(name) > 1:
            raise ConfigurationError('--vary', name, 'is varied more than once')
        if name in fixed:
            raise ConfigurationError('--set', f'{name}={fixed[name]}', 'is also varied')
    return {name: scenario_mod.validate_value(name, value) for name, value in fixed.items()}


def scenario_name(parameters: dict, fixed: dict, default: str) -> str:
    name = {**parameters, **fixed}.get('scenario', default)
    return name if isinstance(name, str) and name else default


def _merge_row(combo: dict, row: dict) -> dict:
    return {**combo, **row}


def _error_row(message: str) -> dict:
    row = dict.fromkeys(SUMMARY_COLUMNS)
    row.update(wall_s=None, error=message)
    return row


def run_sweep(name_or_path: str, fixed: dict, varied, workers: int | None = None,
              scheduler: str | None = None, progress=None,
              worker_timeout: float = WORKER_TIMEOUT_S, notify=None,
              size_limit: int | None = SIZE_LIMIT_BYTES, samples=(), runs: int = 0,
              seed: int | None = None) -> SweepResult:
    """Run every combination; `progress(done, total, row)` after each finished run.

    `workers`: local processes (default os.cpu_count()); `scheduler`: the address of an
    existing Dask distributed scheduler instead (e.g. tcp://127.0.0.1:8786), `worker_timeout`
    the seconds it may have no worker, `notify(text)` the message that it has none (default:
    a line on stderr). `size_limit`: the memory of the runs at once (None: unbounded). With
    `samples` (Sample), each combination runs `runs` times with the draws of
    `draw_samples(seed)`.
    """
    if not varied and not samples:
        raise ConfigurationError('--vary', None, 'at least one parameter must be varied')
    parameters = scenario_parameters(name_or_path)
    fixed = check_fixed(dict(fixed), list(varied) + [Vary(d.name, ()) for d in samples])
    seed = check_sampling(varied, samples, runs, seed)
    combos = sampled_combinations(varied, samples, runs, seed)
    base = {**parameters, **fixed}
    tasks = [(i, combo) for i, combo in enumerate(combos)]
    rows = [None] * len(tasks)
    wall0 = time.perf_counter()

    def collect(index, row):
        rows[index] = _merge_row(combos[index], row)
        if progress is not None:
            progress(sum(r is not None for r in rows), len(rows), rows[index])

    if scheduler:
        budget = _budget(size_limit, None)
        where = _run_dask(scheduler, [(i, base, combo, budget) for i, combo in tasks], collect,
                          worker_timeout, notify or (lambda text: print(text, file=sys.stderr)))
    else:
        if workers is None:
            workers = os.cpu_count() or 1
        if not 1 <= workers <= MAX_WORKERS:
            raise ConfigurationError('--workers', workers, f'allowed range [1, {MAX_WORKERS}]')
        workers = min(workers, len(tasks))
        where = f'{workers} local process{"es" if workers > 1 else ""}'
        # the shared parameters go once to each worker, the combinations in small batches
        size = max(1, len(tasks) // (25 * workers))
        batches = [tasks[k:k + size] for k in range(0, len(tasks), size)]
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_start_worker,
                                   initargs=(base, _budget(size_limit, workers)))
        try:
            # the workers are forked by submit(): with SIGINT and SIGTERM blocked until they
            # have their own handlers; here a signal is answered once the submits are done
            previous = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
            try:
                futures = {pool.submit(_run_batch, batch): batch for batch in batches}
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)
            for future in as_completed(futures):
                try:
                    for done in future.result():
                        collect(done['index'], done['row'])
                except Exception as exc:   # noqa: BLE001 - e.g. a worker process killed
                    for index, _ in futures[future]:
                        collect(index, _error_row(f'{type(exc).__name__}: {exc}'))
        except BaseException:              # interrupted (a signal), or the sweep itself failed
            _stop_workers(pool)
            raise
        pool.shutdown()
    return SweepResult(scenario_name(parameters, fixed, Path(name_or_path).stem), list(varied),
                       rows, time.perf_counter() - wall0, where, base, fixed, list(samples),
                       seed if samples else None)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel the runs not started, terminate the pool's processes and reap them (STOP_S)."""
    processes = list((pool._processes or {}).values())   # public only from Python 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    deadline = time.monotonic() + STOP_S
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
            process.join()


def _run_dask(address: str, tasks, collect, worker_timeout: float, notify) -> str:
    try:
        from distributed import Client, wait
    except ImportError:
        raise ConfigurationError('--scheduler', address, 'needs the `distributed` package '
                                 '(pip install distributed)') from None
    try:
        client = Client(address, timeout=20)
    except Exception as exc:   # noqa: BLE001 - OSError, TimeoutError, bad address ...
        raise ConfigurationError('--scheduler', address,
                                 'cannot connect to a Dask scheduler: '
                                 + ' '.join(str(exc).split())) from None
    with client:
        futures = client.map(run_case, tasks, pure=False)
        index_of = {future.key: task[0] for future, task in zip(futures, tasks)}
        pending, seen, idle_since = set(futures), bool(client.nthreads()), None
        while pending:
            try:
                done, pending = wait(pending, timeout=_POLL_S, return_when='FIRST_COMPLETED')
            except TimeoutError:
                done = ()
            for future in done:
                try:
                    row = future.result()['row']
                except Exception as exc:   # noqa: BLE001 - e.g. KilledWorker
                    row = _error_row(f'{type(exc).__name__}: {exc}')
                collect(index_of[future.key], row)
                future.release()
            if not pending:
                break
            if client.nthreads():           # a worker: lost runs are the scheduler's to resubmit
                seen, idle_since = True, None
                continue
            if idle_since is None:
                idle_since = time.monotonic()
                notify(f'phobos-elevator: no Dask worker at {address}: {len(pending)} runs wait '
                       f'for one, at most {worker_timeout:g} s (--worker-timeout)')
            elif time.monotonic() - idle_since >= worker_timeout:
                if not seen:
                    raise ConfigurationError('--scheduler', address, 'no Dask worker joined in '
                                             f'{worker_timeout:g} s (--worker-timeout)')
                client.cancel(list(pending))
                for future in pending:
                    collect(index_of[future.key], _error_row(
                        f'lost: no Dask worker at {address} for {worker_timeout:g} s'))
                break
    return address


# --- outputs -------------------------------------------------------------------------------

def _csv_value(value):
    if value is None:
        return ''
    if isinstance(value, float):
        return repr(value)          # shortest round-trip text: read back exactly
    return value


def write_csv(result: SweepResult, path) -> Path:
    """sweep.csv: a header line, then one row per combination (empty cells for None)."""
    path = Path(path)
    names = columns(result.varied, result.samples)
    with path.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        for row in result.rows:
            writer.writerow([_csv_value(row[name]) for name in names])
    return path


def read_csv(path) -> list[dict]:
    """sweep.csv back as dicts of text (csv.DictReader)."""
    with Path(path).open(newline='') as handle:
        return list(csv.DictReader(handle))


def _axis(name: str) -> tuple[str, float]:
    """Label and scale of a varied parameter on the x axis: lengths in km."""
    if name.endswith('_m'):
        return f'{name[:-2]} (km)', 1e3
    return name, 1.0


def _groups(result: SweepResult) -> list[tuple[str, list]]:
    """Return the rows grouped by the values of the varied parameters other than the first."""
    others = [v.name for v in result.varied[1:]]
    groups = {}
    for row in result.rows:
        key = tuple(row[name] for name in others)
        groups.setdefault(key, []).append(row)
    return [(', '.join(f'{n} = {v:g}' for n, v in zip(others, key)), rows)
            for key, rows in groups.items()]


def is_probe_sweep(result: SweepResult) -> bool:
    return any(row['probe_outcome'] for row in result.rows if not row['error'])


def is_control_sweep(result: SweepResult) -> bool:
    return any(row['arrival_s'] is not None for row in result.rows if not row['error'])


def meets_control_targets(row: dict) -> bool:
    """Tell whether a feedback run arrived, never went slack and kept CONTROL_TARGETS."""
    return (not row['error'] and row['termination_reason'] == 'completed'
            and row['arrival_s'] is not None and row['slack_events'] == 0
            and row['tension2_N_min'] > 0.0
            and all(row[k] <= bound for k, bound in CONTROL_TARGETS.items()))


def figure_control_sweep(result: SweepResult):
    """Plot a feedback-law sweep.

    With two or more varied parameters, the plane of the first two with the runs that meet
    CONTROL_TARGETS (filled, labelled with the arrival in days) and those that do not (crosses);
    with one, the arrival time against the final swing amplitude (the trade-off), each run labelled
    with its value.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plotting import SERIES_SIZE
    fig = Figure(figsize=SERIES_SIZE, layout='constrained')
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.grid(True, alpha=0.3)
    names = [v.name for v in result.varied]
    rows = [r for r in result.rows if not r['error']]
    bounds = ', '.join(f'{k.split("_rad")[0]} <= {v:g}' for k, v in CONTROL_TARGETS.items())
    if len(names) >= 2:
        fig.suptitle(f'{result.scenario}: arrival (d) of the runs that meet\n'
                     f'{bounds} rad, taut')
        for ok, style in ((True, {'color': 'tab:green', 'marker': 'o', 'label': 'meets'}),
                          (False, {'color': 'tab:red', 'marker': 'x', 'label': 'misses'})):
            chosen = [r for r in rows if meets_control_targets(r) == ok]
            ax.scatter([r[names[0]] for r in chosen], [r[names[1]] for r in chosen], s=50,
                       **style)
            for r in chosen if ok else ():
                ax.annotate(f'{r["arrival_s"] / 86400:.2f} d', (r[names[0]], r[names[1]]),
                            fontsize='x-small', xytext=(4, 4), textcoords='offset points')
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
    else:
        fig.suptitle(f'{result.scenario}: arrival time vs final swing ({names[0]} varied)')
        arrived = [r for r in rows if r['arrival_s'] is not None]
        ax.plot([r['arrival_s'] / 86400 for r in arrived],
                [r['final_amplitude_rad'] for r in arrived], 'o-')
        for r in arrived:
            ax.annotate(f'{r[names[0]]:g}', (r['arrival_s'] / 86400, r['final_amplitude_rad']),
                        fontsize='x-small', xytext=(4, 4), textcoords='offset points')
        ax.set_xlabel('arrival (d)')
        ax.set_ylabel('final swing amplitude (rad)')
        ax.set_yscale('log')
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize='small')
    return fig


def figure_sweep(result: SweepResult):
    """Return the sweep's figure against the first varied parameter (a matplotlib Figure, Agg).

    Probe runs: the periapsis altitude against the varied value, points by outcome, with the
    surface (0 km) and the entry interface (the picture behind the paper's Fig. 7). Otherwise
    the largest tensions T1 and T2. Failed runs are left out (counted in the title).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plotting import SERIES_SIZE
    first = result.varied[0].name
    label, scale = _axis(first)
    fig = Figure(figsize=SERIES_SIZE, layout='constrained')
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.grid(True, alpha=0.3)
    failed = len(result.failed)
    note = f' ({failed} of {len(result.rows)} runs failed)' if failed else ''
    groups = _groups(result)
    if is_probe_sweep(result):
        fig.suptitle(f'{result.scenario}: probe periapsis altitude vs {first}{note}')
        seen = set()
        for group_label, rows in groups:
            ok = [r for r in rows if not r['error'] and r['probe_outcome']]
            if len(ok) > 1:
                ax.plot([r[first] / scale for r in ok],
                        [r['periapsis_altitude_km'] for r in ok], color='0.7', lw=0.8,
                        zorder=1)
            for r in ok:
                outcome = r['probe_outcome']
                colour, marker = _OUTCOME_STYLE.get(outcome, ('black', '*'))
                ax.scatter(r[first] / scale, r['periapsis_altitude_km'], color=colour,
                           marker=marker, s=40, zorder=3,
                           label=outcome.replace('_', ' ') if outcome not in seen else None)
                seen.add(outcome)
        entry_km = float(result.parameters.get(
            'entry_interface_altitude_m',
            scenario_mod.SPECS['entry_interface_altitude_m'].default)) / 1e3
        ax.axhline(0.0, color='tab:brown', lw=1.2, label='Mars surface (0 km)')
        ax.axhline(entry_km, color='tab:orange', ls='--', lw=1.0,
                   label=f'entry interface ({entry_km:g} km)')
        ax.set_ylabel('periapsis altitude (km)')
    else:
        fig.suptitle(f'{result.scenario}: largest tensions vs {first}{note}')
        for i, (group_label, rows) in enumerate(groups[:10]):
            ok = [r for r in rows if not r['error']]
            x = [r[first] / scale for r in ok]
            suffix = f' ({group_label})' if group_label else ''
            colour = f'C{i}'
            ax.plot(x, [r['tension1_N_max'] for r in ok], 'o-', color=colour,
                    label=f'T1 max{suffix}')
            ax.plot(x, [r['tension2_N_max'] for r in ok], 's--', color=colour,
                    label=f'T2 max{suffix}')
        ax.set_ylabel('largest tension (N)')
    ax.set_xlabel(label)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize='small')
    return fig


def plot_sweep(result: SweepResult, path) -> Path:
    from .plotting import DPI
    path = Path(path)
    figure = figure_control_sweep if is_control_sweep(result) else figure_sweep
    if result.samples and is_probe_sweep(result):
        figure = figure_dispersion
    elif result.samples and not result.varied:      # against the first drawn parameter
        result = replace(result, varied=[Vary(result.samples[0].name, ())])
    figure(result).savefig(path, dpi=DPI, format='png')
    return path


def write_files(result: SweepResult, folder: Path) -> None:
    """Write sweep.csv, sweep.json and sweep.png into `folder`.

    sweep.json holds what made the sweep: `outputs.provenance`, the varied values.
    """
    write_csv(result, folder / 'sweep.csv')
    made = {'scenario': result.scenario, 'varied': {v.name: list(v.values) for v in result.varied},
            **provenance(result.parameters, result.overrides), **sampling_record(result)}
    (folder / 'sweep.json').write_text(json.dumps(made, indent=2, allow_nan=False) + '\n')
    plot_sweep(result, folder / 'sweep.png')


def write_outputs(result: SweepResult, out: Path, force: bool = False) -> Path:
    """`write_files` into `out` through an `outputs.OutputFolder` (`force`: as --force)."""
    with OutputFolder(out, OUTPUT_NAMES, force) as folder:
        write_files(result, folder.work)
    return folder.out


def format_table(result: SweepResult, limit: int = 30) -> str:
    """Return a short table of the runs (the first `limit`) and a line of totals."""
    names = [v.name for v in result.varied] + [d.name for d in result.samples]
    probe = is_probe_sweep(result)
    head = names + ['result', 'periapsis_km' if probe else 'T2_max_N', 'wall_s', 'error']
    lines = []
    for row in result.rows[:limit]:
        if row['error']:
            outcome, figure = 'error', ''
        else:
            outcome = row['probe_outcome'] or row['termination_reason']
            value = row['periapsis_altitude_km'] if probe else row['tension2_N_max']
            figure = '' if value is None else f'{value:.4g}'
        wall = '' if row['wall_s'] is None else f'{row["wall_s"]:.2f}'
        lines.append([f'{row[n]:g}' for n in names] + [outcome, figure, wall, row['error']])
    widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(head)]
    text = ['  '.join(h.ljust(w) for h, w in zip(head, widths)).rstrip()]
    text += ['  '.join(c.ljust(w) for c, w in zip(line, widths)).rstrip() for line in lines]
    if len(result.rows) > limit:
        text.append(f'... {len(result.rows) - limit} more rows in sweep.csv')
    busy = sum(r['wall_s'] or 0.0 for r in result.rows)
    text.append(f'{len(result.rows)} runs, {len(result.failed)} failed, '
                f'wall {result.wall_s:.1f} s ({busy:.1f} s of runs on {result.workers})')
    return '\n'.join(text)


# --- Monte Carlo draws (--sample, --runs, --seed) -------------------------------------------

@dataclass(frozen=True)
class Sample:
    """One parameter drawn at random: normal (a = mean, b = sd) or uniform (a = low, b = high)."""

    name: str
    law: str
    a: float
    b: float

    @property
    def text(self) -> str:
        return f'{self.name}={self.law}:{self.a!r}:{self.b!r}'


def parse_sample(text: str) -> Sample:
    """`name=normal:MEAN:SD` or `name=uniform:LOW:HIGH` -> Sample (ConfigurationError else)."""
    name, sep, spec = text.partition('=')
    name = name.strip()
    usage = 'must look like name=normal:MEAN:SD or name=uniform:LOW:HIGH'
    parts = spec.split(':')
    if not sep or not name or len(parts) != 3 or parts[0] not in ('normal', 'uniform'):
        raise ConfigurationError('--sample', text, usage)
    if name not in scenario_mod.SPECS or scenario_mod.SPECS[name].kind is not float:
        raise ConfigurationError('--sample', text, f'{name} is not a numeric parameter; numeric '
                                 'parameters: ' + ', '.join(numeric_parameters()))
    try:
        a, b = float(parts[1]), float(parts[2])
    except ValueError:
        raise ConfigurationError('--sample', text, usage) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ConfigurationError('--sample', text, 'the two numbers must be finite')
    if (parts[0] == 'normal' and b < 0.0) or (parts[0] == 'uniform' and b < a):
        raise ConfigurationError('--sample', text, 'needs SD >= 0 (normal), LOW <= HIGH (uniform)')
    return Sample(name, parts[0], a, b)


def check_sampling(varied, samples, runs: int, seed) -> int | None:
    """Return the seed to draw with (a fresh one if None); refuse a bad run count."""
    if not samples:
        check_run_count(varied)
        return seed
    grid = math.prod(len(v.values) for v in varied)
    if not 1 <= runs or grid * runs > MAX_RUNS:
        raise ConfigurationError('--runs', runs, f'allowed range [1, {MAX_RUNS // grid}] (a sweep '
                                 f'runs at most {MAX_RUNS}, here {grid} combinations each)')
    if seed is None:
        return int(np.random.SeedSequence().entropy % 2 ** 63)
    if not 0 <= seed < 2 ** 63:
        raise ConfigurationError('--seed', seed, 'allowed range [0, 2^63)')
    return seed


def draw_samples(samples, runs: int, seed: int) -> list[dict]:
    """Return `runs` override mappings drawn with numpy's default_rng(seed).

    The parameters in their order, each `runs` values at once: the same seed gives the same
    draws wherever the runs then go (local workers or Dask).
    """
    rng = np.random.default_rng(seed)
    values = [rng.normal(d.a, d.b, runs) if d.law == 'normal' else rng.uniform(d.a, d.b, runs)
              for d in samples]
    return [{d.name: float(v[i]) for d, v in zip(samples, values)} for i in range(runs)]


def sampled_combinations(varied, samples, runs: int, seed) -> list[dict]:
    """Return the grid's combinations, each with the `runs` draws when there are samples."""
    grid = combinations(varied) if varied else [{}]
    if not samples:
        return grid
    draws = draw_samples(samples, runs, seed)
    return [{**combo, **draw} for combo in grid for draw in draws]


def column_statistics(rows: list) -> dict:
    """Return per output column of the runs without error: numbers' count, mean, sd, quantiles.

    And for text columns (the outcomes) how many runs ended how.
    """
    ok = [row for row in rows if not row['error']]
    stats = {'runs': len(rows), 'failed': len(rows) - len(ok)}
    for name in SUMMARY_COLUMNS:
        values = [row[name] for row in ok if row[name] is not None]
        if values and isinstance(values[0], str):
            stats[name] = {'counts': {v: values.count(v) for v in sorted(set(values))}}
        elif values:
            data = np.asarray(values, dtype=float)
            q = np.quantile(data, QUANTILES)
            stats[name] = {'count': len(values), 'mean': float(data.mean()),
                           'sd': float(data.std(ddof=1)) if len(values) > 1 else 0.0,
                           **{f'q{round(100 * p):02d}': float(v) for p, v in zip(QUANTILES, q)}}
    return stats


def sampling_record(result: SweepResult) -> dict:
    """sweep.json's draws (specs, runs, seed) and the statistics of every output column."""
    record = {'statistics': column_statistics(result.rows)}
    if result.samples:
        runs = len(result.rows) // max(1, math.prod(len(v.values) for v in result.varied))
        record.update(sampled=[d.text for d in result.samples], runs=runs, seed=result.seed)
    return record


def figure_dispersion(result: SweepResult):
    """Landing dispersion of a sampled probe sweep.

    The landed runs' downrange (histogram) and the entry speed against the entry flight-path
    angle, points by outcome.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plotting import SERIES_SIZE
    fig = Figure(figsize=(SERIES_SIZE[0] * 1.6, SERIES_SIZE[1]), layout='constrained')
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    rows = [r for r in result.rows if not r['error']]
    landed = [r['impact_downrange_km'] for r in rows if r['probe_outcome'] == 'mars_impact']
    fig.suptitle(f'{result.scenario}: landing dispersion, {len(landed)} of {len(result.rows)} '
                 'runs landed')
    if landed:
        left.hist(landed, bins=max(5, min(40, len(landed) // 5)), color='tab:red', alpha=0.8)
    left.set_xlabel('downrange from below the release (km)')
    left.set_ylabel('runs')
    seen = set()
    for r in rows:
        if r['entry_speed_mps'] is None:
            continue
        colour, marker = _OUTCOME_STYLE.get(r['probe_outcome'], ('black', '*'))
        label = r['probe_outcome'] if r['probe_outcome'] not in seen else None
        seen.add(r['probe_outcome'])
        right.scatter(r['entry_flight_path_angle_deg'], r['entry_speed_mps'] / 1e3, s=12,
                      color=colour, marker=marker, label=label)
    right.set_xlabel('entry flight-path angle (deg)')
    right.set_ylabel('entry speed relative to the air (km/s)')
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    if right.get_legend_handles_labels()[0]:
        right.legend(fontsize='small')
    return fig
