"""Tests of phobos_elevator_ros.plotting: PNG output, figure contents and unit choices."""

from types import SimpleNamespace

from matplotlib.image import imread
import numpy as np
from phobos_elevator_ros import plotting
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
import pytest

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
SERIES_PX = (900, 1200)   # rows, columns: SERIES_SIZE at 150 dpi
DAY = 86400.0


def synthetic_series(duration_s: float, n: int = 200) -> dict:
    """Equal-length columns of simulation.COLUMNS with recognisable values."""
    t = np.linspace(0.0, duration_s, n)
    series = {name: np.zeros(n) for name in simulation.COLUMNS}
    series.update(t_s=t, theta1_rad=0.1 * np.sin(t / 3000.0), theta2_rad=0.2 * np.cos(t / 3000.0),
                  tension1_N=1.0 + np.linspace(0.0, 2.0, n), tension2_N=np.linspace(-0.1, 1.5, n),
                  l1_m=np.full(n, 10e3), l2_m=np.linspace(10.0, 500e3, n),
                  l2_rate_mps=np.full(n, 0.5))
    return series


def synthetic_envelope(duration_s: float, n: int = 20) -> dict:
    t = np.linspace(0.05, 0.95, n) * duration_s
    return {'t_s': t, 'l2_m': np.linspace(100.0, 4e5, n), 'numeric_rad': np.linspace(0.2, 0.05, n),
            'adiabatic_rad': np.linspace(0.18, 0.04, n), 'constant': np.float64(1.0)}


def assert_png(path, shape=SERIES_PX):
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert imread(path).shape[:2] == shape


def lines_by_gid(ax) -> dict:
    return {line.get_gid(): line for line in ax.get_lines() if line.get_gid()}


@pytest.mark.parametrize('duration_s, unit', [(600.0, 's'), (2 * 3600.0, 's'), (10 * 3600.0, 'h'),
                                              (72 * 3600.0, 'h'), (4 * DAY, 'd'), (35 * DAY, 'd')])
def test_time_unit_follows_duration(duration_s, unit):
    assert plotting.time_unit(duration_s)[0] == unit
    assert plotting.time_unit(duration_s)[1] == {'s': 1.0, 'h': 3600.0, 'd': DAY}[unit]


@pytest.mark.parametrize('duration_s, label', [(20 * 3600.0, 'time (h)'), (30 * DAY, 'time (d)')])
def test_time_axis_is_scaled_and_labelled(duration_s, label):
    series = synthetic_series(duration_s)
    fig = plotting.figure_tensions(series, 'demo')
    (ax,) = fig.axes
    scale = 3600.0 if label.endswith('(h)') else DAY
    assert ax.get_xlabel() == label
    assert ax.get_lines()[0].get_xdata() == pytest.approx(series['t_s'] / scale)
    assert ax.get_xlim() == pytest.approx((0.0, duration_s / scale))


def test_plot_angles_writes_png_without_envelope(tmp_path):
    series = synthetic_series(20 * 3600.0)
    path = plotting.plot_angles(series, tmp_path / 'angles.png', 'demo-run', envelope={})
    assert path == tmp_path / 'angles.png'
    assert_png(path)
    ax1, ax2 = plotting.figure_angles(series, 'demo-run').axes
    assert ax1.get_lines()[0].get_ydata() == pytest.approx(series['theta1_rad'])
    assert ax2.get_lines()[0].get_ydata() == pytest.approx(series['theta2_rad'])
    assert len(ax2.get_lines()) == 1 and ax2.get_legend() is None
    assert ax1.get_shared_x_axes().joined(ax1, ax2)
    assert 'demo-run' in plotting.figure_angles(series, 'demo-run').get_suptitle()


def test_envelope_lines_on_theta2_panel():
    duration = 30 * DAY
    series, envelope = synthetic_series(duration), synthetic_envelope(duration)
    ax1, ax2 = plotting.figure_angles(series, 'hovering-ascent', envelope).axes
    lines = lines_by_gid(ax2)
    assert set(lines) == {'adiabatic_rad+', 'adiabatic_rad-', 'numeric_rad+', 'numeric_rad-'}
    assert not lines_by_gid(ax1)
    for key, style in (('adiabatic_rad', '--'), ('numeric_rad', ':')):
        for sign in (1, -1):
            line = lines[key + ('+' if sign > 0 else '-')]
            assert line.get_linestyle() == style
            assert line.get_xdata() == pytest.approx(envelope['t_s'] / DAY)
            assert line.get_ydata() == pytest.approx(sign * envelope[key])
    legend = [text.get_text() for text in ax2.get_legend().get_texts()]
    assert len(legend) == 3 and any('A(l)' in text for text in legend)


