"""The paper's plants as Gymnasium environments.

``CarOnHillEnv`` and ``AcrobotEnv`` are ``gymnasium.Env`` subclasses that hold the Rust plant;
``CarOnHillVectorEnv`` and ``AcrobotVectorEnv`` are native ``gymnasium.vector.VectorEnv``\\ s over
the batched Rust step. ``import fqi_cmac`` registers ``fqi_cmac/CarOnHill-v0`` (300 steps) and
``fqi_cmac/Acrobot-v0`` (500 steps, the paper's learning limit; its tests use 1000), so that
``gymnasium.make`` and ``gymnasium.make_vec`` find them.

Rewards are the paper's: 0 on reaching a goal state, −1000 on violating a constraint (both
terminal: ``terminated``), −1 otherwise. ``truncated`` comes only from the time limit.
``info["status"]`` is ``"continuing"``, ``"goal"`` or ``"failure"``.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core

STATUS_NAMES = ("continuing", "goal", "failure")

Obs = npt.NDArray[np.float64]


class _PlantEnv(gym.Env[Obs, np.int64]):
    """A Gymnasium environment over one of the Rust plants."""

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 10}

    _plant: Any
    _low: tuple[float, ...]
    _high: tuple[float, ...]

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode should be None (no renderer), but is {render_mode!r}")
        self.render_mode = None
        self.observation_space = spaces.Box(
            np.array(self._low), np.array(self._high), dtype=np.float64
        )
        self.action_space = spaces.Discrete(self._plant.n_actions)
        self._n_actions = self._plant.n_actions
        self._dim = len(self._low)
        self._state: tuple[float, ...] | None = None

    def _sample_start(self, rng: np.random.Generator) -> tuple[float, ...]:
        raise NotImplementedError

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Starts an episode: a start state drawn from the paper's distribution with
        ``self.np_random``, or ``options["state"]`` if given (finite, inside the observation
        space)."""
        super().reset(seed=seed)
        if options and options.get("state") is not None:
            state = _start_state(options["state"], self.observation_space, 'options["state"]')
        else:
            state = self._sample_start(self.np_random)
        self._state = state
        status = "goal" if self._plant.is_goal(list(state)) else "continuing"
        return np.array(state, dtype=np.float64), {"status": status}

    def step(self, action: Any) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        """One control step of the plant."""
        if self._state is None:
            raise gym.error.ResetNeeded("call reset before step")
        a = _action(action, self._n_actions)
        state, reward, code = self._plant.step_one(self._state, a)
        self._state = state
        return (
            np.array(state, dtype=np.float64),
            reward,
            code != 0,
            False,
            {"status": STATUS_NAMES[code]},
        )


class CarOnHillEnv(_PlantEnv):
    """The paper's mountain car, the car on the hill of Ernst, Geurts & Wehenkel (2005).

    Observation (x, ẋ) in float64; actions 0 (force −4) and 1 (force +4); dt = 0.1 s by RK4
    in 20 sub-steps, split at x = 0 where the hill's curvature jumps. Start: x uniform in
    [−0.5, 0.5], ẋ = 0. Goal: x ≥ 1; failure: x outside [−2, 2] or |ẋ| > 5. The observation
    space is wider than the constraint box, x ∈ [−4, 4] and ẋ ∈ [−20, 20], since the step into
    a failure can end past the constraints (from the box's faces one step reaches |x| ≈ 2.5 and
    |ẋ| ≈ 10.6; ``tests/test_envs.py`` checks the bound).
    """

    _low = (-4.0, -20.0)
    _high = (4.0, 20.0)

    def __init__(self, render_mode: str | None = None) -> None:
        self._plant = _core.CarOnHill()
        super().__init__(render_mode)

    def _sample_start(self, rng: np.random.Generator) -> tuple[float, ...]:
        return _car_start(rng)


