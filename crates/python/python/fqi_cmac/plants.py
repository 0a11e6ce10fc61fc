"""The paper's plants as generative models: batched steps on numpy arrays."""

from __future__ import annotations

import enum
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _arrays, _core


class Status(enum.IntEnum):
    """The status of a transition, decided by its next state (the ``.fqt`` file's codes)."""

    CONTINUING = 0
    GOAL = 1
    FAILURE = 2

    @property
    def label(self) -> str:
        """``"continuing"``, ``"goal"`` or ``"failure"``."""
        return self.name.lower()


class _Plant:
    _native: Any

    @property
    def name(self) -> str:
        """The plant's name in transition files."""
        return self._native.name

    @property
    def state_names(self) -> list[str]:
        """The names of the state's components."""
        return self._native.state_names

    @property
    def action_values(self) -> list[float]:
        """The physical value of each action index."""
        return self._native.action_values

    @property
    def n_actions(self) -> int:
        """The number of actions."""
        return self._native.n_actions

    @property
    def state_dim(self) -> int:
        """The state dimension."""
        return len(self._native.state_names)

    @property
    def state_box(self) -> list[tuple[float, float, bool]]:
        """The tile-coding box: (lo, hi, wraps) per dimension."""
        return self._native.state_box

    def is_goal(self, state: Any) -> bool:
        """Whether ``state`` is a goal state."""
        return self._native.is_goal([float(v) for v in np.asarray(state, dtype=np.float64)])

    def step(
        self, states: Any, actions: Any
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int8]]:
        """Steps every state (n, d) under its action (n,): returns the next states (n, d),
        the rewards (n,) and the statuses (n,) as :class:`Status` codes (int8).

        The numbers are those of the Rust plant's ``step``, bit for bit, for any batch size.
        Raises ``ValueError`` for a wrong shape, a non-finite state or an action out of range,
        ``TypeError`` for non-numeric states or non-integer actions.
        """
        return self._native.step(_arrays.states(states), _arrays.indices(actions))


class CarOnHill(_Plant):
    """The car on the hill of Ernst, Geurts & Wehenkel (the paper's mountain car), with RK4 in
    20 sub-steps split at x = 0. State (x, ẋ); actions 0 = force −4, 1 = force +4; dt = 0.1 s.
    Failure outside x ∈ [−2, 2] or |ẋ| ≤ 5 (reward −1000), goal at x ≥ 1 (reward 0), −1 otherwise.
    Batches are stepped by the Rust batched step (vectorised lanes), bit-identical to one at a
    time."""

    def __init__(self) -> None:
        self._native = _core.CarOnHill()


class Acrobot(_Plant):
    """The acrobot of Sutton & Barto (book dynamics, one RK4 step of 0.2 s). State
    (θ₁, θ₂, θ̇₁, θ̇₂); actions 0, 1, 2 = torque −1, 0, +1. Failure beyond |θ̇₁| > 4π or
    |θ̇₂| > 9π (reward −1000), goal when the tip is more than one link above the pivot (0),
    −1 otherwise."""

    def __init__(self) -> None:
        self._native = _core.Acrobot()
