"""Training comparisons under one protocol: every (algorithm, seed) job trains with the same budget, networks
and hyper-parameters (``hyperparams/``, in the manner of rl-zoo3) and the same evaluation callback.

A job writes its run folder ``<out>/<env>/<algorithm>/seed_<s>/``: ``job.json`` (what it is), ``progress.csv``
(SB3's logger: losses, EADRL's stage), ``evaluations.csv`` and ``training_episodes.csv``
(:mod:`eadrl.evaluation.callback`), ``model.zip`` and, last, ``done.json``. A job with a ``done.json`` is never
rerun; an unfinished one starts again from scratch, so an interrupted comparison continues where it stopped.

Jobs run in local processes (``backend="local"``) or as Ray tasks (``backend="ray"``) on an existing cluster
(``ray.init(address=...)``; the run folders must then be on a file system every node sees) or on a local Ray.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import shutil
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from eadrl.algorithms import ALGORITHMS
from eadrl.data_paths import HYPERPARAMS_DIR
from eadrl.io import write_text_atomic

#: settings of ``hyperparams/common.yml`` that an algorithm's own file may not change (the protocol)
SHARED_SETTINGS: tuple[str, ...] = (
    "learning_rate", "buffer_size", "learning_starts", "batch_size", "gamma", "tau", "train_freq", "gradient_steps",
    "policy_kwargs", "noise_std", "eval_every", "eval_episodes",
)  # fmt: skip
#: settings that are the protocol's, not the algorithm's constructor's
PROTOCOL_SETTINGS: tuple[str, ...] = ("noise_std", "eval_every", "eval_episodes")
#: env names of training besides gymnasium ids: several vessels sharing one policy
PARALLEL_ENVS: tuple[str, ...] = ("sea-parallel", "ebg-parallel")
#: training seeds are 0..TRAINING_SEED_LIMIT-1 (evaluation suites use larger ones)
TRAINING_SEED_LIMIT = 1_000_000
#: algorithms explored by Gaussian action noise (TD3 and those built on it)
_TD3_FAMILY = ("EADRL", "DRL", "D2RL-style", "TD3")


def hyperparams_file(algorithm: str) -> Path:
    """``hyperparams/<algorithm>.yml`` (lower case)."""
    return HYPERPARAMS_DIR / f"{algorithm.lower()}.yml"


def _read_yaml(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise FileNotFoundError(f"no hyper-parameter file {path}")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to settings")
    return data


def load_hyperparams(algorithm: str, env: str) -> dict[str, Any]:
    """The settings of ``algorithm`` on ``env``: ``common.yml``'s for the env, then the algorithm file's additions.

    :raises ValueError: unknown algorithm, an env neither file lists, or an algorithm file changing a shared setting
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; algorithms: {', '.join(ALGORITHMS)}")
    common_path, own_path = HYPERPARAMS_DIR / "common.yml", hyperparams_file(algorithm)
    common, own = _read_yaml(common_path), _read_yaml(own_path)
    if env not in common:
        envs = ", ".join(k for k in common if k != "default")
        raise ValueError(f"{common_path}: no settings for env {env!r}; envs there: {envs}")
    if env not in own:
        raise ValueError(f"{own_path}: no settings for env {env!r} (add '{env}: {{}}' to use the shared ones)")
    changed = sorted(set(own[env] or {}) & set(SHARED_SETTINGS))
    if changed:
        raise ValueError(f"{own_path}: {env}: {changed} are shared settings of the protocol; change them in {common_path}")
    return {**common[env], **(own[env] or {})}


def parse_seeds(text: str | Sequence[str]) -> list[int]:
    """Seeds from ``"0-9"``, ``"0,3,5"`` or a list of such items (training seeds, below 1,000,000).

    :raises ValueError: a malformed item, an empty or reversed range, or a seed out of range
    """
    items = [text] if isinstance(text, str) else list(text)
    seeds: list[int] = []
    for item in (part for chunk in items for part in chunk.split(",") if part.strip()):
        match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", item)
        if not match:
            raise ValueError(f"--seeds: expected N, N-M or N,M,..., got {item!r}")
        low, high = int(match[1]), int(match[2] or match[1])
        if high < low:
            raise ValueError(f"--seeds: range {item!r} runs backwards")
        seeds.extend(range(low, high + 1))
    if not seeds:
        raise ValueError("--seeds: no seed given")
    if max(seeds) >= TRAINING_SEED_LIMIT:
        raise ValueError(
            f"--seeds: training seeds are below {TRAINING_SEED_LIMIT:,} (larger ones belong to the evaluation suites)"
        )
    return sorted(set(seeds))


