"""Monte Carlo sweeps: --sample draws reproducible by --seed, and their statistics.

The runs are a short hovering reel (1 km at 0.5 m/s); hold_time_s maps 1:1 onto t_end_s (the
run ends at the law's end plus the hold), so t_end_s carries the drawn distribution.
"""

import json
from statistics import NormalDist

from phobos_elevator_ros import cli, parameter_sweep
from phobos_elevator_ros.core.errors import ConfigurationError
import pytest

SHORT = {'configuration': 'hovering', 'reel_target_m': 1000.0, 'ramp_time_s': 25.0,
         'telemetry_rate_hz': 0.01, 'control_rate_hz': 0.01}
HOLD = parameter_sweep.parse_sample('hold_time_s=normal:500:50')


def sampled(seed, runs=120, samples=(HOLD,), workers=2, scheduler=None):
    return parameter_sweep.run_sweep('hovering-ascent', SHORT, [], workers=workers,
                                     scheduler=scheduler, samples=list(samples), runs=runs,
                                     seed=seed)


def outputs(result):
    return [{k: v for k, v in row.items() if k != 'wall_s'} for row in result.rows]


@pytest.fixture(scope='module')
def first():
    return sampled(7)


def test_the_same_seed_gives_the_same_draws_and_rows(first):
    again = sampled(7)
    assert outputs(again) == outputs(first)
    other = sampled(8, runs=20)
    assert [r['hold_time_s'] for r in other.rows] != [r['hold_time_s'] for r in first.rows][:20]
    # the draws are made once, before the runs go anywhere (local workers or Dask)
    assert parameter_sweep.draw_samples([HOLD], 120, 7) == [{'hold_time_s': r['hold_time_s']}
                                                  for r in first.rows]


def test_quantiles_of_a_drawn_normal_through_a_one_to_one_output(first):
    assert not first.failed
    stats = parameter_sweep.column_statistics(first.rows)
    base = min(r['t_end_s'] - r['hold_time_s'] for r in first.rows)
    holds = parameter_sweep.column_statistics([{**r, 't_end_s': r['hold_time_s']}
                                               for r in first.rows])
    law = NormalDist(500.0, 50.0)
    runs = len(first.rows)
    for q in ('q05', 'q50', 'q95'):
        # t_end = end of the law + hold: its quantiles are the hold's, shifted
        assert stats['t_end_s'][q] - base == pytest.approx(holds['t_end_s'][q], abs=1e-6)
        # and the drawn law's within 4 standard errors of a sample quantile
        p = int(q[1:]) / 100
        error = (p * (1 - p) / runs) ** 0.5 / law.pdf(law.inv_cdf(p))
        assert abs(holds['t_end_s'][q] - law.inv_cdf(p)) < 4 * error, q
    assert stats['t_end_s']['sd'] == pytest.approx(50.0, rel=0.15)
    assert stats['termination_reason'] == {'counts': {'completed': runs}}
    assert stats['t_end_s']['count'] == runs


def test_sampled_sweep_writes_its_draws_and_statistics(tmp_path, capsys):
    out = tmp_path / 'mc'
    args = [item for k, v in SHORT.items() for item in ('--set', f'{k}={v!r}')]
    assert cli.main(['sweep', 'hovering-ascent', *args, '--sample',
                     'hold_time_s=uniform:0:100', '--runs', '8', '--seed', '3', '--workers', '1',
                     '--out', str(out)]) == 0
    made = json.loads((out / 'sweep.json').read_text())
    assert made['seed'] == 3 and made['runs'] == 8
    assert made['sampled'] == ['hold_time_s=uniform:0.0:100.0']
    t_end = made['statistics']['t_end_s']
    assert t_end['q05'] <= t_end['q50'] <= t_end['q95'] and t_end['count'] == 8
    header = (out / 'sweep.csv').read_text().splitlines()[0].split(',')
    assert header[0] == 'hold_time_s'
    assert (out / 'sweep.png').read_bytes()[:4] == b'\x89PNG'
    assert '8 runs, 0 failed' in capsys.readouterr().out


@pytest.mark.parametrize('text', ['hold_time_s=gauss:1:2', 'hold_time_s=normal:1',
                                  'nope=normal:1:2', 'configuration=uniform:0:1',
                                  'hold_time_s=uniform:2:1', 'hold_time_s=normal:1:-1'])
def test_bad_sample_specs_are_refused(text):
    with pytest.raises(ConfigurationError, match='--sample'):
        parameter_sweep.parse_sample(text)


def test_a_dask_cluster_gives_the_local_rows_for_the_same_seed():
    distributed = pytest.importorskip('distributed')
    local = sampled(11, runs=12, workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = sampled(11, runs=12, scheduler=cluster.scheduler_address)
    assert outputs(remote) == outputs(local)


def test_a_probe_sweep_draws_its_landing_dispersion(tmp_path):
    rows = []
    for i in range(40):
        landed = i % 4 != 0
        row = dict.fromkeys(parameter_sweep.columns([], [HOLD]))
        row.update(error='', probe_outcome='mars_impact' if landed else 'time_limit',
                   termination_reason='released', entry_speed_mps=3850.0 + i,
                   entry_flight_path_angle_deg=-5.0 - 0.01 * i,
                   impact_downrange_km=16000.0 + 10.0 * i if landed else None)
        rows.append(row)
    result = parameter_sweep.SweepResult('probe-landing', [], rows, 1.0, '1 local process',
                               samples=[HOLD], seed=1)
    figure = parameter_sweep.figure_dispersion(result)
    histogram, scatter = figure.axes
    assert sum(patch.get_height() for patch in histogram.patches) == 30      # the landed ones
    assert sum(len(c.get_offsets()) for c in scatter.collections) == 40
    assert '30 of 40 runs landed' in figure.texts[0].get_text()
    stats = parameter_sweep.column_statistics(rows)
    assert stats['probe_outcome'] == {'counts': {'mars_impact': 30, 'time_limit': 10}}
    assert stats['impact_downrange_km']['count'] == 30
    figure = parameter_sweep.plot_sweep(result, tmp_path / 'sweep.png')
    assert figure.read_bytes()[:4] == b'\x89PNG'
