"""D2RL-style: the learner acts and learns only at critical states; reconnected transitions, hand-solved; predict is
the executed behaviour; the calibrated threshold."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import eadrl  # noqa: F401  (registers the env ids)
from eadrl.algorithms import D2RLStyle
from eadrl.algorithms.d2rl import ReconnectedReplayBuffer
from eadrl.baselines.maritime import LineOfSight
from eadrl.envs.common.features import Feature, ObservationLayout
from eadrl.evaluation.compare import hyperparams_file, make_training_env
from tests.algorithms.envs import ActionRecorder, PartitionedEnv, RiskCountEnv

GAMMA = 0.9
DEFAULT_ACTION = 0.5
TINY: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [16, 16]},
    "batch_size": 8,
    "buffer_size": 1_000,
    "gamma": GAMMA,
    "device": "cpu",
    "seed": 0,
}


class RiskObsEnv(RiskCountEnv):
    """:class:`RiskCountEnv` observing its risk: observation (t / 10, risk), declared as features (identity
    normalisation), critical at risk 1 (t % 3 == 0)."""

    observation_layout = ObservationLayout([Feature("t", "1", -1.0, 1.0), Feature("risk", "1", -1.0, 1.0)])

    def _obs(self) -> np.ndarray:
        return np.array([self._t / 10.0, self.risk(self._t)], dtype=np.float32)


def constant_controller(obs: np.ndarray) -> np.ndarray:
    return np.full((obs.shape[0], 1), DEFAULT_ACTION, dtype=np.float32)


def tiny_d2rl(env: Any, **kwargs: Any) -> D2RLStyle:
    settings = {**TINY, "default_controller": constant_controller, "criticality_features": "risk"}
    return D2RLStyle("MlpPolicy", env, **{**settings, "criticality_threshold": 0.5, **kwargs})


def stored(model: D2RLStyle) -> dict[str, np.ndarray]:
    buffer = model.reconnected_buffer
    n = buffer.size()
    return {
        "t": np.rint(buffer.observations[:n, 0, 0] * 10).astype(int),
        "next_t": np.rint(buffer.next_observations[:n, 0, 0] * 10).astype(int),
        "reward": buffer.rewards[:n, 0],
        "done": buffer.dones[:n, 0],
        "discount": buffer.discounts[:n, 0],
    }


def test_reconnected_transitions_hand_solved() -> None:
    recorder = ActionRecorder(RiskObsEnv())
    model = tiny_d2rl(recorder, learning_starts=1_000)
    model.learn(30)  # three 10-step episodes; critical at t = 0, 3, 6, 9
    rows = stored(model)
    assert rows["t"].tolist() == [0, 3, 6, 9] * 3
    assert rows["next_t"].tolist() == [3, 6, 9, 10] * 3  # t = 10 is the terminal observation
    np.testing.assert_allclose(rows["reward"], np.tile([1 + GAMMA + GAMMA**2] * 3 + [1.0], 3), rtol=1e-6)
    np.testing.assert_allclose(rows["discount"], np.tile([GAMMA**3, GAMMA**3, GAMMA**3, GAMMA], 3), rtol=1e-6)
    assert rows["done"].tolist() == [0, 0, 0, 1] * 3
    # the default controller acted at every non-critical state, the learner (random warm-up here) elsewhere
    for obs, action in recorder.records:
        t = round(float(obs[0]) * 10)
        if t % 3:
            assert action[0] == pytest.approx(DEFAULT_ACTION)
        else:
            assert action[0] != pytest.approx(DEFAULT_ACTION)
    assert model.n_critical_steps == 12 and model.n_steps_seen == 30


def test_learns_only_from_critical_states_with_their_discounts() -> None:
    model = tiny_d2rl(make_vec_env(RiskObsEnv, n_envs=2), learning_starts=20)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(100)
    rows = stored(model)
    assert (rows["t"] % 3 == 0).all() and len(rows["t"]) == 2 * 4 * 5  # two envs, five episodes, four each
    sample = model.reconnected_buffer.sample(64)
    assert sample.discounts is not None
    discounts = sample.discounts.numpy().ravel()
    assert (np.isclose(discounts, GAMMA**3) | np.isclose(discounts, GAMMA)).all()
    assert any(not np.array_equal(a.detach(), b) for a, b in zip(model.policy.parameters(), before, strict=True))


def test_predict_is_the_executed_behaviour() -> None:
    """Without exploration noise and with the policy frozen, every action executed in training is ``predict``'s for
    the same observation: the learner's at critical states, the default controller's at the others."""
    recorder = ActionRecorder(RiskObsEnv())
    model = tiny_d2rl(recorder, learning_starts=0, exploration_noise_std=0.0, gradient_steps=0)
    model.learn(20)
    observations = np.stack([obs for obs, _ in recorder.records])
    executed = np.stack([action for _, action in recorder.records])
    predicted, _ = model.predict(observations, deterministic=True)
    np.testing.assert_allclose(predicted, executed, atol=1e-6)
    critical = observations[:, 1] == 1.0
    assert critical.any() and (~critical).any()
    learned, _ = model.policy.predict(observations, deterministic=True)
    np.testing.assert_array_equal(predicted[critical], learned[critical])
    assert (predicted[~critical] == DEFAULT_ACTION).all() and (learned[~critical] != DEFAULT_ACTION).all()
    single, _ = model.predict(observations[1], deterministic=True)  # one observation (D,) -> one action (A,)
    np.testing.assert_array_equal(single, predicted[1])


def test_save_load_round_trip(tmp_path: Path) -> None:
    model = tiny_d2rl(RiskObsEnv(), learning_starts=10, criticality_threshold=0.75)
    model.learn(40)
    obs = np.array([[0.3, 1.0], [0.9, 0.0]], dtype=np.float32)
    model.save(tmp_path / "d2rl")
    model.save_replay_buffer(tmp_path / "buffer")
    loaded = D2RLStyle.load(tmp_path / "d2rl", env=RiskObsEnv(), device="cpu")
    loaded.load_replay_buffer(tmp_path / "buffer")
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    assert loaded.criticality_threshold == 0.75 and loaded.reconnected_buffer.size() == model.reconnected_buffer.size()
    # as the evaluation loads it: no env, the saved criticality and controller act
    bare = D2RLStyle.load(tmp_path / "d2rl", device="cpu")
    actions, _ = bare.predict(obs, deterministic=True)
    assert actions[1, 0] == DEFAULT_ACTION and actions[0, 0] == loaded.policy.predict(obs[:1], deterministic=True)[0][0, 0]
    loaded.learn(20, reset_num_timesteps=False)
    assert loaded.num_timesteps == 60


def test_critical_below_a_threshold() -> None:
    model = tiny_d2rl(RiskObsEnv(), criticality_features=["t", "risk"], critical_when="below", criticality_threshold=0.2)
    obs = np.array([[0.1, 1.0], [0.3, 0.5], [0.5, 0.0], [0.4, 0.3]], dtype=np.float32)
    np.testing.assert_allclose(model.criticality(obs), [0.1, 0.3, 0.0, 0.3], atol=1e-7)  # the least of the two
    assert model.is_critical(obs).tolist() == [True, False, True, False]


def test_default_controller_defaults_to_the_centre_of_the_action_box() -> None:
    model = D2RLStyle("MlpPolicy", PartitionedEnv(), **TINY, criticality_features="speed_m_s")
    np.testing.assert_array_equal(model.default_actions(np.zeros((2, 3), dtype=np.float32)), np.zeros((2, 1)))
    np.testing.assert_allclose(model.criticality(np.zeros((1, 3), dtype=np.float32)), [5.0])  # raw m/s, not normalised


def test_the_calibrated_default_marks_about_a_tenth_of_los_steps_critical() -> None:
    """On training seeds of the sea, the default threshold (calibrated for 10 % on seeds 0-49) marks 5-20 % of
    LOS's steps as critical; the old 0.2 marked about 90 %."""
    env = gym.make("eadrl/SeaEncounter-v0")
    model = D2RLStyle("MlpPolicy", env, **TINY)
    los, flags, values = LineOfSight(), [], []
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        task = env.unwrapped.task  # type: ignore[attr-defined]
        done = False
        while not done:
            flags.append(model.is_critical(obs[None])[0])
            values.append(model.criticality(obs[None])[0])
            if not flags[-1]:  # the default controller is LOS
                np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], np.zeros(2))
            obs, _, terminated, truncated, _ = env.step(los.predict(obs[None], task)[0])
            done = terminated or truncated
    assert 0.05 <= np.mean(flags) <= 0.2
    assert np.mean(np.array(values) >= 0.2) > 0.8


