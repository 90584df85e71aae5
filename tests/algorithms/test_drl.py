"""DRL's deployed actor: a running average of the actor's weights that acting uses (``deployed_actor_tau``)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from eadrl.algorithms import DRL, EADRL
from eadrl.algorithms.common.model_files import load_model, save_model

SMALL = {"net_arch": [8]}


def _flat(module: th.nn.Module) -> th.Tensor:
    return th.cat([p.detach().flatten() for p in module.parameters()])


def _drl(tau: float, **kwargs: object) -> DRL:
    return DRL(
        "MlpPolicy",
        "Pendulum-v1",
        learning_starts=20,
        batch_size=16,
        deployed_actor_tau=tau,
        policy_kwargs=SMALL,
        device="cpu",
        seed=0,
        **kwargs,  # type: ignore[arg-type]
    )


def test_without_a_tau_the_policy_acts_with_the_actor_itself() -> None:
    model = _drl(0.0)
    assert model.policy.deployed_actor is None
    model.learn(40)
    obs = np.array([[0.3, -0.2, 1.0]], dtype=np.float32)
    with th.no_grad():
        raw = model.actor(th.as_tensor(obs)).numpy()  # in [-1, 1]; Pendulum's torque bounds are [-2, 2]
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(action, 2.0 * raw, rtol=1e-6)


def test_each_train_call_moves_the_deployed_actor_by_the_compounded_tau() -> None:
    tau, steps = 0.1, 3
    model = _drl(tau)
    model.learn(40)
    deployed = model.policy.deployed_actor
    assert deployed is not None and not any(p.requires_grad for p in deployed.parameters())
    before = _flat(deployed).clone()
    model.train(gradient_steps=steps, batch_size=16)
    weight = 1.0 - (1.0 - tau) ** steps
    expected = before + weight * (_flat(model.actor) - before)
    th.testing.assert_close(_flat(deployed), expected, rtol=1e-5, atol=1e-6)
    assert not th.allclose(_flat(deployed), _flat(model.actor))  # an average, not a copy


def test_predict_acts_with_the_deployed_actor() -> None:
    model = _drl(0.01)
    model.learn(60)
    deployed = model.policy.deployed_actor
    assert deployed is not None
    obs = np.array([[0.3, -0.2, 1.0], [-1.0, 0.0, -3.0]], dtype=np.float32)
    with th.no_grad():
        from_deployed = 2.0 * deployed(th.as_tensor(obs)).numpy()
        from_actor = 2.0 * model.actor(th.as_tensor(obs)).numpy()
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(action, from_deployed, rtol=1e-6)
    assert not np.allclose(action, from_actor)


def test_the_deployed_actor_is_saved_and_loaded(tmp_path: Path) -> None:
    model = _drl(0.05)
    model.learn(40)
    path = tmp_path / "drl.zip"
    save_model(model, path)
    loaded = load_model(path, DRL)
    assert loaded.deployed_actor_tau == 0.05 and loaded.policy.deployed_actor is not None
    assert model.policy.deployed_actor is not None
    th.testing.assert_close(_flat(loaded.policy.deployed_actor), _flat(model.policy.deployed_actor))
    obs = np.array([0.3, -0.2, 1.0], dtype=np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])


def test_eadrl_averages_in_stage_one_too() -> None:
    """Stage 1's own update (the classic actions) goes through the same averaging as TD3's."""
    model = EADRL(
        "MlpPolicy",
        gym.make("Pendulum-v1"),
        learning_starts=20,
        batch_size=16,
        deployed_actor_tau=0.1,
        min_function_learning_steps=1_000,
        max_function_learning_steps=1_000,
        policy_kwargs=SMALL,
        device="cpu",
        seed=0,
    )
    model.learn(60)
    assert model.stage == 1
    deployed = model.policy.deployed_actor
    assert deployed is not None
    before = _flat(deployed).clone()
    model.train(gradient_steps=2, batch_size=16)
    expected = before + (1.0 - 0.9**2) * (_flat(model.actor) - before)
    th.testing.assert_close(_flat(deployed), expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("tau", [-0.1, 1.5, float("nan"), "0.1"])
def test_a_bad_tau_is_a_clear_error(tau: object) -> None:
    with pytest.raises(ValueError, match="deployed_actor_tau"):
        _drl(tau)  # type: ignore[arg-type]


def test_sb3s_own_policy_trains_without_a_deployed_actor_and_refuses_one() -> None:
    """Models saved before this policy class have SB3's: they train on as before; averaging needs ours."""
    from stable_baselines3.td3.policies import MlpPolicy as SB3MlpPolicy

    model = DRL(SB3MlpPolicy, "Pendulum-v1", learning_starts=20, batch_size=16, policy_kwargs=SMALL, device="cpu", seed=0)
    model.learn(40)
    assert not hasattr(model.policy, "deployed_actor")
    with pytest.raises(ValueError, match="deployed_actor_tau needs a policy of eadrl"):
        DRL(SB3MlpPolicy, "Pendulum-v1", deployed_actor_tau=0.1, policy_kwargs=SMALL, device="cpu")
