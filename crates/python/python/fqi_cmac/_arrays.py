"""Conversion of array-likes to the contiguous arrays the native module takes."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt


def states(value: Any, name: str = "states") -> npt.NDArray[np.float64]:
    """A C-contiguous float64 array of shape (n, d); a single state (d,) becomes (1, d)."""
    arr = _numeric(value, name)
    if arr.ndim == 1:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2:
        raise ValueError(f"{name} should be a 2-d array (one state a row), but has {arr.ndim} dimensions")
    return np.ascontiguousarray(arr, dtype=np.float64)


def floats(value: Any, name: str) -> npt.NDArray[np.float64]:
    """A C-contiguous float64 array of one dimension."""
    arr = _numeric(value, name)
    if arr.ndim != 1:
        raise ValueError(f"{name} should be a 1-d array, but has {arr.ndim} dimensions")
    return np.ascontiguousarray(arr, dtype=np.float64)


def indices(value: Any, name: str = "actions") -> npt.NDArray[np.int64]:
    """A C-contiguous int64 array of one dimension from integers (a float array is refused)."""
    arr = np.asarray(value)
    if arr.ndim == 0:
        arr = arr[np.newaxis]
    if arr.size and arr.dtype.kind not in "iu":
        raise TypeError(f"{name} should hold integers, but has dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{name} should be a 1-d array, but has {arr.ndim} dimensions")
    return np.ascontiguousarray(arr, dtype=np.int64)


def flags(value: Any, name: str) -> npt.NDArray[np.bool_]:
    """A C-contiguous bool array of one dimension."""
    arr = np.asarray(value)
    if arr.size and arr.dtype.kind != "b":
        raise TypeError(f"{name} should hold booleans, but has dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.bool_)


def _numeric(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value)
    if arr.size and arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} should hold numbers, but has dtype {arr.dtype}")
    return arr
