"""Figures of a run in the style of the paper's Figs. 3-7, written as PNG files.

Built on the object-oriented `matplotlib.figure.Figure` API with the Agg canvas: no pyplot, no
global state, safe in nodes and tests. Each `figure_*` function builds and returns a Figure (for
inspection); each `plot_*` function writes it at DPI dots per inch and returns the path.
Axes are in SI units except time (s, h or d, chosen from the run's duration), tether lengths
(km) and trajectories (thousands of km).
"""

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
import numpy as np

from .core.environment import constants

DPI = 150
SERIES_SIZE = (8.0, 6.0)      # inches: 1200 x 900 px at DPI
PROBE_SIZE = (13.0, 6.5)      # inches: 1950 x 975 px at DPI
# (unit, seconds per unit, longest duration shown in that unit)
TIME_UNITS = (('s', 1.0, 2 * 3600.0), ('h', 3600.0, 72 * 3600.0), ('d', 86400.0, np.inf))


def time_unit(duration_s: float) -> tuple[str, float]:
    """Return the unit ('s', 'h' or 'd') and its length in seconds for a run lasting duration_s."""
    return next((name, scale) for name, scale, longest in TIME_UNITS if duration_s <= longest)


def _new_figure(rows: int, title: str, size=SERIES_SIZE, sharex=True, cols=1):
    fig = Figure(figsize=size, layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False).ravel()
    fig.suptitle(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def _time_figure(series: dict, rows: int, title: str):
    """`rows` panels sharing a time axis: (fig, axes, t in the chosen unit, s per unit)."""
    t = np.asarray(series['t_s'], dtype=float)
    unit, scale = time_unit(float(t[-1] - t[0]))
    fig, axes = _new_figure(rows, title)
    axes[-1].set_xlabel(f'time ({unit})')
    axes[-1].set_xlim(t[0] / scale, t[-1] / scale)
    return fig, axes, t / scale, scale


def _save(fig: Figure, path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=DPI, format='png')
    return path


def figure_angles(series: dict, scenario_name: str, envelope: dict | None = None) -> Figure:
    """Deflection angles th1 (top) and th2 (bottom) against time: paper Figs. 3a, 4a, 5a-b, 6a-b.

    With a non-empty hovering `envelope`, the th2 panel also shows +-A(l) of eq. (71) dashed and
    the numerically measured envelope dotted.
    """
    title = f'{scenario_name}: tether deflection angles'
    fig, (ax1, ax2), t, scale = _time_figure(series, 2, title)
    ax1.plot(t, series['theta1_rad'], lw=0.6, color='C0')
    ax1.set_ylabel(r'$\theta_1$ (rad)')
    ax2.plot(t, series['theta2_rad'], lw=0.6, color='C1', label=r'$\theta_2$')
    ax2.set_ylabel(r'$\theta_2$ (rad)')
    if envelope:
        te = np.asarray(envelope['t_s'], dtype=float) / scale
        for key, style, color, label in (('adiabatic_rad', '--', 'k', r'$\pm A(l)$, eq. (71)'),
                                         ('numeric_rad', ':', 'C3', 'numerical envelope')):
            values = np.asarray(envelope[key], dtype=float)
            ax2.plot(te, values, style, color=color, lw=1.4, label=label, gid=f'{key}+')
            ax2.plot(te, -values, style, color=color, lw=1.4, gid=f'{key}-')
        ax2.legend(loc='upper right', fontsize='small')
    return fig


def figure_tensions(series: dict, scenario_name: str) -> Figure:
    """Tether tensions T1 and T2 against time, with the slack line T = 0: Figs. 3b, 4b, 5c, 6c."""
    fig, (ax,), t, _ = _time_figure(series, 1, f'{scenario_name}: tether tensions')
    ax.plot(t, series['tension1_N'], lw=0.8, label='$T_1$')
    ax.plot(t, series['tension2_N'], lw=0.8, label='$T_2$')
    ax.axhline(0.0, color='k', lw=0.8, gid='zero')
    ax.set_ylabel('tension (N)')
    ax.legend(loc='best', fontsize='small')
    return fig


def figure_lengths(series: dict, scenario_name: str) -> Figure:
    """Tether lengths l1, l2 (km, top) and reel rates (m/s, bottom) against time.

    The reel law behind Figs. 3-6 (eqs. 44-46).
    """
    fig, (ax1, ax2), t, _ = _time_figure(series, 2, f'{scenario_name}: tether lengths and rates')
    for i in (1, 2):
        ax1.plot(t, np.asarray(series[f'l{i}_m']) / 1e3, label=f'$l_{i}$')
        ax2.plot(t, series[f'l{i}_rate_mps'], label=f'$\\dot l_{i}$')
    ax1.set_ylabel('length (km)')
    ax2.set_ylabel('rate (m/s)')
    ax1.legend(loc='best', fontsize='small')
    ax2.legend(loc='best', fontsize='small')
    return fig


def figure_probe_trajectories(flights, mars_radius_m: float, phobos_orbit_radius_m: float,
                              title: str, mars_x_m: float = 0.0) -> Figure:
    """Free-flight probe trajectories after release (Fig. 7), Mars-centred, in 10^3 km.

    Left: the inertial (non-rotating) frame, flight.inertial[:, :2]. Right: the rotating frame,
    flight.rotating[:, :2] shifted by -mars_x_m (Mars's x in that frame: -mu a when circular).
    `flights` is a sequence of (label, ProbeFlight) pairs.
    """
    fig, (ax_in, ax_rot) = _new_figure(1, title, size=PROBE_SIZE, sharex=False, cols=2)[:2]
    k = 1e-6   # m -> 10^3 km
    for i, (label, flight) in enumerate(flights):
        style = {'color': f'C{i}', 'lw': 1.0}
        ax_in.plot(flight.inertial[:, 0] * k, flight.inertial[:, 1] * k,
                   label=f'{label} ({flight.outcome})', **style)
        ax_rot.plot((flight.rotating[:, 0] - mars_x_m) * k, flight.rotating[:, 1] * k, **style)
        for ax, xy in ((ax_in, flight.inertial), (ax_rot, flight.rotating - (mars_x_m, 0, 0, 0))):
            ax.plot(xy[0, 0] * k, xy[0, 1] * k, 'o', ms=4, color=f'C{i}')
    for ax, frame in ((ax_in, 'inertial frame'), (ax_rot, 'rotating frame')):
        ax.add_patch(Circle((0.0, 0.0), mars_radius_m * k, color='tab:red', alpha=0.6, lw=0,
                            label='Mars', gid='mars'))
        ax.add_patch(Circle((0.0, 0.0), phobos_orbit_radius_m * k, fill=False, ls='--',
                            color='0.4', lw=0.8, label="Phobos's orbit", gid='phobos_orbit'))
        ax.set_aspect('equal', adjustable='datalim')
        ax.set_title(f'Mars-centred, {frame}')
        ax.set_xlabel(r'$x$ ($10^3$ km)')
        ax.set_ylabel(r'$y$ ($10^3$ km)')
        ax.autoscale_view()
    ax_rot.plot(phobos_orbit_radius_m * k, 0.0, 'ks', ms=4, label='Phobos')
    ax_in.legend(loc='upper left', fontsize='small')
    ax_rot.legend(loc='upper left', fontsize='small')
    return fig


def plot_angles(series: dict, path, scenario_name: str, envelope: dict | None = None) -> Path:
    """Write figure_angles (Figs. 3a, 4a, 5a-b, 6a-b) to path."""
    return _save(figure_angles(series, scenario_name, envelope), path)


def plot_tensions(series: dict, path, scenario_name: str) -> Path:
    """Write figure_tensions (Figs. 3b, 4b, 5c, 6c) to path."""
    return _save(figure_tensions(series, scenario_name), path)


def plot_lengths(series: dict, path, scenario_name: str) -> Path:
    """Write figure_lengths (the reel law of Figs. 3-6) to path."""
    return _save(figure_lengths(series, scenario_name), path)


def plot_probe_trajectories(flights, path, mars_radius_m: float, phobos_orbit_radius_m: float,
                            title: str, mars_x_m: float = 0.0) -> Path:
    """Write figure_probe_trajectories (Fig. 7) to path."""
    return _save(figure_probe_trajectories(flights, mars_radius_m, phobos_orbit_radius_m, title,
                                           mars_x_m), path)


def figure_tether_shape(nodes: dict, scenario_name: str, count: int = 6) -> Figure:
    """Return the lumped tether's nodes at `count` instants, relative to the anchor.

    In the orbit plane (left, y against the distance towards Mars -x) and out of it (right, z
    against -x).
    """
    fig, axes = _new_figure(1, f'{scenario_name}: tether shape', sharex=False, cols=2)
    t = np.asarray(nodes['t_s'])
    instants = np.unique(t)
    unit, scale = time_unit(float(instants[-1] - instants[0]))
    picks = instants[np.unique(np.linspace(0, len(instants) - 1, count).round().astype(int))]
    for instant in picks:
        at = t == instant
        down = np.concatenate(([0.0], -np.asarray(nodes['dx_m'])[at])) / 1e3
        label = f't = {instant / scale:.3g} {unit}'
        for ax, key in zip(axes, ('dy_m', 'dz_m')):
            ax.plot(np.concatenate(([0.0], np.asarray(nodes[key])[at])) / 1e3, down, '.-',
                    label=label, markersize=3)
    for ax, name in zip(axes, ('y (km), in the orbit plane', 'z (km), out of the plane')):
        ax.set_xlabel(name)
        ax.set_ylabel('towards Mars from the anchor, -x (km)')
        ax.invert_yaxis()
    axes[0].legend(fontsize='small')
    return fig


def figure_tether_tension(nodes: dict, scenario_name: str) -> Figure:
    """Tension of every element (colour) against time and arc position from the anchor."""
    t = np.asarray(nodes['t_s'])
    unit, scale = time_unit(float(t[-1] - t[0]))
    fig, axes = _new_figure(1, f'{scenario_name}: tension along the tether')
    ax = axes[0]
    points = ax.scatter(t / scale, np.asarray(nodes['arc_m']) / 1e3,
                        c=nodes['tension_above_N'], s=4, cmap='viridis', marker='s')
    fig.colorbar(points, ax=ax, label='tension of the element above the node (N)')
    ax.set_xlabel(f'time ({unit})')
    ax.set_ylabel('unstretched arc from the anchor (km)')
    return fig


def plot_tether_shape(nodes: dict, path, scenario_name: str) -> Path:
    return _save(figure_tether_shape(nodes, scenario_name), path)


def figure_probe_descent(flight, mars_radius_m: float, rotation_rate: float, top_m: float,
                         title: str) -> Figure:
    """Plot the probe's descent through the air.

    Altitude against downrange (from the point below the release, Mars-fixed), and the speed
    relative to the air and the aerodynamic deceleration against altitude, below `top_m`.
    """
    from .core.probe.propagator import TABLE_COLUMNS
    fig, axes = _new_figure(1, title, size=PROBE_SIZE, sharex=False, cols=3)
    column = {name: flight.table[:, i] for i, name in enumerate(TABLE_COLUMNS)}
    angle = np.unwrap(column['inertial_angle_rad'])
    downrange = (angle - angle[0] - rotation_rate * flight.t) * mars_radius_m / 1e3
    air = column['altitude_m'] <= top_m
    h = column['altitude_m'][air] / 1e3
    axes[0].plot(downrange[air], h, color='C0')
    axes[0].set_xlabel('downrange from below the release (km)')
    axes[1].plot(column['airspeed_mps'][air] / 1e3, h, color='C1')
    axes[1].set_xlabel('speed relative to the air (km/s)')
    axes[2].plot(column['deceleration_mps2'][air], h, color='C3')
    axes[2].set_xlabel('aerodynamic deceleration (m/s^2)')
    for ax in axes:
        ax.set_ylabel('altitude (km)')
        ax.grid(True, alpha=0.3)
    return fig


def plot_tether_tension(nodes: dict, path, scenario_name: str) -> Path:
    return _save(figure_tether_tension(nodes, scenario_name), path)


def write_figures(result, out_dir) -> list[Path]:
    """Write angles.png, tensions.png.

    lengths.png (and probe.png after a release, and for a lumped tether tether_shape.png and
    tether_tension.png) to out_dir.

    `result` needs series, envelope, summary and probe (a SimulationResult); the geometry of the
    probe plot comes from result.scenario when present, else from the constants' defaults.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = result.summary.get('scenario', 'run')
    paths = [plot_angles(result.series, out / 'angles.png', name, result.envelope),
             plot_tensions(result.series, out / 'tensions.png', name),
             plot_lengths(result.series, out / 'lengths.png', name)]
    nodes = getattr(result, 'nodes', None)
    if nodes:
        paths += [plot_tether_shape(nodes, out / 'tether_shape.png', name),
                  plot_tether_tension(nodes, out / 'tether_tension.png', name)]
    if result.probe is not None:
        s = getattr(result, 'scenario', None)
        mars_radius = getattr(s, 'mars_radius_m', constants.MARS_EQUATORIAL_RADIUS)
        a = getattr(s, 'semi_major_axis_m', constants.PHOBOS_SEMI_MAJOR_AXIS)
        gm_mars = getattr(s, 'gm_mars_m3ps2', constants.GM_MARS)
        gm_phobos = getattr(s, 'gm_phobos_m3ps2', constants.GM_PHOBOS)
        mu = gm_phobos / (gm_mars + gm_phobos)
        label = f"release at l2 = {result.series['l2_m'][-1] / 1e3:.0f} km"
        descent = getattr(result.probe, 'descent', None) or {}
        if descent.get('peak_deceleration_mps2') is not None:
            top = mars_radius + s.entry_interface_altitude_m
            paths.append(_save(figure_probe_descent(
                result.probe, mars_radius, s.mars_rotation_rate_radps, top - mars_radius,
                f'{name}: the probe through the air ({label})'), out / 'probe.png'))
            return paths
        paths.append(plot_probe_trajectories([(label, result.probe)], out / 'probe.png',
                                             mars_radius, a, f'{name}: probe after release',
                                             mars_x_m=-mu * a))
    return paths


def figure_retrieval_comparison(runs: dict) -> Figure:
    """Plot retrievals side by side, {label: series}.

    |th2| against l2 (left, l2 shrinking to the right) and T2 against time (right), e.g. the
    paper's constant-speed law (hovering-descent) and the libration_damping law
    (hovering-retrieval-controlled).
    """
    fig, (swing, tension) = _new_figure(1, 'End-mass retrieval: constant speed vs feedback',
                                        size=(13.0, 5.5), sharex=False, cols=2)
    longest = max(float(series['t_s'][-1]) for series in runs.values())
    unit, scale = time_unit(longest)
    for i, (label, series) in enumerate(runs.items()):
        swing.plot(series['l2_m'] / 1e3, np.abs(series['theta2_rad']), color=f'C{i}', lw=0.6,
                   label=label)
        tension.plot(series['t_s'] / scale, series['tension2_N'], color=f'C{i}', lw=0.6,
                     label=label)
    swing.set_xscale('log')
    swing.invert_xaxis()
    swing.set_xlabel('l2 (km)')
    swing.set_ylabel('|theta2| (rad)')
    tension.axhline(0.0, color='k', lw=0.8)
    tension.set_xlabel(f'time ({unit})')
    tension.set_ylabel('T2 (N)')
    tension.set_yscale('symlog', linthresh=1e-2)
    for ax in (swing, tension):
        ax.legend(fontsize='small')
    return fig


def plot_retrieval_comparison(runs: dict, path) -> Path:
    return _save(figure_retrieval_comparison(runs), path)
