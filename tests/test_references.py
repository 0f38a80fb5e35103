"""References: the corrected Section 5 trajectory (docs/reference.md §1) and the generic generators."""

import numpy as np
import pytest

from auvsim.signals import references


def _fd_check(ref, times, tol):
    """Each jet order equals the central difference of the order below."""
    eps = 1e-4
    for t in times:
        hi, lo, mid = ref.jet([t + eps])[0], ref.jet([t - eps])[0], ref.jet([t])[0]
        for k in range(3):
            fd = (hi[3 * k:3 * k + 3] - lo[3 * k:3 * k + 3]) / (2 * eps)
            np.testing.assert_allclose(fd, mid[3 * k + 3:3 * k + 6], atol=tol)


# docs/reference.md §1 table: (t, x_d, y_d, z_d)
TABLE = [
    (0.0, 0.0, 100.0, 0.0),
    (500.0, 100 * np.sin(5.0), 100 * np.cos(5.0), 50.0),
    (1000.0, -54.4, -84.0, 100.0),
    (1025.0, -79.4, -84.0, 100.0),
    (1050.0, -104.4, -84.0, 100.0),
    (1100.0, -104.4, -34.0, 100.0),
    (1200.0, -104.4, 66.0, 100.0),
    (1225.0, -129.4, 66.0, 100.0),
    (1300.0, -154.4, 16.0, 100.0),
    (1400.0, -154.4, -84.0, 100.0),
    (1425.0, -179.4, -84.0, 100.0),
    (1500.0, -204.4, -34.0, 100.0),
    (1600.0, -204.4, 66.0, 100.0),
]


def test_paper_reference_matches_spec_table():
    ref = references.section5_reference()
    t = np.array([row[0] for row in TABLE])
    np.testing.assert_allclose(ref.position(t), np.array([row[1:] for row in TABLE]), atol=1e-9)
    assert [label for label, _ in ref.corners] == list("abcdef")
    assert [t for _, t in ref.corners] == [1000.0, 1050.0, 1200.0, 1250.0, 1400.0, 1450.0]
    # 1 m/s on every straight piece, 1 m/s horizontal on the spiral
    j = ref.jet(np.linspace(1000, 1600, 601))
    np.testing.assert_allclose(np.linalg.norm(j[:, 3:6], axis=1), 1.0)
    # the spiral ends 0.093 m from a (docs/reference.md)
    gap = np.linalg.norm(ref.position([1000.0 - 1e-9])[0] - ref.position([1000.0])[0])
    assert gap == pytest.approx(0.093, abs=0.001)


def test_yaw_reference_jumps_90_deg_at_corners_b_to_f():
    ref = references.section5_reference()
    for label, t in ref.corners:
        before, after = ref.jet([t - 1e-6])[0], ref.jet([t])[0]  # one-sided jet of the new piece at t
        jump = np.degrees(np.arctan2(after[4], after[3]) - np.arctan2(before[4], before[3]))
        jump = (jump + 180) % 360 - 180
        if label == "a":
            assert 25 < abs(jump) < 40
        else:
            assert abs(jump) == pytest.approx(90.0, abs=1e-6)


def test_jets_are_derivatives_of_each_other():
    _fd_check(references.section5_reference(), [3.0, 321.0, 999.0, 1010.0, 1300.0], 1e-7)
    _fd_check(references.Helix(center=(1, 2), radius=20, omega=-0.05, climb=0.2, z0=3, phase=0.3),
              [0.0, 10.0, 77.0], 1e-6)
    expr = references.Expression("10*sin(0.1*t)", "t + cos(t)", "0.5*t**2/100")
    _fd_check(expr, [0.5, 3.0], 1e-6)
    _fd_check(references.Waypoints(points=((0, 0, 0), (10, 0, 0), (10, 10, 5)), speed=2.0), [1.0, 8.0], 1e-9)


