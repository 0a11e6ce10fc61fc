"""Tile coding (CMAC layouts): ``fqi-tiles``' ``Layout`` on numpy arrays."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _arrays, _core


class TileCoder:
    """``n_grids`` regular grids over a box, one cell per discrete action (model.md §3).

    Args:
        n_grids: the number of grids m; every input activates exactly m features.
        lo, hi: the box's bounds per dimension.
        resolution: cells per dimension (an int for all, or one per dimension).
        n_actions: the number of discrete actions.
        wraps: per dimension, whether it is an angle that wraps from ``hi`` to ``lo``.
        offsets: ``"displacement"`` (default: δ = the first odd integers coprime with m),
            ``"uniform"``, ``{"random": {"seed": s}}`` or an explicit displacement vector.
        hash_table_size: hash the cells into a table of this size (off by default).

    Bad parameters raise ``ValueError`` with the Rust message.
    """

    def __init__(
        self,
        n_grids: int,
        lo: Sequence[float],
        hi: Sequence[float],
        resolution: int | Sequence[int],
        n_actions: int,
        wraps: Sequence[bool] | None = None,
        offsets: str | dict[str, Any] | Sequence[int] = "displacement",
        hash_table_size: int | None = None,
    ) -> None:
        d = len(lo)
        if len(hi) != d:
            raise ValueError(f"hi should have {d} values (one per dimension of lo), but has {len(hi)}")
        res = [resolution] * d if isinstance(resolution, (int, np.integer)) else list(resolution)
        wr = [False] * d if wraps is None else list(wraps)
        for name, values in (("resolution", res), ("wraps", wr)):
            if len(values) != d:
                raise ValueError(f"{name} should have {d} values, but has {len(values)}")
        if isinstance(offsets, str) or isinstance(offsets, dict):
            off: Any = offsets
        else:
            off = {"explicit": [int(v) for v in offsets]}
        params = {
            "n_grids": _count(n_grids, "n_grids"),
            "dims": [
                {"lo": float(a), "hi": float(b), "resolution": _count(r, "resolution"), "wraps": bool(w)}
                for a, b, r, w in zip(lo, hi, res, wr)
            ],
            "n_actions": _count(n_actions, "n_actions"),
            "offsets": off,
            "hash_table_size": None if hash_table_size is None else _count(hash_table_size, "hash_table_size"),
        }
        self._native = _core.TileCoder(json.dumps(params))

    @classmethod
    def car_on_hill(cls) -> TileCoder:
        """The paper's layout for the car on the hill: 10 grids of 10 × 10 cells over
        x ∈ [−2, 2], ẋ ∈ [−5, 5], 2 actions."""
        return cls(10, [-2.0, -5.0], [2.0, 5.0], 10, 2)

    @classmethod
    def acrobot(cls) -> TileCoder:
        """The paper's layout for the acrobot: 20 grids of 10⁴ cells, the angles wrapping,
        3 actions."""
        pi = float(np.pi)
        return cls(
            20, [-pi, -pi, -4 * pi, -9 * pi], [pi, pi, 4 * pi, 9 * pi], 10, 3,
            wraps=[True, True, False, False],
        )

    @classmethod
    def _from_native(cls, native: Any) -> TileCoder:
        self = cls.__new__(cls)
        self._native = native
        return self

    @property
    def params(self) -> dict[str, Any]:
        """The parameters, as ``fqi_tiles::LayoutParams`` serialises them."""
        return json.loads(self._native.params_json())

    @property
    def n_features(self) -> int:
        """The number of features (weights)."""
        return self._native.n_features

    @property
    def n_grids(self) -> int:
        """Features active per input."""
        return self._native.n_grids

    @property
    def n_actions(self) -> int:
        """The number of actions."""
        return self._native.n_actions

    @property
    def dim(self) -> int:
        """The state dimension."""
        return self._native.dim

    def encode(self, states: Any, actions: Any = None) -> npt.NDArray[np.int64]:
        """The active feature indices of each (state, action): an (n, n_grids) int64 array.
        Without ``actions``, the base indices (those of action 0; action a's are base + a)."""
        s = _arrays.states(states)
        if actions is None:
            return self._native.encode_base(s)
        return self._native.encode(s, _arrays.indices(actions))

    def __repr__(self) -> str:
        return f"TileCoder({self.params!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_from_params_json, (self._native.params_json(),))


def _from_params_json(text: str) -> TileCoder:
    return TileCoder._from_native(_core.TileCoder(text))


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} should be an integer, but is {value!r}")
    if value < 0:
        raise ValueError(f"{name} should be at least 0, but is {value}")
    return int(value)
