"""The moving-obstacle tracker: clusters, tracks, movers and their predicted points."""

from __future__ import annotations

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.safety.moving_obstacles import MovingObstacleParams, MovingObstacleTracker


def _disc(cx: float, cy: float, r: float = 0.3, n: int = 12) -> np.ndarray:
    a = np.linspace(-np.pi / 2, np.pi / 2, n)  # the half a lidar sees
    return np.column_stack((cx - r * np.cos(a), cy + r * np.sin(a)))


def _wall() -> np.ndarray:
    return np.column_stack((np.linspace(0.0, 6.0, 60), np.full(60, 5.0)))


def test_a_walking_pedestrian_is_a_mover_and_a_tree_and_a_wall_are_not() -> None:
    trk = MovingObstacleTracker()
    for k in range(8):
        t = 0.1 * k
        cloud = np.vstack((_disc(2.0 + 1.2 * t, 0.0), _disc(4.0, -2.0, r=0.5), _wall()))
        trk.update(t, cloud)
    movers = trk.movers()
    assert len(movers) == 1
    m = movers[0]
    assert m.vx == pytest.approx(1.2, abs=0.1) and abs(m.vy) < 0.1
    pred = trk.predicted_points(0.7)
    # 1.5 s ahead in 0.25 s steps: the farthest predicted points are ≈ 1.8 m ahead of the pedestrian
    assert pred.shape[1] == 2 and len(pred) == 6 * 12
    assert pred[:, 0].max() == pytest.approx(2.0 + 1.2 * 0.7 + 1.2 * 1.5, abs=0.2)
    assert np.all(np.abs(pred[:, 1]) < 0.35)  # along its own line, not towards the tree


def test_wide_clusters_are_static_and_nothing_moves_in_a_static_scene() -> None:
    trk = MovingObstacleTracker()
    assert trk.clusters(_wall()) == []  # 6 m wide: static by definition
    for k in range(10):
        trk.update(0.1 * k, np.vstack((_disc(1.0, 1.0), _wall())))
    assert trk.movers() == [] and len(trk.predicted_points(1.0)) == 0


def test_lost_tracks_are_dropped_and_bad_parameters_refused() -> None:
    trk = MovingObstacleTracker(MovingObstacleParams(keep_s=0.3))
    trk.update(0.0, _disc(0.0, 0.0))
    trk.update(1.0, np.zeros((0, 2)))
    assert trk.tracks == []
    with pytest.raises(ConfigError, match="min_speed_mps"):
        MovingObstacleParams(min_speed_mps=-1.0)
    with pytest.raises(ConfigError, match="min_hits"):
        MovingObstacleParams(min_hits=0)


def test_a_pedestrian_seen_on_two_or_three_scans_is_tentative_and_then_a_mover() -> None:
    trk = MovingObstacleTracker()
    seen = []
    for k in range(5):
        t = 0.1 * k
        trk.update(t, np.vstack((_disc(2.0, 1.3 * t - 2.0), _disc(4.0, -2.0, r=0.5))))
        seen.append((len(trk.tentative()), len(trk.movers())))
    # scan 1: no velocity yet; scans 2–3: tentative (moving, not confirmed); from scan 4 (min_hits): a mover
    assert seen == [(0, 0), (1, 0), (1, 0), (0, 1), (0, 1)]
    by_track = trk.predicted_by_track(0.4)
    assert list(by_track) == [trk.movers()[0].track_id]
    assert np.array_equal(np.vstack(list(by_track.values())), trk.predicted_points(0.4))
