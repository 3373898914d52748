"""The figure of a navigation run that replanned: every planned path drawn, the last one solid."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from gerona.path import Path as GPath
from gerona.path import PathSequence
from gerona.viz import nav_plot


def test_the_navigation_figure_draws_replanned_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    plans = [
        PathSequence([GPath(np.column_stack([np.linspace(0, 3, 8), k * np.linspace(0, 1, 8)]))])
        for k in range(3)
    ]
    run = SimpleNamespace(
        paths=plans,
        trajectory={"x": np.linspace(0.0, 3.0, 20), "y": np.linspace(0.0, 2.0, 20)},
        goal=SimpleNamespace(x=3.0, y=2.0),
        summary={"scenario": "rooms", "status": "success", "reason": "reached the goal"},
    )
    figs: list[Any] = []
    monkeypatch.setattr(nav_plot.plt, "close", figs.append)  # keep the figure to look at its lines
    out = nav_plot.plot_navigation(run, None, tmp_path / "nav" / "rooms.png")
    assert out.stat().st_size > 1000
    ax = figs[0].axes[0]
    lines = [ln for ln in ax.get_lines() if ln.get_gid() == "global_path"]
    assert len(lines) == 3 and [ln.get_alpha() == 1.0 for ln in lines] == [False, False, True]
    np.testing.assert_array_equal(lines[-1].get_xydata(), plans[-1][0].xy)
    assert "planned path (replanned ×2)" in [t.get_text() for t in ax.get_legend().get_texts()]
    monkeypatch.undo()
    plt.close(figs[0])