def make_env(name: str, n_vessels: int = 5, config: Mapping[str, Any] | None = None) -> Any:
    """The env ``name`` names: ``gym.make(name, config=...)`` or, for :data:`PARALLEL_ENVS`, the parallel env of
    several vessels.

    :param config: config settings (e.g. the SUMO backend, a policy's :attr:`~eadrl.evaluation.policy.Policy.env_overrides`)
    :raises ValueError: an unknown env
    """
    import gymnasium as gym

    settings = dict(config or {})
    if name == "sea-parallel":
        from eadrl.envs.maritime.envs import SeaParallelEnv

        return SeaParallelEnv(config={"n_vessels": n_vessels, **settings})
    if name == "ebg-parallel":
        from eadrl.ais.envs import AISParallelEnv

        return AISParallelEnv(config=settings)
    if name not in gym.registry:
        eadrl_ids = sorted(env_id for env_id in gym.registry if env_id.startswith("eadrl/"))
        raise ValueError(f"--env: unknown env {name!r}; use a gymnasium id ({', '.join(eadrl_ids)}, ...) or {PARALLEL_ENVS}")
    return gym.make(name, config=settings) if name.startswith("eadrl/") else gym.make(name)


def env_class(name: str) -> Any:
    """The class of env ``name`` (a gymnasium id or one of :data:`PARALLEL_ENVS`).

    :raises ValueError: an unknown env
    """
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    if name == "sea-parallel":
        from eadrl.envs.maritime.envs import SeaParallelEnv

        return SeaParallelEnv
    if name == "ebg-parallel":
        from eadrl.ais.envs import AISParallelEnv

        return AISParallelEnv
    if name not in gym.registry:
        make_env(name)  # raises with the list of ids
    entry_point = gym.spec(name).entry_point
    return load_env_creator(entry_point) if isinstance(entry_point, str) else entry_point


def load_env_config(path: str | Path, env: str) -> dict[str, Any]:
    """The env settings of a YAML file, checked against ``env``'s config class: a mapping of its config settings
    (:class:`~eadrl.envs.road.config.RoadConfig` fields for a road env, ``MaritimeConfig`` fields for a sea env).

    :raises ValueError: the file is missing, not YAML or not a mapping, ``env`` takes no config, or a key is unknown or a
        value bad (the message names the file and the key)
    """
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"--config: no config file {str(path)!r}")
    try:
        data = yaml.safe_load(file.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"--config: {file} is not valid YAML ({error})") from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ValueError(f"--config: {file} must be a mapping of setting: value, got {type(data).__name__}")
    cls = env_class(env)
    task_class = getattr(cls, "task_class", None)
    if task_class is None:
        raise ValueError(f"--config: {file}: env {env!r} takes no eadrl config (only the eadrl envs do)")
    config_class = task_class.config_class
    try:
        config_class.from_mapping({**getattr(cls, "config_defaults", {}), **data}, source=str(file))
    except (TypeError, ValueError) as error:
        message = str(error)
        raise ValueError(message if message.startswith(str(file)) else f"{file}: {message}") from None
    return {str(key): value for key, value in data.items()}


def make_training_env(name: str, n_vessels: int = 5, config: Mapping[str, Any] | None = None) -> Any:
    """The training env: :func:`make_env` wrapped in SB3's ``Monitor``, or a shared-policy VecEnv of the vessels.

    :param config: the env's config settings (:func:`load_env_config` of ``eadrl train --config``)
    """
    from stable_baselines3.common.monitor import Monitor

    from eadrl.envs.common.vec_env import SharedPolicyVecEnv

    env = make_env(name, n_vessels, config)
    return SharedPolicyVecEnv(env) if name in PARALLEL_ENVS else Monitor(env)


