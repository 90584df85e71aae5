"""The comparison protocol: one set of shared settings for every algorithm, seeds, job records."""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import yaml
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import CallbackList

from eadrl.algorithms import ALGORITHMS
from eadrl.envs.road.simulation import SumoInstanceError
from eadrl.evaluation import compare
from eadrl.evaluation.callback import (
    DeploymentGateCallback,
    EvaluationCallback,
    EvaluationProcessError,
    SubprocessEvaluation,
    evaluate_episodes,
)
from eadrl.evaluation.compare import (
    SHARED_SETTINGS,
    build_model,
    compare_jobs,
    load_hyperparams,
    make_evaluation_env,
    make_training_env,
    parse_overrides,
    parse_seeds,
    stability_table,
)
from eadrl.evaluation.policy import make_policy

ENVS = [env for env in yaml.safe_load((compare.HYPERPARAMS_DIR / "common.yml").read_text()) if env != "default"]


@pytest.mark.parametrize("env", ENVS)
def test_every_algorithm_gets_the_same_shared_settings(env: str) -> None:
    listed = [a for a in ALGORITHMS if env in yaml.safe_load(compare.hyperparams_file(a).read_text())]
    assert len(listed) >= 4
    settings = {algorithm: load_hyperparams(algorithm, env) for algorithm in listed}
    for name in SHARED_SETTINGS:
        assert len({repr(values.get(name)) for values in settings.values()}) == 1, name


def test_an_algorithm_file_may_not_change_a_shared_setting(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "common.yml").write_text("Pendulum-v1: {batch_size: 128}\n")
    (tmp_path / "td3.yml").write_text("Pendulum-v1: {batch_size: 256}\n")
    monkeypatch.setattr(compare, "HYPERPARAMS_DIR", tmp_path)
    with pytest.raises(ValueError, match=r"td3.yml: Pendulum-v1: \['batch_size'\] are shared settings"):
        load_hyperparams("TD3", "Pendulum-v1")
    with pytest.raises(ValueError, match="unknown algorithm 'PPO'"):
        load_hyperparams("PPO", "Pendulum-v1")
    with pytest.raises(FileNotFoundError, match=r"eadrl\.yml"):
        load_hyperparams("EADRL", "Pendulum-v1")


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
def test_every_algorithm_of_the_table_trains_under_the_protocol(algorithm: str) -> None:
    env_id = "eadrl/SeaEncounter-v0" if algorithm == "D2RL-style" else "Pendulum-v1"  # D2RL needs a navigation env
    env = gym.make(env_id)
    settings = {**load_hyperparams(algorithm, env_id), "learning_starts": 50, "policy_kwargs": {"net_arch": [8]}}
    if algorithm == "EADRL":
        settings.update(min_function_learning_steps=50, max_function_learning_steps=100)
    model = build_model(algorithm, env, settings, seed=0)
    model.learn(150)
    assert model.num_timesteps == 150
    rows = evaluate_episodes(model, gym.make(env_id), [2_000_000, 2_000_001])
    assert [r["seed"] for r in rows] == [2_000_000, 2_000_001] and all(r["length_steps"] > 10 for r in rows)
    assert rows == evaluate_episodes(model, gym.make(env_id), [2_000_000, 2_000_001])  # deterministic


def test_a_classical_policy_is_evaluated_like_a_model_on_a_navigation_env() -> None:
    env = gym.make("eadrl/SeaEncounter-v0")
    rows = evaluate_episodes(make_policy("los"), env, [2_000_000])
    assert rows[0]["success"] in (0.0, 1.0) and rows[0]["length_steps"] > 10
    with pytest.raises(ValueError, match="eval_every must be positive"):
        EvaluationCallback(lambda: env, [1], 0, Path("x.csv"))


def test_seeds_and_overrides_parse_or_fail_clearly() -> None:
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds(["5", "1,2", "2-3"]) == [1, 2, 3, 5]
    for bad, message in [("a", "expected N, N-M"), ("3-1", "runs backwards"), ("999999-1000000", "below 1,000,000")]:
        with pytest.raises(ValueError, match=message):
            parse_seeds(bad)
    assert parse_overrides(["learning_starts=10", "policy_kwargs={net_arch: [8]}"]) == {
        "learning_starts": 10, "policy_kwargs": {"net_arch": [8]},
    }  # fmt: skip
    with pytest.raises(ValueError, match="expected KEY=VALUE"):
        parse_overrides(["learning_starts"])


