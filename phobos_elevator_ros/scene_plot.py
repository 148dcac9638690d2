"""scene.png: the elevator's scene drawn from a bag's /elevator/markers alone.

The markers (docs/topics.md, "Seeing the elevator") at a few instants of the run, in
`phobos_fixed` to scale (km): the tether strips (`tether` 1, 2), the masses (`masses` 1, 2),
Phobos's ellipsoid (`phobos` 0, its x-y or x-z section), the direction of Mars (`mars` 0, far
beyond the scene at -x: an arrow with its distance), the L1 point (`l1` 0) and, after a
release, the probe's path (`probe` 0) where it crosses the view. The orbit plane (x-y) always;
the plane through the orbit normal (x-z) too when a strip has inner vertices (a lumped
tether, which may leave the plane).
"""

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse
import numpy as np

from . import interfaces as ifc
from .bag.reader import read_messages
from .plotting import DPI, time_unit

INSTANTS = 5                  # the run's first and last recorded scene, and evenly between
ADD = 0                       # visualization_msgs/Marker.ADD


def scene_instants(bag, count: int = INSTANTS) -> list[dict]:
    """Return `count` recorded scenes, evenly spread over the run (first and last included).

    Each {'t_s', 'tether': {id: (n, 3) array}, 'masses': {id: (3,)}, 'phobos': semi-axes (3,),
    'mars': (distance m, radius m), 'l1': (3,) or None, 'probe': (n, 3) or None}, metres in
    phobos_fixed; a deleted marker (the end-mass after a release) is absent.
    """
    arrays = [msg for _, _, _, _, msg in read_messages(bag, [ifc.MARKERS])]
    if not arrays:
        raise ValueError(f'{bag}: no {ifc.MARKERS} recorded')
    picks = sorted(set(np.linspace(0, len(arrays) - 1, min(count, len(arrays))).round()
                       .astype(int).tolist()))
    return [_scene(arrays[k]) for k in picks]


def _scene(array) -> dict:
    found = {(m.ns, m.id): m for m in array.markers if m.action == ADD}
    stamp = array.markers[0].header.stamp

    def points(m):
        return np.array([(p.x, p.y, p.z) for p in m.points]).reshape(-1, 3)

    def at(m):
        return np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
    mars = found[('mars', 0)]
    return {
        't_s': stamp.sec + stamp.nanosec * 1e-9,
        'tether': {k: points(found[('tether', k)]) for k in (1, 2) if ('tether', k) in found},
        'masses': {k: at(found[('masses', k)]) for k in (1, 2) if ('masses', k) in found},
        'phobos': np.array([found[('phobos', 0)].scale.x, found[('phobos', 0)].scale.y,
                            found[('phobos', 0)].scale.z]) / 2.0,
        'mars': (float(-at(mars)[0]), mars.scale.x / 2.0),
        'l1': at(found[('l1', 0)]) if ('l1', 0) in found else None,
        'probe': points(found[('probe', 0)]) if ('probe', 0) in found else None,
    }


def figure_scene(scenes: list[dict], title: str):
    """Return (Figure, drawn).

    drawn: {(plane, 'tether', id, t_s) or (plane, 'mass', id, t_s): (n, 2) array of the
    coordinates drawn, km}, plane 'xy' or 'xz', for a test to hold the picture to the bag.
    """
    lumped = any(len(strip) > 2 for s in scenes for strip in s['tether'].values())
    planes = ('xy', 'xz') if lumped else ('xy',)
    fig = Figure(figsize=(7.0 * len(planes), 6.5), layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(planes), squeeze=False)[0]
    fig.suptitle(title)
    drawn = {}
    unit, scale = time_unit(scenes[-1]['t_s'])
    for ax, plane in zip(axes, planes):
        j = 'xyz'.index(plane[1])
        for s, color in zip(scenes, _colors(len(scenes))):
            label = f't = {s["t_s"] / scale:,.1f} {unit}'
            for k, strip in s['tether'].items():
                xy = strip[:, [0, j]] / 1e3
                ax.plot(xy[:, 0], xy[:, 1], '-', color=color, lw=1.2 if k == 1 else 0.9,
                        label=label if k == 1 else None)
                drawn[(plane, 'tether', k, s['t_s'])] = xy
            for k, p in s['masses'].items():
                xy = p[[0, j]][None, :] / 1e3
                ax.plot(xy[:, 0], xy[:, 1], 'o' if k == 1 else 's', color=color, ms=5,
                        mec='black', mew=0.5)
                drawn[(plane, 'mass', k, s['t_s'])] = xy
        _frame(ax, scenes, plane, j)
    axes[0].legend(loc='best', fontsize=8, title='tether; masses 1 (o), 2 (□) at',
                   title_fontsize=8)
    return fig, drawn


def _colors(n: int):
    from matplotlib import colormaps
    return [colormaps['viridis'](x) for x in np.linspace(0.0, 0.85, n)]


def _frame(ax, scenes, plane: str, j: int) -> None:
    """Phobos, the view's limits (the tether's extent), L1, the probe, the arrow to Mars."""
    last = scenes[-1]
    semi = last['phobos']
    ax.add_patch(Ellipse((0.0, 0.0), 2 * semi[0] / 1e3, 2 * semi[j] / 1e3, color='#8c735f',
                         zorder=3, label='Phobos'))
    pts = np.vstack([strip for s in scenes for strip in s['tether'].values()] +
                    [np.diag(semi), -np.diag(semi)])[:, [0, j]] / 1e3
    low, high = pts.min(axis=0), pts.max(axis=0)
    half = max(0.55 * float(np.max(high - low)), 20.0)
    centre = (low + high) / 2.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect('equal')
    if last['l1'] is not None:
        l1 = last['l1'][[0, j]] / 1e3
        ax.plot(*l1, 'x', color='tab:red', ms=7)
        ax.annotate('L1', l1, textcoords='offset points', xytext=(4, 4), color='tab:red')
    probes = [s['probe'] for s in scenes if s['probe'] is not None]
    if probes:
        path = probes[-1][:, [0, j]] / 1e3
        ax.plot(path[:, 0], path[:, 1], ':', color='tab:orange', lw=1.0, label='probe')
    # Mars lies along -x, thousands of km beyond the view: an arrow in the lower left corner
    y = centre[1] - 0.9 * half
    ax.annotate(f'to Mars ({last["mars"][0] / 1e3:,.0f} km)', xy=(centre[0] - 0.95 * half, y),
                xytext=(centre[0] - 0.5 * half, y), color='#b85c38', fontsize=9, va='center',
                arrowprops={'arrowstyle': '->', 'color': '#b85c38'})
    ax.set_xlabel('x (km), phobos_fixed: away from Mars')
    ax.set_ylabel(f'{plane[1]} (km)' + (', along the orbit' if plane == 'xy' else
                                        ', orbit normal'))
    ax.set_title('orbit plane (x-y)' if plane == 'xy' else 'out of the plane (x-z)')
    ax.grid(True, lw=0.3)


def plot_scene(bag, path, title: str | None = None) -> tuple[Path, dict]:
    """Write scene.png from the bag's markers; return (its path, what figure_scene drew)."""
    scenes = scene_instants(bag)
    fig, drawn = figure_scene(scenes, title or f'{Path(bag).name}: the scene at '
                                               f'{len(scenes)} instants (/elevator/markers)')
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path, drawn
