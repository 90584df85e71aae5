"""Environments on AIS scenario files (default: the Singapore Eastern Boarding Ground reconstruction).

* :class:`AISReplayEnv` (gymnasium): one controlled ego among vessels replayed from their AIS tracks.
* :class:`AISParallelEnv` (PettingZoo parallel): every controlled vessel of the file is an agent — for the
  EBG file all five, to be driven by one shared policy (wrap in
  :class:`~eadrl.envs.common.vec_env.SharedPolicyVecEnv`), the EADRL paper's setting; vessels the file marks
  ``replayed`` replay.
* :class:`AISJointEnv` (gymnasium): the same controlled vessels as one centralised agent.

Each takes ``scenario_file=`` (a YAML scenario file, :mod:`eadrl.ais.scenario_file`) besides ``config`` (settings of
:class:`~eadrl.envs.maritime.task.MaritimeConfig`) and ``render_mode``. The scenario is fixed, so the config's
``scenario``, ``controlled`` and generator settings do not apply; ``decision_interval_s`` should divide the file's
``resample_step_s`` grid or be a multiple of it.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, ClassVar

from eadrl.ais.scenario_file import Replay, load_replay
from eadrl.data_paths import MARITIME_SCENARIOS_DIR
from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.env import JointNavigationEnv, NavigationEnv
from eadrl.envs.common.parallel import ParallelNavigationEnv
from eadrl.envs.maritime.scenario import Scenario
from eadrl.envs.maritime.task import MaritimeTask

#: The headline scenario: the Singapore EBG encounter, reconstructed (``maritime_scenarios/README.md``).
SINGAPORE_EBG_FILE = MARITIME_SCENARIOS_DIR / "singapore_ebg.yaml"
_KNOTS_PER_M_S = 3600.0 / 1852.0


@functools.lru_cache(maxsize=8)
def _cached_replay(path: str, mtime_ns: int) -> Replay:
    return load_replay(path)


def replay_of(scenario_file: str | Path | None) -> Replay:
    """The (cached) replay of a scenario file; None = :data:`SINGAPORE_EBG_FILE`."""
    path = Path(SINGAPORE_EBG_FILE if scenario_file is None else scenario_file).resolve()
    if not path.is_file():
        raise ValueError(f"scenario_file: expected an existing scenario file, got {str(path)!r}")
    return _cached_replay(str(path), path.stat().st_mtime_ns)


def warn_of_fast_vessels(replay: Replay, scenario: Scenario, task: MaritimeTask) -> None:
    """Warn, one line each, of controlled vessels whose recorded mean speed is above the top speed of the model the
    task gives them (its vessel model scaled to their AIS length and beam): they cannot keep their recorded schedule."""
    model = task.model
    for vessel in scenario.vessels:
        if vessel.role != "controlled":
            continue
        scaled = model.scaled(vessel.length_m or model.length_m, vessel.beam_m or model.beam_m)
        if vessel.speed_m_s > scaled.top_speed_m_s:
            size = "" if vessel.length_m else "; AIS gives no length: set length_m and beam_m in the scenario file"
            warnings.warn(
                f"{replay.spec.path}: vessel {vessel.name} is recorded at {vessel.speed_m_s:.1f} m/s "
                f"({vessel.speed_m_s * _KNOTS_PER_M_S:.1f} kn) on average, above the {scaled.top_speed_m_s:.1f} m/s top speed "
                f"of its model ({scaled.name}): it falls behind its recorded track{size}",
                stacklevel=2,
            )


class AISReplayEnv(NavigationEnv):
    """One controlled vessel (``ego``) among the other vessels of a scenario file, replayed as recorded.

    ``gym.make("eadrl/SeaAISReplay-v0", scenario_file="my.yaml", ego="IntV3", config={...})``.

    :param config: :class:`~eadrl.envs.maritime.task.MaritimeConfig` or overrides
    :param render_mode: ``"rgb_array"`` or None
    :param scenario_file: the scenario file; None = the Singapore EBG reconstruction
    :param ego: the vessel to control; None = the file's ``ego`` (its first controlled vessel by default)
    """

    task_class: ClassVar[type[MaritimeTask]] = MaritimeTask
    task: MaritimeTask

    def __init__(
        self,
        config: EnvConfig | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        scenario_file: str | Path | None = None,
        ego: str | None = None,
    ) -> None:
        self.replay = replay_of(scenario_file)
        self.ego = self.replay.spec.ego if ego is None else ego
        scenario = self.replay.scenario([self.ego])
        super().__init__(config, render_mode, scenario=scenario)
        warn_of_fast_vessels(self.replay, scenario, self.task)


class AISParallelEnv(ParallelNavigationEnv):
    """The controlled vessels of a scenario file as PettingZoo parallel agents (the file's replayed ones replay).

    :param config: :class:`~eadrl.envs.maritime.task.MaritimeConfig` or overrides
    :param render_mode: ``"rgb_array"`` or None
    :param scenario_file: the scenario file; None = the Singapore EBG reconstruction (five controlled vessels)
    :param controlled: names of the vessels to control (the rest replay); None = the roles in the file
    """

    task_class: ClassVar[type[MaritimeTask]] = MaritimeTask
    task: MaritimeTask

    def __init__(
        self,
        config: EnvConfig | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        scenario_file: str | Path | None = None,
        controlled: Iterable[str] | None = None,
    ) -> None:
        self.replay = replay_of(scenario_file)
        scenario = self.replay.scenario(controlled)
        super().__init__(config, render_mode, scenario=scenario)
        warn_of_fast_vessels(self.replay, scenario, self.task)


class AISJointEnv(JointNavigationEnv):
    """The controlled vessels of a scenario file as one centralised gymnasium agent (see :class:`AISParallelEnv`)."""

    task_class: ClassVar[type[MaritimeTask]] = MaritimeTask
    task: MaritimeTask

    def __init__(
        self,
        config: EnvConfig | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        scenario_file: str | Path | None = None,
        controlled: Iterable[str] | None = None,
    ) -> None:
        self.replay = replay_of(scenario_file)
        scenario = self.replay.scenario(controlled)
        super().__init__(config, render_mode, scenario=scenario)
        warn_of_fast_vessels(self.replay, scenario, self.task)