def test_tensions_zero_line_and_png(tmp_path):
    series = synthetic_series(5 * DAY)
    (ax,) = plotting.figure_tensions(series, 'demo').axes
    t1, t2 = ax.get_lines()[:2]
    assert t1.get_ydata() == pytest.approx(series['tension1_N'])
    assert t2.get_ydata() == pytest.approx(series['tension2_N'])
    assert np.all(np.asarray(lines_by_gid(ax)['zero'].get_ydata()) == 0.0)
    assert ax.get_ylabel() == 'tension (N)'
    assert_png(plotting.plot_tensions(series, tmp_path / 't.png', 'demo'))


def test_lengths_in_km_and_rates_in_mps(tmp_path):
    series = synthetic_series(10 * DAY)
    ax1, ax2 = plotting.figure_lengths(series, 'demo').axes
    assert ax1.get_lines()[1].get_ydata() == pytest.approx(series['l2_m'] / 1e3)
    assert ax1.get_lines()[0].get_ydata() == pytest.approx(np.full(200, 10.0))
    assert ax2.get_lines()[1].get_ydata() == pytest.approx(series['l2_rate_mps'])
    assert (ax1.get_ylabel(), ax2.get_ylabel()) == ('length (km)', 'rate (m/s)')
    assert_png(plotting.plot_lengths(series, tmp_path / 'l.png', 'demo'))


def fake_flight(outcome: str, radius_m: float) -> SimpleNamespace:
    phase = np.linspace(0.0, 2.0 * np.pi, 100)
    xy = np.column_stack([radius_m * np.cos(phase), radius_m * np.sin(phase)])
    states = np.hstack([xy, np.zeros_like(xy)])
    return SimpleNamespace(outcome=outcome, t=phase, inertial=states,
                           rotating=states + (5e3, 0, 0, 0))


def test_probe_trajectories_geometry_and_legend(tmp_path):
    flights = [('l2 = 500 km', fake_flight('orbit', 8.5e6)),
               ('l2 = 1500 km', fake_flight('mars_impact', 7.9e6))]
    fig = plotting.figure_probe_trajectories(flights, 3.3962e6, 9.376e6, 'Fig. 7', mars_x_m=5e3)
    ax_in, ax_rot = fig.axes
    for ax in (ax_in, ax_rot):
        radii = {p.get_gid(): p.get_radius() for p in ax.patches}
        assert radii == pytest.approx({'mars': 3.3962, 'phobos_orbit': 9.376})   # 10^3 km
        assert ax.get_aspect() == 1.0
    assert ax_in.get_lines()[0].get_xdata() == pytest.approx(flights[0][1].inertial[:, 0] * 1e-6)
    # rotating panel: Mars's offset removed, so the fake rotating track coincides with inertial
    rot = [line for line in ax_rot.get_lines() if len(line.get_xdata()) == 100]
    assert rot[1].get_xdata() == pytest.approx(flights[1][1].inertial[:, 0] * 1e-6)
    legend = [text.get_text() for text in ax_in.get_legend().get_texts()]
    assert 'l2 = 500 km (orbit)' in legend and 'l2 = 1500 km (mars_impact)' in legend
    path = plotting.plot_probe_trajectories(flights, tmp_path / 'p.png', 3.3962e6, 9.376e6,
                                            'Fig. 7')
    assert_png(path, shape=(975, 1950))


def test_write_figures_for_a_real_classical_run(tmp_path):
    result = simulate(scenario.from_parameters({'configuration': 'classical',
                                                      'reel_target_m': 5000.0}))
    out = tmp_path / 'new' / 'figures'
    paths = plotting.write_figures(result, out)
    assert [p.name for p in paths] == ['angles.png', 'tensions.png', 'lengths.png']
    assert sorted(p.name for p in out.iterdir()) == ['angles.png', 'lengths.png', 'tensions.png']
    for path in paths:
        assert_png(path)


def test_write_figures_adds_probe_png(tmp_path):
    series = synthetic_series(3 * DAY)
    result = SimpleNamespace(series=series, envelope=synthetic_envelope(3 * DAY),
                             summary={'scenario': 'release'}, probe=fake_flight('orbit', 8e6))
    paths = plotting.write_figures(result, tmp_path)   # tmp_path exists already: reused
    assert [p.name for p in paths] == ['angles.png', 'tensions.png', 'lengths.png', 'probe.png']
    assert_png(paths[-1], shape=(975, 1950))
