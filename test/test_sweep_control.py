"""Sweeps of a feedback law's gains.

The rows carry the control figures, the plot shows the region that meets the targets; the retrieval
comparison figure.
"""

import numpy as np
from phobos_elevator_ros import parameter_sweep, plotting
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate


def test_gain_sweep_tells_the_runs_that_meet_the_targets(tmp_path):
    varied = [parameter_sweep.parse_vary('damping_gain=0:2:2'),
              parameter_sweep.parse_vary('lean_angle_rad=0.05:0.05:1')]
    result = parameter_sweep.run_sweep('hovering-retrieval-controlled', {}, varied, workers=1)
    undamped, damped = result.rows
    assert not undamped['error'] and not damped['error']
    assert not parameter_sweep.meets_control_targets(undamped)
    assert parameter_sweep.meets_control_targets(damped)
    assert damped['arrival_s'] > 0 and damped['max_abs_swing_rad'] <= 0.15
    assert parameter_sweep.is_control_sweep(result)
    fig = parameter_sweep.figure_control_sweep(result)
    meets, misses = fig.axes[0].collections
    assert meets.get_offsets().tolist() == [[2.0, 0.05]]
    assert misses.get_offsets().tolist() == [[0.0, 0.05]]
    out = parameter_sweep.write_outputs(result, tmp_path / 'out')
    assert (out / 'sweep.png').stat().st_size > 0


def test_retrieval_comparison_sets_both_runs_side_by_side():
    runs = {name: simulate(scenario.load(name)).series
            for name in ('hovering-descent', 'hovering-retrieval-controlled')}
    swing, tension = plotting.figure_retrieval_comparison(runs).axes
    for ax, key in ((swing, 'theta2_rad'), (tension, 'tension2_N')):
        lines = ax.get_lines()[:2]
        assert [line.get_label() for line in lines] == list(runs)
        for line, series in zip(lines, runs.values()):
            y = np.abs(series[key]) if key == 'theta2_rad' else series[key]
            assert np.array_equal(line.get_ydata(), y)