def test_waypoints_timing_and_extension():
    ref = references.Waypoints(points=((0, 0, 0), (10, 0, 0), (10, 20, 0)), speed=2.0, t_start=5.0)
    assert ref.corners == (("p1", 10.0),)
    np.testing.assert_allclose(ref.position([5.0, 10.0, 20.0, 25.0]),
                               [[0, 0, 0], [10, 0, 0], [10, 20, 0], [10, 30, 0]])
    assert ref.min_horizontal_speed(0.0, 30.0)[0] == pytest.approx(2.0)


def test_expression_constant_component_broadcasts():
    ref = references.Expression("t", "2", "0")
    j = ref.jet(np.array([0.0, 1.0, 2.0]))
    np.testing.assert_array_equal(j[:, 1], 2.0)
    np.testing.assert_array_equal(j[:, 3], 1.0)


def test_rounded_corners_are_tangent_arcs_at_constant_speed():
    """corner_radius (docs/reference.md §4): an arc of radius R tangent to both segments, R tan(phi/2)
    before and after the point, flown at the same speed; the jet is that of circular motion."""
    R, v = 5.0, 2.0
    pts = ((0, 0, 0), (10, 0, 0), (10, 20, 0), (30, 20, 10))
    ref = references.Waypoints(points=pts, speed=v, t_start=3.0, corner_radius=R)
    (l1, t1), (l2, t2) = ref.corners
    assert (l1, l2) == ("p1", "p2")
    assert t1 == pytest.approx(3.0 + (10 - R) / v)        # 90 deg turn: the arc starts R before p1
    assert ref.position([t1])[0] == pytest.approx([10 - R, 0, 0])
    t = np.linspace(0.0, 40.0, 4001)
    j = ref.jet(t)
    np.testing.assert_allclose(np.linalg.norm(j[:, 3:6], axis=1), v, rtol=1e-12)  # constant speed
    on_arc = (t > t1 + 1e-6) & (t < t1 + R * np.pi / 2 / v - 1e-6)
    centre = np.array([10 - R, R, 0])
    np.testing.assert_allclose(np.linalg.norm(j[on_arc, 0:3] - centre, axis=1), R, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(j[on_arc, 6:9], axis=1), v ** 2 / R, rtol=1e-12)
    # continuous position and velocity everywhere (no corner left), the arcs join the segments
    dt = t[1] - t[0]
    assert np.max(np.linalg.norm(np.diff(j[:, 0:3], axis=0), axis=1)) <= v * dt * (1 + 1e-9)
    assert np.max(np.linalg.norm(np.diff(j[:, 3:6], axis=0), axis=1)) <= v ** 2 / R * dt * (1 + 1e-6)
    # the second arc (a turn out of the horizontal plane) ends on the last segment's line
    d = np.subtract(pts[3], pts[2]) / np.linalg.norm(np.subtract(pts[3], pts[2]))
    late = ref.position([40.0])[0] - np.asarray(pts[2])
    np.testing.assert_allclose(np.cross(late, d), 0.0, atol=1e-9)
    _fd_check(ref, [t1 + 0.3, t1 + 2.0, t2 + 1.0, 1.0, 39.0], 1e-6)


def test_rounded_section5_and_radii_that_do_not_fit():
    ref = references.section5_reference(corner_radius=25.0)
    labels = [label for label, _ in ref.corners]
    assert labels == list("abcdef")
    # b's arc starts 25 m before b; the 50 m legs c-d, e-f are then two arcs with no straight between
    assert dict(ref.corners)["b"] == pytest.approx(1025.0)
    assert dict(ref.corners)["c"] - dict(ref.corners)["b"] == pytest.approx((25 * np.pi / 2 + 100.0) / 1.0)
    assert dict(ref.corners)["d"] - dict(ref.corners)["c"] == pytest.approx(25 * np.pi / 2)
    with pytest.raises(ValueError, match="corner_radius 26"):
        references.section5_reference(corner_radius=26.0)
    with pytest.raises(ValueError, match="turns back"):
        references.Waypoints(points=((0, 0, 0), (10, 0, 0), (0, 0, 0)), corner_radius=1.0)
    assert references.section5_reference(0.0).corners == references.section5_reference().corners
