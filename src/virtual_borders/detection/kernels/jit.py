"""The one decorator of the compiled kernels."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

__all__ = ["compiled"]

F = TypeVar("F", bound=Callable[..., Any])


def compiled(fn: F) -> F:
    """``fn`` compiled by numba on first use (per argument types) and cached on disk; no
    bounds checks (every index is computed inside the image), the GIL released."""
    return cast(F, numba.njit(cache=True, nogil=True, boundscheck=False)(fn))
