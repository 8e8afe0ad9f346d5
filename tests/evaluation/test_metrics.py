"""The Jaccard index of two cell sets."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis.extra.numpy import arrays

from virtual_borders.evaluation import MetricsError, jaccard_index


def test_known_values() -> None:
    a = np.zeros((4, 4), dtype=bool)
    b = np.zeros((4, 4), dtype=bool)
    a[0, :3] = True  # 3 cells
    b[0, 1:] = True  # 3 cells, 2 shared, union 4
    assert jaccard_index(a, b) == pytest.approx(0.5)
    assert jaccard_index(a, a) == 1.0
    assert jaccard_index(a, ~a) == 0.0


def test_both_empty_is_one_and_one_empty_is_zero() -> None:
    empty = np.zeros((3, 3), dtype=bool)
    assert jaccard_index(empty, empty) == 1.0
    assert jaccard_index(empty, ~empty) == 0.0


def test_integer_zero_one_masks_are_accepted() -> None:
    assert jaccard_index(np.array([1, 0, 1]), np.array([1, 1, 1], dtype=np.uint8)) == pytest.approx(
        2 / 3
    )


def test_bad_input() -> None:
    with pytest.raises(MetricsError, match="shape"):
        jaccard_index(np.zeros((2, 2), bool), np.zeros((2, 3), bool))
    with pytest.raises(MetricsError, match="boolean"):
        jaccard_index(np.array([0, 100]), np.array([0, 1]))
    with pytest.raises(MetricsError, match="boolean"):
        jaccard_index(np.array([0.5]), np.array([True]))


@given(arrays(np.bool_, (5, 7)), arrays(np.bool_, (5, 7)))
def test_symmetric_and_bounded(a: npt.NDArray[np.bool_], b: npt.NDArray[np.bool_]) -> None:
    j = jaccard_index(a, b)
    assert j == jaccard_index(b, a)
    assert 0.0 <= j <= 1.0
    assert (j == 1.0) == bool(np.array_equal(a, b))