class AcrobotEnv(_PlantEnv):
    """The paper's acrobot (Sutton & Barto 1998, book dynamics, Gymnasium's equations).

    Observation (θ₁, θ₂, θ̇₁, θ̇₂) in float64, the angles in [−π, π); actions 0, 1, 2 (torque
    −1, 0, +1); one RK4 step of 0.2 s. Start: θ₁ uniform in [−π, π), the rest 0; about a third
    of these starts are already goal states (the paper's distribution), which ``reset`` reports
    with ``info["status"] == "goal"``. Goal: the tip more than one link above the pivot;
    failure: |θ̇₁| > 4π or |θ̇₂| > 9π (the paper terminates where Gymnasium's Acrobot-v1 clips).
    The step into a failure can end far past these bounds (the accelerations grow with the
    squared velocities: one 0.2 s step from the constraint box's faces reaches |θ̇₁| ≈ 1,070
    and |θ̇₂| ≈ 7,800), so the observation space's velocity bounds are 10⁴ and 10⁵
    (``tests/test_envs.py`` steps the box's faces and random states into it).
    """

    _low = (-math.pi, -math.pi, -1e4, -1e5)
    _high = (math.pi, math.pi, 1e4, 1e5)

    def __init__(self, render_mode: str | None = None) -> None:
        self._plant = _core.Acrobot()
        super().__init__(render_mode)

    def _sample_start(self, rng: np.random.Generator) -> tuple[float, ...]:
        return _acrobot_start(rng)


def _car_start(rng: np.random.Generator) -> tuple[float, ...]:
    # lo + (hi − lo)·u, as the Rust plant draws its starts.
    return (-0.5 + 1.0 * float(rng.random()), 0.0)


def _acrobot_start(rng: np.random.Generator) -> tuple[float, ...]:
    return (-math.pi + 2.0 * math.pi * float(rng.random()), 0.0, 0.0, 0.0)


def _action(action: Any, n: int) -> int:
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
        if isinstance(action, np.ndarray) and action.shape == () and action.dtype.kind in "iu":
            action = int(action)
        else:
            raise TypeError(f"action should be an integer in [0, {n}), but is {action!r}")
    if not 0 <= action < n:
        raise ValueError(f"action should be in [0, {n}), but is {action}")
    return int(action)


def _start_state(value: Any, space: spaces.Box, name: str) -> tuple[float, ...]:
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} should hold numbers, but has dtype {arr.dtype}")
    arr = arr.astype(np.float64)
    if arr.shape != space.shape:
        raise ValueError(f"{name} should have shape {space.shape}, but has shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} should be finite, but is {arr.tolist()}")
    if not space.contains(arr):
        raise ValueError(f"{name} should lie in the observation space {space}, but is {arr.tolist()}")
    return tuple(float(v) for v in arr)


