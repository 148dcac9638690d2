"""Validation 6: the L1 point from the collinear-equilibrium equation."""

import pytest

from phobos_elevator_ros.core.libration import (hill_radius, l1_distance_from_phobos,
                                                 l1_height_above_anchor, l1_position)
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit


def test_l1_lies_three_to_four_km_above_the_anchor():
    height = l1_height_above_anchor(MarsPhobosOrbit(), 13.0e3)
    assert 3.0e3 < height < 4.0e3
    # the equilibrium root, not the Hill radius: they differ by about mu^(1/3)/3 relative
    assert abs(l1_distance_from_phobos(MarsPhobosOrbit()) - hill_radius(MarsPhobosOrbit())) > 5.0


def test_l1_balances_gravity_and_centrifugal_force():
    orbit = MarsPhobosOrbit()
    a, x = orbit.semi_major_axis, l1_position(orbit)
    mars = orbit.gm_mars / (x + orbit.mu * a) ** 2
    phobos = orbit.gm_phobos / (orbit.nu * a - x) ** 2
    assert orbit.mean_motion ** 2 * x + phobos == pytest.approx(mars, rel=1e-12)
