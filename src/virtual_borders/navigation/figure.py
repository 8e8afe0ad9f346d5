"""The plan figure: costmap, virtual borders and path, one panel or "without / with" two.

Drawn with matplotlib's object API (a bare ``Figure`` rendered by Agg: no pyplot, no
display) in the ``map`` frame, metres, x to the right and y up; the costmap image is placed
with the map origin's pose, so a rotated map is drawn rotated. Colours: free white, inflated
costs yellow to red, inscribed (253) light blue, lethal (254) black, unknown (255) grey;
keep-off cells (when the costmap knows them) are tinted magenta, borders are magenta lines,
the path blue, the start a green dot and the goal a red cross; a legend under the panels
names every colour (:func:`legend_entries`). The paper's figure "Navigational costmap
without / with virtual borders" is the two-panel form.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib as mpl
import numpy as np
import numpy.typing as npt
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.transforms import Affine2D

from virtual_borders.atomic import write_bytes_atomic
from virtual_borders.navigation.costmap import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    MAX_NON_OBSTACLE,
    NO_INFORMATION,
    Costmap,
)
from virtual_borders.navigation.planner import PlanResult

__all__ = ["Outline", "PlanPanel", "legend_entries", "render_plan_png", "save_plan_figure"]

_INSCRIBED_RGBA = (0.55, 0.8, 0.95, 1.0)
_LETHAL_RGBA = (0.0, 0.0, 0.0, 1.0)
_UNKNOWN_RGBA = (0.6, 0.6, 0.6, 1.0)
_KEEP_OFF_TINT = (0.85, 0.2, 0.75, 1.0)
_KEEP_OFF_SHARE = 0.55  # how much of the keep-off tint shows over the cost colour
_BORDER_COLOUR, _PATH_COLOUR = "#b0179c", "#1f4fd8"
_START_COLOUR, _GOAL_COLOUR = "#1a9e3a", "#d7191c"


@dataclass(frozen=True, eq=False)
class Outline:
    """A border to draw: (N, 2) map-frame metres; ``closed`` joins the last point to the first."""

    points_xy: npt.NDArray[np.float64]
    closed: bool = False


@dataclass(frozen=True, eq=False)
class PlanPanel:
    """One panel: a title, the costmap, the plan on it (or None) and borders to draw."""

    title: str
    costmap: Costmap
    result: PlanResult | None = None
    outlines: Sequence[Outline] = field(default_factory=tuple)


def _cost_colours(costmap: Costmap) -> npt.NDArray[np.float64]:
    """(H, W, 4) RGBA image of the costs, keep-off cells tinted."""
    table = np.ones((256, 4))
    ramp = mpl.colormaps["YlOrRd"](np.linspace(0.15, 1.0, MAX_NON_OBSTACLE))
    table[1 : MAX_NON_OBSTACLE + 1] = ramp
    table[INSCRIBED_INFLATED_OBSTACLE] = _INSCRIBED_RGBA
    table[LETHAL_OBSTACLE] = _LETHAL_RGBA
    table[NO_INFORMATION] = _UNKNOWN_RGBA
    rgba = table[costmap.costs]
    if costmap.keep_off is not None:
        tint = np.array(_KEEP_OFF_TINT)
        share = _KEEP_OFF_SHARE
        rgba[costmap.keep_off] = (1.0 - share) * rgba[costmap.keep_off] + share * tint
    return rgba


def legend_entries(panels: Sequence[PlanPanel]) -> list[Artist]:
    """The legend's entries for ``panels``: the costmap's colours (keep-off only when a
    panel's costmap has keep-off cells, borders only when a panel draws some, the path only
    when a panel has one), start and goal. Each entry's label is what the colour means."""
    mid = mpl.colormaps["YlOrRd"](0.55)
    white = (1.0, 1.0, 1.0, 1.0)
    entries: list[Artist] = [
        Patch(facecolor=white, edgecolor="0.5", label="free (cost 0)"),
        Patch(facecolor=mid, edgecolor="0.5", label=f"inflated (cost 1..{MAX_NON_OBSTACLE})"),
        Patch(facecolor=_INSCRIBED_RGBA, label="inscribed: robot touches (253)"),
        Patch(facecolor=_LETHAL_RGBA, label="lethal: obstacle (254)"),
        Patch(facecolor=_UNKNOWN_RGBA, label="unknown (255)"),
    ]
    if any(p.costmap.keep_off is not None and bool(p.costmap.keep_off.any()) for p in panels):
        entries.append(Patch(facecolor=_KEEP_OFF_TINT, alpha=_KEEP_OFF_SHARE, label="keep-off"))
    if any(p.outlines for p in panels):
        entries.append(Line2D([], [], color=_BORDER_COLOUR, linewidth=2.0, label="virtual border"))
    if any(p.result is not None and p.result.found for p in panels):
        entries.append(Line2D([], [], color=_PATH_COLOUR, linewidth=2.0, label="path"))
    entries += [
        Line2D([], [], marker="o", color=_START_COLOUR, linestyle="", label="start"),
        Line2D([], [], marker="X", color=_GOAL_COLOUR, linestyle="", label="goal"),
    ]
    return entries