def make_evaluation_env(name: str, n_vessels: int = 5, config: Mapping[str, Any] | None = None) -> Any:
    """The protocol's evaluation env of training env ``name``: the same env with the same settings, the road's on
    its default backend, libsumo, the SUMO it trains on. libsumo runs one simulation per process and the training
    env holds the trainer's, so :func:`run_job` builds a road env's evaluation env in a child process
    (:class:`~eadrl.evaluation.callback.SubprocessEvaluation`)."""
    return make_env(name, n_vessels, config)


def build_model(algorithm: str, env: Any, settings: Mapping[str, Any], seed: int, verbose: int = 0) -> Any:
    """An untrained ``algorithm`` on ``env`` with ``settings`` (:func:`load_hyperparams`; protocol-only keys taken out,
    ``noise_std`` turned into Gaussian action noise for the TD3 family)."""
    from stable_baselines3.common.noise import NormalActionNoise

    from eadrl.algorithms import algorithm_class

    kwargs = {k: v for k, v in settings.items() if k not in PROTOCOL_SETTINGS}
    if algorithm in _TD3_FAMILY:
        n_actions = env.action_space.shape[0]
        std = float(settings.get("noise_std", 0.1))
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n_actions), std * np.ones(n_actions))
    return algorithm_class(algorithm)("MlpPolicy", env, seed=seed, verbose=verbose, **kwargs)


def env_folder_name(env: str) -> str:
    """A folder name for an env id (``eadrl/SeaEncounter-v0`` -> ``eadrl-SeaEncounter-v0``)."""
    return env.replace("/", "-")


class JobsFailed(RuntimeError):
    """Some training jobs of a comparison raised; the finished ones are kept."""


@dataclass(frozen=True)
class TrainingJob:
    """One (algorithm, seed) training run of a comparison."""

    algorithm: str
    env: str
    seed: int
    steps: int
    run_dir: str
    hyperparams: dict[str, Any] = field(default_factory=dict)
    n_vessels: int = 5
    threads: int = 1
    #: the run folder's name under ``<out>/<env>/`` (the algorithm's name, or a variant's label)
    label: str = ""
    #: env config settings (``--config``), for training and evaluation alike
    env_config: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The run's label, else its algorithm."""
        return self.label or self.algorithm

    @property
    def done_file(self) -> Path:
        return Path(self.run_dir) / "done.json"


