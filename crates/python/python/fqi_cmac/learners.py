"""The CMAC learners of ``fqi-cmac`` as estimators on states, actions and targets."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _arrays, _core
from .tiles import TileCoder


@dataclass(frozen=True)
class FitReport:
    """What one fit did."""

    n_patterns: int
    """|TF|: pattern updates (transitions × ``n_duplicates``)."""
    alpha: float | None
    """The learning rate used (1/|TF| for the AE-CMAC; ``None`` for the exact mean)."""
    finite: bool
    """Whether every weight is finite after the fit (``False``: the learner diverged)."""


class QFunction:
    """A learned Q-function with its tile coder: values and greedy actions of states."""

    def __init__(self, native: Any) -> None:
        self._native = native

    def predict(self, states: Any) -> npt.NDArray[np.float64]:
        """Q̂(s, a) for every state and action: an (n, n_actions) array."""
        return self._native.predict(_arrays.states(states))

    def greedy(self, states: Any) -> npt.NDArray[np.int64]:
        """The greedy action of each state (ties to the lowest index): an (n,) array."""
        return self._native.greedy(_arrays.states(states))

    def __call__(self, state: Any) -> int:
        """The greedy action of one state, as a policy for ``env.step``."""
        return self._native.greedy_one([float(v) for v in np.ravel(np.asarray(state, dtype=np.float64))])

    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """A copy of the weights."""
        return self._native.weights

    @property
    def tile_coder(self) -> TileCoder:
        """The layout."""
        return TileCoder._from_native(self._native.tile_coder)


class Learner:
    """A CMAC learner over a tile coder's features (model.md §4), weights starting at 0.

    Use :class:`CMAC`, :class:`ACMAC`, :class:`AECMAC` or :class:`ExactMean`. Fits warm-start
    from the previous weights unless ``weight_reset``. ``order`` is ``"sweeps"`` (the default:
    ``n_duplicates`` passes in the given order), ``"consecutive"`` or ``"shuffled"`` (with
    ``shuffle_seed``). Bad parameters raise ``ValueError`` with the Rust message.
    """

    kind: str = ""

    def __init__(
        self,
        tile_coder: TileCoder,
        *,
        alpha: float = 0.01,
        n_duplicates: int = 10,
        order: str = "sweeps",
        shuffle_seed: int = 0,
        lms_step: str = "per-weight",
        weight_reset: bool = False,
    ) -> None:
        if not isinstance(tile_coder, TileCoder):
            raise TypeError(f"tile_coder should be a TileCoder, but is {type(tile_coder).__name__}")
        if isinstance(n_duplicates, bool) or not isinstance(n_duplicates, (int, np.integer)):
            raise TypeError(f"n_duplicates should be an integer, but is {n_duplicates!r}")
        if n_duplicates < 1:
            raise ValueError(f"n_duplicates should be at least 1, but is {n_duplicates}")
        if order not in ("sweeps", "consecutive", "shuffled"):
            raise ValueError(f"order should be sweeps, consecutive or shuffled, but is {order!r}")
        if lms_step not in ("per-weight", "normalized"):
            raise ValueError(f"lms_step should be per-weight or normalized, but is {lms_step!r}")
        params = {
            "kind": self.kind,
            "alpha": float(alpha),
            "n_duplicates": int(n_duplicates),
            "order": order,
            "shuffle_seed": int(shuffle_seed) if order == "shuffled" else 0,
            "lms_step": lms_step,
            "weight_reset": bool(weight_reset),
        }
        self._native = _core.Learner(tile_coder._native, json.dumps(params))

    @property
    def params(self) -> dict[str, Any]:
        """The parameters: ``kind``, ``alpha``, ``n_duplicates``, ``order`` (a shuffled order as
        ``{"shuffled": {"seed": shuffle_seed}}``), ``lms_step`` and ``weight_reset``."""
        params = json.loads(self._native.params_json())
        seed = params.pop("shuffle_seed")
        if params["order"] == "shuffled":
            params["order"] = {"shuffled": {"seed": seed}}
        return params

    @property
    def tile_coder(self) -> TileCoder:
        """The layout."""
        return TileCoder._from_native(self._native.tile_coder)

    def fit(self, states: Any, actions: Any, targets: Any) -> FitReport:
        """Fits Q̂ to the patterns ((state, action), target), each presented ``n_duplicates``
        times. Releases the GIL. Raises ``ValueError`` for a wrong shape, a non-finite state or
        target, or an action out of range."""
        n, alpha, finite = self._native.fit(
            _arrays.states(states), _arrays.indices(actions), _arrays.floats(targets, "targets")
        )
        return FitReport(n, alpha, finite)

    def predict(self, states: Any) -> npt.NDArray[np.float64]:
        """Q̂(s, a) for every state and action: an (n, n_actions) array."""
        return self._native.predict(_arrays.states(states))

    def greedy(self, states: Any) -> npt.NDArray[np.int64]:
        """The greedy action of each state (ties to the lowest index): an (n,) array."""
        return self._native.greedy(_arrays.states(states))

    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """A copy of the weights."""
        return self._native.weights

    def reset(self) -> None:
        """Zero weights and a fresh "never updated" state."""
        self._native.reset()

    @property
    def q_function(self) -> QFunction:
        """A snapshot of the current Q-function."""
        return QFunction(self._native.q_function())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"


class CMAC(Learner):
    """The LMS CMAC: Q̂(x) = Σ w_i, per pattern w_i += α (y − Q̂(x)) (the paper's rule (2))."""

    kind = "cmac"


class ACMAC(Learner):
    """The averager A-CMAC: Q̂(x) = mean of the active w_i; w_i = y on its first update,
    else (1 − α) w_i + α y (rule (4))."""

    kind = "acmac"


class AECMAC(Learner):
    """The AE-CMAC: the A-CMAC rule with α = 1/|TF| (``alpha`` is validated, then ignored)."""

    kind = "aecmac"


class ExactMean(Learner):
    """The exact-mean CMAC: every active weight is the mean of its patterns' targets."""

    kind = "aecmac-exact"
