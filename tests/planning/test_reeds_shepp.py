"""Reeds–Shepp and Dubins paths: lengths, symmetries, exact end poses, sampling (reeds_shepp.py)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gerona.errors import ConfigError
from gerona.planning.reeds_shepp import (
    CurvePath,
    dubins_length,
    dubins_path,
    dubins_paths,
    end_pose,
    reeds_shepp_length,
    reeds_shepp_path,
    reeds_shepp_paths,
    sample_path,
)

coord = st.floats(-12.0, 12.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
pose = st.tuples(coord, coord, angle)
radius = st.floats(0.3, 6.0, allow_nan=False)
FAST = settings(max_examples=60, deadline=None, derandomize=True)


def pose_error(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]), abs(math.remainder(a[2] - b[2], 2.0 * math.pi)))


def menger(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    p = np.column_stack([x, y])
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = (np.hypot(*(q - r).T) for q, r in ((b, a), (c, b), (a, c)))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    den = ab * bc * ca
    return np.where(den > 1e-12, 2.0 * np.abs(cross) / np.maximum(den, 1e-300), 0.0)


# ---------------------------------------------------------------------- hand-computed cases
@pytest.mark.parametrize("r", [0.5, 1.0, 4.4])
def test_straight_line_forward_is_the_distance(r: float) -> None:
    assert reeds_shepp_length(
        (1.0, 2.0, 0.3), (1.0 + 7.0 * math.cos(0.3), 2.0 + 7.0 * math.sin(0.3), 0.3), r
    ) == (pytest.approx(7.0, abs=1e-9))
    assert dubins_length((0.0, 0.0, 0.0), (7.0, 0.0, 0.0), r) == pytest.approx(7.0, abs=1e-9)
    p = reeds_shepp_path((0.0, 0.0, 0.0), (7.0, 0.0, 0.0), r)
    assert p.cusps == 0 and all(v >= -1e-12 for v in p.lengths)


def test_straight_line_backward_reverses_with_reeds_shepp_and_turns_with_dubins() -> None:
    p = reeds_shepp_path((0.0, 0.0, 0.0), (-5.0, 0.0, 0.0), 1.0)
    assert p.length == pytest.approx(5.0, abs=1e-9)
    assert all(v <= 1e-12 for v in p.lengths)  # all in reverse
    assert dubins_length((0.0, 0.0, 0.0), (-5.0, 0.0, 0.0), 1.0) > 5.0 + math.pi  # must turn around


@pytest.mark.parametrize("r", [1.0, 2.5])
def test_quarter_circle_is_one_arc(r: float) -> None:
    goal = (r, r, math.pi / 2)
    assert reeds_shepp_length((0.0, 0.0, 0.0), goal, r) == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    d = dubins_path((0.0, 0.0, 0.0), goal, r)
    assert d.length == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    assert "L" in d.kinds


def test_bad_radius_and_step_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="turning radius"):
        reeds_shepp_length((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0)
    with pytest.raises(ConfigError, match="turning radius"):
        dubins_paths((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), math.nan)
    p = reeds_shepp_path((0.0, 0.0, 0.0), (3.0, 1.0, 0.5), 1.0)
    with pytest.raises(ConfigError, match="step_m"):
        sample_path(p, (0.0, 0.0, 0.0), 0.0)


def test_curve_path_properties() -> None:
    p = CurvePath("LSR", (0.5, -2.0, 1.0), 2.0)
    assert p.length == pytest.approx(2.0 * 3.5)
    assert p.segment_lengths_m == pytest.approx((1.0, -4.0, 2.0))
    assert p.cusps == 2


# ---------------------------------------------------------------------- properties
@FAST
@given(pose, pose, radius)
def test_reeds_shepp_length_bounds_and_symmetries(s: tuple, g: tuple, r: float) -> None:
    length = reeds_shepp_length(s, g, r)
    euclid = math.hypot(g[0] - s[0], g[1] - s[1])
    assert length >= euclid - 1e-9
    # reversibility: the same path driven backwards joins g to s
    assert reeds_shepp_length(g, s, r) == pytest.approx(length, rel=1e-9, abs=1e-9)
    # rigid motion of both poses changes nothing
    a, tx, ty = 0.7, 3.0, -2.0
    ca, sa = math.cos(a), math.sin(a)

    def move(q: tuple) -> tuple:
        return (ca * q[0] - sa * q[1] + tx, sa * q[0] + ca * q[1] + ty, q[2] + a)

    assert reeds_shepp_length(move(s), move(g), r) == pytest.approx(length, rel=1e-9, abs=1e-9)
    # scaling the problem scales the length
    k = 1.7
    assert reeds_shepp_length((k * s[0], k * s[1], s[2]), (k * g[0], k * g[1], g[2]), k * r) == pytest.approx(
        k * length, rel=1e-9, abs=1e-9
    )
    # the allocation-free length is the shortest candidate
    assert length == pytest.approx(min(p.length for p in reeds_shepp_paths(s, g, r)), rel=1e-12, abs=1e-12)


@FAST
@given(pose, pose, radius)
def test_dubins_is_never_shorter_than_reeds_shepp(s: tuple, g: tuple, r: float) -> None:
    d = dubins_length(s, g, r)
    assert d >= reeds_shepp_length(s, g, r) - 1e-9
    assert d >= math.hypot(g[0] - s[0], g[1] - s[1]) - 1e-9
    assert all(v >= 0.0 for p in dubins_paths(s, g, r) for v in p.lengths)


@FAST
@given(pose, pose, radius)
def test_every_candidate_ends_exactly_at_the_goal(s: tuple, g: tuple, r: float) -> None:
    cands = reeds_shepp_paths(s, g, r) + dubins_paths(s, g, r)
    assert cands
    for p in cands:
        assert pose_error(end_pose(p, s), g) < 1e-6, p


@FAST
@given(pose, pose, radius, st.booleans())
def test_sampled_path_is_continuous_curvature_bounded_and_ends_at_goal(
    s: tuple, g: tuple, r: float, reverse: bool
) -> None:
    p = reeds_shepp_path(s, g, r) if reverse else dubins_path(s, g, r)
    step = 0.1
    x, y, yaw, d = sample_path(p, s, step)
    assert pose_error((x[0], y[0], yaw[0]), s) < 1e-12
    assert pose_error((x[-1], y[-1], yaw[-1]), g) < 1e-6
    if len(x) < 2:  # start == goal: nothing to drive
        assert p.length < 1e-7
        return
    gaps = np.hypot(np.diff(x), np.diff(y))
    assert gaps.max() <= step + 1e-9
    assert np.all(np.abs(np.diff(yaw)) <= step / r + 1e-9)  # heading changes at most 1/R per metre
    assert set(np.unique(d)) <= {-1, 1}
    if not reverse:
        assert (d == 1).all()
    # direction changes happen at the word's cusps only
    assert int(np.count_nonzero(np.diff(d))) == p.cusps
    # curvature ≤ 1/R within each direction run (a cusp folds the polyline back: not a curvature)
    bounds = [0, *(np.flatnonzero(np.diff(d[1:])) + 1).tolist(), len(x) - 1]
    for a, b in itertools.pairwise(bounds):
        if b - a >= 2:
            assert menger(x[a : b + 1], y[a : b + 1]).max() <= (1.0 + 1e-6) / r


def test_samples_drive_consistently_with_their_direction_flags() -> None:
    p = reeds_shepp_path((0.0, 0.0, 0.0), (0.5, 2.0, math.pi), 1.0)
    assert p.cusps >= 1
    x, y, yaw, d = sample_path(p, (0.0, 0.0, 0.0), 0.05)
    # the displacement into each sample points along the heading (forward) or against it (reverse)
    dots = np.diff(x) * np.cos(yaw[1:]) + np.diff(y) * np.sin(yaw[1:])
    assert np.all(np.sign(dots[np.abs(dots) > 1e-9]) == d[1:][np.abs(dots) > 1e-9])


def _numpy_samples(path: CurvePath, start: tuple[float, float, float], step_m: float) -> tuple:  # type: ignore[type-arg]
    """`sample_path` as the numpy formulation computed it (vectorised per segment)."""
    x, y, th = (float(v) for v in start)
    xs, ys, ths, dirs = [np.array([x])], [np.array([y])], [np.array([th])], [np.array([0])]
    r = path.radius
    for kind, v in zip(path.kinds, path.lengths, strict=True):
        seg_m = abs(v) * r
        if seg_m <= 1e-7:
            continue
        n = max(1, math.ceil(seg_m / step_m - 1e-9))
        t = v * np.arange(1, n + 1) / n
        if kind == "L":
            px, py, pth = (
                x + r * (np.sin(th + t) - math.sin(th)),
                y + r * (math.cos(th) - np.cos(th + t)),
                th + t,
            )
            x, y, th = (
                x + r * (math.sin(th + v) - math.sin(th)),
                y + r * (math.cos(th) - math.cos(th + v)),
                th + v,
            )
        elif kind == "R":
            px, py, pth = (
                x + r * (math.sin(th) - np.sin(th - t)),
                y + r * (np.cos(th - t) - math.cos(th)),
                th - t,
            )
            x, y, th = (
                x + r * (math.sin(th) - math.sin(th - v)),
                y + r * (math.cos(th - v) - math.cos(th)),
                th - v,
            )
        else:
            px, py, pth = x + r * t * math.cos(th), y + r * t * math.sin(th), np.full(n, th)
            x, y = x + r * v * math.cos(th), y + r * v * math.sin(th)
        xs, ys, ths = [*xs, px], [*ys, py], [*ths, pth]
        dirs.append(np.full(n, 1 if v > 0 else -1))
    d = np.concatenate(dirs)
    d[0] = d[1] if len(d) > 1 else 1
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ths), d


def test_compiled_sampling_equals_the_numpy_formulation() -> None:
    """Every word of random start/goal pairs, sampled at random steps: the compiled samples are the numpy
    formulation's (to 1e-12: numpy's vectorised sine may round differently on some CPUs), the same count
    and directions, a numerically empty segment dropped alike."""
    rng = np.random.default_rng(4)
    words = 0
    for _ in range(60):
        s = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), float(rng.uniform(-4, 4)))
        g = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), float(rng.uniform(-4, 4)))
        radius, step = float(rng.uniform(0.3, 2.0)), float(rng.uniform(0.02, 0.5))
        paths = [*reeds_shepp_paths(s, g, radius), CurvePath("LSR", (0.5, 1e-9, -0.7), radius)]
        for p in paths:
            got, want = sample_path(p, s, step), _numpy_samples(p, s, step)
            for a, b in zip(got[:3], want[:3], strict=True):
                np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12)
            np.testing.assert_array_equal(got[3], want[3])
            words += 1
    assert words > 400
