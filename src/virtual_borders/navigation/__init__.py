"""Navigation on the posterior map: a Nav2-style inflated costmap and a minimum-cost planner."""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.navigation.costmap import (
        FREE_SPACE,
        INSCRIBED_INFLATED_OBSTACLE,
        LETHAL_OBSTACLE,
        MAX_NON_OBSTACLE,
        NO_INFORMATION,
        Costmap,
        CostmapConfig,
        UnknownPolicy,
        build_costmap,
        inflation_cost,
    )
    from virtual_borders.navigation.figure import (
        Outline,
        PlanPanel,
        render_plan_png,
        save_plan_figure,
    )
    from virtual_borders.navigation.planner import PlannerConfig, PlanResult, plan_path

__all__ = [
    "FREE_SPACE",
    "INSCRIBED_INFLATED_OBSTACLE",
    "LETHAL_OBSTACLE",
    "MAX_NON_OBSTACLE",
    "NO_INFORMATION",
    "Costmap",
    "CostmapConfig",
    "Outline",
    "PlanPanel",
    "PlanResult",
    "PlannerConfig",
    "UnknownPolicy",
    "build_costmap",
    "inflation_cost",
    "plan_path",
    "render_plan_png",
    "save_plan_figure",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "costmap": (
        "FREE_SPACE",
        "INSCRIBED_INFLATED_OBSTACLE",
        "LETHAL_OBSTACLE",
        "MAX_NON_OBSTACLE",
        "NO_INFORMATION",
        "Costmap",
        "CostmapConfig",
        "UnknownPolicy",
        "build_costmap",
        "inflation_cost",
    ),
    "figure": (
        "Outline",
        "PlanPanel",
        "render_plan_png",
        "save_plan_figure",
    ),
    "planner": (
        "PlannerConfig",
        "PlanResult",
        "plan_path",
    ),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
