"""The training-stability protocol's callbacks, the same for every algorithm.

* :class:`EvaluationCallback`: every ``eval_every`` env steps (and once before training), the current policy
  runs the same fixed evaluation episodes (deterministic actions, seeds from
  :data:`~eadrl.evaluation.suites.VALIDATION_SEED_BASE`, never a suite's) and their returns go to the SB3 logger
  (``eval/mean_return``, ``eval/success_rate``, ``eval/collision_rate``: TensorBoard when the model logs there)
  and to ``evaluations.csv`` in the run folder, one row per evaluation episode. With ``in_subprocess`` the
  episodes run in a child process (:class:`SubprocessEvaluation`), which holds the evaluation env: a road env's
  libsumo runs one simulation per process, and the training env holds the trainer's.
* :class:`TrainingEpisodeLog`: every finished training episode (return, length, success, collision) to
  ``training_episodes.csv``, for the paper's own measure (std of training returns per stage).

Both append to their files as they go, so an interrupted run keeps what it measured.
"""

from __future__ import annotations

import csv
import io
import math
import multiprocessing
import time
import traceback
import weakref
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from eadrl.algorithms.eadrl.eadrl import EADRL
from eadrl.envs.common.parallel import ParallelNavigationEnv
from eadrl.evaluation.policy import ModelPolicy, Policy
from eadrl.evaluation.runner import run_episode

EVALUATION_COLUMNS: tuple[str, ...] = ("step", "episode", "seed", "return", "length_steps", "success", "collision", "stage")
TRAINING_EPISODE_COLUMNS: tuple[str, ...] = ("step", "return", "length_steps", "success", "collision")


class _CsvLog:
    """Rows appended to a CSV file with a fixed header (written when the file is new)."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path, self.columns = path, tuple(columns)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.is_file() or path.stat().st_size == 0:
            path.write_text(",".join(self.columns) + "\n")

    def append(self, rows: Sequence[dict[str, Any]]) -> None:
        with self.path.open("a", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=self.columns, extrasaction="ignore")
            writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)


def _collided(row: dict[str, Any]) -> int:
    """1 if the episode row ended in a collision or grounding (sea) or a crash or off the road (road)."""
    return int(any(row.get(name, 0) for name in ("collision", "grounding", "crash", "off_road")))


def evaluate_episodes(model: Any, env: gym.Env | ParallelNavigationEnv, seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Return, length, success and collision of the deterministic ``model`` (a saved SB3 model or a
    :class:`~eadrl.evaluation.policy.Policy`) on the episodes of ``seeds``.

    Navigation envs (with several vessels: summed over the vessels, success and collision as the share of vessels)
    go through :func:`~eadrl.evaluation.runner.run_episode`; any other gymnasium env (e.g. Pendulum-v1) is
    stepped directly, and its success and collision are empty.
    """
    rows = []
    if hasattr(env.unwrapped if isinstance(env, gym.Env) else env, "task"):
        policy = model if isinstance(model, Policy) else ModelPolicy(model, "model")
        for k, seed in enumerate(seeds):
            result = run_episode(env, policy, seed)
            rows.append(
                {
                    "episode": k,
                    "seed": seed,
                    "return": float(sum(r["return"] for r in result.rows)),
                    "length_steps": max(r["length_steps"] for r in result.rows),
                    "success": float(np.mean([r["arrived"] for r in result.rows])),
                    "collision": float(np.mean([_collided(r) for r in result.rows])),
                }
            )
        return rows
    assert isinstance(env, gym.Env)
    for k, seed in enumerate(seeds):
        observation, _ = env.reset(seed=seed)
        total, length, done = 0.0, 0, False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)  # type: ignore[arg-type]
            length += 1
            done = bool(terminated or truncated)
        rows.append({"episode": k, "seed": seed, "return": total, "length_steps": length, "success": None, "collision": None})
    return rows


class EvaluationProcessError(RuntimeError):
    """The evaluation child process failed (the message holds its traceback) or died."""