def _draw_panel(
    ax: Axes, panel: PlanPanel, start_xy: Sequence[float], goal_xy: Sequence[float]
) -> None:
    """Draw one panel on ``ax``."""
    cm = panel.costmap
    w_m, h_m = cm.width * cm.resolution, cm.height * cm.resolution
    place = Affine2D().rotate(cm.origin.yaw).translate(cm.origin.x, cm.origin.y)
    ax.imshow(
        _cost_colours(cm),
        origin="lower",
        extent=(0.0, w_m, 0.0, h_m),
        interpolation="nearest",
        transform=place + ax.transData,
    )
    corners = cm.origin.transform_points(np.array([[0, 0], [w_m, 0], [w_m, h_m], [0, h_m]]))
    ax.set_xlim(corners[:, 0].min(), corners[:, 0].max())
    ax.set_ylim(corners[:, 1].min(), corners[:, 1].max())
    for outline in panel.outlines:
        pts = np.asarray(outline.points_xy, dtype=np.float64)
        if outline.closed:
            pts = np.vstack([pts, pts[:1]])
        ax.plot(pts[:, 0], pts[:, 1], color=_BORDER_COLOUR, linewidth=2.0)
    status = "no plan"
    if panel.result is not None and panel.result.found:
        path = panel.result.path_xy
        ax.plot(path[:, 0], path[:, 1], color=_PATH_COLOUR, linewidth=2.0)
        status = f"{panel.result.length_m:.2f} m"
    elif panel.result is not None:
        status = "no path"
    ax.plot([start_xy[0]], [start_xy[1]], "o", color=_START_COLOUR, markersize=8)
    ax.plot([goal_xy[0]], [goal_xy[1]], "X", color=_GOAL_COLOUR, markersize=9)
    ax.set_title(f"{panel.title} ({status})")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")


def render_plan_png(
    panels: Sequence[PlanPanel], start_xy: Sequence[float], goal_xy: Sequence[float]
) -> bytes:
    """PNG bytes of the panels side by side (start and goal in map-frame metres)."""
    first = panels[0].costmap
    aspect = first.height / first.width
    fig = Figure(figsize=(6.5 * len(panels), 6.5 * aspect + 2.0))
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=True):
        _draw_panel(ax, panel, start_xy, goal_xy)
    entries = legend_entries(panels)
    fig.legend(handles=entries, loc="lower center", ncol=min(len(entries), 5), fontsize=8)
    rows = -(-len(entries) // 5)
    fig.tight_layout(rect=(0.0, 0.035 * rows + 0.02, 1.0, 1.0))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def save_plan_figure(
    path: Path | str,
    panels: Sequence[PlanPanel],
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
) -> None:
    """Write :func:`render_plan_png` to ``path`` atomically."""
    write_bytes_atomic(path, render_plan_png(panels, start_xy, goal_xy))
