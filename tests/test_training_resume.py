"""Training that survives (issue 12): checkpoints, SIGINT/SIGTERM and ``eadrl train --resume`` (:mod:`eadrl.training`).

What a resumed run reproduces: the learner's whole state (networks, optimisers, replay buffer or classic pool, step
count, EADRL's stage and switch window, the RNG states of python, numpy, torch, the action space and the env), so
with one thread on CPU it is bit for bit the uninterrupted run when the interruption falls on an episode end of an
env whose reset draws nothing (:func:`test_a_run_resumed_at_an_episode_end_is_the_uninterrupted_run`). The env's
state inside the episode in progress is not saved (SB3 resets the env of a loaded model): interrupted within an
episode (the Pendulum runs here), the resumed run starts a new episode there, so its transitions, and from them its
parameters, differ from the uninterrupted run's from that step on, while its step count and stage do not.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from eadrl import training
from eadrl.algorithms import EADRL, algorithm_class
from eadrl.algorithms.common.model_files import load_model
from eadrl.cli import main
from eadrl.data_paths import PROJECT_ROOT
from eadrl.evaluation.compare import build_model
from tests.algorithms.envs import ManoeuvringEnv

#: the tiny CLI run: EADRL on Pendulum-v1 (200-step episodes), the switch at the cap, 0.25 x 400 = step 100
TRAIN = ["train", "--env", "Pendulum-v1", "--steps", "400", "--learning-starts", "50", "--net-arch", "8", "--quiet"]
#: the in-process runs' settings (a small buffer: quick checkpoints)
SETTINGS = {"learning_starts": 20, "batch_size": 32, "buffer_size": 1_000, "policy_kwargs": {"net_arch": [8]}}


class FixedStartEnv(ManoeuvringEnv):
    """:class:`ManoeuvringEnv` (20-step episodes, drift drawn from ``np_random``) starting every episode at 0: its
    reset draws nothing, so a new episode at the resume is the one the uninterrupted run starts there."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        gym.Env.reset(self, seed=seed)
        self._state = np.zeros(3, dtype=np.float32)
        self._t = 0
        return self._state.copy(), {}


class StopAt(BaseCallback):
    """Ask ``stop`` to stop (as SIGINT does) during step ``step``, or send ``signum`` to this process then."""

    def __init__(self, step: int, stop: training.StopSignals | None = None, signum: int | None = None) -> None:
        super().__init__()
        self.step, self.stop, self.signum = step, stop, signum

    def _on_step(self) -> bool:
        if self.num_timesteps == self.step:
            if self.stop is not None:
                self.stop.request(signal.SIGINT)
            else:
                assert self.signum is not None
                os.kill(os.getpid(), self.signum)
        return True


def _parameters(model: Any) -> dict[str, torch.Tensor]:
    return {name: value.clone() for name, value in model.policy.state_dict().items()}


def _manifest(run: Path) -> dict[str, Any]:
    return json.loads((run / "checkpoint" / "manifest.json").read_text())


