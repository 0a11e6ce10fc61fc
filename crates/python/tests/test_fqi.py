"""Fitted Q iteration from Python against the command line's run files, and offline FQI."""

from __future__ import annotations

import json
import subprocess
import tomllib

import numpy as np
import pytest

import fqi_cmac


def blank_wall(text: str) -> dict:
    record = json.loads(text)
    record["wall_seconds"] = None
    return record


@pytest.fixture(scope="module")
def cli_mc50(xtask, tmp_path_factory):
    """`cargo xtask reproduce mc-50 --runs 1` for two learners: the run-0.json files."""
    out = tmp_path_factory.mktemp("reproduce")
    subprocess.run(
        [str(xtask), "reproduce", "mc-50", "--runs", "1", "--learners", "cmac,acmac", "--out", str(out)],
        check=True, capture_output=True,
    )
    return {l: (out / "results" / "mc-50" / l / "run-0.json").read_text() for l in ("cmac", "acmac")}


@pytest.mark.parametrize("learner", ["cmac", "acmac"])
def test_mc50_run0_equals_cli_run_file(cli_mc50, learner):
    result = fqi_cmac.fitted_q_iteration("mc-50", run=0, learner=learner)
    text = result.to_json()
    expected = cli_mc50[learner]
    # The same bytes but for the value of wall_seconds.
    strip = lambda t: "\n".join(l for l in t.splitlines() if '"wall_seconds"' not in l)
    assert strip(text) == strip(expected)
    assert blank_wall(text) == blank_wall(expected)
    assert result.record["learner"] == learner and len(result.evaluations) == 50
    assert len(result.transitions) == result.record["rounds"][-1]["transitions"]


def test_default_learner_is_the_configurations_first(cli_mc50):
    result = fqi_cmac.fitted_q_iteration("mc-50", run=0)
    assert result.record["learner"] == "cmac"


def test_dict_and_toml_path_configurations_equal_the_preset(tmp_path):
    toml_text = fqi_cmac.preset_toml("mc-50")
    config = tomllib.loads(toml_text)
    config["fqi"]["iterations_per_round"] = 20
    config["fqi"]["n_eval_episodes"] = 20
    from_dict = fqi_cmac.fitted_q_iteration(config, run=1, learner="aecmac")
    path = tmp_path / "small.toml"
    path.write_text(toml_text.replace("iterations_per_round = 500", "iterations_per_round = 20")
                    .replace("n_eval_episodes = 1000", "n_eval_episodes = 20"))
    from_path = fqi_cmac.fitted_q_iteration(path, run=1, learner="aecmac")
    assert blank_wall(from_dict.to_json()) == blank_wall(from_path.to_json())
    assert from_dict.record["run"] == 1 and len(from_dict.bellman_residuals) == 20


def test_configuration_errors_name_the_field(tmp_path):
    config = tomllib.loads(fqi_cmac.preset_toml("mc-50"))
    config["fqi"]["discount"] = 1.5
    with pytest.raises(ValueError, match=r"fqi.discount should be in \[0, 1\), but is 1.5"):
        fqi_cmac.fitted_q_iteration(config)
    config = tomllib.loads(fqi_cmac.preset_toml("mc-50"))
    config["fqi"]["colour"] = 1
    with pytest.raises(ValueError, match="unknown field `colour`"):
        fqi_cmac.fitted_q_iteration(config)
    with pytest.raises(ValueError, match="unknown experiment `mc-51`"):
        fqi_cmac.fitted_q_iteration("mc-51")
    with pytest.raises(ValueError, match=r"run should be in \[0, 20\), but is 20"):
        fqi_cmac.fitted_q_iteration("mc-50", run=20)
    with pytest.raises(ValueError, match="learner should be one of"):
        fqi_cmac.fitted_q_iteration("mc-50", learner="dqn")
    with pytest.raises(OSError):
        fqi_cmac.fitted_q_iteration(tmp_path / "missing.toml")
    with pytest.raises(TypeError, match="run should be an integer"):
        fqi_cmac.fitted_q_iteration("mc-50", run=0.5)


def test_offline_fqi_on_a_runs_transitions_matches_its_learning():
    # The transitions of a short run, then the inference loop on them from Python: the A-CMAC's
    # residual falls geometrically (Theorem 1), and the greedy policy is a valid action array.
    config = tomllib.loads(fqi_cmac.preset_toml("mc-50"))
    config["fqi"]["iterations_per_round"] = 10
    config["fqi"]["n_eval_episodes"] = 10
    run = fqi_cmac.fitted_q_iteration(config, learner="acmac")
    data = run.transitions.to_arrays()
    learner = fqi_cmac.ACMAC(fqi_cmac.TileCoder.car_on_hill())
    residuals = fqi_cmac.fitted_q_iteration_offline(learner, data, n_iterations=150, discount=0.98)
    assert len(residuals) == 150 and all(np.isfinite(residuals))
    assert residuals[-1] < 1e-3 * max(residuals)
    again = fqi_cmac.ACMAC(fqi_cmac.TileCoder.car_on_hill())
    assert fqi_cmac.fitted_q_iteration_offline(again, run.transitions, 150) == residuals
    assert np.array_equal(again.weights, learner.weights)
    # The first 10 iterations on the same F are the run's own (explored once, ε = 1).
    assert residuals[:10] == run.bellman_residuals
    with pytest.raises(ValueError, match=r"discount should be in \[0, 1\), but is 1"):
        fqi_cmac.fitted_q_iteration_offline(learner, data, 5, discount=1.0)
    with pytest.raises(ValueError, match="state dimension"):
        fqi_cmac.fitted_q_iteration_offline(fqi_cmac.CMAC(fqi_cmac.TileCoder.acrobot()), data, 5)
