"""Renders of environments and trajectories (matplotlib, Agg canvas, imported only when drawing).

World X is drawn horizontally and Y vertically (so the pixel *rows* run left to right). Walls are the real
solid geometry: each wall pixel is a square of side `wall_box_px * resolution` centred on the pixel, drawn
exactly by rasterising their union on a half-pixel grid.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np

from footbot_sim.environment import Environment

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

WALL_COLOUR = "#3a3a3a"
TRAJECTORY_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b")
FAIL_COLOUR = "#d62728"
# Top margins of `render_grid`: a 9 pt panel title plus matplotlib's 6 pt pad; a 12 pt suptitle.
PANEL_TITLE_IN = 0.3
SUPTITLE_IN = 0.3
LEGEND_IN = 0.22  # one row of the key of `render_grid(legend=True)`


def wall_raster(env: Environment) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """The union of wall squares on a half-pixel grid, bool [2(H-1)+2b, 2(W-1)+2b], and its world extent.

    Cell (i, j) covers half-pixel interval i..i+1 counted from the lower edge of pixel 0's square.
    """
    b = env.wall_box_px
    h, w = env.shape
    canvas = np.zeros((2 * (h - 1) + 2 * b, 2 * (w - 1) + 2 * b), dtype=bool)
    walls = env.pixels.astype(bool)
    for a in range(2 * b):  # pixel r covers half-cells 2r .. 2r+2b-1
        for c in range(2 * b):
            canvas[a : a + 2 * h - 1 : 2, c : c + 2 * w - 1 : 2] |= walls
    half = 0.5 * b * env.resolution_m
    x0, y0 = env.origin_m
    res = env.resolution_m
    extent = (x0 - half, x0 + (h - 1) * res + half, y0 - half, y0 + (w - 1) * res + half)
    return canvas, extent


def _as_list(trajectories: Any) -> list[np.ndarray]:
    if trajectories is None:
        return []
    if isinstance(trajectories, np.ndarray) and trajectories.ndim == 2:
        return [trajectories]
    return [np.asarray(t, dtype=np.float64) for t in trajectories]


def render_environment(
    env: Environment,
    trajectories: np.ndarray | Sequence[np.ndarray] | None = None,
    ax: Axes | None = None,
    *,
    success_radius_m: float | None = 1.0,
    title: str | None = None,
    failed: bool = False,
    astar_path: np.ndarray | None = None,
    show_axes: bool = True,
) -> Axes:
    """Draw walls, start pose, goal, success radius and trajectories ([T, 2] world XY) on `ax`."""
    from matplotlib.patches import Circle

    if ax is None:
        ax = new_figure(1, 1, panel_in=6.0).subplots()
    canvas, extent = wall_raster(env)
    rgba = np.zeros(canvas.shape + (4,))
    rgba[canvas] = (0.23, 0.23, 0.23, 1.0)
    # imshow rows are vertical: transpose so that X (pixel rows) runs horizontally, Y upwards.
    ax.imshow(np.transpose(rgba, (1, 0, 2)), origin="lower", extent=extent, interpolation="nearest")
    if astar_path is not None and len(astar_path):
        xs = env.origin_m[0] + astar_path[:, 0] * env.resolution_m
        ys = env.origin_m[1] + astar_path[:, 1] * env.resolution_m
        ax.plot(xs, ys, color="#7f7f7f", lw=0.8, ls=":", label="A*")
    sx, sy, yaw = env.start
    gx, gy = env.goal
    if success_radius_m:
        ax.add_patch(Circle((gx, gy), success_radius_m, fill=False, ls="--", lw=0.8, color="#2ca02c"))
    for i, xy in enumerate(_as_list(trajectories)):
        colour = FAIL_COLOUR if failed else TRAJECTORY_COLOURS[i % len(TRAJECTORY_COLOURS)]
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) == 0:
            raise ValueError(f"trajectory {i}: expected an array of shape [T, 2], got {xy.shape}")
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.0)
        ax.plot(xy[-1, 0], xy[-1, 1], marker="x" if failed else "o", ms=5, color=colour)
    ax.plot(sx, sy, marker="o", ms=6, color="#1f77b4", mec="k", mew=0.5)
    heading = (0.5 * np.cos(yaw), 0.5 * np.sin(yaw))
    ax.arrow(sx, sy, *heading, width=0.04, color="#1f77b4", length_includes_head=True)
    ax.plot(gx, gy, marker="*", ms=10, color="#2ca02c", mec="k", mew=0.5)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    if show_axes:
        ax.set_xlabel("X (m)")
        ax.set_ylabel("Y (m)")
    else:
        ax.set_xticks([])
        ax.set_yticks([])
    if title:
        ax.set_title(title, color=FAIL_COLOUR if failed else "black", fontsize=9 if not show_axes else 11)
    if failed:
        for spine in ax.spines.values():
            spine.set_edgecolor(FAIL_COLOUR)
            spine.set_linewidth(2.0)
    return ax


def new_figure(
    nrows: int,
    ncols: int,
    *,
    panel_in: float = 3.0,
    layout: Literal["constrained", "compressed", "tight"] | None = "constrained",
) -> Figure:
    """A figure on an Agg canvas (no pyplot, no global backend switch)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(panel_in * ncols, panel_in * nrows), layout=layout)
    FigureCanvasAgg(figure)
    return figure


