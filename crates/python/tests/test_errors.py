"""Bad input raises ValueError or TypeError naming the argument, with the Rust message; nothing
panics across the boundary."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import fqi_cmac


@pytest.mark.parametrize("env_id,n", [("fqi_cmac/CarOnHill-v0", 2), ("fqi_cmac/Acrobot-v0", 3)])
def test_env_bad_actions_and_start_states(env_id, n):
    env = gym.make(env_id).unwrapped
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action should be in \[0, {n}\), but is {n}"):
        env.step(n)
    with pytest.raises(ValueError, match="action should be in"):
        env.step(-1)
    with pytest.raises(TypeError, match="action should be an integer"):
        env.step(0.5)
    assert env.step(np.int64(1))[0].dtype == np.float64
    d = env.observation_space.shape[0]
    with pytest.raises(ValueError, match=r'options\["state"\] should have shape'):
        env.reset(options={"state": [0.0] * (d + 1)})
    with pytest.raises(ValueError, match=r'options\["state"\] should be finite'):
        env.reset(options={"state": [np.nan] + [0.0] * (d - 1)})
    with pytest.raises(ValueError, match="observation space"):
        env.reset(options={"state": [1e9] * d})
    with pytest.raises(ValueError, match="render_mode"):
        type(env)(render_mode="human")


@pytest.mark.parametrize("model,d,n", [(fqi_cmac.CarOnHill(), 2, 2), (fqi_cmac.Acrobot(), 4, 3)])
def test_generative_model_bad_batches(model, d, n):
    s = np.zeros((3, d))
    with pytest.raises(ValueError, match=f"states should have {d} columns"):
        model.step(np.zeros((3, d + 1)), [0, 0, 0])
    with pytest.raises(ValueError, match=rf"actions\[2\] should be an action index in \[0, {n}\), but is {n}"):
        model.step(s, [0, 0, n])
    # A negative index is refused as well (the bound check wraps it above every bound).
    with pytest.raises(ValueError, match=rf"actions\[1\] should be an action index in \[0, {n}\), but is -1"):
        model.step(s, [0, -1, 0])
    with pytest.raises(ValueError, match="actions should have one entry per state"):
        model.step(s, [0, 0])
    bad = s.copy()
    bad[1, d - 1] = np.nan
    with pytest.raises(ValueError, match=f"states should be finite, but row 1 column {d - 1} is NaN"):
        model.step(bad, [0, 0, 0])
    with pytest.raises(TypeError, match="actions should hold integers"):
        model.step(s, [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="2-d array"):
        model.step(np.zeros((2, 2, d)), [0, 0])
    # Non-contiguous and non-float64 inputs are converted, with the same numbers.
    wide = np.zeros((3, 2 * d))
    a, _, _ = model.step(wide[:, ::2], [0, 1, 0])
    b, _, _ = model.step(np.zeros((3, d), dtype=np.float32), [0, 1, 0])
    assert np.array_equal(a, b)


def test_tile_coder_bad_inputs():
    coder = fqi_cmac.TileCoder.acrobot()
    with pytest.raises(ValueError, match="states should have 4 columns"):
        coder.encode(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"actions\[0\] should be an action index in \[0, 3\), but is 3"):
        coder.encode(np.zeros((1, 4)), [3])
    with pytest.raises(ValueError, match="finite"):
        coder.encode([[np.inf, 0, 0, 0]])
    with pytest.raises(TypeError, match="n_grids should be an integer"):
        fqi_cmac.TileCoder(2.5, [0.0], [1.0], 3, 2)
