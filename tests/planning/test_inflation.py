"""The inflation cost layer: lethal zone, exponential decay, unknown cells, caching, marked-point updates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.core import PlanStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning import PlanRequest, make_planner
from gerona.planning.grid import OccupancyGrid
from gerona.planning.inflation import InflationLayer, InflationParams, inflation_layer, inscribed_radius_m
from gerona.robots.presets import get_preset

RES = 0.05


def one_obstacle(n: int = 81) -> OccupancyGrid:
    data = np.zeros((n, n), dtype=np.int8)
    data[n // 2, n // 2] = 100  # the cell centre at (2.025, 2.025) for n = 81
    return OccupancyGrid(data, RES)


def test_lethal_within_the_inscribed_radius_then_nav2_decay_then_zero() -> None:
    p = InflationParams(inscribed_radius_m=0.3, inflation_radius_m=1.0, cost_scaling_factor=3.0)
    layer = InflationLayer.build(one_obstacle(), p)
    row = layer.cost[40]  # along x through the obstacle at column 40
    for cells in (0, 3, 6):  # d = 0, 0.15, 0.30 m: lethal (cost 1)
        assert layer.lethal[40, 40 + cells] and row[40 + cells] == 1.0
    for cells in (7, 10, 20):  # d = 0.35, 0.5, 1.0 m: 253·exp(−k(d − r))/253
        d = cells * RES
        assert not layer.lethal[40, 40 + cells]
        assert row[40 + cells] == pytest.approx(math.exp(-3.0 * (d - 0.3)))
    assert row[40 + 21] == 0.0 and row[0] == 0.0  # beyond the inflation radius
    assert (np.diff(row[40:]) <= 1e-12).all()  # never increasing away from the obstacle
    assert layer.dist_m[40, 45] == pytest.approx(0.25)


def test_unknown_cells_free_lethal_or_a_cost() -> None:
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 20] = -1  # a column of unknown cells
    grid = OccupancyGrid(data, RES)
    base = {"inscribed_radius_m": 0.1, "inflation_radius_m": 0.5}
    free = inflation_layer(grid, InflationParams(**base, unknown="free"))
    assert not free.lethal.any() and not free.cost.any()
    lethal = inflation_layer(grid, InflationParams(**base, unknown="lethal"))
    assert lethal.lethal[:, 20].all() and lethal.lethal[:, 22].all() and not lethal.lethal[:, 23].any()
    assert lethal.cost[5, 25] == pytest.approx(math.exp(-3.0 * (0.25 - 0.1)))
    costed = inflation_layer(grid, InflationParams(**base, unknown=0.4))
    assert not costed.lethal.any()
    assert (costed.cost[:, 20] == 0.4).all() and costed.cost[:, 21].max() == 0.0  # no inflation round them
    # the grid planner goes through costed unknown cells but not through lethal ones
    req = PlanRequest(Pose2D(0.5, 1.0), Pose2D(1.5, 1.0), grid=grid, options={"unknown_cost": "lethal"})
    assert make_planner("grid").plan(req).status is PlanStatus.NO_PATH_FOUND
    ok = make_planner("grid").plan(PlanRequest(Pose2D(0.5, 1.0), Pose2D(1.5, 1.0), grid=grid,
                                               options={"unknown_cost": 0.4}))  # fmt: skip
    assert ok.ok and ok.cost > ok.diagnostics["metrics"]["raw_length_m"]  # the unknown column costs


def test_layers_are_cached_per_grid_and_share_the_distance_transform() -> None:
    grid = one_obstacle()
    a = inflation_layer(grid, InflationParams(inscribed_radius_m=0.2))
    assert inflation_layer(grid, InflationParams(inscribed_radius_m=0.2)) is a
    b = inflation_layer(grid, InflationParams(inscribed_radius_m=0.4, cost_scaling_factor=5.0))
    assert b is not a and b.dist_m is a.dist_m  # one distance transform per grid and obstacle rule
    assert not b.dist_m.flags.writeable and not b.cost.flags.writeable


def test_marked_points_update_a_window_and_match_a_full_rebuild() -> None:
    rng = np.random.default_rng(4)
    data = (rng.random((120, 160)) < 0.02).astype(np.int8) * 100
    grid = OccupancyGrid(data, RES, Pose2D(-2.0, 1.0, 0.3))
    p = InflationParams(inscribed_radius_m=0.25, inflation_radius_m=0.8, update_margin_m=1.0)
    layer = inflation_layer(grid, p)
    pts = np.array([[1.0, 3.0], [1.2, 3.1], [1e4, 1e4]])  # the last one is off the grid: ignored
    new = layer.with_points(pts)
    assert new.grid is not grid and (grid.data == data).all()  # the input is untouched
    full = InflationLayer.build(new.grid, p)
    assert (new.obstacles == full.obstacles).all()
    exact = full.dist_m <= new.exact_up_to_m
    assert new.exact_up_to_m == pytest.approx(1.0)
    np.testing.assert_allclose(new.dist_m[exact], full.dist_m[exact])
    assert (new.dist_m >= full.dist_m - 1e-12).all()  # beyond the margin never below the truth
    np.testing.assert_allclose(new.cost, full.cost)  # the cost ends at 0.8 m < the margin: exact
    cells = grid.world_to_cells(pts[:2])
    assert (new.grid.data[cells[:, 1], cells[:, 0]] == 100).all()
    assert layer.with_points(np.empty((0, 2))) is layer
    with pytest.raises(ConfigError, match="points_xy"):
        layer.with_points([[1.0, 2.0, 3.0]])
    with pytest.raises(ConfigError, match="mask"):
        layer.with_cells(np.zeros((3, 3), dtype=bool))


def test_planning_on_an_updated_layer_avoids_the_sensed_box() -> None:
    data = np.zeros((60, 200), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    grid = OccupancyGrid(data, RES)  # a 10 m × 3 m corridor
    robot = get_preset("summit_xl")
    start, goal = Pose2D(1.0, 1.5, 0.0), Pose2D(9.0, 1.5, 0.0)
    planner = make_planner("kinematic")
    before = planner.plan(PlanRequest(start, goal, grid=grid, robot=robot))
    box = np.array([[x, y] for x in np.arange(4.8, 5.2, 0.02) for y in np.arange(1.2, 1.8, 0.02)])
    layer = planner.cost_layer(PlanRequest(start, goal, grid=grid, robot=robot)).with_points(box)
    after = planner.plan(PlanRequest(start, goal, robot=robot, costmap=layer))
    assert before.ok and after.ok
    assert before.diagnostics["metrics"]["min_clearance_m"] > 0.95  # down the middle of the empty corridor
    clear = layer.clearance_at(np.vstack([seg.xy for seg in after.path]))
    assert clear.min() >= 0.305  # round the box, the footprint's inscribed radius kept


def test_inscribed_radius_about_the_reference_point() -> None:
    assert inscribed_radius_m(get_preset("summit_xl").footprint) == pytest.approx(0.305)
    assert inscribed_radius_m(get_preset("ackermann").footprint) == pytest.approx(0.08)  # rear axle
    assert inscribed_radius_m(get_preset("omni").footprint) == pytest.approx(0.26 * math.cos(math.pi / 16))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"inscribed_radius_m": -0.1}, "inscribed_radius_m"),
        ({"inscribed_radius_m": 0.5, "inflation_radius_m": 0.2}, "inflation_radius_m"),
        ({"cost_scaling_factor": 0.0}, "cost_scaling_factor"),
        ({"unknown": "maybe"}, "unknown"),
        ({"unknown": 1.0}, "unknown"),
        ({"threshold": 0}, "threshold"),
    ],
)
def test_bad_settings_are_named(kw: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        InflationParams(**kw)


def test_updated_layers_reuse_the_arrays_of_layers_that_are_gone_and_stay_exact(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Updates take their arrays from the pool of layers that are gone, restoring only the windows where
    those differed from the parent (`gerona.planning.inflation_buffers`): every updated layer equals a full
    rebuild, a layer (or a view of its arrays) still alive never changes, and a chain of updates from one
    parent keeps the pool at one set of arrays."""
    import gc

    from gerona.planning import inflation_buffers

    monkeypatch.setattr(inflation_buffers, "POOL_MIN_CELLS", 0)
    inflation_buffers.clear()
    rng = np.random.default_rng(7)
    data = (rng.random((90, 110)) < 0.02).astype(np.int8) * 100
    grid = OccupancyGrid(data, RES)
    p = InflationParams(inscribed_radius_m=0.15, inflation_radius_m=0.6, update_margin_m=0.8)
    base = inflation_layer(grid, p)

    def check(layer: InflationLayer) -> None:
        full = InflationLayer.build(layer.grid, p)
        assert (layer.obstacles == full.obstacles).all() and (layer.lethal == full.lethal).all()
        np.testing.assert_allclose(layer.cost, full.cost)
        exact = full.dist_m <= layer.exact_up_to_m
        np.testing.assert_allclose(layer.dist_m[exact], full.dist_m[exact])

    kept = base.with_points(np.array([[0.5, 0.5]]))
    snapshot = [np.array(a) for a in (kept.grid.data, kept.obstacles, kept.dist_m, kept.cost, kept.lethal)]
    view = base.with_points(np.array([[4.5, 3.5]])).cost.reshape(-1)  # the layer is gone, a view lives
    view_copy = np.array(view)
    for k in range(8):  # each layer dropped before the next: its arrays serve the next one
        xy = np.array([[0.6 + 0.6 * k, 1.0 + 0.4 * k], [0.7 + 0.6 * k, 1.0 + 0.4 * k]])
        layer = base.with_points(xy)
        check(layer)
        check(layer.with_points(xy + np.array([0.5, 0.0])))  # an update of an update
        assert not np.shares_memory(layer.cost, kept.cost) and not np.shares_memory(layer.cost, view)
        del layer
        gc.collect()
    alive = (kept.grid.data, kept.obstacles, kept.dist_m, kept.cost, kept.lethal)
    for a, b in zip(alive, snapshot, strict=True):
        assert (a == b).all()
    assert (view == view_copy).all()
    floats = inflation_buffers._POOL[(base.cost.shape, base.cost.dtype.str)]
    assert len(floats) <= 8  # distances and costs of kept, the view's and the loop's chain: not 32


def test_the_update_windows_distances_equal_scipys_distance_transform() -> None:
    from scipy import ndimage

    from gerona.planning.inflation_edt import marked_distances

    rng = np.random.default_rng(1)
    for trial in range(200):
        hh, ww = (int(v) for v in rng.integers(1, 50, 2))
        k = int(rng.integers(1, max(2, hh * ww // (4 if trial % 3 else 40))))
        ys, xs = rng.integers(0, hh, k), rng.integers(0, ww, k)
        window = np.ones((hh, ww), dtype=bool)
        window[ys, xs] = False
        want = ndimage.distance_transform_edt(window)
        np.testing.assert_array_equal(marked_distances(hh, ww, ys, xs), want)
