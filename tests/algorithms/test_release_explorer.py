"""EADRL's release explorer: during the release the rollouts act with a second actor trained on TD3's loss alone,
while ``predict`` (and so every evaluation) keeps the released actor (``release_explorer``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from eadrl.algorithms import EADRL
from tests.algorithms.envs import RiskCountEnv
from tests.algorithms.test_drl import _flat
from tests.algorithms.test_eadrl import capture_logs, tiny_eadrl

SWITCH, RELEASE = 200, 200


class ActionSources(BaseCallback):
    """At every env step: the executed (scaled) action, the actor's and the explorer's on the same observation.

    ``on_step`` runs after ``env.step`` and before the networks train, so both actors are those that chose it.
    """

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[int, float, float, float]] = []

    def _on_step(self) -> bool:
        model = self.model
        assert isinstance(model, EADRL) and model._last_obs is not None
        obs = th.as_tensor(model._last_obs)
        explorer = model.policy.explorer_actor
        assert explorer is not None
        with th.no_grad():
            actor, explored = model.actor(obs).item(), explorer(obs).item()
        self.rows.append((model.num_timesteps, float(self.locals["buffer_actions"][0, 0]), actor, explored))
        return True


def explorer_model(**kwargs: Any) -> EADRL:
    return tiny_eadrl(
        RiskCountEnv(),
        max_function_learning_steps=SWITCH,
        actor_release_steps=RELEASE,
        release_explorer=True,
        exploration_noise_std=0.0,
        policy_delay=1,
        **kwargs,
    )


def test_the_release_acts_with_the_explorer_and_predict_with_the_actor() -> None:
    model = explorer_model()
    sources = ActionSources()
    model.learn(SWITCH + RELEASE + 100, callback=sources)
    release = [row for row in sources.rows if SWITCH < row[0] <= SWITCH + RELEASE]
    after = [row for row in sources.rows if row[0] > SWITCH + RELEASE + 1]
    assert release and after
    for step, executed, _, explored in release:
        assert executed == pytest.approx(explored, abs=1e-6), step
    # The explorer left the actor (TD3's loss against the release's blend), so the rows above tell them apart.
    assert max(abs(actor - explored) for _, _, actor, explored in release[-50:]) > 1e-3
    for step, executed, actor, _ in after:
        assert executed == pytest.approx(actor, abs=1e-6), step
    obs = np.array([[0.3, 0.0]], dtype=np.float32)
    with th.no_grad():
        actor_action = model.actor(th.as_tensor(obs)).numpy()
    np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], actor_action, atol=1e-6)  # [-1, 1] box


def test_the_explorer_starts_from_the_actor_at_the_switch_and_trains_on_td3s_loss() -> None:
    """Rewards +1 (Q > 0): the explorer's loss -Q is negative, as TD3's actor loss is."""
    model = explorer_model()
    output = capture_logs(model)
    model.learn(SWITCH - 1, log_interval=1)
    actor_at_switch = _flat(model.actor)
    model.learn(1, log_interval=1, reset_num_timesteps=False)  # the switch, then the actor's update of that step
    explorer = model.policy.explorer_actor
    assert model.stage == 2 and explorer is not None
    th.testing.assert_close(_flat(explorer), actor_at_switch)  # not trained at the switch step: release 0
    model.learn(RELEASE // 2, log_interval=1, reset_num_timesteps=False)
    losses = [row["train/explorer_loss"] for row in output.rows if "train/explorer_loss" in row]
    assert losses and max(losses) < 0.0
    assert not th.allclose(_flat(explorer), _flat(model.actor))


def test_without_the_setting_there_is_no_explorer() -> None:
    model = tiny_eadrl(RiskCountEnv(), max_function_learning_steps=50)
    model.learn(100)
    assert model.policy.explorer_actor is None


def test_the_explorer_and_its_optimiser_are_saved_and_loaded(tmp_path: Path) -> None:
    model = explorer_model()
    model.learn(SWITCH + RELEASE // 2)
    model.save(tmp_path / "model")
    loaded = EADRL.load(tmp_path / "model", env=RiskCountEnv(), device="cpu")
    assert loaded.release_explorer and loaded.policy.explorer_actor is not None
    assert model.policy.explorer_actor is not None
    th.testing.assert_close(_flat(loaded.policy.explorer_actor), _flat(model.policy.explorer_actor))
    saved_state = model.policy.explorer_actor.optimizer.state_dict()["state"]
    loaded_state = loaded.policy.explorer_actor.optimizer.state_dict()["state"]
    assert saved_state.keys() == loaded_state.keys() and saved_state
    for key, value in saved_state.items():
        th.testing.assert_close(loaded_state[key]["exp_avg"], value["exp_avg"])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"release_explorer": "yes"}, "release_explorer must be True or False"),
        ({"release_explorer": True, "function_learning_update": "td3"}, "release_explorer needs function_learning_update"),
    ],
)
def test_bad_explorer_settings_are_clear_errors(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        tiny_eadrl(RiskCountEnv(), **kwargs)


def test_the_explorer_needs_the_projects_policy() -> None:
    from stable_baselines3.td3.policies import MlpPolicy as SB3MlpPolicy

    with pytest.raises(ValueError, match="release_explorer needs a policy of eadrl"):
        EADRL(SB3MlpPolicy, RiskCountEnv(), release_explorer=True, policy_kwargs={"net_arch": [8]}, device="cpu")