def test_hyperparams_name_features_of_their_envs() -> None:
    settings = yaml.safe_load(hyperparams_file("D2RL-style").read_text())
    keys = ("criticality_features", "critical_when", "criticality_threshold")
    for env_id, own in settings.items():
        env = make_training_env(env_id, n_vessels=2)
        try:
            model = D2RLStyle("MlpPolicy", env, **TINY, **{k: v for k, v in (own or {}).items() if k in keys})
            assert model.observed_criticality is not None
        finally:
            env.close()
    road = settings["eadrl/RoadAdverse-v0"]
    assert road["critical_when"] == "below" and 0.0 < road["criticality_threshold"] < 10.0  # under the TTC cap


def test_missing_criticality_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match=r"no feature \['risk'\] for the criticality.*set criticality_features"):
        tiny_d2rl(PartitionedEnv())
    with pytest.raises(ValueError, match="declares no observation_layout"):
        tiny_d2rl(RiskCountEnv())


def test_vec_normalize_is_refused() -> None:
    with pytest.raises(ValueError, match="VecNormalize is not supported"):
        tiny_d2rl(VecNormalize(DummyVecEnv([RiskObsEnv])))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"criticality_features": ()}, "criticality_features must be a non-empty str"),
        ({"critical_when": "sideways"}, "critical_when must be one of"),
        ({"criticality_threshold": float("inf")}, "criticality_threshold must be a finite number"),
        ({"default_controller": 3}, "default_controller must be callable"),
        ({"n_steps": 2}, "n_steps must be 1"),
        ({"replay_buffer_class": None}, "needs a ReconnectedReplayBuffer"),
    ],
)
def test_bad_arguments_give_clear_errors(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        tiny_d2rl(RiskObsEnv(), **kwargs)


def test_wrong_controller_output_shape() -> None:
    model = tiny_d2rl(RiskObsEnv(), default_controller=lambda obs: np.zeros(3))
    with pytest.raises(ValueError, match=r"default_controller returned actions of shape \(3,\), expected \(1, 1\)"):
        model.learn(5)


def test_buffer_rejects_memory_optimisation() -> None:
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        ReconnectedReplayBuffer(10, RiskCountEnv.observation_space, RiskCountEnv.action_space, optimize_memory_usage=True)
