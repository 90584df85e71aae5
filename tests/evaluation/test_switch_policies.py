"""``scripts/switch_policies.py``: a switched EADRL model evaluated as stage 1, as its actor and as its snapped actor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eadrl.algorithms import EADRL
from tests.algorithms.envs import ActionRecorder, PartitionedEnv
from tests.algorithms.test_eadrl import tiny_eadrl
from tests.script_loading import load_script, run_script

GRID = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])  # PartitionedEnv's classic actions (5 bins)
EPISODE_STEPS = 20


def _model(switch_at: int) -> EADRL:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=switch_at)
    model.learn(300)
    return model


def test_the_three_policies_act_as_stage_one_the_actor_and_the_snapped_actor() -> None:
    module = load_script("switch_policies")
    model = _model(switch_at=300)
    assert model.switch_step == 300
    recorder = ActionRecorder(PartitionedEnv(EPISODE_STEPS))
    results = module.evaluate_at_switch(model, recorder, [5, 6])
    assert list(results) == ["stage 1", "actor", "actor, snapped"] and all(len(rows) == 2 for rows in results.values())
    assert model.switch_step == 300  # restored after the stage-1 evaluation
    actions = np.array([a for _, a in recorder.records]).reshape(3, 2, EPISODE_STEPS)  # policy, episode, step
    assert np.isin(actions[0], GRID).all() and np.isin(actions[2], GRID).all()
    assert not np.isin(actions[1], GRID).all()  # the actor's own, continuous actions
    # from the same reset observation the snapped actor takes the classic action nearest to the actor's
    first_obs = np.array([recorder.records[k * EPISODE_STEPS][0] for k in (2, 3)])
    actor_first, _ = model.predict(first_obs, deterministic=True)
    np.testing.assert_array_equal(actor_first, actions[1, :, :1])
    nearest = GRID[np.abs(actor_first - GRID).argmin(axis=1)]
    np.testing.assert_array_equal(actions[2, :, 0], nearest)


def test_a_model_that_has_not_switched_is_refused() -> None:
    module = load_script("switch_policies")
    with pytest.raises(ValueError, match="the model has not switched"):
        module.evaluate_at_switch(_model(switch_at=10_000), PartitionedEnv(), [0])


def test_fewer_than_one_episode_is_refused(tmp_path: Path) -> None:
    done = run_script("switch_policies", str(tmp_path / "model.zip"), "--env", "Pendulum-v1", "--episodes", "0")
    assert done.returncode == 2 and "--episodes must be at least 1, got 0" in done.stderr
