"""The benchmark rows (see bench/README.md).

`Suite(args).run()` runs the chosen rows, prints the table and writes bench/results/latest.json.
"""

import cProfile
import datetime
import io
import json
import math
import os
from pathlib import Path
import platform
import pstats
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np
from phobos_elevator_ros.core import scenario as scenario_mod
from phobos_elevator_ros.core.rigid import dynamics as elevator_dynamics, simulation
from phobos_elevator_ros.core.run import simulate
import yaml

from . import baseline, compiled

HERE = Path(__file__).resolve().parent
RESULTS = HERE / 'results'
PAPER_SCENARIOS = ('classical-ascent', 'classical-descent', 'hovering-ascent',
                   'hovering-descent', 'probe-release')
STATE_NAMES = ('f_rad', 'theta1_rad', 'theta2_rad', 'theta1_rate_radps', 'theta2_rate_radps')
# Row 1: the core and the baseline must agree within these on the final state and max tensions.
AGREEMENT = {'f_rad': 1e-9, 'angle_rad': 1e-6, 'rate_radps': 1e-6, 'tension_max_rel': 1e-8}
TARGETS = {'core_vs_scipy': 10.0, 'graph_vs_core': 3.0, 'recorder_msgps': 5000.0,
           'sweep_ratio': 0.6, 'graph_vs_floor': 2.0}
FLOOR_MARKERS = ('object', 'bytes')
SHORT_RUN = ('--set', 'reel_target_m=100.0')   # classical-ascent ended after 4 control periods
SWEEP_FIXED = {'reel_target_m': 2.0e6, 'reel_speed_mps': 10.0, 'ramp_time_s': 5000.0}
SWEEP_RANGE = (1.0e5, 2.0e6)
RECORDER_TOPIC = '/bench/joint_states'
# what the interpreter's own start-up adds on top of the profiled code
_BOOTSTRAP = ('runpy', '(<module>)', '<string>', '<built-in method builtins.exec>', 'cProfile.py')


def median(values):
    return float(statistics.median(values))


def fmt(value, digits=3):
    """Return a number in a short, readable form."""
    if value is None:
        return '-'
    if isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f'{int(value):,}'
    if value == 0 or not math.isfinite(value):
        return f'{value:g}'
    if abs(value) >= 1000:
        return f'{value:,.0f}'
    return f'{value:.{digits}g}'


def python_env() -> dict:
    env = dict(os.environ)
    root = str(HERE.parent)
    env['PYTHONPATH'] = root + (os.pathsep + env['PYTHONPATH'] if env.get('PYTHONPATH') else '')
    return env


def core_state(series, index=-1) -> np.ndarray:
    return np.array([series[name][index] for name in STATE_NAMES])


def top_entries(stats: pstats.Stats, key: str, count: int) -> list:
    """Return the `count` first entries of `stats` sorted by key ('cumulative' or 'tottime').

    Without the interpreter's bootstrap frames (runpy, exec).
    """
    rows = []
    for (filename, line, func), (cc, nc, tt, ct, _callers) in stats.stats.items():
        where = f'{filename}:{line}({func})' if line else func
        if any(part in where for part in _BOOTSTRAP):
            continue
        rows.append({'function': _short(where), 'ncalls': nc, 'tottime_s': round(tt, 4),
                     'cumtime_s': round(ct, 4)})
    sort = 'cumtime_s' if key == 'cumulative' else 'tottime_s'
    rows.sort(key=lambda r: r[sort], reverse=True)
    return rows[:count]


def _short(where: str) -> str:
    for marker in ('site-packages/', '/work/main/', 'lib/python3'):
        i = where.find(marker)
        if i >= 0:
            return where[i + len(marker):] if marker != 'lib/python3' else where[i:]
    return where


