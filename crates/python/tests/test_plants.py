"""The generative models and the environments against `cargo xtask rollout`, bit for bit."""

from __future__ import annotations

import csv
import subprocess
from collections import defaultdict

import gymnasium as gym
import numpy as np
import pytest

import fqi_cmac
from conftest import DATA

PLANTS = {
    "mountain-car": ("mountain_car.csv", 2, "fqi_cmac/CarOnHill-v0", fqi_cmac.CarOnHill),
    "acrobot": ("acrobot.csv", 4, "fqi_cmac/Acrobot-v0", fqi_cmac.Acrobot),
}


def reference_trajectories(plant: str) -> list[tuple[list[float], list[int]]]:
    """(start state, actions) of every reference trajectory."""
    name, d, _, _ = PLANTS[plant]
    trajs: dict[int, tuple[list[float], list[int]]] = defaultdict(lambda: ([], []))
    with open(DATA / name, newline="") as f:
        for row in csv.reader(f):
            if row[0] == "traj":
                continue
            start, actions = trajs[int(row[0])]
            if row[1] == "0":
                start.extend(float(v) for v in row[2 : 2 + d])
            else:
                actions.append(int(row[2 + d]))
    return list(trajs.values())


def cli_rollout(xtask, plant, start, actions):
    """The rows (state, reward, status) of `xtask rollout`, floats parsed exactly."""
    out = subprocess.run(
        [str(xtask), "rollout", "--plant", plant, "--state", ",".join(repr(v) for v in start),
         "--actions", ",".join(map(str, actions))],
        check=True, capture_output=True, text=True,
    ).stdout
    d = len(start)
    rows = list(csv.reader(out.splitlines()))[2:]
    return [([float(v) for v in r[1 : 1 + d]], float(r[2 + d]), r[3 + d]) for r in rows]


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_env_trajectories_equal_cli_rollout(xtask, plant):
    _, d, env_id, _ = PLANTS[plant]
    trajs = reference_trajectories(plant)
    assert len(trajs) >= 20
    env = gym.make(env_id, max_episode_steps=10_000)
    compared = 0
    for start, actions in trajs:
        expected = cli_rollout(xtask, plant, start, actions)
        obs, info = env.reset(options={"state": start})
        assert obs.tolist() == start
        for a, (state, reward, status) in zip(actions, expected):
            obs, r, terminated, truncated, info = env.step(a)
            assert obs.tolist() == state  # exact equality of every float
            assert r == reward and info["status"] == status
            assert terminated == (status != "continuing") and not truncated
            compared += 1
    assert compared > 500


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_generative_model_equals_cli_and_any_batch_size(xtask, plant):
    _, d, _, cls = PLANTS[plant]
    model = cls()
    trajs = reference_trajectories(plant)[:10]
    states, actions, expected = [], [], []
    for start, acts in trajs:
        rows = cli_rollout(xtask, plant, start, acts)
        prev = start
        for a, (state, reward, status) in zip(acts, rows):
            states.append(prev)
            actions.append(a)
            expected.append((state, reward, status))
            prev = state
    states_arr = np.array(states)
    nxt, rewards, statuses = model.step(states_arr, actions)
    assert nxt.dtype == np.float64 and rewards.dtype == np.float64 and statuses.dtype == np.int8
    names = ["continuing", "goal", "failure"]
    for i, (state, reward, status) in enumerate(expected):
        assert nxt[i].tolist() == state
        assert rewards[i] == reward
        assert names[statuses[i]] == status
    # Any batch size, including 0 and sizes that are not multiples of the lanes, gives the same.
    for size in [0, 1, 3, 31, 33, 100]:
        n2, r2, s2 = model.step(states_arr[:size], actions[:size])
        assert n2.shape == (size, d)
        assert np.array_equal(n2, nxt[:size]) and np.array_equal(r2, rewards[:size])
        assert np.array_equal(s2, statuses[:size])


def test_car_batched_step_equals_single_steps_on_random_states():
    rng = np.random.default_rng(7)
    model = fqi_cmac.CarOnHill()
    states = np.column_stack([rng.uniform(-2, 2, 2000), rng.uniform(-5, 5, 2000)])
    actions = rng.integers(0, 2, 2000)
    nxt, rewards, statuses = model.step(states, actions)
    native = model._native
    for i in range(0, 2000, 7):
        s, r, c = native.step_one(tuple(states[i]), int(actions[i]))
        assert list(s) == nxt[i].tolist() and r == rewards[i] and c == statuses[i]


def test_time_optimal_car_sequence_reaches_goal_at_step_17():
    env = gym.make("fqi_cmac/CarOnHill-v0")
    env.reset(options={"state": [-0.3, 0.0]})
    for k, a in enumerate([0] * 5 + [1] * 12, start=1):
        obs, reward, terminated, truncated, info = env.step(a)
    assert k == 17 and terminated and info["status"] == "goal" and reward == 0.0
