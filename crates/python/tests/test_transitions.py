"""Transition sets to and from numpy, .fqt files and CSV."""

from __future__ import annotations

import numpy as np
import pytest

import fqi_cmac


def small_set() -> fqi_cmac.TransitionSet:
    return fqi_cmac.TransitionSet.from_arrays(
        states=[[-0.5, 0.0], [-0.49, 0.01], [0.1, 0.0], [0.2, 0.1]],
        actions=[1, 1, 0, 1],
        rewards=[-1.0, 0.0, -1.0, -1.0],
        next_states=[[-0.49, 0.01], [1.0, 0.02], [0.09, -0.01], [0.3, 0.2]],
        statuses=[0, 1, 0, 0],
        truncated=[False, False, True, False],
        n_actions=2,
        plant="mountain-car",
        metadata={"source": "test"},
    )


def test_columns_round_trip_through_numpy_fqt_and_csv(tmp_path):
    s = small_set()
    assert len(s) == 4 and s.n_episodes == 3 and s.state_dim == 2 and s.plant == "mountain-car"
    cols = s.to_arrays()
    assert cols["states"].shape == (4, 2) and cols["actions"].dtype == np.int64
    assert cols["statuses"].tolist() == [0, 1, 0, 0]
    assert cols["truncated"].tolist() == [False, False, True, False]
    again = fqi_cmac.TransitionSet.from_arrays(n_actions=2, plant="mountain-car", metadata={"source": "test"}, **cols)
    assert again == s
    path = tmp_path / "f.fqt"
    s.save(path)
    assert fqi_cmac.TransitionSet.load(path) == s
    text = s.to_csv()
    assert text.splitlines()[0] == "episode,step,s0,s1,action,reward,ns0,ns1,status"
    assert fqi_cmac.TransitionSet.from_csv(text, s.to_csv_meta()) == s
    assert fqi_cmac.TransitionSet.from_csv(s.to_csv_meta() + text) == s  # the older layout
    bare = fqi_cmac.TransitionSet.from_csv(text)
    assert len(bare) == len(s) and bare.plant == ""
    assert s.metadata == {"source": "test"}


def test_bad_files_and_columns_raise(tmp_path):
    with pytest.raises(OSError):
        fqi_cmac.TransitionSet.load(tmp_path / "missing.fqt")
    path = tmp_path / "bad.fqt"
    small_set().save(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum"):
        fqi_cmac.TransitionSet.load(path)
    path.write_bytes(b"not a transition file")
    with pytest.raises(ValueError):
        fqi_cmac.TransitionSet.load(path)
    kw = dict(states=[[0.0, 0.0]], actions=[0], rewards=[-1.0], next_states=[[0.0, 0.0]], statuses=[0], n_actions=2)
    with pytest.raises(ValueError, match=r"statuses\[0\] should be 0"):
        fqi_cmac.TransitionSet.from_arrays(**{**kw, "statuses": [3]})
    with pytest.raises(ValueError, match=r"actions\[0\] should be an action index in \[0, 2\), but is 2"):
        fqi_cmac.TransitionSet.from_arrays(**{**kw, "actions": [2]})
    with pytest.raises(ValueError, match="next_states should have 2 columns"):
        fqi_cmac.TransitionSet.from_arrays(**{**kw, "next_states": [[0.0, 0.0, 0.0]]})
    with pytest.raises(ValueError, match="finite"):
        fqi_cmac.TransitionSet.from_arrays(**{**kw, "rewards": [np.nan]})
    with pytest.raises(ValueError, match="truncated"):
        fqi_cmac.TransitionSet.from_arrays(**{**kw, "statuses": [1], "truncated": [True]})
