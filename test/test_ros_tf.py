"""/tf as the dynamics node publishes it (conversions.transforms, cdr.tf_message).

tf2_msgs has no wheel: `make install` generates it (tools/tf2_msgs); the tests skip without it.
"""

import math

from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
import numpy as np
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.environment.rotating_frame import to_mars_inertial
from phobos_elevator_ros.nodes import conversions as conv
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

tf2_msgs = pytest.importorskip('tf2_msgs.msg', reason='tf2_msgs not generated (make install)')
STAMP_NS = 7_200_123_456_789
MASSES = np.array([[1.5e5, -2.0e3, 0.0], [-6.0e5, 4.0e4, 1.0e3]])


def _rotate(q, v):
    """Return v turned by the unit quaternion q = (x, y, z, w)."""
    u, w = np.array(q[:3]), q[3]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def test_tf_bytes_decode_to_the_message_rclpy_would_send():
    f, r = 0.3, 9.4e6
    msg = deserialize_message(conv.transforms(STAMP_NS, f, r, MASSES), tf2_msgs.TFMessage)
    values = [(ifc.MARS_INERTIAL, ifc.PHOBOS_FIXED, (r * math.cos(f), r * math.sin(f), 0.0),
               (0.0, 0.0, math.sin(f / 2), math.cos(f / 2)))]
    values += [(ifc.PHOBOS_FIXED, frame, point, (0.0, 0.0, 0.0, 1.0))
               for frame, point in zip(ifc.MASS_FRAMES, MASSES)]
    expected = tf2_msgs.TFMessage(transforms=[TransformStamped(
        header=Header(stamp=conv.to_time(STAMP_NS), frame_id=parent), child_frame_id=child,
        transform=Transform(translation=Vector3(x=p[0], y=p[1], z=p[2]),
                            rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])))
        for parent, child, p, q in values])
    assert msg == expected
    # and rclpy's own bytes of it decode to it (the padding's bytes may differ)
    assert deserialize_message(serialize_message(expected), tf2_msgs.TFMessage) == msg


@pytest.mark.parametrize('f', [0.0, 1.1, -2.5])
def test_a_mass_through_tf_is_where_the_core_puts_it_in_mars_inertial(f):
    orbit = MarsPhobosOrbit()
    r = orbit.kinematics(f)[0]
    msg = deserialize_message(conv.transforms(STAMP_NS, f, r, MASSES), tf2_msgs.TFMessage)
    frames = [(t.header.frame_id, t.child_frame_id) for t in msg.transforms]
    assert frames == [(ifc.MARS_INERTIAL, ifc.PHOBOS_FIXED),
                      *((ifc.PHOBOS_FIXED, frame) for frame in ifc.MASS_FRAMES)]
    assert {conv.to_ns(t.header.stamp) for t in msg.transforms} == {STAMP_NS}
    phobos = msg.transforms[0].transform
    q = (phobos.rotation.x, phobos.rotation.y, phobos.rotation.z, phobos.rotation.w)
    assert math.fsum(c * c for c in q) == pytest.approx(1.0, abs=1e-15)
    origin = np.array([phobos.translation.x, phobos.translation.y, phobos.translation.z])
    for t, point in zip(msg.transforms[1:], MASSES):
        local = np.array([t.transform.translation.x, t.transform.translation.y,
                          t.transform.translation.z])
        np.testing.assert_array_equal(local, point)
        # the core: barycentric x = Phobos-centred x + nu r, Mars at -mu r
        x, y = to_mars_inertial(orbit.mu, f, r, 0.0, 0.0, point[0] + orbit.nu * r, point[1],
                                0.0, 0.0)[:2]
        np.testing.assert_allclose(origin + _rotate(q, local), (x, y, point[2]), rtol=0,
                                   atol=1e-8 * r)


def test_after_a_release_only_the_station_s_frame_is_sent():
    msg = deserialize_message(conv.transforms(STAMP_NS, 0.0, 9.4e6, MASSES[:1]),
                              tf2_msgs.TFMessage)
    assert [t.child_frame_id for t in msg.transforms] == [ifc.PHOBOS_FIXED, ifc.MASS_FRAMES[0]]