@pytest.fixture(scope="module")
def interrupted_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """``eadrl train`` in a subprocess, sent SIGINT once its first checkpoint (step 50) is written: (run, stderr)."""
    run = tmp_path_factory.mktemp("interrupted") / "run"
    command = [sys.executable, "-m", "eadrl.cli", *TRAIN, "--checkpoint-every", "50", "--out", str(run)]
    process = subprocess.Popen(command, cwd=PROJECT_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (run / "checkpoint" / "manifest.json").is_file():
        assert process.poll() is None and time.monotonic() < deadline, "no checkpoint before the run ended"
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    return run, err


def _copy(run: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(run, tmp_path / "run"))


def test_sigint_saves_a_whole_checkpoint_and_exits_130(interrupted_run: tuple[Path, str]) -> None:
    run, err = interrupted_run
    manifest = _manifest(run)
    step = manifest["num_timesteps"]
    assert 50 <= step < 400 and manifest["total_timesteps"] == 400 and manifest["algorithm"] == "EADRL"
    assert f"eadrl train: stopped by SIGINT: checkpoint at step {step} in {run / 'checkpoint'}" in err
    assert f"continue with: eadrl train --resume {run}" in err
    names = sorted(path.name for path in (run / "checkpoint").iterdir())
    assert names == sorted(["manifest.json", f"model_{step}.zip", f"replay_buffer_{step}.pkl", f"rng_{step}.json"])
    assert not (run / "model.zip").exists()  # written only by a finished run
    checkpoint = training.read_checkpoint(run / "checkpoint")  # every file matches its SHA-256
    assert checkpoint.num_timesteps == step and checkpoint.stage == (1 if step < 100 else 2)


def test_a_resumed_cli_run_reaches_the_uninterrupted_runs_steps_and_stage(
    interrupted_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Interrupted within its first episode, the resumed run's parameters differ from the uninterrupted run's (see
    the module docstring); its step count and switch (the cap, step 100) are the same."""
    run = _copy(interrupted_run[0], tmp_path)
    step = _manifest(run)["num_timesteps"]
    assert main(["train", "--resume", str(run), "--quiet", "--checkpoint-every", "1000"]) == 0
    out = capsys.readouterr().out
    stage = "EADRL stage 1" if step < 100 else "EADRL stage 2 since step 100"
    assert f"resuming {run} from step {step} of 400, {stage}" in out and f"saved {run / 'model.zip'} after 400 steps" in out
    assert main([*TRAIN, "--out", str(tmp_path / "whole")]) == 0
    resumed, whole = (load_model(path / "model.zip", EADRL) for path in (run, tmp_path / "whole"))
    assert resumed.num_timesteps == whole.num_timesteps == 400
    assert (resumed.switch_step, resumed.switch_reason) == (whole.switch_step, whole.switch_reason) == (100, "max_steps")
    assert _manifest(run)["num_timesteps"] == 400  # the last checkpoint is the finished run's
    assert (run / "command.txt").read_text().splitlines()[-1] == f"eadrl train --resume {run} --quiet --checkpoint-every 1000"
    capsys.readouterr()
    assert main(["train", "--resume", str(run)]) == 2
    err = capsys.readouterr().err
    assert err == f"eadrl train: {run} is a finished run (400 of 400 steps, model {run / 'model.zip'}): nothing to resume\n"


def test_resuming_without_the_replay_buffer_warns_that_the_classic_pool_starts_empty(
    interrupted_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(interrupted_run[0], tmp_path)
    buffer = run / "checkpoint" / f"replay_buffer_{_manifest(run)['num_timesteps']}.pkl"
    buffer.unlink()
    assert main(["train", "--resume", str(run), "--quiet", "--checkpoint-every", "0"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert warnings == [
        f"eadrl train: warning: {buffer} is missing: resuming with an empty replay buffer (EADRL: the classic pool "
        "starts empty, without the classic behaviours seen so far)"
    ]
    assert load_model(run / "model.zip", EADRL).num_timesteps == 400


def _damage_model(run: Path) -> str:
    model = run / "checkpoint" / f"model_{_manifest(run)['num_timesteps']}.zip"
    data = bytearray(model.read_bytes())
    data[len(data) // 2] ^= 0xFF
    model.write_bytes(bytes(data))
    return f"damaged checkpoint ({model.name} differs from its SHA-256 in manifest.json: changed after the save)"


def _damage_manifest(run: Path) -> str:
    (run / "checkpoint" / "manifest.json").write_text('{"format": "eadrl-checkpoint/1", "num_timesteps": ')
    return "damaged checkpoint (manifest.json unreadable: JSONDecodeError"


def _remove_checkpoint(run: Path) -> str:
    shutil.rmtree(run / "checkpoint")
    return "no checkpoint to resume from"


@pytest.mark.parametrize(
    ("damage", "option"),
    [(_damage_model, []), (_damage_manifest, []), (_remove_checkpoint, []), (None, ["--seed", "7", "--net-arch", "8", "8"])],
    ids=["damaged-model", "damaged-manifest", "no-checkpoint", "conflicting-options"],
)
def test_a_run_that_cannot_be_resumed_is_one_error_line(
    interrupted_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: Any, option: list[str]
) -> None:
    run = _copy(interrupted_run[0], tmp_path)
    expected = (
        damage(run) if damage is not None else "conflicting: --net-arch [8, 8] (the run's: [8]); --seed 7 (the run's: 0)"
    )
    before = sorted((path.name, path.stat().st_mtime_ns) for path in run.rglob("*"))
    assert main(["train", "--resume", str(run), *option]) == 2
    err = capsys.readouterr().err
    assert err.startswith("eadrl train: ") and err.count("\n") == 1 and expected in err
    assert sorted((path.name, path.stat().st_mtime_ns) for path in run.rglob("*")) == before


def test_resume_refuses_a_folder_that_is_no_run_and_train_refuses_to_start_over_a_checkpoint(
    interrupted_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["train", "--resume", str(tmp_path)]) == 2
    assert (
        capsys.readouterr().err
        == f"eadrl train: --resume: {tmp_path} is not a run folder of eadrl train (no {tmp_path / 'args.json'})\n"
    )
    run = interrupted_run[0]
    assert main([*TRAIN, "--out", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already holds a run with a checkpoint" in err and f"--resume {run}" in err


@pytest.mark.parametrize("algorithm", ["EADRL", "TD3"])
@pytest.mark.parametrize("stop_step", [20, 40], ids=["before-the-switch", "after-the-switch"])
def test_a_run_resumed_at_an_episode_end_is_the_uninterrupted_run(tmp_path: Path, algorithm: str, stop_step: int) -> None:
    """Interrupted at an episode end (FixedStartEnv: 20-step episodes, a reset that draws nothing) and resumed from
    its checkpoint, the run equals the uninterrupted one bit for bit: parameters, pool, step count, stage (EADRL
    switches at the cap, step 30 of 120, before or after the interruption). The uninterrupted run takes no
    checkpoint and the interrupted one takes them every 15 steps: checkpoints change nothing."""
    whole = build_model(algorithm, Monitor(FixedStartEnv()), SETTINGS, seed=3)
    assert training.train(whole, 120, tmp_path / "whole", checkpoint_every=0) == training.TrainingResult(None, None)
    stop = training.StopSignals()
    cut = build_model(algorithm, Monitor(FixedStartEnv()), SETTINGS, seed=3)
    result = training.train(cut, 120, tmp_path / "cut", checkpoint_every=15, callback=StopAt(stop_step, stop), stop=stop)
    assert result.signal == signal.SIGINT and result.checkpoint is not None and result.checkpoint.num_timesteps == stop_step
    checkpoint = training.read_checkpoint(tmp_path / "cut")
    assert checkpoint == result.checkpoint
    resumed = training.load_checkpoint(checkpoint, algorithm_class(algorithm), Monitor(FixedStartEnv()))
    assert resumed.num_timesteps == stop_step and resumed.replay_buffer.pos == stop_step
    final = training.train(resumed, 120, tmp_path / "cut", checkpoint_every=15)
    assert final.signal is None and final.checkpoint is not None and final.checkpoint.finished
    assert resumed.num_timesteps == whole.num_timesteps == 120 and resumed._n_updates == whole._n_updates
    assert (
        getattr(resumed, "switch_step", None) == getattr(whole, "switch_step", None) == (30 if algorithm == "EADRL" else None)
    )
    expected, actual = _parameters(whole), _parameters(resumed)
    assert all(torch.equal(expected[name], actual[name]) for name in expected)
    assert np.array_equal(whole.replay_buffer.observations, resumed.replay_buffer.observations)
    assert np.array_equal(whole.replay_buffer.actions, resumed.replay_buffer.actions)


def test_sigterm_stops_after_the_step_with_a_checkpoint_and_the_handlers_are_put_back(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    model = build_model("EADRL", Monitor(FixedStartEnv()), SETTINGS, seed=0)
    result = training.train(model, 200, tmp_path, checkpoint_every=0, callback=StopAt(45, signum=signal.SIGTERM))
    assert result.signal == signal.SIGTERM and result.checkpoint is not None and result.checkpoint.num_timesteps == 45
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
    assert training.read_checkpoint(tmp_path).num_timesteps == 45


def test_a_checkpoint_cut_short_leaves_the_previous_one_whole(tmp_path: Path) -> None:
    model = build_model("TD3", Monitor(FixedStartEnv()), SETTINGS, seed=0)
    model.learn(40)
    first = training.save_checkpoint(model, tmp_path, 100)
    (tmp_path / "model_60.zip").write_bytes(b"PK\x03\x04 half")  # a later save killed before its manifest
    (tmp_path / ".replay_buffer_60.123.abcd.tmp.pkl").write_bytes(b"half")
    assert training.read_checkpoint(tmp_path) == first
    model.learn(20, reset_num_timesteps=False)
    second = training.save_checkpoint(model, tmp_path, 100)
    assert second.num_timesteps == 60 and training.read_checkpoint(tmp_path) == second
    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "manifest.json",
        "model_60.zip",
        "replay_buffer_60.pkl",
        "rng_60.json",
    ]


def test_vecnormalize_statistics_come_back(tmp_path: Path) -> None:
    """Exact up to the resume: VecNormalize's reset at the resume updates its statistics once more than the
    uninterrupted run's auto-reset does, so a resumed VecNormalize run is not bit for bit the uninterrupted one."""
    env = VecNormalize(DummyVecEnv([lambda: Monitor(FixedStartEnv())]))
    model = build_model("TD3", env, SETTINGS, seed=0)
    model.learn(50)
    checkpoint = training.save_checkpoint(model, tmp_path, 100)
    assert checkpoint.path("vecnormalize") is not None
    resumed = training.load_checkpoint(checkpoint, algorithm_class("TD3"), Monitor(FixedStartEnv()))
    loaded = resumed.get_vec_normalize_env()
    assert loaded is not None and loaded.obs_rms.count == env.obs_rms.count
    assert np.array_equal(loaded.obs_rms.mean, env.obs_rms.mean) and np.array_equal(loaded.obs_rms.var, env.obs_rms.var)
