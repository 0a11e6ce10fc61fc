"""Transition sets: numpy columns, ``.fqt`` files and CSV."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _arrays, _core


class TransitionSet:
    """Transitions (s, u, r, s′, status) in episodes, in collection order (``fqi-transitions``).

    Build one with :meth:`from_arrays`, read one with :meth:`load` (a ``.fqt`` file) or
    :meth:`from_csv`; :meth:`to_arrays` gives the columns back.
    """

    def __init__(self, native: Any) -> None:
        self._native = native

    @classmethod
    def from_arrays(
        cls,
        states: Any,
        actions: Any,
        rewards: Any,
        next_states: Any,
        statuses: Any,
        *,
        n_actions: int,
        truncated: Any = None,
        plant: str = "",
        metadata: dict[str, str] | None = None,
    ) -> TransitionSet:
        """A set from columns: states and next states (n, d), actions (n,) in
        [0, n_actions), rewards (n,), statuses (n,) of :class:`~fqi_cmac.Status` codes.
        A goal or failure status ends an episode; ``truncated[i]`` (optional, bool) ends one
        after transition i by a time limit. Values must be finite."""
        s = _arrays.states(states)
        n = s.shape[0]
        tr = np.zeros(n, dtype=np.bool_) if truncated is None else _arrays.flags(truncated, "truncated")
        native = _core.TransitionSet.from_columns(
            int(n_actions),
            s,
            _arrays.indices(actions, "actions"),
            _arrays.floats(rewards, "rewards"),
            _arrays.states(next_states, "next_states"),
            _arrays.indices(statuses, "statuses"),
            tr,
            plant,
            dict(metadata or {}),
        )
        return cls(native)

    def to_arrays(self) -> dict[str, npt.NDArray[Any]]:
        """The columns: ``states``, ``actions``, ``rewards``, ``next_states``, ``statuses``,
        ``truncated``."""
        names = ("states", "actions", "rewards", "next_states", "statuses", "truncated")
        return dict(zip(names, self._native.columns()))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> TransitionSet:
        """Reads a ``.fqt`` file (validated: a damaged file raises ``ValueError``, a missing or
        unreadable one ``OSError``)."""
        return cls(_core.TransitionSet.load(os.fspath(path)))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes a ``.fqt`` file atomically."""
        self._native.save(os.fspath(path))

    @classmethod
    def from_csv(cls, text: str, meta: str | None = None) -> TransitionSet:
        """A set from the CSV of :meth:`to_csv` and, if given, the sidecar text of
        :meth:`to_csv_meta` (without it: no plant, the largest action plus one actions)."""
        return cls(_core.TransitionSet.from_csv(text, meta))

    def to_csv(self) -> str:
        """The set as CSV, the column row first (``pandas.read_csv`` reads it as it is)."""
        return self._native.to_csv()

    def to_csv_meta(self) -> str:
        """The CSV's sidecar text (``NAME.meta``): plant, parameters, actions, metadata."""
        return self._native.to_csv_meta()

    def __len__(self) -> int:
        return len(self._native)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TransitionSet) and self._native == other._native

    __hash__ = None  # type: ignore[assignment]

    @property
    def state_dim(self) -> int:
        """The state dimension."""
        return self._native.state_dim

    @property
    def n_actions(self) -> int:
        """The number of actions."""
        return self._native.n_actions

    @property
    def n_episodes(self) -> int:
        """The number of episodes."""
        return self._native.n_episodes

    @property
    def plant(self) -> str:
        """The plant's name, or ``""``."""
        return self._native.plant

    @property
    def metadata(self) -> dict[str, str]:
        """The free-form metadata."""
        return self._native.metadata

    def __repr__(self) -> str:
        return f"TransitionSet(len={len(self)}, state_dim={self.state_dim}, n_actions={self.n_actions}, n_episodes={self.n_episodes})"
