"""The elevator's scene as `visualization_msgs/MarkerArray`, all in `phobos_fixed`.

For RViz and Foxglove (fixed frame `phobos_fixed`, no TF tree needed).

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
`Scene.update` returns the array serialized (`cdr`), written from the scene's few changing
values and the fields serialized once: rclpy's conversion of ten nested Marker messages cost
more than everything else the dynamics node publishes at a sample.
"""

import math
import struct

import numpy as np
from visualization_msgs.msg import Marker

from . import cdr
from .. import interfaces as ifc
from ..core.environment import constants

# the colour ramp of tension / breaking load, in the square root of it (low loads, the usual
# ones, stay distinguishable): blue, cyan, green, yellow, red at 0, 1/16, 1/4, 9/16, 1
RAMP = ((0.0, 0.0, 1.0), (0.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 1.0, 0.0), (1.0, 0.0, 0.0))
SLACK_COLOR = (0.5, 0.5, 0.5)          # an element at zero tension
OVERLOAD_COLOR = (1.0, 0.0, 1.0)       # beyond the breaking load
PROBE_PATH_POINTS = 2000       # the probe's path keeps at most this many points, the latest
PHOBOS_SEMI_AXES = (constants.PHOBOS_LONG_SEMI_AXIS, constants.PHOBOS_INTERMEDIATE_SEMI_AXIS,
                    constants.PHOBOS_SHORT_SEMI_AXIS)
WHITE = (1.0, 1.0, 1.0)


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


def _head_piece(ns: str, marker_id: int, kind: int) -> bytes:
    """header.frame_id, ns, id and type, serialized for a start at a multiple of 4."""
    w = cdr.Writer()
    w.put(cdr.string(ifc.PHOBOS_FIXED))
    w.align(4)
    w.put(cdr.string(ns))
    w.align(4)
    w.put(struct.pack('<ii', marker_id, kind))
    return w.value()[len(cdr.HEADER):]


def _empty_piece(fields: str) -> bytes:
    """Empty strings ('s'), zero stamps ('t'), empty sequences ('q') and False ('b') in order.

    Serialized for a start at a multiple of 4 (none needs more).
    """
    w = cdr.Writer()
    for f in fields:
        if f == 's':
            w.align(4)
            w.put(cdr.string(''))
        elif f == 't':
            w.align(4)
            w.put(bytes(8))
        elif f == 'q':
            w.u32(0)
        else:
            w.put(b'\x00')
    return w.value()[len(cdr.HEADER):]


# texture_resource; texture (header: stamp, frame_id; format; data); uv_coordinates
_TEXTURE = _empty_piece('stssqq')
# mesh_resource; mesh_file (filename, data); mesh_use_embedded_materials
_MESH = _empty_piece('ssqb')
_ACTION = struct.Struct('<i').pack
# pose (position, orientation), scale, color, lifetime, frame_locked; after a 4-byte pad or not
_BODY = (struct.Struct('<7d3d4fiI?').pack, struct.Struct('<4x7d3d4fiI?').pack)
_POINT = struct.Struct('<3d').pack
_U32 = struct.Struct('<I').pack
_RGBA = struct.Struct('<4f').pack
ADD, DELETE = Marker.ADD, Marker.DELETE


class _Marker:
    """One marker's changing fields.

    The fixed ones (frame, ns, id, type) are in `head`, serialized. `points` and `colors` are
    serialized too (float64 xyz, float32 rgba).
    """

    __slots__ = ('head', 'action', 'position', 'scale', 'color', 'points', 'n_points',
                 'colors', 'n_colors', 'text')

    def __init__(self, ns: str, marker_id: int, kind: int, rgb=WHITE, scale=(1.0, 1.0, 1.0),
                 at=(0.0, 0.0, 0.0)):
        self.head = _head_piece(ns, marker_id, kind)
        self.action = ADD
        self.position = tuple(float(v) for v in at)
        self.scale = tuple(float(v) for v in scale)
        self.color = (*rgb, 1.0)
        self.points, self.n_points = b'', 0
        self.colors, self.n_colors = b'', 0
        self.text = cdr.string('')

    def set_points(self, points: np.ndarray) -> None:
        self.points = np.ascontiguousarray(points, dtype='<f8').tobytes()
        self.n_points = len(points)

    def set_colors(self, colors) -> None:
        """Vertex colours (r, g, b), opaque."""
        self.colors = b''.join(_RGBA(r, g, b, 1.0) for r, g, b in colors)
        self.n_colors = len(self.colors) // 16

    def write(self, w: cdr.Writer, stamp: bytes) -> None:
        """Serialize the marker in the field order of visualization_msgs/Marker.

        From a start at a multiple of 4 only the pose (8-byte values) and the end of the text need
        a computed pad: the 105 bytes from the pose to frame_locked end 3 bytes short of a multiple
        of 4, after which the points start at a multiple of 8.
        """
        w.align(4)
        head = stamp + self.head + _ACTION(self.action)
        text = self.text
        w.put(b''.join((
            head,
            _BODY[(w.offset + len(head)) % 8 != 0](*self.position, 0.0, 0.0, 0.0, 1.0,
                                                   *self.scale, *self.color, 0, 0, False),
            b'\x00\x00\x00', _U32(self.n_points), self.points,
            _U32(self.n_colors), self.colors, _TEXTURE, text, bytes(-len(text) % 4), _MESH)))


