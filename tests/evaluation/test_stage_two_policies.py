"""``scripts/stage_two_policies.py``: a stage-2 EADRL model evaluated with the critics' pick and with its actor, and
with stage 1's and stage 2's policies of its deployment gate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eadrl.algorithms import EADRL
from tests.algorithms.envs import ActionRecorder, PartitionedEnv
from tests.algorithms.test_eadrl import GRID, tiny_eadrl
from tests.script_loading import load_script, run_script

EPISODE_STEPS = 20


def _model(switch_at: int) -> EADRL:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=switch_at, critic_arbitration=True)
    model.learn(300)
    return model


def test_the_two_policies_act_with_the_critics_pick_and_with_the_actor() -> None:
    module = load_script("stage_two_policies")
    model = _model(switch_at=100)
    recorder = ActionRecorder(PartitionedEnv(EPISODE_STEPS))
    results = module.evaluate_arbitration(model, recorder, [5, 6])
    assert list(results) == ["critics' pick", "actor"] and all(len(rows) == 2 for rows, _ in results.values())
    assert model.critic_arbitration  # restored
    obs = np.array([o for o, _ in recorder.records], dtype=np.float32).reshape(2, 2 * EPISODE_STEPS, 3)
    actions = np.array([a for _, a in recorder.records]).reshape(2, 2 * EPISODE_STEPS, 1)  # policy, step, action
    picked, _ = model.predict(obs[0], deterministic=True)
    np.testing.assert_allclose(actions[0], picked, rtol=1e-6, atol=1e-6)
    actor, _ = model.policy.predict(obs[1], deterministic=True)
    np.testing.assert_allclose(actions[1], actor, rtol=1e-6, atol=1e-6)
    own_actor, _ = model.policy.predict(obs[0], deterministic=True)
    share = results["critics' pick"][1]
    assert share == pytest.approx(np.mean(~np.isclose(picked, own_actor).all(axis=1)))
    assert 0.0 < share < 1.0


def test_a_stage_one_model_is_refused() -> None:
    module = load_script("stage_two_policies")
    with pytest.raises(ValueError, match="the model is in stage 1"):
        module.evaluate_arbitration(_model(switch_at=10_000), PartitionedEnv(), [0])


def test_fewer_than_one_episode_is_refused(tmp_path: Path) -> None:
    done = run_script(
        "stage_two_policies", str(tmp_path / "model.zip"), "--env", "Pendulum-v1", "--episodes", "0", "--compare", "pick"
    )
    assert done.returncode == 2 and "--episodes must be at least 1, got 0" in done.stderr


def test_the_gate_policies_are_stage_ones_frozen_policy_and_stage_twos() -> None:
    module = load_script("stage_two_policies")
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100, deployment_gate_episodes=3)
    model.learn(120)  # one episode since the switch: the gate is closed
    assert not model.gate_open
    recorder = ActionRecorder(PartitionedEnv(EPISODE_STEPS))
    results = module.evaluate_gate(model, recorder, [5])
    assert list(results) == ["stage 1's policy", "stage 2's policy"] and not model.gate_open  # restored
    obs = np.array([o for o, _ in recorder.records], dtype=np.float32).reshape(2, EPISODE_STEPS, 3)
    actions = np.array([a for _, a in recorder.records]).reshape(2, EPISODE_STEPS, 1)
    np.testing.assert_array_equal(actions[0], model.predict(obs[0], deterministic=True)[0])  # the closed gate's
    assert np.isin(actions[0], GRID).all()
    actor, _ = model.policy.predict(obs[1], deterministic=True)
    np.testing.assert_allclose(actions[1], actor, rtol=1e-6, atol=1e-6)


def test_a_model_without_a_gate_is_refused() -> None:
    module = load_script("stage_two_policies")
    with pytest.raises(ValueError, match="no deployment gate"):
        module.evaluate_gate(_model(switch_at=100), PartitionedEnv(), [0])