def test_overrides_reach_only_the_algorithms_that_take_them(tmp_path: Path) -> None:
    jobs = compare_jobs(["EADRL", "TD3"], "Pendulum-v1", [0, 1], 100, tmp_path, overrides={"max_function_learning_steps": 7})
    assert [(j.algorithm, j.seed) for j in jobs] == [("EADRL", 0), ("TD3", 0), ("EADRL", 1), ("TD3", 1)]
    assert jobs[0].hyperparams["max_function_learning_steps"] == 7 and "max_function_learning_steps" not in jobs[1].hyperparams
    assert jobs[3].run_dir == str(tmp_path / "Pendulum-v1" / "TD3" / "seed_1")


def test_episode_callbacks_refuse_a_bad_interval_or_no_seeds(tmp_path: Path) -> None:
    make = functools.partial(make_evaluation_env, "Pendulum-v1")
    with pytest.raises(ValueError, match=r"eval_every must be positive and seeds non-empty, got 0 and \[2000000\]"):
        EvaluationCallback(make, [2_000_000], 0, tmp_path / "e.csv")
    with pytest.raises(ValueError, match=r"every must be positive and seeds non-empty, got 100 and \[\]"):
        DeploymentGateCallback(make, [], 100)


def test_a_validation_gate_is_judged_on_its_own_episodes_in_a_compare_job(tmp_path: Path) -> None:
    overrides = {
        "min_function_learning_steps": 50, "max_function_learning_steps": 100, "deployment_gate_episodes": 1,
        "deployment_gate_validation": True,
        "eval_every": 100, "eval_episodes": 1, "learning_starts": 50, "policy_kwargs": {"net_arch": [8]},
    }  # fmt: skip
    [job] = compare_jobs(["EADRL"], "Pendulum-v1", [0], 800, tmp_path, overrides=overrides)  # logs after 4 episodes
    compare.run_job(job)
    progress = pd.read_csv(Path(job.run_dir) / "progress.csv")
    judged = progress["gate/open"].dropna()
    assert len(judged) >= 1 and set(judged) <= {0, 1}
    assert progress["gate/stage_one_return"].dropna().size == judged.size


def test_stability_rows_flatten_a_summary() -> None:
    entry = {
        "n_runs": 3,
        "per_run": {"final": {"mean": 1.0, "low": 0.5, "high": 1.5}},
        "final_iqm": {"point": 2.0, "low": 1.0, "high": 3.0},
        "paper_training_return_std": float(np.float64(4.0)),
        "collapses": {"total": 2, "runs_with_collapse": 1},
        "steps_to_baseline": {"median": 1500.0, "runs_reaching": 2},
    }
    rows = stability_table(entry)
    assert rows["final IQM"] == {"mean": 2.0, "low": 1.0, "high": 3.0}
    assert rows["collapses (total / runs with one)"] == "2 / 1"
    assert rows["steps to baseline (median; runs reaching)"] == "1500; 2"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="reads process liveness from /proc (Linux)")
def test_local_workers_end_when_compare_is_killed(tmp_path: Path) -> None:
    # A parent that starts a pool worker on a long task and dies: the worker must not train on as an orphan.
    pid_file = tmp_path / "worker.pid"
    parent = f"""
import multiprocessing, os, pathlib, time
from concurrent.futures import ProcessPoolExecutor
from eadrl.evaluation.compare import _exit_with_parent

def task(path):
    pathlib.Path(path).write_text(str(os.getpid()))
    time.sleep(120)

if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_exit_with_parent)
    pool.submit(task, {str(pid_file)!r})
    while not pathlib.Path({str(pid_file)!r}).exists():
        time.sleep(0.1)
    os._exit(0)
"""
    script = tmp_path / "parent.py"
    script.write_text(parent)
    subprocess.run([sys.executable, str(script)], check=True, timeout=60)
    worker = int(pid_file.read_text())
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline and Path(f"/proc/{worker}").exists():
        time.sleep(0.2)
    assert not Path(f"/proc/{worker}").exists(), "the pool worker outlived its parent"


def test_a_labelled_variant_gets_its_own_run_folders_and_env_config(tmp_path: Path) -> None:
    config = {"action_mode": "lane", "decision_interval_s": 0.2}
    [job] = compare_jobs(
        ["EADRL"], "eadrl/RoadAdverse-v0", [3], 100, tmp_path, overrides={"classic_mix_fraction": 0.0},
        label="EADRL-no-classic-share", env_config=config,
    )  # fmt: skip
    assert job.run_dir == str(tmp_path / "eadrl-RoadAdverse-v0" / "EADRL-no-classic-share" / "seed_3")
    assert job.name == "EADRL-no-classic-share" and job.algorithm == "EADRL"
    assert job.hyperparams["classic_mix_fraction"] == 0.0 and job.env_config == config
    with pytest.raises(ValueError, match="--label names one variant: give one algorithm"):
        compare_jobs(["EADRL", "TD3"], "Pendulum-v1", [0], 100, tmp_path, label="x")
    with pytest.raises(ValueError, match="--label must be a folder name"):
        compare_jobs(["TD3"], "Pendulum-v1", [0], 100, tmp_path, label="../up")


