"""Contact geometry of a wheel (a thin disc) against the road profiles (sim.terrain)."""

import math

import pytest

from sim import terrain

R = 0.152
AXLE = (0.0, 1.0, 0.0)


def test_a_wheel_pressed_against_a_curb_edge_touches_the_road_and_the_edge():
    """The thesis's wheel-road and wheel-curb contacts (ids 1 and 2) act together: the curb's
    edge must not take the wheel off the road."""
    curb = terrain.curb(1.0, 0.10)
    # centre 2 mm down into the road and 1 mm into the edge (distance to the edge R - 1 mm)
    cz = R - 0.002
    cx = 1.0 - math.sqrt((R - 0.001) ** 2 - (cz - 0.10) ** 2)
    contacts = curb.wheel_contacts((cx, 0.3, cz), AXLE, R)
    assert len(contacts) == 2
    by_height = sorted(contacts, key=lambda c: c[2][2])
    (pen_road, n_road, p_road), (pen_edge, n_edge, p_edge) = by_height
    assert pen_road == pytest.approx(0.002, abs=1e-12)
    assert n_road == pytest.approx((0.0, 0.0, 1.0))
    assert pen_edge == pytest.approx(0.001, abs=1e-12)
    assert p_edge == pytest.approx((1.0, 0.3, 0.10))
    assert n_edge[0] < 0.0 < n_edge[2]  # pushes the wheel back and up
    assert math.hypot(n_edge[0], n_edge[2]) == pytest.approx(1.0)
    # the deepest single contact is the road's
    assert curb.wheel_contact((cx, 0.3, cz), AXLE, R)[0] == pytest.approx(0.002, abs=1e-12)


def test_an_edge_shared_by_two_segments_counts_once():
    """Rolling over the pothole's leading edge: the road's end and the wall's top are one point."""
    hole = terrain.pothole(1.0, 0.6, 0.10, 0.0)
    centre = (1.05, 0.0, R - 0.05**2 / (2 * R) - 0.001)  # over the hole, resting on the edge
    contacts = hole.wheel_contacts(centre, AXLE, R)
    assert len(contacts) == 1
    assert contacts[0][2] == pytest.approx((1.0, 0.0, 0.0))


def test_a_wheel_on_the_flat_has_one_contact_and_none_in_the_air():
    for road in (terrain.flat(), terrain.curb(5.0, 0.1), terrain.pothole(5.0, 0.6, 0.1, 0.0)):
        (pen, n, _p), *rest = road.wheel_contacts((0.0, 0.0, R - 0.002), AXLE, R)
        assert not rest
        assert pen == pytest.approx(0.002, abs=1e-12)
        assert n == pytest.approx((0.0, 0.0, 1.0))
        assert road.wheel_contacts((0.0, 0.0, R + 0.001), AXLE, R) == ()
