"""The speed targets of the Python package, each measured in one run (figures in
docs/performance.md):

1. one environment stepped one step at a time through ``env.step`` (both made by
   ``gymnasium.make``, so with the same wrappers): ``fqi_cmac/Acrobot-v0`` against Gymnasium's
   own ``Acrobot-v1``; target at least 10×;
2. the batched generative model over 1,000 car-on-the-hill states, numpy conversion included,
   and the vector env: at least 3 million steps per second, and at least 0.5× the Rust batched
   step's rate on the same states, measured in-process;
3. an A-CMAC ``fit`` from Python on 20,000 acrobot patterns against the same fit (encoding
   and fit) timed inside Rust: within 1.2×.

Repetitions alternate between the compared sides, and each figure is the median, so that both
sides share the machine's load. Usage: ``python crates/python/bench/bench.py [--quick] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

import fqi_cmac
from fqi_cmac import _core


def env_steps_per_second(env, steps: int, seed: int) -> float:
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, env.action_space.n, steps).tolist()
    started = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - started)


def single_env(reps: int, steps: int) -> dict[str, float]:
    ours = gym.make("fqi_cmac/Acrobot-v0")
    theirs = gym.make("Acrobot-v1")
    a, b = [], []
    for r in range(reps):
        a.append(env_steps_per_second(ours, steps, r))
        b.append(env_steps_per_second(theirs, steps, r))
    ra, rb = statistics.median(a), statistics.median(b)
    return {"env_steps_per_second": ra, "gymnasium_acrobot_v1_steps_per_second": rb, "env_step_ratio": ra / rb}


def batched(reps: int, calls: int) -> dict[str, float]:
    rng = np.random.default_rng(1)
    n = 1000
    states = np.column_stack([rng.uniform(-1.0, 0.9, n), rng.uniform(-3.0, 3.0, n)])
    actions = rng.integers(0, 2, n)
    model = fqi_cmac.CarOnHill()
    venv = fqi_cmac.envs.CarOnHillVectorEnv(n)
    venv.reset(seed=0)
    venv_actions = [rng.integers(0, 2, n) for _ in range(calls)]
    py, rust, vec = [], [], []
    for _ in range(reps):
        started = time.perf_counter()
        for _ in range(calls):
            model.step(states, actions)
        py.append(n * calls / (time.perf_counter() - started))
        rust.append(n * calls / _core._rust_step_batch_seconds(model._native, states, actions, calls))
        started = time.perf_counter()
        for acts in venv_actions:
            venv.step(acts)
        vec.append(n * calls / (time.perf_counter() - started))
    p, r, v = statistics.median(py), statistics.median(rust), statistics.median(vec)
    return {
        "car_batched_model_steps_per_second": p,
        "car_rust_batched_steps_per_second": r,
        "car_batched_model_to_rust_ratio": p / r,
        "car_vector_env_steps_per_second": v,
    }


def acrobot_patterns(n: int, seed: int):
    """States of random acrobot episodes (as FQI collects them), actions, and targets."""
    env = fqi_cmac.envs.AcrobotEnv()
    rng = np.random.default_rng(seed)
    states = []
    obs, _ = env.reset(seed=seed, options={"state": [0.0, 0.0, 0.0, 0.0]})
    while len(states) < n:
        a = int(rng.integers(0, 3))
        states.append(obs)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc or len(states) % 500 == 0:
            obs, _ = env.reset(options={"state": [float(rng.uniform(-1, 1)), 0.0, 0.0, 0.0]})
    return np.array(states), rng.integers(0, 3, n), rng.normal(-50.0, 20.0, n)


def fit(reps: int) -> dict[str, float]:
    states, actions, targets = acrobot_patterns(20_000, 3)
    coder = fqi_cmac.TileCoder.acrobot()
    ours, theirs = fqi_cmac.ACMAC(coder), fqi_cmac.ACMAC(coder)
    py, rust = [], []
    for _ in range(reps):
        started = time.perf_counter()
        ours.fit(states, actions, targets)
        py.append(time.perf_counter() - started)
        rust.append(_core._rust_fit_seconds(theirs._native, states, actions, targets))
    assert np.array_equal(ours.weights, theirs.weights)
    p, r = statistics.median(py), statistics.median(rust)
    return {"acmac_fit_seconds_python": p, "acmac_fit_seconds_rust": r, "acmac_fit_ratio": p / r}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    reps = 3 if args.quick else 9
    figures = {}
    figures.update(single_env(reps, 2_000 if args.quick else 20_000))
    figures.update(batched(reps, 20 if args.quick else 200))
    figures.update(fit(reps))
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(f"env.step, one env:       {figures['env_steps_per_second']:12,.0f} steps/s "
          f"({figures['env_step_ratio']:.1f}x Gymnasium's Acrobot-v1 at {figures['gymnasium_acrobot_v1_steps_per_second']:,.0f}; target >= 10x)")
    print(f"batched model, 1000 cars:{figures['car_batched_model_steps_per_second']:12,.0f} steps/s "
          f"({figures['car_batched_model_to_rust_ratio']:.2f}x Rust's {figures['car_rust_batched_steps_per_second']:,.0f}; targets >= 3e6 and >= 0.5x)")
    print(f"vector env, 1000 cars:   {figures['car_vector_env_steps_per_second']:12,.0f} steps/s")
    print(f"A-CMAC fit, 20k acrobot: {figures['acmac_fit_seconds_python'] * 1e3:9.2f} ms from Python, "
          f"{figures['acmac_fit_seconds_rust'] * 1e3:.2f} ms in Rust ({figures['acmac_fit_ratio']:.3f}x; target <= 1.2x)")


if __name__ == "__main__":
    main()
