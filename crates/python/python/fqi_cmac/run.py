"""Fitted Q iteration: the paper's experiments from a configuration, and offline on a user's
transitions."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from . import _core
from .learners import Learner, QFunction
from .tiles import TileCoder
from .transitions import TransitionSet


def preset_names() -> list[str]:
    """The names of the paper's experiments (``mc-50``, ``mc-150``, ``acrobot``, …)."""
    return _core.preset_names()


def preset_toml(name: str) -> str:
    """A preset as the TOML that ``cargo xtask preset NAME`` prints (edit it, then pass it to
    :func:`fitted_q_iteration`)."""
    return _core.preset_toml(name)


class RunResult:
    """The result of one run: the record of the command line's ``run-<k>.json``, the final
    Q-function and the transitions collected."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self._record: dict[str, Any] | None = None

    def to_json(self) -> str:
        """The bytes of ``cargo xtask run``'s ``run-<k>.json`` (its ``wall_seconds`` aside)."""
        return self._native.to_json()

    @property
    def record(self) -> dict[str, Any]:
        """The result as a dict (``iterations``, ``evaluations``, ``rounds``, ``config``, …)."""
        if self._record is None:
            self._record = json.loads(self.to_json())
        return self._record

    @property
    def evaluations(self) -> list[dict[str, Any]]:
        """The evaluations: ``n``, ``success_rate``, ``mean_steps_success``,
        ``mean_steps_capped``."""
        return self.record["evaluations"]

    @property
    def bellman_residuals(self) -> list[float | None]:
        """The Bellman residual of every iteration (``None`` once diverged)."""
        return [it["bellman_residual"] for it in self.record["iterations"]]

    @property
    def diverged_at(self) -> int | None:
        """The iteration at which a weight or target became non-finite, if one did."""
        return self.record["diverged_at"]

    @property
    def q_function(self) -> QFunction:
        """The last Q-function; call it on a state for the greedy action."""
        return QFunction(self._native.q_function)

    @property
    def tile_coder(self) -> TileCoder:
        """The run's layout."""
        return TileCoder._from_native(self._native.tile_coder)

    @property
    def transitions(self) -> TransitionSet:
        """The transitions F collected by the run."""
        return TransitionSet(self._native.transitions)

    def __repr__(self) -> str:
        r = self.record
        return f"RunResult(experiment={r['experiment']!r}, learner={r['learner']!r}, run={r['run']})"


def fitted_q_iteration(
    config: str | os.PathLike[str] | dict[str, Any],
    run: int = 0,
    learner: str | None = None,
) -> RunResult:
    """Runs fitted Q iteration (the paper's Fig. 1) as ``cargo xtask run`` does.

    Args:
        config: a preset name (:func:`preset_names`), a dict with the fields of
            ``cargo xtask preset`` (as ``tomllib`` reads them), or the path of such a TOML file.
        run: the run index k (seeds the exploration), in [0, runs).
        learner: the learner's name in the configuration (``cmac``, ``acmac``, ``aecmac``,
            ``aecmac-exact``, ``cmac-reset``); ``None`` for the configuration's first.

    The GIL is released; Ctrl-C raises ``KeyboardInterrupt`` within about a second. A bad
    configuration raises ``ValueError`` naming the field; an unreadable file ``OSError``.
    """
    if isinstance(config, dict):
        text, fmt = json.dumps(config), "json"
    elif isinstance(config, os.PathLike) or (isinstance(config, str) and config.endswith(".toml")):
        text, fmt = Path(config).read_text(encoding="utf-8"), "toml"
    elif isinstance(config, str):
        text, fmt = config, "preset"
    else:
        raise TypeError(f"config should be a preset name, a dict or a path, but is {type(config).__name__}")
    if isinstance(run, bool) or not isinstance(run, int):
        raise TypeError(f"run should be an integer, but is {run!r}")
    return RunResult(_core.fitted_q_iteration(text, fmt, run, learner))


def fitted_q_iteration_offline(
    learner: Learner,
    transitions: TransitionSet | dict[str, Any],
    n_iterations: int,
    discount: float = 0.98,
) -> list[float]:
    """The paper's inference loop on fixed transitions (pure batch): ``n_iterations`` times,
    targets y = r for terminal transitions, else r + γ max_a Q̂(s′, a), then ``learner.fit``
    on all of them. ``transitions`` is a :class:`TransitionSet` or a dict of its columns
    (``states``, ``actions``, ``rewards``, ``next_states``, ``statuses``, optional
    ``truncated``). Returns the Bellman residual of each iteration; a divergence ends the list
    with NaN. Releases the GIL; Ctrl-C stops after the current iteration and raises
    ``KeyboardInterrupt``."""
    if not isinstance(learner, Learner):
        raise TypeError(f"learner should be a Learner, but is {type(learner).__name__}")
    if isinstance(transitions, dict):
        transitions = TransitionSet.from_arrays(n_actions=learner.tile_coder.n_actions, **transitions)
    if not isinstance(transitions, TransitionSet):
        raise TypeError(f"transitions should be a TransitionSet or a dict of arrays, but is {type(transitions).__name__}")
    if isinstance(n_iterations, bool) or not isinstance(n_iterations, int):
        raise TypeError(f"n_iterations should be an integer, but is {n_iterations!r}")
    return _core.fitted_q_iteration_offline(learner._native, transitions._native, n_iterations, float(discount))