class Suite:
    def __init__(self, args):
        self.args = args
        self.table = []          # the printed table, one dict per line
        self.raw = {}            # row -> detailed measurements
        self.targets = []
        self.profiles = {}
        self.notes = []
        self.core_walls = {}     # scenario name -> [wall_s] of simulate
        self.core_results = {}   # scenario name -> last SimulationResult
        self.t_start = time.perf_counter()
        self.tmp = Path(tempfile.mkdtemp(prefix='phobos-bench-'))

    # --- helpers ---------------------------------------------------------------------------

    def elapsed(self) -> float:
        return time.perf_counter() - self.t_start

    def log(self, text: str) -> None:
        print(f'[bench {self.elapsed():6.1f} s] {text}', file=sys.stderr, flush=True)

    def add(self, row, case, metric, values: dict, ratio=None, ratio_name=''):
        text = ', '.join(f'{k} {fmt(v)}' for k, v in values.items())
        self.table.append({'row': row, 'case': case, 'metric': metric, 'values': values,
                           'ratio_name': ratio_name, 'ratio': ratio, 'text': text})

    def target(self, name, description, value, threshold, met, unit=''):
        self.targets.append({'name': name, 'target': description, 'measured': value,
                             'threshold': threshold, 'unit': unit, 'met': bool(met)})

    def core_run(self, name, sc=None):
        """One timed simulate of a paper scenario (kept for the other rows)."""
        sc = sc or scenario_mod.load(name)
        t0 = time.perf_counter()
        result = simulate(sc)
        wall = time.perf_counter() - t0
        self.core_walls.setdefault(name, []).append(wall)
        self.core_results[name] = result
        return result, wall

    def core_median(self, name) -> float:
        if name not in self.core_walls:
            simulate(scenario_mod.load(name))   # loads the compiled kernels, untimed
        while len(self.core_walls.get(name, ())) < self.args.reps:
            self.core_run(name)
        return median(self.core_walls[name])

    # --- the suite -------------------------------------------------------------------------

    def run(self) -> int:
        rows = self.args.rows
        meta = self.meta()
        # rclpy (row 4) is initialised in this process last: the sweep (row 6) forks workers.
        order = [r for r in (1, 2, 5, 3, 6, 7) if r in rows]
        methods = {1: self.row1, 2: self.row2, 3: self.row3, 4: self.row4, 5: self.row5,
                   6: self.row6, 7: self.row7}
        try:
            for r in order:
                self.log(f'row {r}')
                methods[r]()
            if not self.args.no_profile:
                self.profile_slow_paths()
            if 4 in rows:
                self.log('row 4')
                self.row4()
        finally:
            shutil.rmtree(self.tmp, ignore_errors=True)
        meta['total_wall_s'] = round(self.elapsed(), 1)
        meta['load_average_end'] = [round(v, 2) for v in os.getloadavg()]
        self.table.sort(key=lambda line: line['row'])
        document = {'meta': meta, 'table': self.table, 'targets': self.targets,
                    'profiles': self.profiles, 'notes': self.notes, 'raw': self.raw}
        out = Path(self.args.out) if self.args.out else RESULTS / 'latest.json'
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(document, indent=2, default=_json_default) + '\n')
        self.print_table(meta, out)
        return 0

    def meta(self) -> dict:
        import scipy
        return {
            'started_utc': datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec='seconds'),
            'host': platform.node(), 'cpus': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__, 'scipy': scipy.__version__,
            'gcc': compiled.compiler_version(), 'reps': self.args.reps,
            'rows': self.args.rows, 'ros_domain_id': int(os.environ['ROS_DOMAIN_ID']),
            'ros_automatic_discovery_range': os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'],
            'load_average_start': [round(v, 2) for v in os.getloadavg()],
            'agreement_tolerances': AGREEMENT,
            'git': _git_state(),
        }

    # --- row 1: core vs plain SciPy ---------------------------------------------------------

    def row1(self):
        raw = {'compile': self.compile_cost()}
        for name in ('hovering-ascent', 'classical-ascent'):
            sc = scenario_mod.load(name)
            t0 = time.perf_counter()
            simulate(sc)            # loads the compiled kernels: not part of the medians
            raw[f'{name}_first_run_s'] = time.perf_counter() - t0
            base_walls = []
            for _ in range(self.args.reps):     # interleaved: load changes hit both alike
                result, _ = self.core_run(name, sc)
                out = baseline.run(sc)
                base_walls.append(out['wall_s'])
            core_wall, base_wall = median(self.core_walls[name]), median(base_walls)
            series = result.series
            core_nfev = result.summary['solver']['rhs_evals']
            same_t = (len(series['t_s']) == len(out['t']) and
                      np.array_equal(series['t_s'], out['t']))
            dy = np.abs(core_state(series) - out['y'][-1])
            tc = np.array([series['tension1_N'].max(), series['tension2_N'].max()])
            tb = out['tensions'].max(axis=0)
            dt_rel = np.abs(tb - tc) / np.abs(tc)
            angles = np.vstack([series['theta1_rad'], series['theta2_rad']]).T
            worst_angle = float(np.abs(angles - out['y'][:, 1:3]).max()) if same_t else None
            agree = (same_t and dy[0] <= AGREEMENT['f_rad'] and
                     dy[1:3].max() <= AGREEMENT['angle_rad'] and
                     dy[3:].max() <= AGREEMENT['rate_radps'] and
                     dt_rel.max() <= AGREEMENT['tension_max_rel'])
            ratio = base_wall / core_wall
            raw[name] = {'core_wall_s': self.core_walls[name], 'baseline_wall_s': base_walls,
                         'core_nfev': core_nfev, 'baseline_nfev': int(out['nfev']),
                         'core_steps': result.log.steps, 'samples': len(out['t']),
                         'sim_s': float(series['t_s'][-1]),
                         'same_sample_times': bool(same_t),
                         'final_state_abs_diff': dy.tolist(),
                         'tension_max_core_N': tc.tolist(), 'tension_max_baseline_N': tb.tolist(),
                         'tension_max_rel_diff': dt_rel.tolist(),
                         'max_angle_diff_over_samples_rad': worst_angle, 'agree': bool(agree)}
            self.add(1, name, 'wall s (median)', {'core': core_wall, 'baseline': base_wall},
                     ratio, 'baseline/core')
            self.add(1, name, 'rhs evaluations (nfev)',
                     {'core': core_nfev, 'baseline': int(out['nfev'])},
                     out['nfev'] / core_nfev, 'baseline/core')
            self.add(1, name, 'wall per rhs eval, us',
                     {'core': core_wall / core_nfev * 1e6,
                      'baseline': base_wall / out['nfev'] * 1e6},
                     (base_wall / out['nfev']) / (core_wall / core_nfev), 'baseline/core')
            self.add(1, name, 'same answer' + (' (agree)' if agree else ' (DISAGREE)'),
                     {'|df|': dy[0], 'max|dth|': dy[1:3].max(), "max|dth'|": dy[3:].max(),
                      'max|dTmax|/T': dt_rel.max()})
            if name == 'hovering-ascent':
                self.add(1, name, 'one-off cost of the compiled kernels, s',
                         {'compile (empty cache)': raw['compile']['cold_s'],
                          'load (warm cache)': raw['compile']['warm_s'],
                          'first run in this process': raw[f'{name}_first_run_s']})
                self.target('core_vs_scipy', 'core >= 10x faster than the SciPy baseline on '
                            'hovering-ascent (wall baseline/core)', round(ratio, 2),
                            TARGETS['core_vs_scipy'], ratio >= TARGETS['core_vs_scipy'], 'x')
        self.raw['1'] = raw

    def compile_cost(self) -> dict:
        """Wall of the first simulate(classical-ascent) in a fresh process.

        With an empty Numba cache (everything compiled) and again with the cache that left (only
        loaded).
        """
        cache = self.tmp / 'numba-cache'
        env = {**python_env(), 'NUMBA_CACHE_DIR': str(cache)}
        code = ('import time; from phobos_elevator_ros.core import scenario; '
                'from phobos_elevator_ros.core.run import simulate; '
                's = scenario.load("classical-ascent"); t0 = time.perf_counter(); '
                'simulate(s); print(time.perf_counter() - t0)')
        walls = []
        for _ in range(2):
            out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                                 text=True, timeout=600, check=True)
            walls.append(float(out.stdout.split()[-1]))
        return {'cold_s': walls[0], 'warm_s': walls[1], 'cache_dir': 'empty temporary'}

    # --- row 2: per-evaluation cost ---------------------------------------------------------

    def row2(self):
        name = 'hovering-ascent'
        sc = scenario_mod.load(name)
        el, law = simulation.build_elevator(sc)
        # a state from the middle of the run (constant reel speed phase)
        t = 0.5 * law.t_end
        y = np.array([sc.orbit.mean_motion * t, 0.02, -0.05, 1e-6, -2e-5])
        core = lambda: elevator_dynamics.rhs(t, y, el)        # noqa: E731
        base_fn = baseline.rhs_function(sc)
        base = lambda: base_fn(t, y)                         # noqa: E731
        comp = compiled.CompiledRhs(sc)
        ccall = lambda: comp.rhs(t, y)                       # noqa: E731
        # the three give the same numbers (random states over the whole run)
        rng = np.random.default_rng(7)
        worst = {'compiled': 0.0, 'baseline': 0.0}
        for _ in range(2000):
            ti = rng.uniform(0.0, law.t_end)
            yi = np.array([rng.uniform(0, 700), *rng.uniform(-0.3, 0.3, 2),
                           *rng.uniform(-1e-3, 1e-3, 2)])
            ref = elevator_dynamics.rhs(ti, yi, el)
            scale = np.abs(ref) + 1e-300
            worst['compiled'] = max(worst['compiled'],
                                    float((np.abs(comp.rhs(ti, yi) - ref) / scale).max()))
            worst['baseline'] = max(worst['baseline'],
                                    float((np.abs(base_fn(ti, yi) - ref) / scale).max()))
        per = {}
        for label, fn, number in (('core_python_call', core, 20000),
                                  ('numpy_baseline', base, 4000),
                                  ('c_ctypes_call', ccall, 40000)):
            fn()
            times = timeit.repeat(fn, number=number, repeat=5)
            per[label] = median(times) / number * 1e6
        loops = [comp.loop_seconds_per_eval(2_000_000, t, 1e-3, y) for _ in range(5)]
        per['c_in_loop'] = median(loops) * 1e6
        loops = [compiled.core_loop_seconds_per_eval(el, 2_000_000, t, 1e-3, y)
                 for _ in range(5)]
        per['core_in_loop'] = median(loops) * 1e6
        self.raw['2'] = {'scenario': name, 't_s': t, 'y': y.tolist(), 'us_per_eval': per,
                         'max_rel_diff_vs_core': worst, 'cflags': compiled.CFLAGS}
        self.add(2, name, 'us per rhs evaluation (median of 5)',
                 {'core in its compiled loop': per['core_in_loop'],
                  'C in a C loop': per['c_in_loop'],
                  'core called from Python': per['core_python_call'],
                  'C via ctypes': per['c_ctypes_call'],
                  'numpy baseline': per['numpy_baseline']},
                 per['core_in_loop'] / per['c_in_loop'], 'core/C, both in-loop')
        self.add(2, name, 'ratios',
                 {'baseline/core in-loop': per['numpy_baseline'] / per['core_in_loop'],
                  'core Python call/in-loop': per['core_python_call'] / per['core_in_loop'],
                  'C-ctypes/C-in-loop': per['c_ctypes_call'] / per['c_in_loop']},
                 per['numpy_baseline'] / per['core_in_loop'], 'baseline/core in-loop')
        self.add(2, name, 'same numbers (max rel diff vs core, 2000 random states)',
                 {'C': worst['compiled'], 'numpy': worst['baseline']})

    # --- row 3: the graph -------------------------------------------------------------------

    def launch(self, name, bag, extra=(), profile_to=None):
        cmd = [sys.executable]
        if profile_to is not None:
            cmd += ['-m', 'cProfile', '-o', str(profile_to)]
        cmd += ['-m', 'phobos_elevator_ros.cli', 'launch', name, '--bag', str(bag), *extra]
        logfile = bag.parent / f'{bag.name}.log'
        t0 = time.perf_counter()
        with open(logfile, 'w') as handle:
            proc = subprocess.Popen(cmd, stdout=handle, stderr=subprocess.STDOUT,
                                    env=python_env(), cwd=str(HERE.parent))
            try:
                code = proc.wait(timeout=300)
            except subprocess.TimeoutExpired:
                proc.send_signal(signal.SIGINT)
                code = proc.wait(timeout=30)
        wall = time.perf_counter() - t0
        return code, wall, logfile

    def row3(self):
        raw = {}
        worst = None
        for name in PAPER_SCENARIOS:
            bag = self.tmp / f'graph-{name}'
            code, proc_wall, logfile = self.launch(name, bag)
            entry = {'exit_status': code, 'process_wall_s': proc_wall}
            try:
                summary = json.loads((bag / 'summary.json').read_text())
                meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
            except (OSError, ValueError) as error:
                entry['error'] = f'{error}; log: ' + logfile.read_text()[-2000:]
                raw[name] = entry
                self.add(3, name, 'graph FAILED', {'exit status': code})
                continue
            info = meta['rosbag2_bagfile_information']
            messages = int(info['message_count'])
            graph_wall = float(summary['solver']['wall_s'])
            sim_s = float(summary['t_end_s'])
            bag_bytes = sum(p.stat().st_size for p in bag.glob('*.mcap'))
            core_wall = self.core_median(name)
            core_nfev = self.core_results[name].summary['solver']['rhs_evals']
            ratio = graph_wall / core_wall
            entry.update(graph_wall_s=graph_wall, sim_s=sim_s, messages=messages,
                         bag_bytes=bag_bytes, graph_rhs_evals=summary['solver']['rhs_evals'],
                         core_rhs_evals=core_nfev, core_wall_s=self.core_walls[name],
                         termination=summary['termination']['reason'],
                         real_time_factor=sim_s / graph_wall,
                         messages_per_s=messages / graph_wall,
                         graph_over_core=ratio, process_over_core=proc_wall / core_wall)
            raw[name] = entry
            worst = ratio if worst is None else max(worst, ratio)
            self.add(3, name, 'graph (launch, 1 process, lockstep, recording)',
                     {'sim s': sim_s, 'graph wall s': graph_wall, 'process wall s': proc_wall,
                      'sim s/wall s': sim_s / graph_wall, 'msg/s': messages / graph_wall,
                      'messages': messages, 'core wall s': core_wall,
                      'nfev graph/core': summary['solver']['rhs_evals'] / core_nfev},
                     ratio, 'graph/core')
            shutil.rmtree(bag, ignore_errors=True)
        self.floor(raw)
        self.raw['3'] = raw
        if worst is not None:
            self.target('graph_vs_core', 'graph/core <= 3x (graph wall of launch, worst of the '
                        'five paper scenarios)', round(worst, 2), TARGETS['graph_vs_core'],
                        worst <= TARGETS['graph_vs_core'], 'x')

    def floor(self, raw):
        """bench/floor.py: rclpy's own cost of one lockstep period.

        Set beside the graph's and the core's per period of classical-ascent (one control period
        per sample there). The graph's per period is past its start-up: (graph wall of
        classical-ascent - median graph wall of the same scenario ended after 4 periods) / the
        periods between them, so that the start (the domain watch, the nodes, the readiness wait)
        and the close of the bag, seconds whatever the length of the run, are not spread over the
        periods.
        """
        periods = 3333
        walls = {form: [] for form in FLOOR_MARKERS}
        short = []
        for _ in range(self.args.reps):
            for form in FLOOR_MARKERS:
                out = subprocess.run([sys.executable, '-m', 'bench.floor', str(periods), form],
                                     env=python_env(), cwd=str(HERE.parent), capture_output=True,
                                     text=True, timeout=120)
                if out.returncode != 0:
                    raw['floor'] = {'error': out.stderr[-2000:]}
                    return
                walls[form].append(json.loads(out.stdout.splitlines()[-1])['wall_s'])
            bag = self.tmp / 'graph-classical-ascent-short'
            code, _, logfile = self.launch('classical-ascent', bag, SHORT_RUN)
            try:
                summary = json.loads((bag / 'summary.json').read_text())
                control_s = scenario_mod.load('classical-ascent').control_period_ns / 1e9
                short.append((float(summary['solver']['wall_s']),
                              round(float(summary['t_end_s']) / control_s)))
            except (OSError, ValueError) as error:
                raw['floor'] = {'error': f'{error}; log: ' + logfile.read_text()[-2000:]}
                return
            shutil.rmtree(bag, ignore_errors=True)
        floor_us = {form: median(w) / periods * 1e6 for form, w in walls.items()}
        entry = raw.get('classical-ascent', {})
        core_us = median(self.core_walls['classical-ascent']) / periods * 1e6
        graph_wall = entry.get('graph_wall_s', math.nan)
        graph_us = graph_wall / periods * 1e6
        short_wall = median(w for w, _ in short)
        past_start_us = (graph_wall - short_wall) / (periods - short[0][1]) * 1e6
        ratio = past_start_us / floor_us['object']
        raw['floor'] = {'periods': periods, 'wall_s': walls, 'us_per_period': floor_us,
                        'core_us_per_period': core_us, 'graph_us_per_period': graph_us,
                        'short_graph_wall_s': [w for w, _ in short],
                        'short_graph_periods': short[0][1],
                        'graph_us_per_period_past_start': past_start_us}
        self.add(3, 'rclpy floor, 1 period', 'bench/floor.py: 3 nodes, 5 messages per period, '
                 'no physics (median of reps); the MarkerArray as rclpy objects, or as bytes',
                 {'floor us/period': floor_us['object'],
                  'floor us/period, markers as bytes': floor_us['bytes'],
                  'graph us/period past start-up (classical-ascent)': past_start_us,
                  'graph us/period incl. start-up': graph_us, 'core us/period': core_us,
                  'graph/floor with markers as bytes': past_start_us / floor_us['bytes']},
                 ratio, 'graph/floor')
        self.target('graph_vs_floor', 'graph per period past start-up <= 2x the rclpy floor '
                    '(classical-ascent, bench/floor.py)', round(ratio, 2),
                    TARGETS['graph_vs_floor'], ratio <= TARGETS['graph_vs_floor'], 'x')

    # --- row 4: recorder throughput ---------------------------------------------------------

    def row4(self):
        os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['ROS_DOMAIN_ID']) + 1)
        import rclpy
        rates = [int(r) for r in self.args.rates.split(',') if r.strip()]
        duration = self.args.rate_duration_s
        raw = {'domain': int(os.environ['ROS_DOMAIN_ID']), 'topic': RECORDER_TOPIC,
               'qos': 'reliable, volatile, keep last 1000', 'duration_s': duration, 'rates': {}}
        rclpy.init(args=[])
        node = rclpy.create_node('bench_publisher')
        best = None
        try:
            for rate in rates:
                entry = self.record_once(node, rate, duration, f'recorder-{rate}')
                raw['rates'][str(rate)] = entry
                count, got = entry['published'], entry['recorded_read_back']
                if (entry['lost'] == 0 and entry['recorded_metadata'] == count and
                        entry['achieved_rate'] >= 0.95 * rate):
                    best = rate if best is None else max(best, rate)
                self.add(4, f'{rate} msg/s for {duration:g} s', 'recorder (separate process)',
                         {'achieved msg/s': entry['achieved_rate'], 'published': count,
                          'recorded': got, 'lost': entry['lost'], 'MB/s': entry['mb_per_s']},
                         got / count, 'recorded/published')
            met = best is not None and best >= TARGETS['recorder_msgps']
            if not met and not self.args.no_profile:
                self.log('profile: recorder at 10000 msg/s')
                prof = self.tmp / 'recorder.prof'
                entry = self.record_once(node, 10000, 2.0, 'recorder-profile', profile_to=prof)
                if prof.exists():
                    stats = pstats.Stats(str(prof), stream=io.StringIO())
                    self.profiles['recorder'] = {
                        'what': 'cProfile of the recorder process (python -m cProfile -m '
                                'phobos_elevator_ros.nodes.recorder) taking 10000 msg/s for 2 s '
                                f'({entry["recorded_read_back"]} of {entry["published"]} '
                                'recorded)',
                        'because': ['recorder_msgps'], 'total_s': round(stats.total_tt, 3),
                        'top5_cumulative': top_entries(stats, 'cumulative', 5),
                        'top8_tottime': top_entries(stats, 'tottime', 8)}
        finally:
            node.destroy_node()
            rclpy.shutdown()
            os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['ROS_DOMAIN_ID']) - 1)
        raw['highest_rate_without_loss'] = best
        self.raw['4'] = raw
        self.add(4, 'all rates', 'highest tested rate with zero loss',
                 {'msg/s': best if best is not None else 'none'})
        self.target('recorder_msgps', 'recorder >= 5000 msg/s without loss (highest tested '
                    'rate with zero loss)', best, TARGETS['recorder_msgps'], met, 'msg/s')

    def record_once(self, node, rate, duration, name, profile_to=None) -> dict:
        """Start a recorder process, publish `rate` JointState/s for `duration` s from `node`.

        SIGINT the recorder, read the bag back.
        """
        from mcap.reader import make_reader
        from rclpy.duration import Duration
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        bag = self.tmp / name
        cmd = [sys.executable]
        if profile_to is not None:
            cmd += ['-m', 'cProfile', '-o', str(profile_to)]
        cmd += ['-m', 'phobos_elevator_ros.nodes.recorder', '--ros-args', '-p',
                f'bag_path:={bag}']
        with open(self.tmp / f'{name}.log', 'w') as handle:
            proc = subprocess.Popen(cmd, stdout=handle, stderr=subprocess.STDOUT,
                                    env=python_env(), cwd=str(HERE.parent))
            pub = node.create_publisher(JointState, RECORDER_TOPIC, qos)
            try:
                deadline = time.monotonic() + 30.0
                while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
                    time.sleep(0.05)
                if pub.get_subscription_count() < 1:
                    raise RuntimeError('the recorder did not subscribe within 30 s')
                time.sleep(0.3)
                msg = JointState()
                msg.name = ['tether1_angle', 'tether2_angle', 'tether1_length', 'tether2_length']
                msg.effort = [0.0, 0.0, 2.0, 2.1]
                count = int(rate * duration)
                period = 1.0 / rate
                t0 = time.monotonic()
                for i in range(count):
                    due = t0 + i * period
                    while time.monotonic() < due:     # tight pacing loop
                        pass
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i, 1_000_000_000)
                    msg.position = [0.1, -0.1, 1.0e4, float(i)]
                    msg.velocity = [1e-6, -1e-6, 0.0, 0.5]
                    pub.publish(msg)
                pub_wall = time.monotonic() - t0
                acked = pub.wait_for_all_acked(Duration(seconds=10.0))
                time.sleep(0.2)
            finally:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                node.destroy_publisher(pub)
        meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
        counted = {t['topic_metadata']['name']: t['message_count'] for t in
                   meta['rosbag2_bagfile_information']['topics_with_message_count']}
        read_back = 0
        mcap_files = sorted(bag.glob('*.mcap'))
        for path in mcap_files:
            with open(path, 'rb') as stream:
                for _ in make_reader(stream, validate_crcs=True).iter_messages(
                        topics=[RECORDER_TOPIC]):
                    read_back += 1
        bag_bytes = sum(p.stat().st_size for p in mcap_files)
        shutil.rmtree(bag, ignore_errors=True)
        return {'nominal_rate': rate, 'published': count, 'publish_wall_s': pub_wall,
                'achieved_rate': count / pub_wall, 'all_acked': bool(acked),
                'recorded_metadata': int(counted.get(RECORDER_TOPIC, 0)),
                'recorded_read_back': read_back, 'lost': count - read_back,
                'bag_bytes': bag_bytes, 'mb_per_s': bag_bytes / 1e6 / pub_wall,
                'recorder_exit_status': proc.returncode}

    # --- row 5: scaling ---------------------------------------------------------------------

    def timed(self, sc):
        walls, result = [], None
        for _ in range(self.args.reps):
            t0 = time.perf_counter()
            result = simulate(sc)
            walls.append(time.perf_counter() - t0)
        return walls, result

    def row5(self):
        raw = {'duration': {}, 'telemetry': {}}
        base = scenario_mod.load('hovering-ascent')
        speed = base.reel_speed_mps
        points = []
        for days in (1, 5, 35):
            target = base.reel_start_m + speed * days * 86400.0
            sc = base.with_values(reel_target_m=target)
            walls, result = self.timed(sc)
            sim_s = float(result.series['t_s'][-1])
            entry = {'days': days, 'reel_target_m': target, 'sim_s': sim_s, 'wall_s': walls,
                     'nfev': result.summary['solver']['rhs_evals'], 'steps': result.log.steps,
                     'samples': len(result.series['t_s'])}
            raw['duration'][str(days)] = entry
            points.append((days, median(walls), entry))
        d0, w0, e0 = points[0]
        for days, wall, entry in points:
            self.add(5, f'hovering ascent {days} d', 'core wall vs simulated duration',
                     {'sim s': entry['sim_s'], 'wall s': wall, 'nfev': entry['nfev'],
                      'steps': entry['steps'], 'us/sim s': wall / entry['sim_s'] * 1e6,
                      'duration x': entry['sim_s'] / e0['sim_s']},
                     wall / w0, f'wall / wall({d0} d)')
        slope = math.log(points[-1][1] / points[0][1]) / math.log(
            points[-1][2]['sim_s'] / points[0][2]['sim_s'])
        raw['duration_exponent'] = slope
        points = []
        for label, rate in (('1/60', 1 / 60), ('1/600', 1 / 600), ('1/6000', 1 / 6000)):
            sc = base.with_values(telemetry_rate_hz=rate, control_rate_hz=rate)
            walls, result = self.timed(sc)
            entry = {'telemetry_rate_hz': rate, 'wall_s': walls,
                     'nfev': result.summary['solver']['rhs_evals'], 'steps': result.log.steps,
                     'samples': len(result.series['t_s'])}
            raw['telemetry'][label] = entry
            points.append((label, median(walls), entry))
        _, w_slow, e_slow = points[-1]
        for label, wall, entry in points:
            self.add(5, f'hovering ascent 35 d, {label} Hz', 'core wall vs telemetry rate',
                     {'samples': entry['samples'], 'wall s': wall, 'nfev': entry['nfev'],
                      'steps': entry['steps'],
                      'us/sample over 1/6000': (wall - w_slow) /
                      max(entry['samples'] - e_slow['samples'], 1) * 1e6},
                     wall / w_slow, 'wall / wall(1/6000 Hz)')
        self.raw['5'] = raw
        self.notes.append(f'row 5: core wall grows as duration^{slope:.2f} between 1 and 35 '
                          'simulated days.')

    def row7(self):
        from .lumped import row7
        row7(self)

    # --- row 6: sweep -----------------------------------------------------------------------

    def row6(self):
        from phobos_elevator_ros import parameter_sweep
        params = parameter_sweep.scenario_parameters('probe-release')
        # calibration: a few single runs spread over the range, to size the sweep to the budget
        probe = np.linspace(*SWEEP_RANGE, 5)
        t0 = time.perf_counter()
        for length in probe:
            parameter_sweep.run_case(
                (0, params, {**SWEEP_FIXED, 'release_length_m': float(length)}, None))
        per_run = (time.perf_counter() - t0) / len(probe)
        estimate_200 = per_run * 200 * (1.0 + 0.6)   # workers=1 plus workers=2
        remaining = self.args.budget_s - self.elapsed() - (40.0 if 4 in self.args.rows else 0.0)
        if self.args.sweep_runs == 'auto':
            runs = 200 if estimate_200 <= remaining else 40
        else:
            runs = int(self.args.sweep_runs)
        scaled = runs < 200
        if scaled:
            self.notes.append(
                f'row 6: measured {runs} release lengths instead of 200: 200 would take an '
                f'estimated {estimate_200:.0f} s (both sweeps), beyond the {remaining:.0f} s left '
                f'of the {self.args.budget_s:.0f} s budget' if self.args.sweep_runs == 'auto' else
                f'row 6: {runs} release lengths (--sweep-runs)')
        varied = [parameter_sweep.Vary('release_length_m',
                                       tuple(float(v) for v in np.linspace(*SWEEP_RANGE, runs)))]
        results, walls = {}, {2: [], 1: []}
        repeats = self.args.reps if not scaled and estimate_200 * self.args.reps <= remaining \
            else 1
        for _ in range(repeats):               # interleaved, as row 1
            for workers in (2, 1):
                results[workers] = parameter_sweep.run_sweep('probe-release', SWEEP_FIXED, varied,
                                                             workers=workers)
                walls[workers].append(results[workers].wall_s)
        w2, w1 = median(walls[2]), median(walls[1])
        keys = ('probe_outcome', 'periapsis_altitude_km', 'termination_reason', 'error')
        identical = all(tuple(a[k] for k in keys) == tuple(b[k] for k in keys)
                        for a, b in zip(results[1].rows, results[2].rows))
        outcomes = {}
        for row in results[1].rows:
            key = row['probe_outcome'] or ('error' if row['error'] else 'none')
            outcomes[key] = outcomes.get(key, 0) + 1
        run_walls = {w: sum(row['wall_s'] for row in results[w].rows if row['wall_s'] is not None)
                     for w in (1, 2)}
        ratio = w2 / w1
        self.raw['6'] = {'runs': runs, 'scaled_from_200': scaled, 'fixed': SWEEP_FIXED,
                         'release_length_range_m': SWEEP_RANGE, 'repeats': repeats,
                         'wall_s': {'1': walls[1], '2': walls[2]},
                         'calibration_s_per_run': per_run, 'estimate_200_both_s': estimate_200,
                         'outcomes': outcomes, 'failed_runs': len(results[1].failed),
                         'rows_identical_1_vs_2_workers': identical,
                         'sum_of_run_walls_s': {'1': run_walls[1], '2': run_walls[2]},
                         'first_last_outcome': [results[1].rows[0]['probe_outcome'],
                                                results[1].rows[-1]['probe_outcome']]}
        label = (f'{runs} release lengths 100-2000 km' +
                 (' (SCALED: 40 of the asked 200)' if scaled else ''))
        self.add(6, label, f'sweep wall s (median of {repeats} sweeps each)',
                 {'1 worker': w1, '2 workers': w2, 's/run (1 worker)': w1 / runs,
                  "sum of the runs' own walls, 1 / 2 workers":
                      f'{run_walls[1]:.2f} / {run_walls[2]:.2f} s',
                  'outcomes': ', '.join(f'{k} {v}' for k, v in sorted(outcomes.items())),
                  'same rows': 'yes' if identical else 'NO'},
                 ratio, '2 workers/1 worker')
        self.target('sweep_ratio', 'sweep wall 2 workers / 1 worker < 0.6', round(ratio, 3),
                    TARGETS['sweep_ratio'], ratio < TARGETS['sweep_ratio'], '')

    # --- profiles ---------------------------------------------------------------------------

    def profile_slow_paths(self):
        missed = {t['name'] for t in self.targets if not t['met']}
        if {'core_vs_scipy', 'sweep_ratio'} & missed:
            self.log('profile: core (hovering-ascent)')
            sc = scenario_mod.load('hovering-ascent')
            profiler = cProfile.Profile()
            profiler.enable()
            simulate(sc)
            profiler.disable()
            stats = pstats.Stats(profiler, stream=io.StringIO())
            self.profiles['core'] = {
                'what': 'cProfile of simulate(hovering-ascent) in the bench process',
                'because': sorted({'core_vs_scipy', 'sweep_ratio'} & missed),
                'total_s': round(stats.total_tt, 3),
                'top5_cumulative': top_entries(stats, 'cumulative', 5),
                'top8_tottime': top_entries(stats, 'tottime', 8)}
        if 'graph_vs_core' in missed:
            self.log('profile: graph (classical-ascent truncated)')
            bag = self.tmp / 'graph-profile'
            prof = self.tmp / 'graph.prof'
            extra = ('--set', 'reel_target_m=20000.0')
            code, wall, logfile = self.launch('classical-ascent', bag, extra, profile_to=prof)
            if prof.exists():
                stats = pstats.Stats(str(prof), stream=io.StringIO())
                self.profiles['graph'] = {
                    'what': 'cProfile (main thread) of `launch classical-ascent --set '
                            'reel_target_m=20000.0` (40,000 sim s, one process, lockstep, '
                            'recording), run as python -m cProfile -m phobos_elevator_ros.cli',
                    'because': ['graph_vs_core'], 'exit_status': code,
                    'total_s': round(stats.total_tt, 3),
                    'top5_cumulative': top_entries(stats, 'cumulative', 5),
                    'top8_tottime': top_entries(stats, 'tottime', 8)}
            else:
                self.profiles['graph'] = {'error': logfile.read_text()[-2000:]}

    # --- output -----------------------------------------------------------------------------

    def print_table(self, meta, out):
        lines = [('row', 'case', 'measured', 'ratio')]
        for line in self.table:
            ratio = (f'{line["ratio_name"]} {fmt(line["ratio"])}'
                     if line['ratio'] is not None else '')
            lines.append((str(line['row']), line['case'], f'{line["metric"]}: {line["text"]}',
                          ratio))
        widths = [min(max(len(cells[i]) for cells in lines), cap) for i, cap in
                  enumerate((3, 42, 200, 40))]
        print()
        print(f'phobos_elevator_ros benchmarks ({meta["started_utc"]}, {meta["cpus"]} CPUs, '
              f'load {meta["load_average_start"][0]} -> {meta["load_average_end"][0]}, '
              f'medians of {meta["reps"]}, total {meta["total_wall_s"]} s)')
        for i, cells in enumerate(lines):
            print(' | '.join(cells[j].ljust(widths[j]) for j in range(4)).rstrip())
            if i == 0:
                print('-+-'.join('-' * w for w in widths))
        if self.targets:
            print()
            print('targets:')
            for t in self.targets:
                print(f'  [{"met" if t["met"] else "NOT met"}] {t["target"]}: '
                      f'{fmt(t["measured"])} {t["unit"]} (threshold {fmt(t["threshold"])})')
        for name, prof in self.profiles.items():
            print()
            print(f'profile {name}: {prof.get("what", "")}')
            for title, key in (('top 5 cumulative', 'top5_cumulative'),
                               ('top 5 self time', 'top8_tottime')):
                print(f'  {title}:')
                for entry in prof.get(key, [])[:5]:
                    print(f'    cum {entry["cumtime_s"]:8.3f} s  self {entry["tottime_s"]:7.3f} s'
                          f'  {entry["ncalls"]:>9}  {entry["function"]}')
            if 'error' in prof:
                print('  ' + prof['error'])
        for note in self.notes:
            print(f'note: {note}')
        print(f'\nwritten to {out}')


def _git_state() -> dict:
    """Return the commit measured and the files changed on top of it (others edit the tree)."""
    def git(*args):
        try:
            return subprocess.run(['git', *args], cwd=str(HERE.parent), capture_output=True,
                                  text=True, timeout=10).stdout
        except (OSError, subprocess.SubprocessError):
            return ''
    changed = [line[3:] for line in git('status', '--porcelain').splitlines()
               if not line[3:].startswith('bench/')]
    return {'head': git('rev-parse', '--short', 'HEAD').strip(),
            'changed_outside_bench': changed}


def _json_default(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value))
