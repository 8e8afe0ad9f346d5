"""What the renderer's kernels share: the compile decorator, the pixel classes, the array
types and the rounding helper."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

import numba
import numpy as np
import numpy.typing as npt

__all__ = ["FLOOR", "NOTHING", "ROUND_MAGIC", "WALL", "compiled", "rint_u8"]

FLOOR = 0
WALL = 1
NOTHING = 2

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
U8 = npt.NDArray[np.uint8]
U16 = npt.NDArray[np.uint16]
U32 = npt.NDArray[np.uint32]
U64 = npt.NDArray[np.uint64]
I16 = npt.NDArray[np.int16]
I32 = npt.NDArray[np.int32]
Bools = npt.NDArray[np.bool_]
F = TypeVar("F", bound=Callable[..., object])


def compiled(fn: F) -> F:
    """``fn`` compiled by numba on first use and cached on disk, as the detector's kernels
    (``detection.kernels.jit.compiled``), with numpy's error model: a float division by zero
    gives inf or nan instead of raising, so loops with a division have no branch and
    vectorise (about ten times faster here)."""
    return cast(F, numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")(fn))


ROUND_MAGIC = np.float32(
    8388608.0
)  # 2^23: (x + 2^23) - 2^23 is x rounded half to even, 0 <= x < 2^23


@compiled
def rint_u8(x: np.float32) -> np.float32:  # pragma: no cover - compiled
    """``saturate_cast<uchar>`` of a float32 >= 0 (rounded half to even, at most 255), as a
    float32; branch-free, so that the loops calling it vectorise."""
    r = (x + ROUND_MAGIC) - ROUND_MAGIC
    return r if r < np.float32(255.0) else np.float32(255.0)
