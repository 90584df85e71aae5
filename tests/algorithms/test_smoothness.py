"""CAPS's smoothness terms in the actor's loss (``temporal_smoothness``, ``spatial_smoothness``) for DRL and EADRL."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import TD3

from eadrl.algorithms import DRL, EADRL
from eadrl.algorithms.common.model_files import load_model, save_model

SMALL = {"net_arch": [16]}


def _drl(**kwargs: object) -> DRL:
    return DRL(
        "MlpPolicy",
        "Pendulum-v1",
        learning_starts=50,
        batch_size=32,
        policy_kwargs=SMALL,
        device="cpu",
        seed=0,
        **kwargs,  # type: ignore[arg-type]
    )


def test_the_terms_are_the_weighted_squared_action_distances() -> None:
    model = _drl(temporal_smoothness=2.0, spatial_smoothness=0.5, smoothness_noise_std=0.0)
    obs = th.tensor([[1.0, 0.0, 0.5], [0.0, 1.0, -0.5]])
    next_obs = th.tensor([[0.9, 0.1, 0.4], [0.2, 0.9, 0.0]])
    dones = th.tensor([[0.0], [1.0]])
    with th.no_grad():
        actions = model.actor(obs)
        gap = (model.actor(next_obs) - actions).square().sum(dim=1)
        loss = model.smoothness_loss(obs, next_obs, dones, actions)
    # the terminal transition's successor is left out; noise of std 0 gives the spatial term 0
    th.testing.assert_close(loss, 2.0 * gap[0] / 2)
    model.spatial_smoothness, model.smoothness_noise_std = 0.5, 1.0
    model.temporal_smoothness = 0.0
    with th.no_grad():
        assert model.smoothness_loss(obs, next_obs, dones, actions) > 0.0


def _mean_successor_gap(model: DRL) -> float:
    buffer = model.replay_buffer
    assert buffer is not None
    n = buffer.size()
    obs = th.as_tensor(buffer.observations[:n, 0])
    next_obs = th.as_tensor(buffer.next_observations[:n, 0])
    with th.no_grad():
        return float((model.actor(next_obs) - model.actor(obs)).square().sum(dim=1).mean())


@pytest.mark.parametrize("algorithm", [DRL, EADRL])
def test_a_heavy_temporal_weight_makes_the_actor_smoother_on_its_own_data(algorithm: type[DRL]) -> None:
    """The same seed and data budget: with the temporal term the actor's actions change less from a state to its
    successor (EADRL: the term joins its own update, the regression onto the classic actions, and TD3's after)."""
    gaps = []
    for weight in (0.0, 50.0):
        model = algorithm(
            "MlpPolicy",
            gym.make("Pendulum-v1"),
            learning_starts=50,
            batch_size=32,
            temporal_smoothness=weight,
            policy_kwargs=SMALL,
            device="cpu",
            seed=0,
        )
        model.learn(600)
        gaps.append(_mean_successor_gap(model))
    assert gaps[1] < 0.5 * gaps[0]


def test_without_the_terms_the_update_is_sb3s_td3(monkeypatch: pytest.MonkeyPatch) -> None:
    """Off (the default), every update is SB3's own ``TD3.train`` and the smoothed loop is never entered; on, the
    other way round."""
    td3_train, smoothed = TD3.train, DRL._train_smoothed
    calls: list[str] = []
    monkeypatch.setattr(TD3, "train", lambda self, *args: calls.append("td3") or td3_train(self, *args))
    monkeypatch.setattr(DRL, "_train_smoothed", lambda self, *args: calls.append("smoothed") or smoothed(self, *args))
    _drl().learn(80)
    assert calls and set(calls) == {"td3"}
    calls.clear()
    _drl(temporal_smoothness=0.1).learn(80)
    assert calls and set(calls) == {"smoothed"}


def test_the_weights_are_saved_and_loaded(tmp_path: Path) -> None:
    model = _drl(temporal_smoothness=0.1, spatial_smoothness=0.2, smoothness_noise_std=0.03)
    model.learn(60)
    path = tmp_path / "model.zip"
    save_model(model, path)
    loaded = load_model(path, DRL)
    assert (loaded.temporal_smoothness, loaded.spatial_smoothness, loaded.smoothness_noise_std) == (0.1, 0.2, 0.03)
    assert loaded.smoothing


@pytest.mark.parametrize("name", ["temporal_smoothness", "spatial_smoothness", "smoothness_noise_std"])
@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), "0.1"])
def test_a_bad_weight_is_a_clear_error(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=name):
        _drl(**{name: value})


def test_eadrl_passes_the_weights_on() -> None:
    model = EADRL("MlpPolicy", gym.make("Pendulum-v1"), temporal_smoothness=0.3, policy_kwargs=SMALL, device="cpu")
    assert model.temporal_smoothness == 0.3 and model.spatial_smoothness == 0.0 and model.smoothing
    assert np.isclose(model.smoothness_noise_std, 0.05)


def test_a_model_saved_before_the_terms_loads_with_them_off(tmp_path: Path) -> None:
    saved = tmp_path / "with_terms.zip"
    save_model(EADRL("MlpPolicy", "Pendulum-v1", temporal_smoothness=0.3, policy_kwargs=SMALL, device="cpu"), saved)
    before = tmp_path / "before_the_terms.zip"  # the same zip without the fields, as models saved before d39b262 are
    with zipfile.ZipFile(saved) as source, zipfile.ZipFile(before, "w") as target:
        for item in source.infolist():
            content = source.read(item)
            if item.filename == "data":
                data = json.loads(content)
                assert {"temporal_smoothness", "spatial_smoothness", "smoothness_noise_std"} <= set(data)
                content = json.dumps({k: v for k, v in data.items() if "smoothness" not in k}).encode()
            target.writestr(item, content)
    assert load_model(saved, EADRL).temporal_smoothness == 0.3
    model = load_model(before, EADRL)
    assert not model.smoothing and (model.temporal_smoothness, model.spatial_smoothness) == (0.0, 0.0)
