"""The verifier's trees, walked in compiled code.

:meth:`~virtual_borders.detection.verify.Verifier.scores` walked every candidate through every
tree with numpy fancy indexing, one array operation per level over (candidates x trees)
index arrays; here each candidate walks each tree in a plain loop. Only the walk moved: the
leaf values come back as the same (candidates, trees) array, and the caller sums them with
numpy as before, so the scores are the same to the last bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from virtual_borders.detection.kernels.jit import compiled

__all__ = ["leaf_values"]


@compiled
def leaf_values(features: Any, feat: Any, split: Any, left: Any, right: Any, value: Any) -> Any:
    """The (N, T) values of the leaves the N rows of ``features`` reach in the T trees given
    as (T, width) node arrays: ``feat`` (feature index, -1 for a leaf), ``split`` (go to
    ``left`` when the feature is <= split, else to ``right``; a NaN goes right), ``value``."""
    n, trees = features.shape[0], feat.shape[0]
    out = np.empty((n, trees), np.float64)
    for i in range(n):
        x = features[i]
        for t in range(trees):
            tf, ts, tl, tr = feat[t], split[t], left[t], right[t]
            node = 0
            while tf[node] >= 0:
                node = tl[node] if x[tf[node]] <= ts[node] else tr[node]
            out[i, t] = value[t, node]
    return out
