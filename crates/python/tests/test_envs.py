"""The Gymnasium contract: check_env, seeding, wrappers, registration, the vector env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import RecordEpisodeStatistics, TimeLimit

import fqi_cmac
from fqi_cmac.envs import AcrobotEnv, CarOnHillEnv

IDS = ["fqi_cmac/CarOnHill-v0", "fqi_cmac/Acrobot-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_warnings(env_id):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id)
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id,steps", [(IDS[0], 300), (IDS[1], 500)])
def test_registration_and_spaces(env_id, steps):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == steps
    assert isinstance(env.unwrapped, gym.Env)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box) and space.dtype == np.float64
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert isinstance(env.action_space, gym.spaces.Discrete)
    assert env.render_mode is None


@pytest.mark.parametrize("env_id", IDS)
def test_reset_with_seed_is_reproducible(env_id):
    env = gym.make(env_id)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(50):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(obs)
            if term or trunc:
                break
        return np.array(out)

    a, b, c = episode(3), episode(3), episode(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[0], c[0])


def test_start_distributions_are_the_papers():
    car, acro = CarOnHillEnv(), AcrobotEnv()
    car_starts = np.array([car.reset(seed=s)[0] for s in range(300)])
    assert np.all(car_starts[:, 1] == 0.0)
    assert car_starts[:, 0].min() >= -0.5 and car_starts[:, 0].max() < 0.5
    assert car_starts[:, 0].std() > 0.25
    goals = 0
    for s in range(300):
        obs, info = acro.reset(seed=s)
        assert np.all(obs[1:] == 0.0) and -np.pi <= obs[0] < np.pi
        goal = abs(obs[0]) > 2 * np.pi / 3
        assert info["status"] == ("goal" if goal else "continuing")
        goals += goal
    assert 60 < goals < 140  # about a third


@pytest.mark.parametrize("env_cls", [CarOnHillEnv, AcrobotEnv])
def test_observation_space_contains_every_step_from_a_non_terminal_state(env_cls):
    # The space is wider than the constraint box: a step into a failure may end past it. Steps
    # from states on and inside the constraint box's border must stay inside the space.
    env = env_cls()
    plant = env._plant
    lo = np.array([b[0] for b in plant.state_box])
    hi = np.array([b[1] for b in plant.state_box])
    rng = np.random.default_rng(11)
    n = 20000
    states = rng.uniform(lo, hi, size=(n, len(lo)))
    # The faces of the box (where the largest velocities start) on a grid of 7 points a side.
    grid = np.array(np.meshgrid(*[np.linspace(a, b, 7) for a, b in zip(lo, hi)])).reshape(len(lo), -1).T
    states = np.vstack([states, grid])
    if env_cls is AcrobotEnv:
        states[:, :2] = np.clip(states[:, :2], -np.pi, np.pi - 1e-12)
    for a in range(plant.n_actions):
        nxt, _, _ = plant.step(states, np.full(len(states), a))
        assert np.all(nxt >= env.observation_space.low) and np.all(nxt <= env.observation_space.high)


@pytest.mark.parametrize("env_id", IDS)
def test_record_episode_statistics_and_time_limit(env_id):
    env = RecordEpisodeStatistics(TimeLimit(gym.make(env_id).unwrapped, max_episode_steps=7))
    env.reset(seed=1)
    if env_id.endswith("Acrobot-v0"):
        env.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(1)
        total += r
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and steps == 7
    assert info["episode"]["l"] == 7 and info["episode"]["r"] == total == -7.0


def test_make_applies_the_registered_time_limit():
    env = gym.make("fqi_cmac/CarOnHill-v0")
    env.reset(seed=0, options={"state": [0.0, 0.0]})
    # Pushing right then left alternately keeps the car in the valley until the limit.
    for k in range(1, 301):
        obs, r, term, trunc, info = env.step(k % 2)
        if term or trunc:
            break
    assert trunc and not term and k == 300 and info["status"] == "continuing"


@pytest.mark.parametrize("env_id", IDS)
def test_vector_env_equals_n_single_envs(env_id):
    n, seed = 5, 42
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    singles = [gym.make(env_id, max_episode_steps=venv.max_episode_steps) for _ in range(n)]
    vobs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert np.array_equal(vobs[i], obs) and vinfo["status"][i] == info["status"]
    rng = np.random.default_rng(0)
    done = [False] * n
    episodes_ended = 0
    for _ in range(700):
        actions = rng.integers(0, venv.single_action_space.n, n)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                obs, info = env.reset()
                r, term, trunc = 0.0, False, False
            else:
                obs, r, term, trunc, info = env.step(int(actions[i]))
            assert np.array_equal(vobs[i], obs)
            assert (vrew[i], vterm[i], vtrunc[i]) == (r, term, trunc)
            assert vinfo["status"][i] == info["status"]
            done[i] = term or trunc
            episodes_ended += done[i]
    assert episodes_ended >= n  # every sub-environment went through an autoreset


def test_vector_env_batched_step_rejects_bad_actions():
    venv = fqi_cmac.envs.CarOnHillVectorEnv(3)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\] should be in \[0, 2\)"):
        venv.step(np.array([0, 2, 1]))
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.array([0, 1]))
    with pytest.raises(TypeError, match="integers"):
        venv.step(np.array([0.0, 1.0, 1.0]))
