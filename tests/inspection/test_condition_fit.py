"""``vpp-fit-condition``'s evidence pass: computed in a pool of processes it gives the rows one
process gives, in the episodes' order, and a second pass reads them from the folder's cache."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from agents.env import make_env
from agents.env.actions import View
from agents.evaluation.condition_fit import FEATURES_FILE, _write_episode, episode_features
from agents.evaluation.condition_samples import ConditionEpisode


@pytest.fixture(scope="module")
def episodes(motor_dir, tmp_path_factory):
    """Three real two-scan episodes of generated motors, written as ``collect`` writes them."""
    out = tmp_path_factory.mktemp("episodes")
    env = make_env(motors=str(motor_dir), split="all")
    u = env.unwrapped
    views = (View(phi_deg=0.0, theta_deg=45.0, r_m=0.5, turntable_deg=0.0),
             View(phi_deg=180.0, theta_deg=45.0, r_m=0.5, turntable_deg=90.0))  # fmt: skip
    for index in range(3):
        env.reset(seed=index, options={"motor_index": index})
        for view in views:
            env.step(u.action_for(view))
        episode = ConditionEpisode(np.asarray(u.cloud(), dtype=np.float32),
                                   np.asarray(u.T_object_scans).reshape(-1, 4, 4), [], {},
                                   "nominal", f"motor_{index:04d}", {}, 0.0)  # fmt: skip
        _write_episode(out, episode)
    env.close()
    return out


class _Refuses:
    def evidence(self, *_):
        raise AssertionError("a cached episode's evidence was computed again")


def test_evidence_in_two_processes_equals_one_and_is_read_back_from_the_cache(
    episodes, tmp_path
):
    one, two = tmp_path / "one", tmp_path / "two"
    shutil.copytree(episodes, one)
    shutil.copytree(episodes, two)
    serial = list(episode_features(one, jobs=1))
    pooled = list(episode_features(two, jobs=2))
    names = sorted(p.name for p in episodes.glob("*.npz"))
    assert [r["episode"] for r in serial] == [r["episode"] for r in pooled] == names
    for a, b in zip(serial, pooled, strict=True):
        assert a["values"].keys() == b["values"].keys()
        assert all(a["values"][k] == pytest.approx(b["values"][k], abs=1e-9) for k in a["values"])
    assert len((two / FEATURES_FILE).read_text().splitlines()) == 3
    again = list(episode_features(two, estimator=_Refuses(), jobs=1))
    assert [r["values"] for r in again] == [r["values"] for r in pooled]
