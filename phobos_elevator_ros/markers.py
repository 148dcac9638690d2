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
Sizes of the spheres and lines are display choices: a fraction of the tether's length.
"""

import math

from geometry_msgs.msg import Point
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


def _marker(stamp_ns: int, ns: str, marker_id: int, kind: int, rgb=(1.0, 1.0, 1.0),
            scale=(1.0, 1.0, 1.0), at=(0.0, 0.0, 0.0)) -> Marker:
    m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    m.header.stamp = conv.to_time(stamp_ns)
    m.header.frame_id = ifc.PHOBOS_FIXED
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in at)
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
    m.color = _rgba(rgb)
    return m


def _deleted(stamp_ns: int, ns: str, marker_id: int) -> Marker:
    m = _marker(stamp_ns, ns, marker_id, Marker.SPHERE)
    m.action = Marker.DELETE
    return m


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def scene(stamp_ns: int, sample, breaking_load: float, mars_distance: float,
          mars_radius: float, l1_distance: float, probe_path=()) -> MarkerArray:
    """The scene at one sample (`core.elevator_model.Sample`): Mars at mars_distance (m)
    from Phobos's centre along -x, L1 at l1_distance; `probe_path` [(x, y, z)] in
    phobos_fixed."""
    pts = sample.points
    span = max(float(max(abs(pts[:, 0]).max(), abs(pts[:, 1]).max())), 1e4)
    size = max(0.01 * span, 2e3)               # sphere diameter, m
    width = max(0.002 * span, 2e2)             # line width, m
    markers = []
    split = sample.first_of_segment2           # element index = index of its end point - 1
    for segment, (first, last) in ((1, (0, split)), (2, (split, pts.shape[0] - 1))):
        if last <= first:
            markers.append(_deleted(stamp_ns, 'tether', segment))
            continue
        m = _marker(stamp_ns, 'tether', segment, Marker.LINE_STRIP, scale=(width, 0, 0))
        m.points = [_point(p) for p in pts[first:last + 1]]
        # a strip's first vertex takes its first element's colour
        elements = [first] + list(range(first, last))
        m.colors = [_rgba(tension_color(sample.element_tensions[e], breaking_load))
                    for e in elements]
        markers.append(m)
    for k in (0, 1):
        if k < len(sample.masses):
            markers.append(_marker(stamp_ns, 'masses', k + 1, Marker.SPHERE, (1.0, 1.0, 1.0),
                                   (size, size, size), pts[sample.masses[k]]))
        else:
            markers.append(_deleted(stamp_ns, 'masses', k + 1))
    markers.append(_marker(stamp_ns, 'phobos', 0, Marker.SPHERE, (0.55, 0.45, 0.4),
                           [2.0 * a for a in PHOBOS_SEMI_AXES]))
    markers.append(_marker(stamp_ns, 'mars', 0, Marker.SPHERE, (0.8, 0.35, 0.2),
                           (2.0 * mars_radius,) * 3, (-mars_distance, 0.0, 0.0)))
    label = _marker(stamp_ns, 'mars', 1, Marker.TEXT_VIEW_FACING, scale=(0, 0, 20 * size),
                    at=(-mars_distance + mars_radius, 0.0, 2.0 * size))
    label.text = f'Mars: {mars_distance / 1e3:,.1f} km'
    markers.append(label)
    markers.append(_marker(stamp_ns, 'l1', 0, Marker.SPHERE, (1.0, 1.0, 1.0),
                           (size, size, size), (-l1_distance, 0.0, 0.0)))
    label = _marker(stamp_ns, 'l1', 1, Marker.TEXT_VIEW_FACING, scale=(0, 0, 10 * size),
                    at=(-l1_distance, 0.0, 2.0 * size))
    label.text = f'L1: {l1_distance / 1e3:,.1f} km'
    markers.append(label)
    if probe_path:
        m = _marker(stamp_ns, 'probe', 0, Marker.LINE_STRIP, (1.0, 1.0, 1.0),
                    scale=(width, 0, 0))
        m.points = [_point(p) for p in probe_path]
        markers.append(m)
    return MarkerArray(markers=markers)
