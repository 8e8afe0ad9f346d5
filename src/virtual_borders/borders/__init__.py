"""Virtual borders: from a taught path to a border in the map (the paper's "Map Creation").

A taught path becomes a polygonal chain, classified as a closed polygon or a separating curve
(whose end segments are extended as rays to the next obstacle or the map edge), drawn
8-connected, and its keep-off side filled 4-connected from L*. Borders form an ordered,
removable :class:`BorderLayer` over a prior map, saved as GeoJSON and exported as a posterior
map and a Nav2 keep-out mask.
"""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.borders.apply import BorderResult, apply_border
    from virtual_borders.borders.export import export_layer, keepout_from_grid, save_keepout_mask
    from virtual_borders.borders.geojson import load_borders, save_borders
    from virtual_borders.borders.layer import BorderLayer
    from virtual_borders.borders.model import (
        DEFAULT_CONFIG,
        Border,
        BorderConfig,
        BorderKind,
        chain_length_m,
        classify_chain,
        make_border,
        new_border_id,
        polygonal_chain,
    )
    from virtual_borders.borders.pathfile import PathFileError, load_path_csv, save_path_csv
    from virtual_borders.borders.warning import (
        AreaWarning,
        AreaWarningConfig,
        area_warning,
        not_closed_warning,
    )

__all__ = [
    "DEFAULT_CONFIG",
    "AreaWarning",
    "AreaWarningConfig",
    "Border",
    "BorderConfig",
    "BorderKind",
    "BorderLayer",
    "BorderResult",
    "PathFileError",
    "apply_border",
    "area_warning",
    "chain_length_m",
    "classify_chain",
    "export_layer",
    "keepout_from_grid",
    "load_borders",
    "load_path_csv",
    "make_border",
    "new_border_id",
    "not_closed_warning",
    "polygonal_chain",
    "save_borders",
    "save_keepout_mask",
    "save_path_csv",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "apply": (
        "BorderResult",
        "apply_border",
    ),
    "export": (
        "export_layer",
        "keepout_from_grid",
        "save_keepout_mask",
    ),
    "geojson": (
        "load_borders",
        "save_borders",
    ),
    "layer": ("BorderLayer",),
    "model": (
        "DEFAULT_CONFIG",
        "Border",
        "BorderConfig",
        "BorderKind",
        "chain_length_m",
        "classify_chain",
        "make_border",
        "new_border_id",
        "polygonal_chain",
    ),
    "pathfile": (
        "PathFileError",
        "load_path_csv",
        "save_path_csv",
    ),
    "warning": ("AreaWarning", "AreaWarningConfig", "area_warning", "not_closed_warning"),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
