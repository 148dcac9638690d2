"""The elevator's scene as `visualization_msgs/MarkerArray`, all in `phobos_fixed`, for RViz
and Foxglove (fixed frame `phobos_fixed`, no TF tree needed).

Markers (namespace, id), every one re-sent with each sample so that a bag opened at any
instant shows the whole scene:
- `tether` 1, 2: a LINE_STRIP per segment through the anchor, the nodes and the masses, each
  vertex coloured by the tension of the element that ends there (`tension_color`);
- `masses` 1 (climber or station), 2 (end-mass, deleted at the release): spheres;
- `phobos` 0: Phobos's triaxial ellipsoid to scale, long axis towards Mars;
- `mars` 0: Mars's sphere to scale at its distance; `mars` 1: a label with the distance;
- `l1` 0, 1: a sphere and a label at the Mars-Phobos L1 point;
- `probe` 0: after a release, the probe's path (its odometry carried into `phobos_fixed`).
Sizes of the spheres and lines are display choices: a fraction of the scene's extent.
`Scene` builds the markers once and updates them in place at each sample (constructing
visualization_msgs objects anew costs more than publishing them).
"""

import math

from geometry_msgs.msg import Point
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from . import conversions as conv
from . import interfaces as ifc
from .core import constants

# the colour ramp of tension / breaking load, in the square root of it (low loads, the usual
# ones, stay distinguishable): blue, cyan, green, yellow, red at 0, 1/16, 1/4, 9/16, 1
RAMP = ((0.0, 0.0, 1.0), (0.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 1.0, 0.0), (1.0, 0.0, 0.0))
SLACK_COLOR = (0.5, 0.5, 0.5)          # an element at zero tension
OVERLOAD_COLOR = (1.0, 0.0, 1.0)       # beyond the breaking load
PROBE_PATH_POINTS = 2000       # the probe's path keeps at most this many points, the latest
PHOBOS_SEMI_AXES = (constants.PHOBOS_LONG_SEMI_AXIS, constants.PHOBOS_INTERMEDIATE_SEMI_AXIS,
                    constants.PHOBOS_SHORT_SEMI_AXIS)


def tension_color(tension: float, breaking_load: float) -> tuple:
    """(r, g, b) of a tension: grey when slack, the ramp over sqrt(T / breaking load)."""
    if tension <= 0.0:
        return SLACK_COLOR
    x = math.sqrt(tension / breaking_load)
    if x > 1.0:
        return OVERLOAD_COLOR
    k = min(int(x * (len(RAMP) - 1)), len(RAMP) - 2)
    w = x * (len(RAMP) - 1) - k
    return tuple((1.0 - w) * a + w * b for a, b in zip(RAMP[k], RAMP[k + 1]))


def _rgba(rgb, alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=alpha)


def _marker(ns: str, marker_id: int, kind: int, rgb=(1.0, 1.0, 1.0), scale=(1.0, 1.0, 1.0),
            at=(0.0, 0.0, 0.0)) -> Marker:
    m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    m.header.frame_id = ifc.PHOBOS_FIXED
    _place(m, at)
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
    m.color = _rgba(rgb)
    return m


def _place(m: Marker, at) -> None:
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in at)


def _size(m: Marker, size: float) -> None:
    m.scale.x = m.scale.y = m.scale.z = size


def _set_points(m: Marker, points) -> None:
    """The marker's points set to `points`, reusing the Point objects it has."""
    have = m.points
    if len(have) != len(points):
        m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points]
        return
    for q, p in zip(have, points):
        q.x, q.y, q.z = float(p[0]), float(p[1]), float(p[2])


class Scene:
    """The markers of a run, updated in place at each sample."""

    def __init__(self, breaking_load: float, mars_radius: float, l1_distance: float):
        self.breaking_load = breaking_load
        self.l1_distance = l1_distance
        self.tether = [_marker('tether', k, Marker.LINE_STRIP) for k in (1, 2)]
        self.masses = [_marker('masses', k, Marker.SPHERE) for k in (1, 2)]
        self.phobos = _marker('phobos', 0, Marker.SPHERE, (0.55, 0.45, 0.4),
                              [2.0 * a for a in PHOBOS_SEMI_AXES])
        self.mars = _marker('mars', 0, Marker.SPHERE, (0.8, 0.35, 0.2), (2.0 * mars_radius,) * 3)
        self.mars_radius = mars_radius
        self.mars_label = _marker('mars', 1, Marker.TEXT_VIEW_FACING)
        self.l1 = _marker('l1', 0, Marker.SPHERE, at=(-l1_distance, 0.0, 0.0))
        self.l1_label = _marker('l1', 1, Marker.TEXT_VIEW_FACING)
        self.l1_label.text = f'L1: {l1_distance / 1e3:,.1f} km'
        self.probe = _marker('probe', 0, Marker.LINE_STRIP)
        self._colour_cache = {}

    def _colour(self, tension: float) -> ColorRGBA:
        c = self._colour_cache.get(tension)
        if c is None:
            if len(self._colour_cache) > 4096:
                self._colour_cache.clear()
            c = self._colour_cache[tension] = _rgba(tension_color(tension, self.breaking_load))
        return c

    def add_probe_point(self, p) -> None:
        """A point (x, y, z) of the probe's path, in phobos_fixed."""
        points = self.probe.points
        points.append(Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))
        if len(points) > PROBE_PATH_POINTS:
            del points[0]

    def update(self, stamp_ns: int, sample, mars_distance: float) -> MarkerArray:
        """The scene at one sample (`core.elevator_model.Sample`), Mars at mars_distance (m)
        from Phobos's centre along -x."""
        pts = sample.points
        span = max(float(np.abs(pts[:, :2]).max()), 1e4)
        size = max(0.01 * span, 2e3)               # sphere diameter, m
        width = max(0.002 * span, 2e2)             # line width, m
        split = sample.first_of_segment2           # element e ends at point e + 1
        for k, (first, last) in enumerate(((0, split), (split, pts.shape[0] - 1))):
            m = self.tether[k]
            m.action = Marker.ADD if last > first else Marker.DELETE
            if last > first:
                m.scale.x = width
                _set_points(m, pts[first:last + 1])
                # a strip's first vertex takes its first element's colour
                tensions = sample.element_tensions
                m.colors = [self._colour(float(tensions[e]))
                            for e in [first, *range(first, last)]]
        for k, m in enumerate(self.masses):
            m.action = Marker.ADD if k < len(sample.masses) else Marker.DELETE
            if k < len(sample.masses):
                _size(m, size)
                _place(m, pts[sample.masses[k]])
        _place(self.mars, (-mars_distance, 0.0, 0.0))
        label = self.mars_label
        label.scale.z = 20 * size
        _place(label, (-mars_distance + self.mars_radius, 0.0, 2.0 * size))
        label.text = f'Mars: {mars_distance / 1e3:,.1f} km'
        _size(self.l1, size)
        self.l1_label.scale.z = 10 * size
        _place(self.l1_label, (-self.l1_distance, 0.0, 2.0 * size))
        markers = [*self.tether, *self.masses, self.phobos, self.mars, label, self.l1,
                   self.l1_label]
        if self.probe.points:
            self.probe.scale.x = width
            markers.append(self.probe)
        stamp = conv.to_time(stamp_ns)
        for m in markers:
            m.header.stamp = stamp
        return MarkerArray(markers=markers)
