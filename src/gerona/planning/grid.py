"""`OccupancyGrid`: a 2-D map with values 0 free, 100 occupied, −1 unknown (nav_msgs/OccupancyGrid).

Cell (ix, iy) covers [origin + ix·res, origin + (ix+1)·res) along the map's x axis (rotated by the
origin's yaw); ``data[iy, ix]`` is row-major with row 0 at the *lowest* y (the ROS message convention —
the map_server image is flipped on load). World ↔ cell conversions are done here once (DESIGN habit 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import Pose2D

FREE = 0
OCCUPIED = 100
UNKNOWN = -1


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy grid. Build with :meth:`from_array`, or load a ROS map with
    ``gerona.planning.maps.load_map`` (YAML + PGM/PNG)."""

    data: np.ndarray  # int8, shape (height, width), values in {−1, 0..100}
    resolution: float  # m per cell
    origin: Pose2D = field(default_factory=Pose2D)
    frame: str = "map"

    def __post_init__(self) -> None:
        d = np.asarray(self.data)
        if d.ndim != 2 or d.size == 0:
            raise ConfigError(f"occupancy grid data must be a non-empty 2-D array, got shape {d.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ConfigError(f"occupancy grid resolution must be > 0, got {self.resolution}")
        d = d.astype(np.int8, copy=True)
        if d.min() < -1 or d.max() > 100:
            raise ConfigError("occupancy grid values must be −1 (unknown) or 0..100")
        d.setflags(write=False)
        object.__setattr__(self, "data", d)

    @classmethod
    def from_array(
        cls,
        occupied: np.ndarray,
        resolution: float,
        origin: Pose2D | None = None,
        *,
        xy_indexing: bool = False,
    ) -> OccupancyGrid:
        """From a boolean (occupied) or int array. ``xy_indexing=True`` means ``occupied[ix, iy]``."""
        a = np.asarray(occupied)
        if xy_indexing:
            a = a.T
        if a.dtype == bool:
            a = np.where(a, OCCUPIED, FREE)
        return cls(a, float(resolution), origin or Pose2D(0.0, 0.0, 0.0))

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    @property
    def size_m(self) -> tuple[float, float]:
        return self.width * self.resolution, self.height * self.resolution

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """(ix, iy) of the cell containing world point (x, y) (may be outside the grid)."""
        o = self.origin
        lx, ly = o.to_local(x, y)
        return math.floor(lx / self.resolution), math.floor(ly / self.resolution)

    def cell_to_world(self, ix: float, iy: float) -> tuple[float, float]:
        """World coordinates of the *centre* of cell (ix, iy)."""
        return self.origin.to_world((ix + 0.5) * self.resolution, (iy + 0.5) * self.resolution)

    def cells_to_world(self, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`cell_to_world`: N×2 world coordinates of the centres of cells (ix, iy)."""
        o, r = self.origin, self.resolution
        lx, ly = (np.asarray(ix) + 0.5) * r, (np.asarray(iy) + 0.5) * r
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        return np.column_stack((o.x + c * lx - s * ly, o.y + s * lx + c * ly))

    def world_to_cells(self, xy: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`world_to_cell` for N×2 points → N×2 int (ix, iy)."""
        o = self.origin
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        dx, dy = xy[:, 0] - o.x, xy[:, 1] - o.y
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return np.column_stack([np.floor(lx / self.resolution), np.floor(ly / self.resolution)]).astype(
            np.int64
        )

    def in_bounds(self, ix: int, iy: int) -> bool:
        return 0 <= ix < self.width and 0 <= iy < self.height

    def value(self, ix: int, iy: int) -> int:
        """The cell value; cells outside the grid count as unknown (−1)."""
        return int(self.data[iy, ix]) if self.in_bounds(ix, iy) else UNKNOWN

    def occupied_mask(self, *, unknown_is_occupied: bool = False, threshold: int = 50) -> np.ndarray:
        """Boolean (height, width): True where the cell blocks motion (value ≥ threshold, or unknown)."""
        d = self.data
        m = d >= threshold
        if unknown_is_occupied:
            m |= d < 0
        return m

    def with_data(self, data: np.ndarray) -> OccupancyGrid:
        return OccupancyGrid(data, self.resolution, self.origin, self.frame)

    def with_trusted_data(self, data: np.ndarray) -> OccupancyGrid:
        """The same grid with ``data``, an int8 array of this shape that the caller made from this grid's
        data by setting cells to valid values: neither copied nor checked again (a sensed-obstacle update
        of a large map), made read-only."""
        if data.dtype != np.int8 or data.shape != self.data.shape:
            raise ConfigError(
                f"occupancy grid data must be int8 of shape {self.data.shape}, got {data.dtype} {data.shape}"
            )
        data.setflags(write=False)
        grid = object.__new__(OccupancyGrid)
        for name, value in (("data", data), ("resolution", self.resolution), ("origin", self.origin),
                            ("frame", self.frame)):  # fmt: skip
            object.__setattr__(grid, name, value)
        return grid