class _PlantVectorEnv(VectorEnv[Obs, npt.NDArray[np.int64], npt.NDArray[Any]]):
    """``num_envs`` copies of a plant stepped together by one batched Rust call.

    Autoreset mode ``NEXT_STEP`` (Gymnasium's default): the step that ends a sub-environment's
    episode returns its final observation with ``terminated`` or ``truncated`` (``truncated``
    once ``max_episode_steps`` steps are taken, as ``TimeLimit`` sets it); the next step
    ignores that sub-environment's action, resets it and returns its first observation with
    reward 0, ``terminated`` and ``truncated`` false. Sub-environment i draws its starts from its
    own generator, seeded with ``seed + i`` by ``reset(seed=seed)`` (as ``SyncVectorEnv`` does),
    so it follows the single environment reset with ``seed + i`` step for step.
    ``info["status"]`` holds each sub-environment's status.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}
    _single: type[_PlantEnv]

    def __init__(
        self, num_envs: int, max_episode_steps: int | None = None, render_mode: str | None = None
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs should be an integer of at least 1, but is {num_envs!r}")
        if max_episode_steps is not None and (
            not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1
        ):
            raise ValueError(f"max_episode_steps should be at least 1 or None, but is {max_episode_steps!r}")
        single = self._single(render_mode)
        self._plant = single._plant
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.max_episode_steps = max_episode_steps
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._n_actions = self._plant.n_actions
        self._states = np.zeros((self.num_envs, single._dim), dtype=np.float64)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._rngs: list[np.random.Generator] = []
        self._started = False

    def _draw(self, i: int) -> tuple[float, ...]:
        raise NotImplementedError

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Resets every sub-environment. ``seed``: an int (sub-environment i gets seed + i),
        a list of one seed (or None) per sub-environment, or None. ``options["state"]``: an
        (num_envs, d) array of start states."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed should have {self.num_envs} entries, but has {len(seeds)}")
        if len(self._rngs) != self.num_envs:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            self._rngs = [
                seeding.np_random(s)[0] if s is not None else rng for s, rng in zip(seeds, self._rngs)
            ]
        if options and options.get("state") is not None:
            given = np.asarray(options["state"], dtype=np.float64)
            if given.shape != self._states.shape:
                raise ValueError(f'options["state"] should have shape {self._states.shape}, but has shape {given.shape}')
            for i in range(self.num_envs):
                self._states[i] = _start_state(given[i], self.single_observation_space, f'options["state"][{i}]')
        else:
            for i in range(self.num_envs):
                self._states[i] = self._draw(i)
        self._elapsed[:] = 0
        self._autoreset[:] = False
        self._started = True
        statuses = np.array(
            ["goal" if self._plant.is_goal(list(s)) else "continuing" for s in self._states], dtype=object
        )
        return self._states.copy(), {"status": statuses, "_status": np.ones(self.num_envs, dtype=np.bool_)}

    def step(
        self, actions: Any
    ) -> tuple[Obs, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]:
        """Steps every sub-environment with its action (NEXT_STEP autoreset, see the class)."""
        if not self._started:
            raise gym.error.ResetNeeded("call reset before step")
        acts = np.asarray(actions)
        if acts.dtype.kind not in "iu":
            raise TypeError(f"actions should hold integers, but has dtype {acts.dtype}")
        if acts.shape != (self.num_envs,):
            raise ValueError(f"actions should have shape ({self.num_envs},), but has shape {acts.shape}")
        acts = np.ascontiguousarray(acts, dtype=np.int64)
        bad = (acts < 0) | (acts >= self._n_actions)
        resetting = self._autoreset
        if np.any(bad & ~resetting):
            i = int(np.flatnonzero(bad & ~resetting)[0])
            raise ValueError(f"actions[{i}] should be in [0, {self._n_actions}), but is {acts[i]}")
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        codes = np.zeros(self.num_envs, dtype=np.int8)
        if not resetting.any():
            self._states, rewards, codes = self._plant.step(self._states, acts)
            codes = codes.astype(np.int8, copy=False)
        else:
            live = ~resetting
            if live.any():
                nxt, r, c = self._plant.step(np.ascontiguousarray(self._states[live]), acts[live])
                self._states[live] = nxt
                rewards[live] = r
                codes[live] = c
            for i in np.flatnonzero(resetting):
                self._states[i] = self._draw(int(i))
                self._elapsed[i] = 0
        self._elapsed[~resetting] += 1
        terminated = codes != 0
        if self.max_episode_steps is None:
            truncated = np.zeros(self.num_envs, dtype=np.bool_)
        else:
            # As Gymnasium's TimeLimit: the limit truncates, also on a step that terminates.
            truncated = (self._elapsed >= self.max_episode_steps) & ~resetting
        self._autoreset = terminated | truncated
        statuses = np.array(STATUS_NAMES, dtype=object)[codes]
        for i in np.flatnonzero(resetting):
            statuses[i] = "goal" if self._plant.is_goal(list(self._states[i])) else "continuing"
        return (
            self._states.copy(),
            rewards,
            terminated,
            truncated,
            {"status": statuses, "_status": np.ones(self.num_envs, dtype=np.bool_)},
        )


class CarOnHillVectorEnv(_PlantVectorEnv):
    """``num_envs`` cars on the hill stepped by the Rust batched step (see
    :class:`CarOnHillEnv`; autoreset NEXT_STEP, see :class:`_PlantVectorEnv`)."""

    _single = CarOnHillEnv

    def _draw(self, i: int) -> tuple[float, ...]:
        return _car_start(self._rngs[i])


class AcrobotVectorEnv(_PlantVectorEnv):
    """``num_envs`` acrobots stepped in one Rust call (see :class:`AcrobotEnv`; autoreset
    NEXT_STEP, see :class:`_PlantVectorEnv`)."""

    _single = AcrobotEnv

    def _draw(self, i: int) -> tuple[float, ...]:
        return _acrobot_start(self._rngs[i])


def register() -> None:
    """Registers ``fqi_cmac/CarOnHill-v0`` and ``fqi_cmac/Acrobot-v0`` (once)."""
    specs = [
        ("fqi_cmac/CarOnHill-v0", "CarOnHillEnv", "CarOnHillVectorEnv", 300),
        ("fqi_cmac/Acrobot-v0", "AcrobotEnv", "AcrobotVectorEnv", 500),
    ]
    for env_id, single, vector, steps in specs:
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"fqi_cmac.envs:{single}",
                vector_entry_point=f"fqi_cmac.envs:{vector}",
                max_episode_steps=steps,
            )
