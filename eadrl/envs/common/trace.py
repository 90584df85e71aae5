"""Per-step trace and per-episode metrics schema, and a recorder that writes them to table files.

Every navigation env puts one trace row per agent per step in ``info["trace"]`` and, on the agent's last step,
its episode metrics in ``info["episode_metrics"]``. Both contain at least the columns below (worlds add their
own, such as ``cross_track_m`` or ``ttc_s``). :class:`TraceRecorder` collects them into ``steps.csv`` and
``episodes.csv`` (or ``.parquet`` when pyarrow is installed and asked for), which plots and reports read.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import pandas as pd

from eadrl.io import atomic_write

#: columns every per-step trace row has
STEP_COLUMNS: tuple[str, ...] = (
    "episode",  # episode counter of the recorder
    "step",  # decision index within the episode
    "time_s",  # simulated time at the end of the step [s]
    "agent",  # controlled vehicle name
    "x_m",  # position in the world's local frame [m] (sea: north; road: SUMO x)
    "y_m",  # position [m] (sea: east; road: SUMO y)
    "heading_rad",  # heading (sea: clockwise from north; road: SUMO angle converted to rad)
    "speed_m_s",  # speed over ground [m/s]
    "reward",  # scalar reward of the step
)

#: columns every per-episode metrics row has
EPISODE_COLUMNS: tuple[str, ...] = (
    "episode",
    "agent",
    "return",  # sum of rewards
    "length_steps",
    "duration_s",  # simulated time [s]
    "termination_reason",
    "success",  # 1 if the agent arrived without collision
    "collision",  # 1 if the episode ended in a collision (or grounding / crash)
)

TABLE_FORMATS = (".csv", ".parquet")


def write_table(rows: Sequence[dict[str, Any]], path: Path, columns: Sequence[str]) -> None:
    """Write ``rows`` to a CSV or Parquet file chosen by ``path``'s suffix, schema columns first."""
    if path.suffix not in TABLE_FORMATS:
        raise ValueError(f"{path}: table format must be one of {TABLE_FORMATS}, got {path.suffix!r}")
    frame = pd.DataFrame(list(rows))
    ordered = [c for c in columns if c in frame.columns] + [c for c in frame.columns if c not in columns]
    frame = frame.reindex(columns=ordered or list(columns))
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".parquet":
        try:
            frame.to_parquet(path, index=False)
        except ImportError as error:
            raise ImportError(f"{path}: writing Parquet needs pyarrow (pip install 'eadrl[parquet]')") from error
    else:
        with atomic_write(path) as temporary:
            frame.to_csv(temporary, index=False)


def read_table(path: Path) -> pd.DataFrame:
    """Read a table written by :func:`write_table`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no trace table at {path}")
    return pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)


class TraceRecorder(gym.Wrapper):
    """Record ``info["trace"]`` rows and ``info["episode_metrics"]`` of a navigation env to table files.

    :param env: a navigation env (single-agent or joint)
    :param directory: where ``steps<suffix>`` and ``episodes<suffix>`` are written
    :param table_format: ``".csv"`` or ``".parquet"``
    :param flush_every_episode: rewrite the files after every episode (so nothing is lost on a crash)
    """

    def __init__(
        self, env: gym.Env, directory: str | Path, table_format: str = ".csv", flush_every_episode: bool = True
    ) -> None:
        super().__init__(env)
        if table_format not in TABLE_FORMATS:
            raise ValueError(f"table_format must be one of {TABLE_FORMATS}, got {table_format!r}")
        self.directory = Path(directory)
        self.table_format = table_format
        self.flush_every_episode = flush_every_episode
        self.step_rows: list[dict[str, Any]] = []
        self.episode_rows: list[dict[str, Any]] = []
        self._episode = -1

    @property
    def steps_path(self) -> Path:
        return self.directory / f"steps{self.table_format}"

    @property
    def episodes_path(self) -> Path:
        return self.directory / f"episodes{self.table_format}"

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._episode += 1
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "trace" not in info:
            raise KeyError("TraceRecorder needs an env that reports info['trace'] (a navigation env)")
        rows = info["trace"] if isinstance(info["trace"], list) else [info["trace"]]
        self.step_rows.extend({"episode": self._episode, **row} for row in rows)
        if terminated or truncated:
            metrics = info["episode_metrics"]
            for row in metrics if isinstance(metrics, list) else [metrics]:
                self.episode_rows.append({"episode": self._episode, **row})
            if self.flush_every_episode:
                self.flush()
        return obs, reward, terminated, truncated, info

    def flush(self) -> None:
        """Write everything recorded so far."""
        write_table(self.step_rows, self.steps_path, STEP_COLUMNS)
        write_table(self.episode_rows, self.episodes_path, EPISODE_COLUMNS)

    def close(self) -> None:
        if self.step_rows:
            self.flush()
        super().close()
