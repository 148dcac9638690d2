"""A very stiff, very light lumped tether behaves as the rigid massless one (issue 12, item 1).

On the paper's classical ascent (the whole run) and the first 5 days of its hovering ascent,
compared at the scenarios' telemetry instants (1 and 10 min).

How stiff is stiff enough: a short segment's whip (the climber tens of metres from the anchor or
the station, swinging at sqrt(T / (m l_short))) also moves the long segment along its length,
which the rigid model forbids and the elastic one resists with EA / l_long; the relative
difference is about the long segment's stretch over the short segment's length,
T l_long / (EA l_short): 2 N * 100 km / (EA * 10 m) in the classical ascent. The chord angles
differ as 1/EA (1.1e-3 rad at EA = 1e7 N, 3.7e-4 at 3e7, 1.1e-4 at 1e8; `make bench`, row 7),
whatever the damping ratio and the tolerances, while the explicit integrator's step shrinks as
EA^-1/2 (the 10 m element's axial mode): 3e7 N, with damping ratio 0.3, whose longer steps
change no figure. The tether's own mass, rho L / 2 on the climber, shifts the climber's final
whip near the station by another 1.5e-4 rad at rho = 1e-9 kg/m, hence 1e-12 kg/m.

The hovering ascent starts slack: the paper's 200 s ramp pays segment 2 out faster than the
end-mass falls away; the rigid model (on_slack: continue) pushes it along for 116 s with T2 < 0,
the elastic one goes slack until t = 322 s and snaps taut (test_core_lumped_slack). The two
describe the same physics only once the tether is taut again: the rigid model starts at
t = 400 s from the chain's chord angles and rates (from t = 0 it differs by up to 9e-3 rad in
th2 after the slack, the slack's doing; bench row 7). Its segments carry 0.2-0.6 N: EA = 1e5 N.
"""

from lumped_helpers import differences, rigid_and_lumped, stiff_light
import numpy as np
from phobos_elevator_ros.core.lumped.simulation import slack_intervals
from phobos_elevator_ros.core.rigid.simulation import build_elevator

ANGLE, TENSION = 1e-3, 0.01      # rad, relative: issue 12's tolerances


def assert_rigid_limit(rows, chain, swing):
    angles, tension = differences(rows)
    assert angles.max() < ANGLE
    assert tension.max() < TENSION
    assert np.all(rows[:, 3:5] > 0.0)           # the rigid tether taut: a tether, not a rod
    # the comparison means something: the angles swing
    assert np.ptp(rows[:, 1]) > swing and np.ptp(rows[:, 2]) > swing
    assert chain.chain.nodes == 2               # one element per segment


def test_stiff_light_classical_ascent_has_the_rigid_angles_and_tensions():
    s = stiff_light('classical-ascent', tether_axial_stiffness_N=3e7, tether_damping_ratio=0.3)
    t_end = build_elevator(s)[1].t_end
    rows, chain = rigid_and_lumped(s, t_end)
    assert len(rows) == int(t_end // 60.0) == 3332
    assert rows[-1, 10] < 50.0                  # the climber ends 10 m from the station
    assert slack_intervals(chain.log.events, chain.t) == []
    assert_rigid_limit(rows, chain, 0.2)


def test_stiff_light_hovering_ascent_has_the_rigid_angles_and_tensions_once_taut():
    s = stiff_light('hovering-ascent', tether_axial_stiffness_N=1e5)
    start = 400.0
    rows, chain = rigid_and_lumped(s, 5 * 86400.0, rigid_from=start)
    assert len(rows) == 720
    slack = slack_intervals(chain.log.events, chain.t)
    # slack from the start, taut (after the snap's last bounce) well before the comparison
    assert slack[0]['start_s'] < 1.0 and slack[0]['end_s'] > 116.0
    assert max(i['end_s'] for i in slack) < start - 30.0
    assert_rigid_limit(rows, chain, 0.2)
