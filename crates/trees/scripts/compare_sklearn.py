#!/usr/bin/env python3
"""Compares fqi-trees' Extra-Trees with scikit-learn's ExtraTreesRegressor, and its tree bagging
with scikit-learn's RandomForestRegressor with every feature tried at every split (bagged CART
trees), on the same data, and times one fitted Q iteration of Extra-Trees on Ernst et al.'s
car-on-the-hill data.

Not run in CI. From the repository root:

    python3 -m venv target/sklearn-venv
    target/sklearn-venv/bin/pip install scikit-learn numpy
    cargo build --release -p fqi-trees --examples
    target/sklearn-venv/bin/python crates/trees/scripts/compare_sklearn.py

It runs `target/release/examples/compare_csv target/sklearn-compare` (the data and our
predictions), fits ExtraTreesRegressor(n_estimators=50, max_features=1.0 (K = 2),
min_samples_split=2, bootstrap=False) and RandomForestRegressor(n_estimators=50,
max_features=1.0, min_samples_split=2, bootstrap=True) on the same training sets, and prints the
held-out mean squared error of ours and theirs, theirs with 5 scikit-learn seeds. Then it times one fitted Q iteration on the car
data with n_jobs=1 (fit one ensemble per action on the targets of iteration 10, predict both at
every next state), and runs `target/release/examples/fqi_iteration 1` right after it for ours.

Criterion, for each method and case: our held-out error lies within 10 % of the mean of
scikit-learn's over its seeds (the two implement the same algorithm with different random
streams, so only the distribution of the error can agree); the script prints the spread of
scikit-learn's seeds beside it.
"""

import csv
import os
import subprocess
import sys
import time

import numpy as np
import sklearn
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
OUT = os.path.join(ROOT, "target", "sklearn-compare")
TOLERANCE = 0.10


def load(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return np.array(rows[1:], dtype=float)


def forest(seed):
    return ExtraTreesRegressor(
        n_estimators=50,
        max_features=1.0,
        min_samples_split=2,
        bootstrap=False,
        n_jobs=1,
        random_state=seed,
    )


def bagged_cart(seed):
    return RandomForestRegressor(
        n_estimators=50,
        max_features=1.0,
        min_samples_split=2,
        bootstrap=True,
        n_jobs=1,
        random_state=seed,
    )


def main():
    subprocess.run(
        [os.path.join(ROOT, "target", "release", "examples", "compare_csv"), OUT], check=True
    )
    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}")
    ok = True
    methods = [("extra-trees", "ours", forest), ("tree-bagging", "ours_bagging", bagged_cart)]
    for case in ["friedman", "car"]:
        train = load(os.path.join(OUT, f"train_{case}.csv"))
        test = load(os.path.join(OUT, f"test_{case}.csv"))
        for method, prefix, model_of in methods:
            ours = load(os.path.join(OUT, f"{prefix}_{case}.csv"))[:, 0]
            mse_ours = float(np.mean((ours - test[:, 2]) ** 2))
            theirs = []
            for seed in range(5):
                model = model_of(seed).fit(train[:, :2], train[:, 2])
                theirs.append(float(np.mean((model.predict(test[:, :2]) - test[:, 2]) ** 2)))
            mean = float(np.mean(theirs))
            within = abs(mse_ours - mean) <= TOLERANCE * mean
            ok &= within
            print(
                f"{case}, {method}: {len(train)} training, {len(test)} test points; held-out MSE "
                f"ours {mse_ours:.6g}, scikit-learn {mean:.6g} (seeds {min(theirs):.6g}.."
                f"{max(theirs):.6g}); ratio {mse_ours / mean:.3f}: "
                f"{'within' if within else 'NOT within'} {TOLERANCE:.0%}"
            )

    car = load(os.path.join(OUT, "car_train.csv"))
    targets = load(os.path.join(OUT, "car_targets.csv"))[:, 0]
    states, actions = car[:, 0:2], car[:, 2].astype(int)
    rewards, next_states, terminal = car[:, 3], car[:, 4:6], car[:, 6] > 0
    start = time.process_time()
    q = []
    for a in (0, 1):
        rows = actions == a
        model = forest(a).fit(states[rows], targets[rows])
        q.append(model.predict(next_states))
    y = np.where(terminal, rewards, rewards + 0.95 * np.maximum(q[0], q[1]))
    seconds = time.process_time() - start
    print(
        f"scikit-learn, one fitted Q iteration on {len(car)} transitions (n_jobs=1): "
        f"{seconds:.3f} s of process CPU time (mean target {y.mean():.6f})"
    )
    subprocess.run(
        [os.path.join(ROOT, "target", "release", "examples", "fqi_iteration"), "1"], check=True
    )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