def _evaluation_worker(conn: Connection, make_env: Callable[[], gym.Env | ParallelNavigationEnv]) -> None:
    """The child of :class:`SubprocessEvaluation`: answer each ``(model class, model zip bytes, seeds)`` with
    ``("rows", rows)`` or ``("error", traceback)`` until ``None`` comes or the parent is gone. The env is built at
    the first request, and again after one that raised."""
    import torch

    torch.set_num_threads(1)
    env: gym.Env | ParallelNavigationEnv | None = None
    try:
        while True:
            try:
                request = conn.recv()
            except (EOFError, OSError):  # the parent is gone
                break
            if request is None:
                break
            reply: tuple[str, Any]
            try:
                cls, data, seeds = request
                if env is None:
                    env = make_env()
                model = cls.load(io.BytesIO(data), device="cpu")
                reply = ("rows", evaluate_episodes(model, env, seeds))
            except Exception:
                reply = ("error", traceback.format_exc())
                if env is not None:  # an env that raised may be mid-episode or broken: the next request builds anew
                    try:
                        env.close()
                    except Exception:
                        pass
                    env = None
            conn.send(reply)
    finally:
        if env is not None:
            env.close()
        conn.close()


def _stop_child(process: multiprocessing.process.BaseProcess, conn: Connection, timeout_s: float) -> None:
    """Ask the child to end (the ``None`` sentinel), wait ``timeout_s`` seconds, then terminate it, then kill it."""
    if process.is_alive():
        try:
            conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        process.join(timeout_s)
    if process.is_alive():
        process.terminate()
        process.join(timeout_s)
    if process.is_alive():
        process.kill()
        process.join(timeout_s)
    conn.close()


class SubprocessEvaluation:
    """Evaluation episodes in a child process (``spawn``, daemon) that holds its own evaluation env.

    :meth:`evaluate` sends the model's SB3 save (networks and settings, no replay buffer) to the child, which loads
    it on the CPU (one torch thread) and runs :func:`evaluate_episodes` on its env (built by ``make_env`` at the
    first evaluation, and again after an evaluation that raised). A road env on libsumo, which runs one simulation
    per process, then evaluates on libsumo next to the trainer's simulation.

    :param make_env: builds the evaluation env in the child; must be picklable (a module-level function or a
        ``functools.partial`` of one, not a lambda)
    :param timeout_s: longest wait for one evaluation's answer, in seconds (None: no limit; a dead child is
        noticed within about a second either way)
    :param close_timeout_s: wait for the child to end at :meth:`close` before terminating it, in seconds
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env | ParallelNavigationEnv],
        timeout_s: float | None = None,
        close_timeout_s: float = 10.0,
    ) -> None:
        self.timeout_s = timeout_s
        context = multiprocessing.get_context("spawn")
        self._conn, child_conn = context.Pipe()
        self._process = context.Process(
            target=_evaluation_worker, args=(child_conn, make_env), name="eadrl-evaluation", daemon=True
        )
        self._process.start()
        child_conn.close()
        self._finalizer = weakref.finalize(self, _stop_child, self._process, self._conn, close_timeout_s)

    @property
    def pid(self) -> int | None:
        """The child's process id."""
        return self._process.pid

    def evaluate(self, model: Any, seeds: Sequence[int]) -> list[dict[str, Any]]:
        """:func:`evaluate_episodes` of the SB3 ``model`` on the child's env for ``seeds``.

        :raises EvaluationProcessError: the evaluation raised in the child (its traceback in the message), the
            child died or was closed, or no answer came within ``timeout_s``
        """
        if not self._finalizer.alive:
            raise EvaluationProcessError("the evaluation process was closed")
        buffer = io.BytesIO()
        model.save(buffer)
        try:
            self._conn.send((type(model), buffer.getvalue(), list(seeds)))
        except (BrokenPipeError, OSError):
            raise EvaluationProcessError(self._died()) from None
        started = time.monotonic()
        while not self._conn.poll(1.0):
            if not self._process.is_alive() and not self._conn.poll(0):
                raise EvaluationProcessError(self._died())
            if self.timeout_s is not None and time.monotonic() - started > self.timeout_s:
                self.close()
                raise EvaluationProcessError(
                    f"the evaluation process gave no answer within {self.timeout_s:g} s; it was stopped"
                )
        try:
            kind, payload = self._conn.recv()
        except (EOFError, OSError):
            raise EvaluationProcessError(self._died()) from None
        if kind == "error":
            raise EvaluationProcessError(f"the evaluation in the child process (pid {self.pid}) raised:\n{payload}")
        return list(payload)

    def _died(self) -> str:
        self._process.join(1.0)
        return (
            f"the evaluation process (pid {self.pid}) died (exit code {self._process.exitcode}) without an answer: "
            "killed, out of memory, or a crash in its env (e.g. SUMO's)"
        )

    def close(self) -> None:
        """Stop the child (idempotent): the sentinel, then terminate after ``close_timeout_s``."""
        self._finalizer()

    def __enter__(self) -> SubprocessEvaluation:
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        self.close()
        return False