class Scene:
    """The markers of a run, updated at each sample."""

    def __init__(self, breaking_load: float, mars_radius: float, l1_distance: float):
        self.breaking_load = breaking_load
        self.l1_distance = l1_distance
        self.tether = [_Marker('tether', k, Marker.LINE_STRIP) for k in (1, 2)]
        self.masses = [_Marker('masses', k, Marker.SPHERE) for k in (1, 2)]
        self.phobos = _Marker('phobos', 0, Marker.SPHERE, (0.55, 0.45, 0.4),
                              [2.0 * a for a in PHOBOS_SEMI_AXES])
        self.mars = _Marker('mars', 0, Marker.SPHERE, (0.8, 0.35, 0.2), (2.0 * mars_radius,) * 3)
        self.mars_radius = mars_radius
        self.mars_label = _Marker('mars', 1, Marker.TEXT_VIEW_FACING)
        self.l1 = _Marker('l1', 0, Marker.SPHERE, at=(-l1_distance, 0.0, 0.0))
        self.l1_label = _Marker('l1', 1, Marker.TEXT_VIEW_FACING)
        self.l1_label.text = cdr.string(f'L1: {l1_distance / 1e3:,.1f} km')
        self.probe = _Marker('probe', 0, Marker.LINE_STRIP)
        self.probe_path = bytearray()

    def add_probe_point(self, p) -> None:
        """Add a point (x, y, z) to the probe's path, in phobos_fixed."""
        self.probe_path += _POINT(*p)
        if len(self.probe_path) > 24 * PROBE_PATH_POINTS:
            del self.probe_path[:24]

    def update(self, stamp_ns: int, sample, mars_distance: float) -> bytes:
        """Update the scene to one sample (`core.plant.Sample`).

        Mars at mars_distance (m) from Phobos's centre along -x, as a serialized MarkerArray.
        """
        pts = sample.points
        span = max(float(np.abs(pts[:, :2]).max()), 1e4)
        size = max(0.01 * span, 2e3)               # sphere diameter, m
        width = max(0.002 * span, 2e2)             # line width, m
        split = sample.first_of_segment2           # element e ends at point e + 1
        segments = ((0, split), (split, pts.shape[0] - 1))
        live = [(m, first, last) for m, (first, last) in zip(self.tether, segments)
                if last > first]
        tensions = np.asarray(sample.element_tensions).tolist()
        for m in self.tether:
            m.action = DELETE
        for m, first, last in live:
            m.action = ADD
            m.scale = (width, 1.0, 1.0)
            m.set_points(pts[first:last + 1])
            # a strip's first vertex takes its first element's colour
            m.set_colors([tension_color(tensions[e], self.breaking_load)
                          for e in (first, *range(first, last))])
        at = pts[list(sample.masses)].tolist()
        for k, m in enumerate(self.masses):
            m.action = ADD if k < len(at) else DELETE
            if k < len(at):
                m.scale = (size, size, size)
                m.position = tuple(at[k])
        self.mars.position = (-mars_distance, 0.0, 0.0)
        label = self.mars_label
        label.scale = (1.0, 1.0, 20 * size)
        label.position = (-mars_distance + self.mars_radius, 0.0, 2.0 * size)
        label.text = cdr.string(f'Mars: {mars_distance / 1e3:,.1f} km')
        self.l1.scale = (size, size, size)
        self.l1_label.scale = (1.0, 1.0, 10 * size)
        self.l1_label.position = (-self.l1_distance, 0.0, 2.0 * size)
        markers = [*self.tether, *self.masses, self.phobos, self.mars, label, self.l1,
                   self.l1_label]
        if self.probe_path:
            self.probe.scale = (width, 1.0, 1.0)
            self.probe.points = bytes(self.probe_path)
            self.probe.n_points = len(self.probe_path) // 24
            markers.append(self.probe)
        w = cdr.Writer()
        w.u32(len(markers))
        stamp = cdr.stamp(stamp_ns)
        for m in markers:
            m.write(w, stamp)
        return w.value()