def run_job(job: TrainingJob) -> dict[str, Any]:
    """Train one job (unless its ``done.json`` exists) and return its ``done.json`` record."""
    if job.done_file.is_file():
        return json.loads(job.done_file.read_text())
    import torch
    from stable_baselines3.common.logger import configure

    from eadrl.algorithms.common.model_files import save_model
    from eadrl.evaluation.callback import DeploymentGateCallback, EvaluationCallback, TrainingEpisodeLog
    from eadrl.evaluation.suites import GATE_SEED_BASE, VALIDATION_SEED_BASE

    torch.set_num_threads(job.threads)
    run_dir = Path(job.run_dir)
    if run_dir.exists():  # an unfinished earlier attempt: start again from scratch
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    settings = job.hyperparams
    seeds = [VALIDATION_SEED_BASE + k for k in range(int(settings.get("eval_episodes", 10)))]
    write_text_atomic(
        run_dir / "job.json",
        json.dumps({**asdict(job), "eval_seeds": seeds, "eval_every": settings.get("eval_every")}, indent=2) + "\n",
    )
    started = time.perf_counter()
    env = make_training_env(job.env, job.n_vessels, job.env_config)
    model = build_model(job.algorithm, env, settings, job.seed)
    model.set_logger(configure(str(run_dir), ["csv", "tensorboard"]))
    callbacks = [
        EvaluationCallback(
            functools.partial(make_evaluation_env, job.env, job.n_vessels, job.env_config), seeds,
            int(settings.get("eval_every", 1000)),
            run_dir / "evaluations.csv",
            in_subprocess=world_of(job.env) == "road",  # libsumo: one simulation per process, the trainer's here
        ),
        TrainingEpisodeLog(run_dir / "training_episodes.csv"),
    ]  # fmt: skip
    if settings.get("deployment_gate_validation"):  # EADRL's gate judged on its own validation episodes
        gate_seeds = [GATE_SEED_BASE + k for k in range(int(settings["deployment_gate_episodes"]))]
        callbacks.insert(0, DeploymentGateCallback(
            functools.partial(make_evaluation_env, job.env, job.n_vessels, job.env_config), gate_seeds,
            int(settings.get("eval_every", 1000)), in_subprocess=world_of(job.env) == "road",
        ))  # fmt: skip
    model.learn(total_timesteps=job.steps, callback=callbacks, progress_bar=False)
    save_model(model, run_dir / "model.zip")
    env.close()
    record = {
        "algorithm": job.algorithm,
        "label": job.name,
        "env": job.env,
        "seed": job.seed,
        "steps": int(model.num_timesteps),
        "wall_s": round(time.perf_counter() - started, 1),
        "switch_step": getattr(model, "switch_step", None),
    }
    write_text_atomic(job.done_file, json.dumps(record, indent=2) + "\n")  # the mark that the job finished
    return record


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` settings (values read as YAML: ``learning_starts=100``, ``policy_kwargs={net_arch: [8]}``).

    :raises ValueError: an item without ``=``
    """
    overrides = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--hyperparams: expected KEY=VALUE, got {item!r}")
        overrides[key.strip()] = yaml.safe_load(value)
    return overrides


def compare_jobs(
    algorithms: Sequence[str],
    env: str,
    seeds: Sequence[int],
    steps: int,
    out: Path,
    n_vessels: int = 5,
    threads: int = 1,
    overrides: Mapping[str, Any] | None = None,
    label: str | None = None,
    env_config: Mapping[str, Any] | None = None,
) -> list[TrainingJob]:
    """The jobs of a comparison, seed by seed (so that an interrupted comparison has every algorithm on the seeds it
    finished), their settings from ``hyperparams/`` with ``overrides`` applied to every algorithm that takes them (a
    shared setting to all alike; e.g. EADRL's stage caps only to EADRL).

    :param label: run folder name of a variant (an ablation: one algorithm with ``overrides``) instead of the
        algorithm's name
    :param env_config: env settings for training and evaluation (:func:`load_env_config`)
    :raises ValueError: a bad budget or label, or an override no algorithm takes
    """
    if steps < 1:
        raise ValueError(f"--steps must be positive, got {steps}")
    if label is not None:
        if len(algorithms) != 1:
            raise ValueError(f"--label names one variant: give one algorithm, got {list(algorithms)}")
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+-]*", label):
            raise ValueError(f"--label must be a folder name of letters, digits and _.+-, got {label!r}")
    overrides = dict(overrides or {})
    settings = {}
    for algorithm in algorithms:
        accepted = _constructor_arguments(algorithm) | set(PROTOCOL_SETTINGS)
        settings[algorithm] = {
            **load_hyperparams(algorithm, env), **{k: v for k, v in overrides.items() if k in accepted}
        }  # fmt: skip
    unused = sorted(set(overrides) - {k for values in settings.values() for k in values})
    if unused:
        raise ValueError(f"--hyperparams: no algorithm of {list(algorithms)} takes {unused}")
    return [
        TrainingJob(algorithm, env, seed, steps, str(out / env_folder_name(env) / (label or algorithm) / f"seed_{seed}"),
                    settings[algorithm], n_vessels, threads, label or "", dict(env_config or {}))
        for seed in seeds
        for algorithm in algorithms
    ]  # fmt: skip


def _constructor_arguments(algorithm: str) -> set[str]:
    import inspect

    from eadrl.algorithms import algorithm_class

    return set(inspect.signature(algorithm_class(algorithm).__init__).parameters) - {"self", "policy", "env"}


def check_algorithm_overrides(algorithm: str, overrides: Mapping[str, Any]) -> None:
    """:raises ValueError: keys of ``overrides`` (``--hyperparams``) that ``algorithm`` does not take"""
    unknown = sorted(set(overrides) - _constructor_arguments(algorithm) - set(PROTOCOL_SETTINGS))
    if unknown:
        raise ValueError(f"--hyperparams: {algorithm} takes no {unknown}")


def _exit_with_parent(poll_s: float = 2.0) -> None:
    """Pool initialiser: end this worker when the process that started it is gone (killed ``eadrl compare``), so
    no orphaned training keeps the CPUs busy and writes into the run folders."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def run_jobs(
    jobs: Sequence[TrainingJob],
    backend: str = "local",
    workers: int = 1,
    ray_address: str | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the jobs not yet done: ``workers`` local processes, or Ray tasks of one CPU each.

    :param ray_address: the Ray cluster to join (default: ``RAY_ADDRESS``, a running local Ray, else a new local
        one with ``workers`` CPUs); ignored when Ray is already initialised in this process
    :param on_done: called with each job's record as it finishes
    :return: the records of all jobs, finished earlier or now, in job order
    :raises JobsFailed: some jobs raised (after every other job has run)
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"--backend must be 'local' or 'ray', got {backend!r}")
    if workers < 1:
        raise ValueError(f"--workers must be positive, got {workers}")
    records: dict[int, dict[str, Any]] = {}
    pending = []
    for index, job in enumerate(jobs):
        if job.done_file.is_file():
            records[index] = json.loads(job.done_file.read_text())
        else:
            pending.append(index)

    def finished(index: int, record: dict[str, Any]) -> None:
        records[index] = record
        if on_done is not None:
            on_done(record)

    failures: list[str] = []
    if pending and backend == "local":
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_exit_with_parent) as pool:
            futures = {pool.submit(run_job, jobs[i]): i for i in pending}
            for future in as_completed(futures):
                try:
                    finished(futures[future], future.result())
                except Exception as error:
                    failures.append(f"{jobs[futures[future]].run_dir}: {type(error).__name__}: {error}")
    elif pending:
        import ray

        if not ray.is_initialized():
            joining = ray_address is not None or "RAY_ADDRESS" in os.environ  # a cluster has its own CPU count
            ray.init(address=ray_address, num_cpus=None if joining else workers, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(num_cpus=1)(run_job)
        refs = {remote.remote(jobs[i]): i for i in pending}
        waiting = list(refs)
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            try:
                finished(refs[ready[0]], ray.get(ready[0]))
            except Exception as error:
                failures.append(f"{jobs[refs[ready[0]]].run_dir}: {type(error).__name__}: {error}")
    if failures:
        raise JobsFailed(f"{len(failures)} of {len(jobs)} jobs failed (the others are kept):\n" + "\n".join(failures))
    return [records[i] for i in range(len(jobs))]


# ---------------------------------------------------------------------- summaries


def evaluation_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(steps, mean evaluation return) of one run folder's ``evaluations.csv``."""
    frame = pd.read_csv(run_dir / "evaluations.csv")
    curve = frame.groupby("step", sort=True)["return"].mean()
    return curve.index.to_numpy(dtype=np.float64), curve.to_numpy(dtype=np.float64)


def world_of(env: str) -> str | None:
    """``"sea"`` or ``"road"`` for the envs of the two worlds, None for others (e.g. Pendulum-v1)."""
    if env.startswith("eadrl/Sea") or env in PARALLEL_ENVS:
        return "sea"
    return "road" if env.startswith("eadrl/Road") else None


def baseline_score(
    env: str, n_vessels: int = 5, eval_episodes: int = 10, env_config: Mapping[str, Any] | None = None
) -> tuple[str, float] | None:
    """The best classical controller of the env's world on the protocol's evaluation episodes (the callback's seeds
    and return) under ``env_config``: (name, mean return); None outside the two worlds or where no controller can
    drive the env's settings (a controller that cannot is skipped with a warning)."""
    import warnings

    from eadrl.baselines.road import ControllerSettingsError
    from eadrl.evaluation.callback import evaluate_episodes
    from eadrl.evaluation.policy import CLASSICAL_POLICIES, make_policy
    from eadrl.evaluation.suites import VALIDATION_SEED_BASE

    world = world_of(env)
    if world is None:
        return None
    seeds = [VALIDATION_SEED_BASE + k for k in range(eval_episodes)]
    scores = {}
    for name in (name for name, (policy_world, _) in CLASSICAL_POLICIES.items() if policy_world == world):
        policy = make_policy(name)
        evaluation_env = make_evaluation_env(env, n_vessels, {**(env_config or {}), **policy.env_overrides})
        try:
            scores[name] = float(np.mean([row["return"] for row in evaluate_episodes(policy, evaluation_env, seeds)]))
        except ControllerSettingsError as error:
            warnings.warn(f"baseline {name} skipped: {error}", stacklevel=2)
        finally:
            evaluation_env.close()
    if not scores:
        return None
    best = max(scores, key=scores.__getitem__)
    return best, scores[best]


def summarise_comparison(env_dir: Path, baseline: tuple[str, float] | None = None) -> dict[str, Any]:
    """The stability metrics of every algorithm's finished runs in ``env_dir`` (``<out>/<env>/``), written to
    ``env_dir/stability.json``.

    The paper's own measure (std of training returns, mean over runs; NaN for a run with fewer than two episodes
    in the window) is taken over one window for every algorithm: from EADRL's median switch step (a quarter of the
    budget without EADRL) to the end.
    """
    from eadrl.evaluation.stability import stage_return_std, summarise_runs

    runs: dict[str, list[Path]] = {}
    for done in sorted(env_dir.glob("*/seed_*/done.json")):
        runs.setdefault(done.parent.parent.name, []).append(done.parent)
    if not runs:
        raise ValueError(f"{env_dir}: no finished runs (*/seed_*/done.json)")
    curves = {algorithm: [evaluation_curve(d) for d in dirs] for algorithm, dirs in runs.items()}
    summary = summarise_runs(curves, baseline=None if baseline is None else baseline[1])
    records = {a: [json.loads((d / "done.json").read_text()) for d in dirs] for a, dirs in runs.items()}
    steps = max(r["steps"] for rs in records.values() for r in rs)
    switches = [r["switch_step"] for r in records.get("EADRL", []) if r.get("switch_step") is not None]
    window = (float(np.median(switches)) if switches else steps / 4.0, float(steps) + 1.0)  # the last episode included
    for algorithm, dirs in runs.items():
        stds = []
        for d in dirs:
            episodes = pd.read_csv(d / "training_episodes.csv")
            ends, returns = episodes["step"].to_numpy(), episodes["return"].to_numpy()
            if ((ends >= window[0]) & (ends < window[1])).sum() >= 2:
                stds.append(stage_return_std(ends, returns, window=window))
        summary[algorithm]["paper_training_return_std"] = float(np.mean(stds)) if stds else math.nan
    result = {
        "env": json.loads((next(iter(runs.values()))[0] / "job.json").read_text())["env"],
        "paper_std_window_steps": list(window),
        "baseline": None if baseline is None else {"policy": baseline[0], "mean_return": baseline[1]},
        "algorithms": summary,
    }
    write_text_atomic(env_dir / "stability.json", json.dumps(result, indent=2, default=float) + "\n")
    return result


def stability_table(entry: Mapping[str, Any]) -> dict[str, Any]:
    """One algorithm's entry of ``stability.json`` as flat rows: metric label -> ``{"mean", "low", "high"}`` or a
    number or text, for tables."""
    rows: dict[str, Any] = {"runs": entry.get("n_runs")}
    rows.update({f"{name} (mean over runs)": value for name, value in (entry.get("per_run") or {}).items()})
    if "final_iqm" in entry:
        iqm = entry["final_iqm"]
        rows["final IQM"] = {"mean": iqm["point"], "low": iqm["low"], "high": iqm["high"]}
    for name in ("dispersion_across_runs", "dispersion_across_runs_final", "risk_across_runs", "paper_training_return_std"):
        if name in entry:
            rows[name] = entry[name]
    if "collapses" in entry:
        rows["collapses (total / runs with one)"] = (
            f"{entry['collapses']['total']} / {entry['collapses']['runs_with_collapse']}"
        )
    if "steps_to_baseline" in entry:
        reach = entry["steps_to_baseline"]
        rows["steps to baseline (median; runs reaching)"] = f"{reach['median']:.0f}; {reach['runs_reaching']}"
    return rows