class _PeriodicEpisodes(BaseCallback):
    """Episodes of fixed seeds every ``every`` env steps, on an env of the callback's own (built at the start of
    training, in a :class:`SubprocessEvaluation` child with ``in_subprocess``) and closed at its end."""

    def __init__(
        self,
        make_env: Callable[[], gym.Env | ParallelNavigationEnv],
        seeds: Sequence[int],
        every: int,
        in_subprocess: bool,
        every_name: str,
    ) -> None:
        super().__init__()
        if every < 1 or not seeds:
            raise ValueError(f"{every_name} must be positive and seeds non-empty, got {every} and {list(seeds)}")
        self.make_env, self.seeds, self.every, self.in_subprocess = make_env, list(seeds), every, in_subprocess
        self.env: gym.Env | ParallelNavigationEnv | None = None
        self.subprocess: SubprocessEvaluation | None = None
        self._next_step = 0

    def _open_env(self) -> None:
        """Build the env (or the child) and schedule the next run at the next multiple of ``every``."""
        if self.in_subprocess:
            self.subprocess = SubprocessEvaluation(self.make_env)
        else:
            self.env = self.make_env()
        self._next_step = -(-self.num_timesteps // self.every) * self.every  # continuing a run

    def _due(self) -> bool:
        return self.num_timesteps >= self._next_step

    def _run_episodes(self) -> list[dict[str, Any]]:
        """:func:`evaluate_episodes` of the model on the seeds now, and the next run scheduled."""
        if self.subprocess is not None:
            rows = self.subprocess.evaluate(self.model, self.seeds)
        else:
            assert self.env is not None, "episodes before training started"
            rows = evaluate_episodes(self.model, self.env, self.seeds)
        self._next_step = (self.num_timesteps // self.every + 1) * self.every
        return rows

    def _on_training_end(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None
        if self.subprocess is not None:
            self.subprocess.close()
            self.subprocess = None


class EvaluationCallback(_PeriodicEpisodes):
    """Evaluate the deterministic policy on fixed episodes every ``eval_every`` env steps.

    :param make_env: builds the evaluation env (called once, at the start of training; in the child process with
        ``in_subprocess``, where it must be picklable: e.g. a ``functools.partial``, not a lambda)
    :param seeds: reset seeds of the evaluation episodes
    :param eval_every: env steps between evaluations (counted in ``model.num_timesteps``)
    :param path: the ``evaluations.csv`` to append to
    :param in_subprocess: run the episodes in a :class:`SubprocessEvaluation` child process (the model must be an
        SB3 model: it travels as its save)
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env | ParallelNavigationEnv],
        seeds: Sequence[int],
        eval_every: int,
        path: Path,
        in_subprocess: bool = False,
    ) -> None:
        super().__init__(make_env, seeds, eval_every, in_subprocess, "eval_every")
        self.log = _CsvLog(path, EVALUATION_COLUMNS)

    def _on_training_start(self) -> None:
        self._open_env()
        if self.num_timesteps == 0:
            self.evaluate()

    def _on_step(self) -> bool:
        if self._due():
            self.evaluate()
        return True

    def evaluate(self) -> list[dict[str, Any]]:
        """Run the evaluation episodes now, log and append them."""
        stage = getattr(self.model, "stage", None)
        rows = [{"step": self.num_timesteps, "stage": stage, **row} for row in self._run_episodes()]
        self.log.append(rows)
        self.logger.record("eval/mean_return", float(np.mean([r["return"] for r in rows])))
        for name in ("success", "collision"):
            values = [r[name] for r in rows if r[name] is not None]
            if values:
                self.logger.record(f"eval/{name}_rate", float(np.mean(values)))
        return rows


class DeploymentGateCallback(_PeriodicEpisodes):
    """Judge an EADRL model's deployment gate (``deployment_gate_validation``) every ``every`` env steps after its
    switch: stage 1's and stage 2's deterministic policies each run the episodes of ``seeds``, and the gate opens
    when stage 2's mean return is at least stage 1's (closed otherwise).

    Logged: ``gate/stage_one_return``, ``gate/stage_two_return`` and ``gate/open``.

    :param make_env: builds the validation env (as for :class:`EvaluationCallback`)
    :param seeds: reset seeds of the validation episodes (apart from the evaluation's and the suites':
        :data:`~eadrl.evaluation.suites.GATE_SEED_BASE`)
    :param every: env steps between judgements
    :param in_subprocess: run the episodes in a :class:`SubprocessEvaluation` child process
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env | ParallelNavigationEnv],
        seeds: Sequence[int],
        every: int,
        in_subprocess: bool = False,
    ) -> None:
        super().__init__(make_env, seeds, every, in_subprocess, "every")
        self.eadrl: EADRL

    def _on_training_start(self) -> None:
        if not (isinstance(self.model, EADRL) and self.model.deployment_gate_validation):
            raise ValueError("DeploymentGateCallback needs an EADRL model with deployment_gate_validation=True")
        self.eadrl = self.model
        self._open_env()

    def _on_step(self) -> bool:
        if self.eadrl.stage == 2 and self._due():
            self.judge()
        return True

    def _mean_return(self) -> float:
        return float(np.mean([row["return"] for row in self._run_episodes()]))

    def judge(self) -> bool:
        """Run both policies' validation episodes now and set the gate; return whether it is open."""
        model = self.eadrl
        model.gate_open = False
        stage_one = self._mean_return()
        model.gate_open = True
        stage_two = self._mean_return()
        model.gate_open = stage_two >= stage_one
        self.logger.record("gate/stage_one_return", stage_one)
        self.logger.record("gate/stage_two_return", stage_two)
        self.logger.record("gate/open", int(model.gate_open))
        return bool(model.gate_open)


class TrainingEpisodeLog(BaseCallback):
    """Append every finished training episode (SB3's ``info["episode"]`` from ``Monitor`` or the shared-policy
    VecEnv; success and collision from the navigation env's episode metrics) to ``path``."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.log = _CsvLog(path, TRAINING_EPISODE_COLUMNS)

    def _on_step(self) -> bool:
        rows = []
        for info in self.locals["infos"]:
            if "episode" in info:
                metrics = info.get("episode_metrics") or {}
                rows.append(
                    {
                        "step": self.num_timesteps,
                        "return": float(info["episode"]["r"]),
                        "length_steps": int(info["episode"]["l"]),
                        "success": metrics.get("success", math.nan) if metrics else None,
                        "collision": metrics.get("collision", math.nan) if metrics else None,
                    }
                )
        if rows:
            self.log.append(rows)
        return True