def test_an_evaluation_in_a_child_process_logs_the_rows_of_one_in_process(tmp_path: Path) -> None:
    # Two callbacks on one training run, one evaluating in-process and one in a child: the same CSV rows.
    model = TD3("MlpPolicy", gym.make("Pendulum-v1"), learning_starts=40, policy_kwargs={"net_arch": [16, 16]}, seed=0)
    make = functools.partial(make_evaluation_env, "Pendulum-v1")
    seeds = [2_000_000, 2_000_001]
    here = EvaluationCallback(make, seeds, 50, tmp_path / "here.csv")
    child = EvaluationCallback(make, seeds, 50, tmp_path / "child.csv", in_subprocess=True)
    model.learn(100, callback=CallbackList([here, child]))
    rows = (tmp_path / "child.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * len(seeds)  # the header, evaluations at steps 0, 50 and 100
    assert rows == (tmp_path / "here.csv").read_text().splitlines()
    assert child.subprocess is None  # closed at the training's end


def test_a_road_env_evaluates_on_libsumo_in_a_child_while_the_parent_holds_libsumo() -> None:
    config = {"duration_s": 2.0}  # 20 steps of 0.1 s
    train_env = make_training_env("eadrl/RoadHighway-v0", config=config)
    evaluation = SubprocessEvaluation(functools.partial(make_evaluation_env, "eadrl/RoadHighway-v0", 5, config))
    try:
        train_env.reset(seed=0)  # the parent's libsumo simulation
        model = TD3("MlpPolicy", train_env, policy_kwargs={"net_arch": [8]}, seed=0)
        second = make_evaluation_env("eadrl/RoadHighway-v0", 5, config)
        with pytest.raises(SumoInstanceError, match="already open in this process"):
            evaluate_episodes(model, second, [2_000_000])  # what the child process is for
        second.close()
        [row] = evaluation.evaluate(model, [2_000_000])
        assert row["seed"] == 2_000_000 and 0 < row["length_steps"] <= 20 and row["collision"] in (0.0, 1.0)
        train_env.step(train_env.action_space.sample())  # the parent's simulation is untouched
    finally:
        evaluation.close()
        train_env.close()


def test_a_failing_or_dead_evaluation_child_raises_in_the_parent() -> None:
    model = TD3("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [8]}, seed=0)
    with SubprocessEvaluation(functools.partial(make_evaluation_env, "eadrl/NoSuchEnv-v0")) as evaluation:
        with pytest.raises(EvaluationProcessError, match=r"(?s)raised:\nTraceback.*ValueError: --env: unknown env 'eadrl/No"):
            evaluation.evaluate(model, [2_000_000])
    make = functools.partial(make_evaluation_env, "Pendulum-v1")
    evaluation = SubprocessEvaluation(make)
    try:
        with pytest.raises(EvaluationProcessError, match=r"(?s)raised:\nTraceback.*Seed must be"):
            evaluation.evaluate(model, [-1])
        assert evaluation.evaluate(model, [2_000_000]) == evaluate_episodes(model, make(), [2_000_000])  # goes on
        assert evaluation.pid is not None
        os.kill(evaluation.pid, signal.SIGKILL)
        with pytest.raises(EvaluationProcessError, match=r"died \(exit code -9\) without an answer"):
            evaluation.evaluate(model, [2_000_000])
    finally:
        evaluation.close()
    with pytest.raises(EvaluationProcessError, match="was closed"):
        evaluation.evaluate(model, [2_000_000])


def test_the_road_baseline_skips_a_controller_that_cannot_drive_the_lane_mode() -> None:
    """IDM + MOBIL needs continuous actions; in the lane mode of the road study it is skipped with a warning (the
    comparison used to stop there) and SUMO's own driver is the baseline."""
    config = {"action_mode": "lane", "decision_interval_s": 0.2}
    with pytest.warns(UserWarning, match="baseline idm-mobil skipped: IdmMobil drives the bicycle"):
        best = compare.baseline_score("eadrl/RoadHighway-v0", eval_episodes=1, env_config=config)
    assert best is not None and best[0] != "idm-mobil" and np.isfinite(best[1])