def save_environment_png(
    env: Environment,
    out_png: str | Path,
    trajectories: np.ndarray | Sequence[np.ndarray] | None = None,
    *,
    dpi: int = 120,
    **kwargs: Any,
) -> Path:
    """Render one environment to a PNG file."""
    figure = new_figure(1, 1, panel_in=6.0)
    render_environment(env, trajectories, figure.subplots(), **kwargs)
    out_png = Path(out_png)
    figure.savefig(out_png, dpi=dpi)
    return out_png


def render_grid(
    first: Sequence[tuple[Environment, np.ndarray | None, bool, str]] | str | Path,
    second: str | Path | Sequence[Environment],
    third: int | Sequence[np.ndarray | None] | None = None,
    /,
    *,
    ncols: int = 6,
    success: Sequence[bool] | None = None,
    titles: Sequence[str] | None = None,
    title: str | None = None,
    success_radius_m: float | None = 1.0,
    panel_in: float = 2.4,
    dpi: int = 90,
    legend: bool = False,
) -> Path:
    """A grid of panels, failures in red with an x at the trajectory's end. Two call forms:

    - `render_grid(items, out_png, ncols=6)` with items = [(env, xy or None, success, title), ...];
    - `render_grid(out_png, envs, trajectories, success=[...], titles=[...], title=...)`.
    `legend=True` adds a key under the title: start, goal, success radius, trajectory, failure frame.
    """
    if isinstance(first, str | Path):
        out_png, envs = Path(first), list(cast("Sequence[Environment]", second))
        trajectories = list(third) if third is not None and not isinstance(third, int) else [None] * len(envs)
        flags = list(success) if success is not None else [True] * len(envs)
        names = list(titles) if titles is not None else [env.name for env in envs]
        if not (len(trajectories) == len(flags) == len(names) == len(envs)):
            raise ValueError(f"{out_png}: render_grid needs one trajectory, success flag and title per env")
        items = list(zip(envs, trajectories, flags, names, strict=True))
    else:
        items, out_png = list(first), Path(second)  # type: ignore[arg-type]
        if isinstance(third, int):
            ncols = third
    if not items:
        raise ValueError(f"{out_png}: render_grid needs at least one item")
    ncols = max(1, min(ncols, len(items)))
    nrows = -(-len(items) // ncols)
    figure = new_figure(nrows, ncols, panel_in=panel_in, layout=None)
    axes = np.atleast_1d(figure.subplots(nrows, ncols)).ravel()
    # A fixed layout (constrained layout is slow with hundreds of panels), with the top margin in inches:
    # room for the top row's panel titles and the suptitle, added to the figure so panels keep their size.
    width_in, panels_in = figure.get_size_inches()
    # The suptitle wraps to the sheet's width (about 8 characters per inch at 12 pt).
    title_lines = textwrap.wrap(title, max(24, int(width_in * 8))) if title else []
    title_in = SUPTITLE_IN + 0.2 * (len(title_lines) - 1) if title_lines else 0.0
    top_in = (PANEL_TITLE_IN if any(name for *_, name in items) else 0.1) + title_in
    key = _grid_legend(success_radius_m) if legend else []
    key_columns = max(1, min(len(key), int(width_in // 2.1)))  # an entry takes about 2 inches at 8 pt
    top_in += LEGEND_IN * -(-len(key) // key_columns)
    height_in = panels_in + top_in
    figure.set_size_inches(width_in, height_in)
    figure.subplots_adjust(
        left=0.01, right=0.99, bottom=0.01, top=1.0 - top_in / height_in, wspace=0.05, hspace=0.15
    )
    for ax, (env, xy, ok, name) in zip(axes, items, strict=False):
        render_environment(
            env, xy, ax, success_radius_m=success_radius_m, title=name, failed=not ok, show_axes=False
        )
    for ax in axes[len(items) :]:
        ax.set_axis_off()
    if title_lines:
        figure.suptitle("\n".join(title_lines), fontsize=12, y=1.0 - 0.08 / height_in, va="top")
    if legend:
        below_title = 1.0 - (title_in + 0.05) / height_in
        figure.legend(
            handles=key,
            loc="upper center",
            ncols=key_columns,
            fontsize=8,
            frameon=False,
            bbox_to_anchor=(0.5, below_title),
        )
    figure.savefig(out_png, dpi=dpi)
    return out_png


def _grid_legend(success_radius_m: float | None) -> list[Any]:
    """Proxy artists for the key of `render_grid` (the markers `render_environment` draws)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Line2D(
            [], [], marker="o", ls="", ms=6, color="#1f77b4", mec="k", mew=0.5, label="start (arrow: heading)"
        ),
        Line2D([], [], marker="*", ls="", ms=10, color="#2ca02c", mec="k", mew=0.5, label="goal"),
        Line2D([], [], color=TRAJECTORY_COLOURS[0], lw=1.0, label="trajectory (o: end)"),
        Patch(facecolor="none", edgecolor=FAIL_COLOUR, lw=2.0, label="failed (red frame, x: end)"),
        Line2D([], [], ls="", label="panel: maze, ok/FAIL, traj/A*"),
    ]
    if success_radius_m:
        handles.insert(
            2,
            Line2D([], [], color="#2ca02c", ls="--", lw=0.8, label=f"success radius {success_radius_m:g} m"),
        )
    return handles
