"""A very stiff, very light lumped tether behaves as the rigid massless one (issue 12, item 1).

EA is chosen so that each element's axial mode is far above the swings: the classical ascent
needs EA = 1e7 N (its 100 km segment carries the 100 kg station: sqrt(EA / (l m)) = 1 rad/s,
and the stretch T l1 / EA = 2 cm of segment 1 shortens the final 10 m segment 2 by 0.2 %), the
hovering ascent 1e5 N. The classical ascent is shortened here to a 20 km climb (the full one
runs in `make bench`); the hovering ascent runs its first 5 days with t_v = 400 s, for which
the rigid segment 2 stays taut: with the paper's 200 s it pushes for 116 s, where the elastic
tether goes slack instead (test_core_lumped_slack).
"""

import numpy as np
import pytest

from lumped_helpers import rigid_and_lumped, stiff_light


@pytest.mark.parametrize('name, values, span', [
    ('classical-ascent', {'tether_axial_stiffness_N': 1e7, 'reel_target_m': 20e3}, None),
    ('hovering-ascent', {'tether_axial_stiffness_N': 1e5, 'ramp_time_s': 400.0}, 5 * 86400.0),
])
def test_stiff_light_tether_has_the_rigid_angles_and_tensions(name, values, span):
    s = stiff_light(name, **values)
    if span is None:
        from phobos_elevator_ros.core.simulation import build_elevator
        span = build_elevator(s)[1].t_end
    rows, chain = rigid_and_lumped(s, span)
    assert len(rows) == 200
    angles = np.abs(rows[:, 5:7] - rows[:, 1:3])
    tension = np.abs(rows[:, 7:9] / rows[:, 3:5] - 1.0)
    assert angles.max() < 1e-3
    assert tension.max() < 0.01
    # the comparison means something: the angles swing and the tensions change
    assert np.ptp(rows[:, 1]) > 0.05 and np.ptp(rows[:, 3]) > 0.1
    assert chain.chain.nodes == 2          # one element per segment
