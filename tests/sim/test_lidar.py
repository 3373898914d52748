"""Tests of gerona.sim.lidar: ranges, field of view, limits, occlusion, robot-frame points, noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.sim.lidar import Lidar, LidarConfig
from gerona.sim.world import BoxObstacle, CircleObstacle, PolygonObstacle, World

EXACT = LidarConfig(noise_std_m=0.0)


def _lidar(world: World, config: LidarConfig = EXACT, seed: int = 0) -> Lidar:
    return Lidar(config, world, rng=np.random.default_rng(seed))


def _beam(lidar: Lidar, angle_rad: float) -> int:
    i = int(np.argmin(np.abs(lidar.angles - angle_rad)))
    assert lidar.angles[i] == pytest.approx(angle_rad, abs=1e-12)
    return i


def _reference_scan(world: World, config: LidarConfig, angles: np.ndarray, x, y, yaw) -> np.ndarray:
    """Brute force, one beam at a time, every edge (no culling) and both roots of every circle."""
    edges, circles = world.ray_segments()
    c, s = math.cos(yaw), math.sin(yaw)
    ox = x + c * config.mount_x_m - s * config.mount_y_m
    oy = y + s * config.mount_x_m + c * config.mount_y_m
    out = np.full(len(angles), np.inf)
    for k, a in enumerate(angles):
        dx, dy = math.cos(yaw + a), math.sin(yaw + a)
        best = math.inf
        for x1, y1, x2, y2 in edges:
            ex, ey = x2 - x1, y2 - y1
            den = dx * ey - dy * ex
            if abs(den) < 1e-15:
                continue
            wx, wy = x1 - ox, y1 - oy
            t = (wx * ey - wy * ex) / den
            u = (wx * dy - wy * dx) / den
            if t > 0 and -1e-12 <= u <= 1 + 1e-12:
                best = min(best, t)
        for cx, cy, r in circles:
            wx, wy = ox - cx, oy - cy
            b = dx * wx + dy * wy
            disc = b * b - (wx * wx + wy * wy - r * r)
            if disc >= 0:
                for t in (-b - math.sqrt(disc), -b + math.sqrt(disc)):
                    if t > 0:
                        best = min(best, t)
        if config.range_min_m <= best <= config.range_max_m:
            out[k] = best
    return out


# --------------------------------------------------------------------------- config and beams


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"range_max_m": 0.0}, "range_max_m"),
        ({"range_max_m": 0.01}, "range_max_m"),  # below range_min
        ({"range_min_m": -0.1}, "range_min_m"),
        ({"fov_deg": 0.0}, "fov_deg"),
        ({"fov_deg": 400.0}, "fov_deg"),
        ({"resolution_deg": 0.0}, "resolution_deg"),
        ({"resolution_deg": 50.0}, "resolution_deg"),
        ({"fov_deg": 5.0, "resolution_deg": 10.0}, "resolution_deg: must be at most fov_deg"),
        ({"resolution_deg": 0.001}, "resolution_deg: .*MAX_LIDAR_BEAMS"),
        ({"fov_rad": 1.0}, "fov_rad: unknown field"),  # radians are derived, not set
        ({"noise_std_m": -0.01}, "noise_std_m"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"mount_x_m": math.nan}, "mount_x_m"),
        ({"mount_y_m": "x"}, "mount_y_m"),
        ({"mount_y_m": True}, "mount_y_m"),
        ({"range_max_m": math.inf}, "range_max_m"),
    ],
)
def test_config_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        LidarConfig(**kwargs)


def test_default_beams_full_circle() -> None:
    lidar = _lidar(World())
    a = lidar.angles
    assert a.shape == (360,)
    assert lidar.num_beams == 360
    np.testing.assert_allclose(np.diff(a), math.radians(1.0), atol=1e-12)
    assert a.min() >= -math.pi - 1e-12
    assert a.max() < math.pi
    assert 0.0 in a
    assert LidarConfig().period_s == pytest.approx(0.1)


def test_partial_fov_beams() -> None:
    lidar = _lidar(World(), LidarConfig(fov_deg=90.0, noise_std_m=0.0))
    a = lidar.angles
    assert a.shape == (91,)
    assert a[0] == pytest.approx(-math.pi / 4)
    assert a[-1] == pytest.approx(math.pi / 4)
    assert 0.0 in a


def test_empty_world() -> None:
    lidar = _lidar(World(), LidarConfig())
    r = lidar.scan(1.0, 2.0, 0.3)
    assert r.shape == (360,)
    assert np.all(np.isinf(r))
    p = lidar.points(1.0, 2.0, 0.3)
    assert p.shape == (0, 2)


# --------------------------------------------------------------------------- geometry of returns


@pytest.mark.parametrize(("d", "r"), [(3.0, 0.5), (1.0, 0.2), (7.5, 1.0)])
def test_circle_straight_ahead(d: float, r: float) -> None:
    lidar = _lidar(World([CircleObstacle(d, 0.0, r)]))
    ranges = lidar.scan(0.0, 0.0, 0.0)
    assert ranges[_beam(lidar, 0.0)] == pytest.approx(d - r, abs=1e-9)
    # the disc subtends ± asin(r / d): beams inside see it, beams well outside see nothing
    half = math.asin(r / d)
    inside = np.abs(lidar.angles) < half - 1e-6
    assert np.all(np.isfinite(ranges[inside]))
    assert np.all(np.isinf(ranges[np.abs(lidar.angles) > half + 1e-6]))
    # law of cosines for an off-centre beam
    k = np.flatnonzero(inside)[-1]
    a = lidar.angles[k]
    expected = d * math.cos(a) - math.sqrt(r * r - (d * math.sin(a)) ** 2)
    assert ranges[k] == pytest.approx(expected, abs=1e-9)


def test_wall_gives_three_over_cos() -> None:
    # a wall whose near face is the line x = 3, from y = -10 to y = 10
    lidar = _lidar(World([BoxObstacle(3.5, 0.0, 1.0, 20.0)]))
    ranges = lidar.scan(0.0, 0.0, 0.0)
    a = lidar.angles
    seen = np.abs(a) < math.acos(3.0 / 10.0) - 1e-6  # within range_max = 10 m
    np.testing.assert_allclose(ranges[seen], 3.0 / np.cos(a[seen]), rtol=1e-12)
    assert np.all(np.isinf(ranges[np.abs(a) > math.acos(3.0 / 10.0) + 1e-6]))  # too far or behind


def test_fov_limits() -> None:
    world = World(
        [CircleObstacle(0.0, 3.0, 0.5), CircleObstacle(3.0 * math.cos(0.6), 3.0 * math.sin(0.6), 0.2)]
    )
    narrow = _lidar(world, LidarConfig(fov_deg=90.0, noise_std_m=0.0))
    r = narrow.scan(0.0, 0.0, 0.0)
    assert np.all(np.abs(narrow.angles) <= math.pi / 4 + 1e-12)
    assert np.isfinite(r).sum() > 0  # the circle at 34° is inside the ±45° field of view
    assert np.all(np.abs(narrow.angles[np.isfinite(r)] - 0.6) < 0.1)  # ... and the one at 90° is not
    full = _lidar(world)
    assert full.scan(0.0, 0.0, 0.0)[_beam(full, math.radians(90.0))] == pytest.approx(2.5)


def test_fov_across_the_back() -> None:
    # robot facing -x, 300° field of view: the circle straight behind the robot (at +x) is in the blind gap,
    # the one at 150° (robot frame) is seen across the ±π seam of the world angles
    cfg = LidarConfig(fov_deg=300.0, noise_std_m=0.0)
    world = World([CircleObstacle(3.0, 0.0, 0.3)])
    lidar = _lidar(world, cfg)
    assert np.all(np.isinf(lidar.scan(0.0, 0.0, math.pi)))
    assert lidar.scan(0.0, 0.0, math.radians(-150.0))[_beam(lidar, math.radians(150.0))] == (
        pytest.approx(2.7)
    )


def test_range_max_and_range_min() -> None:
    world = World([CircleObstacle(12.0, 0.0, 0.5)])
    assert np.all(np.isinf(_lidar(world).scan(0.0, 0.0, 0.0)))
    far = _lidar(world, LidarConfig(range_max_m=20.0, noise_std_m=0.0))
    assert far.scan(0.0, 0.0, 0.0)[_beam(far, 0.0)] == pytest.approx(11.5)
    # a surface 3 cm away is nearer than range_min (5 cm): no return (REP-117: -inf, where "nothing in
    # range" is +inf), and it blocks what is behind it
    close = World([BoxObstacle(0.53, 0.0, 1.0, 0.2), CircleObstacle(3.0, 0.0, 0.5)])
    lidar = _lidar(close)
    r = lidar.scan(0.0, 0.0, 0.0)
    assert r[_beam(lidar, 0.0)] == -math.inf and r[_beam(lidar, math.pi / 2)] == math.inf
    assert len(lidar.points(0.0, 0.0, 0.0)) == np.isfinite(r).sum() and lidar.last_scan is not None
    assert lidar.scan(-1.0, 0.0, 0.0)[_beam(lidar, 0.0)] == pytest.approx(1.03)  # from farther back


def test_occlusion() -> None:
    near = CircleObstacle(2.0, 0.0, 0.3)
    far = CircleObstacle(5.0, 0.0, 1.0)
    lidar = _lidar(World([far, near]))  # the order of obstacles must not matter
    r = lidar.scan(0.0, 0.0, 0.0)
    assert r[_beam(lidar, 0.0)] == pytest.approx(1.7)  # the near one hides the far one's centre
    k = _beam(lidar, math.radians(10.0))  # outside the near circle's ±8.6°, inside the far one's ±11.5°
    assert 3.9 < r[k] < 5.0
    # a wall behind a box: the box's near face wins where both are on the beam
    lidar2 = _lidar(World([BoxObstacle(6.5, 0.0, 1.0, 20.0), BoxObstacle(2.5, 0.0, 1.0, 1.0)]))
    r2 = lidar2.scan(0.0, 0.0, 0.0)
    assert r2[_beam(lidar2, 0.0)] == pytest.approx(2.0)
    assert r2[_beam(lidar2, math.radians(20.0))] == pytest.approx(6.0 / math.cos(math.radians(20.0)))


def test_points_are_in_the_robot_frame() -> None:
    # An obstacle at world +y is straight ahead of a robot turned by 90°.
    lidar = _lidar(World([CircleObstacle(1.0, 4.0, 0.5)]))
    pts = lidar.points(1.0, 1.0, math.pi / 2)
    assert pts.ndim == 2
    assert pts.shape[1] == 2
    assert len(pts) > 0
    nearest = pts[np.argmin(np.hypot(pts[:, 0], pts[:, 1]))]
    np.testing.assert_allclose(nearest, [2.5, 0.0], atol=1e-9)
    assert np.all(pts[:, 0] > 2.4)
    assert np.all(np.abs(pts[:, 1]) <= 0.5 + 1e-9)
    # every point lies on the circle once mapped back to the world
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    wx = 1.0 + c * pts[:, 0] - s * pts[:, 1]
    wy = 1.0 + s * pts[:, 0] + c * pts[:, 1]
    np.testing.assert_allclose(np.hypot(wx - 1.0, wy - 4.0), 0.5, atol=1e-9)


def test_mount_offset() -> None:
    cfg = LidarConfig(mount_x_m=0.5, mount_y_m=0.2, noise_std_m=0.0)
    lidar = _lidar(World([CircleObstacle(3.0, 0.2, 0.5)]), cfg)
    assert lidar.origin(0.0, 0.0, 0.0) == pytest.approx((0.5, 0.2))
    r = lidar.scan(0.0, 0.0, 0.0)
    assert r[_beam(lidar, 0.0)] == pytest.approx(2.0)  # from the sensor, not from the robot
    pts = lidar.to_points(r)
    nearest = pts[np.argmin(np.hypot(pts[:, 0] - 0.5, pts[:, 1] - 0.2))]
    np.testing.assert_allclose(nearest, [2.5, 0.2], atol=1e-9)  # robot frame includes the mount offset


def test_matches_brute_force_reference() -> None:
    rng = np.random.default_rng(11)
    obstacles = []
    for k in range(14):
        x, y = rng.uniform(-8.0, 8.0, 2)
        if math.hypot(x, y) < 2.0:
            continue
        if k % 3 == 0:
            obstacles.append(CircleObstacle(x, y, rng.uniform(0.1, 1.0)))
        elif k % 3 == 1:
            obstacles.append(
                BoxObstacle(x, y, rng.uniform(0.2, 3.0), rng.uniform(0.2, 1.0), rng.uniform(-3, 3))
            )
        else:
            t = np.sort(rng.uniform(0, 2 * math.pi, 5))
            rr = rng.uniform(0.3, 1.0, 5)
            obstacles.append(PolygonObstacle(tuple(zip(x + rr * np.cos(t), y + rr * np.sin(t), strict=True))))
    world = World(obstacles)
    cfg = LidarConfig(noise_std_m=0.0, resolution_deg=0.5, mount_x_m=0.3)
    lidar = _lidar(world, cfg)
    for x, y, yaw in [(0.0, 0.0, 0.0), (0.5, -0.7, 2.0), (-1.0, 0.4, -2.9)]:
        got = lidar.scan(x, y, yaw)
        ref = _reference_scan(world, cfg, lidar.angles, x, y, yaw)
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        np.testing.assert_allclose(got[np.isfinite(got)], ref[np.isfinite(ref)], rtol=1e-9, atol=1e-9)
        assert np.isfinite(got).sum() > 50  # the test sees something


# --------------------------------------------------------------------------- noise and determinism


def test_noise_is_seeded_and_only_on_hits() -> None:
    world = World([BoxObstacle(3.5, 0.0, 1.0, 20.0)])
    cfg = LidarConfig(noise_std_m=0.02)
    a = _lidar(world, cfg, seed=42)
    b = _lidar(world, cfg, seed=42)
    c = _lidar(world, cfg, seed=43)
    ra, rb, rc = a.scan(0.0, 0.0, 0.0), b.scan(0.0, 0.0, 0.0), c.scan(0.0, 0.0, 0.0)
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(ra, rc)
    truth = _lidar(world).scan(0.0, 0.0, 0.0)
    np.testing.assert_array_equal(np.isinf(ra), np.isinf(truth))  # misses stay inf
    np.testing.assert_array_equal(np.isinf(rc), np.isinf(truth))
    np.testing.assert_array_equal(a.points(0.0, 0.0, 0.0), b.points(0.0, 0.0, 0.0))  # still in step
    assert not np.array_equal(ra, a.scan(0.0, 0.0, 0.0))  # the generator advances
    hit = np.isfinite(truth)
    err = ra[hit] - truth[hit]
    assert len(err) > 100
    assert abs(float(np.mean(err))) < 0.006
    assert float(np.std(err)) == pytest.approx(0.02, rel=0.2)


def test_noisy_ranges_stay_within_limits() -> None:
    lidar = _lidar(World([CircleObstacle(10.0, 0.0, 0.0501)]), LidarConfig(noise_std_m=0.5), seed=1)
    for _ in range(20):
        r = lidar.scan(0.0, 0.0, 0.0)
        f = r[np.isfinite(r)]
        assert np.all((f >= 0.05) & (f <= 10.0))
