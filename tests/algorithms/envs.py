"""Tiny envs for the algorithm tests: a declared behaviour partition and manoeuvres, a step-counted criticality,
an action recorder."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres, Feature, FeatureBins, ObservationLayout


def demo_layout() -> ObservationLayout:
    """Three features; raw ranges chosen so that normalised edges are round numbers."""
    return ObservationLayout(
        [
            Feature("bearing_deg", "deg", -180.0, 180.0),
            Feature("speed_m_s", "m/s", 0.0, 10.0),
            Feature("cross_track_m", "m", -100.0, 100.0),
        ]
    )


def demo_partition(layout: ObservationLayout) -> BehaviourPartition:
    """Bearing in 3 sectors (edges -90, 90 deg -> -0.5, 0.5) and cross-track in 2 bands (edge 0 m -> 0)."""
    return BehaviourPartition(
        layout,
        [
            FeatureBins("bearing_deg", (-90.0, 90.0), ("port", "ahead", "starboard")),
            FeatureBins("cross_track_m", (0.0,), ("port_of_path", "starboard_of_path")),
        ],
    )


class PartitionedEnv(gym.Env[np.ndarray, np.ndarray]):
    """A point in [-1, 1]^3 pushed by a 1-D action; reward -|x0|; 20-step episodes (truncated).

    It declares ``observation_layout`` and ``behaviour_partition`` as the project's envs do.
    """

    def __init__(self, episode_steps: int = 20) -> None:
        self.observation_layout = demo_layout()
        self.behaviour_partition = demo_partition(self.observation_layout)
        self.observation_space = self.observation_layout.space()
        self.action_space = spaces.Box(-2.0, 2.0, shape=(1,), dtype=np.float32)  # not [-1, 1]: exercises scaling
        self.episode_steps = episode_steps
        self._state = np.zeros(3, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._state = self.np_random.uniform(-1.0, 1.0, size=3).astype(np.float32)
        self._t = 0
        return self._state.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action).reshape(-1)[0], -2.0, 2.0))
        drift = self.np_random.normal(0.0, 0.05, size=3)
        self._state = np.clip(self._state + np.array([0.1 * a, 0.0, 0.05 * a]) + drift, -1.0, 1.0).astype(np.float32)
        self._t += 1
        return self._state.copy(), -abs(float(self._state[0])), False, self._t >= self.episode_steps, {}


class ManoeuvringEnv(PartitionedEnv):
    """:class:`PartitionedEnv` that also declares three classic manoeuvres, as the project's envs do."""

    def __init__(self, episode_steps: int = 20) -> None:
        super().__init__(episode_steps)
        self.classic_manoeuvres = ClassicManoeuvres(("back", "hold", "push"), np.array([[-1.5], [0.0], [0.6]]))


class RiskCountEnv(gym.Env[np.ndarray, np.ndarray]):
    """Step counter t; a state is critical (risk 1) when t % 3 == 0; reward 1 per step; terminates at t = 10.

    Observation (t / 10, 0). Risk is reported as ``info["trace"]["max_collision_risk"]`` like the maritime envs,
    in the reset info too.
    """

    observation_space = spaces.Box(-1.0, 2.0, shape=(2,), dtype=np.float32)
    action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def __init__(self) -> None:
        self._t = 0

    @staticmethod
    def risk(t: int) -> float:
        return 1.0 if t % 3 == 0 else 0.0

    def _obs(self) -> np.ndarray:
        return np.array([self._t / 10.0, 0.0], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._t = 0
        return self._obs(), {"trace": {"max_collision_risk": self.risk(0)}}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._t += 1
        return self._obs(), 1.0, self._t >= 10, False, {"trace": {"max_collision_risk": self.risk(self._t)}}


class ActionRecorder(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Records every (observation before the step, executed action)."""

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray]) -> None:
        super().__init__(env)
        self.records: list[tuple[np.ndarray, np.ndarray]] = []
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, Any, bool, bool, dict[str, Any]]:
        assert self._obs is not None
        self.records.append((self._obs.copy(), np.array(action, dtype=np.float64)))
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._obs = obs
        return obs, reward, terminated, truncated, info


class ManoeuvreBanditEnv(gym.Env[np.ndarray, np.ndarray]):
    """One-step episodes from the observation (0,); reward -(a - 0.3)^2; manoeuvres at -0.9, 0 and 0.9.

    The best manoeuvre (0) is not the best continuous action (0.3).
    """

    observation_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def __init__(self) -> None:
        self.classic_manoeuvres = ClassicManoeuvres(("port", "hold", "starboard"), np.array([[-0.9], [0.0], [0.9]]))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.asarray(action).reshape(-1)[0])
        return np.zeros(1, dtype=np.float32), -((a - 0.3) ** 2), True, False, {}
