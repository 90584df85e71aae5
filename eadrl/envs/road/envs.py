"""The road gymnasium envs (ids registered in :mod:`eadrl.envs`).

Every env is :class:`RoadEnv` with other defaults; ``config={...}`` overrides any
:class:`~eadrl.envs.road.task.RoadConfig` setting (network, route, scenario, action mode, ...). One libsumo
simulation runs per process: close an env before making the next one in the same process, and run envs in
parallel through ``SubprocVecEnv``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.env import NavigationEnv
from eadrl.envs.common.features import ClassicManoeuvres
from eadrl.envs.road.config import META_ACTIONS
from eadrl.envs.road.task import RoadTask


def meta_action_index(action: Any) -> int:
    """The index of a meta action given as an integer (or a one-element integer array).

    :raises ValueError: not an integer in [0, 5)
    """
    array = np.asarray(action)
    value = array.reshape(-1)[0] if array.size == 1 else None
    if value is None or not float(value).is_integer() or not 0 <= int(value) < len(META_ACTIONS):
        raise ValueError(
            f"meta action must be an integer in [0, {len(META_ACTIONS)}) ({', '.join(META_ACTIONS)}), got {action!r}"
        )
    return int(value)


class RoadEnv(NavigationEnv):
    """An ego car among SUMO traffic (settings: :class:`~eadrl.envs.road.task.RoadConfig`).

    Continuous action ``Box([-1, 1]^2)`` (acceleration, steering); with ``action_mode="meta"`` the action is
    ``Discrete(5)``: keep, left, right, faster, slower. ``render_mode="rgb_array"`` draws a top view (no display
    needed); ``render_mode="human"`` opens ``sumo-gui`` through TraCI (needs a display; ``render()`` then returns
    None, sumo-gui draws itself).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}  # noqa: RUF012 - gymnasium's attribute
    task_class: ClassVar[type[RoadTask]] = RoadTask
    task: RoadTask

    def __init__(
        self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None, **task_kwargs: Any
    ) -> None:
        if render_mode == "human":
            gui = {"gui": True, "backend": "traci"}
            config = config.replace(**gui) if isinstance(config, EnvConfig) else {**(config or {}), **gui}
        super().__init__(config, render_mode, **task_kwargs)
        if self.task.config.action_mode == "meta":
            self.action_space = spaces.Discrete(len(META_ACTIONS))  # type: ignore[assignment]

    @property
    def classic_manoeuvres(self) -> ClassicManoeuvres | None:
        """The task's classic manoeuvres in this env's action units: with meta actions, a column of their indices."""
        manoeuvres = self.task.manoeuvres
        if manoeuvres is None or not isinstance(self.action_space, spaces.Discrete):
            return manoeuvres
        return dataclasses.replace(manoeuvres, actions=np.rint((manoeuvres.actions + 1.0) * 2.0))  # code -1 + 0.5 k

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if isinstance(self.action_space, spaces.Discrete):  # the task takes the meta action's normalised code
            action = np.array([-1.0 + 0.5 * meta_action_index(action)])
        return super().step(action)


class RoadHighwayEnv(RoadEnv):
    """Straight three-lane highway, about 50 vehicles of mixed cars and trucks."""

    config_defaults: ClassVar[Mapping[str, Any]] = {"network": "highway", "duration_s": 100.0}


class RoadBendsEnv(RoadEnv):
    """Three-lane highway with an S-bend and a tighter curve."""

    config_defaults: ClassVar[Mapping[str, Any]] = {"network": "bends", "duration_s": 120.0}


class RoadIntersectionEnv(RoadEnv):
    """Signalised four-arm crossing; the ego goes straight (``config={"route": "left"}`` or ``"right"`` to turn)."""

    config_defaults: ClassVar[Mapping[str, Any]] = {
        "network": "intersection_tls",
        "duration_s": 60.0,
        "target_speed_m_s": 13.89,
    }


class RoadPriorityIntersectionEnv(RoadEnv):
    """Unsignalised (priority) four-arm crossing; the ego is on the main road."""

    config_defaults: ClassVar[Mapping[str, Any]] = {
        "network": "intersection_priority",
        "duration_s": 60.0,
        "target_speed_m_s": 13.89,
    }


class RoadTestRoadEnv(RoadEnv):
    """The EADRL test road (Fig. 3b): straight, S-bend, curve, then a signalised and a priority intersection."""

    config_defaults: ClassVar[Mapping[str, Any]] = {"network": "test_road", "duration_s": 240.0}


class RoadAdverseEnv(RoadEnv):
    """The test road with one seeded adverse scenario per episode (cut-in, hard braking, red-light runner, ...)."""

    config_defaults: ClassVar[Mapping[str, Any]] = {"network": "test_road", "scenario": "adverse", "duration_s": 240.0}


class RoadHighwayMetaEnv(RoadEnv):
    """The straight highway with meta actions (keep, left, right, faster, slower) at 1 Hz."""

    config_defaults: ClassVar[Mapping[str, Any]] = {
        "network": "highway",
        "action_mode": "meta",
        "decision_interval_s": 1.0,
        "duration_s": 100.0,
    }
