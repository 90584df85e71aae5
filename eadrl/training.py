"""Training that survives interruption: checkpoints every N env steps and on SIGINT/SIGTERM, and resuming from them.

A checkpoint is the folder ``RUN_DIR/checkpoint/`` (:data:`CHECKPOINT_FOLDER`):

* ``model_<step>.zip``: the model (:func:`~eadrl.algorithms.common.model_files.save_model`), with the step count,
  the optimisers, the last observations, the action noise and EADRL's stage (``switch_step``, ``switch_reason``,
  the switch window, the classifier);
* ``replay_buffer_<step>.pkl``: the replay buffer, SB3's ``save_replay_buffer`` (for EADRL the classic-behaviour
  pool, :class:`~eadrl.algorithms.common.classic_buffer.ClassicBehaviourReplayBuffer`);
* ``vecnormalize_<step>.pkl``: VecNormalize's statistics, when the model's env has a VecNormalize;
* ``rng_<step>.json``: the RNG states: python's ``random``, numpy's global RNG (the action noise's and the
  buffers' draws), torch's (CPU and CUDA), the model's action space (the draws before ``learning_starts``) and the
  env's ``np_random`` where the VecEnv reaches it (``get_attr("np_random")``);
* ``manifest.json``, written last: the step count, the run's total, the stage and each file's name and SHA-256.

Every file is written atomically (:mod:`eadrl.io`) and named by its step, and the manifest is replaced only once
the new files are whole, so a checkpoint cut short (SIGKILL, power loss) leaves the previous one readable; files
no manifest names are removed after the next one is written.

Checkpoints are taken at the start of a rollout (:class:`CheckpointCallback`), after the previous step's
transition is stored and its gradient steps are done, so the saved state is that of a whole step. A SIGINT or
SIGTERM (:class:`StopSignals`) lets the current step finish, then saves and stops; a second one acts at once.

Resuming (:func:`resume_point`, :func:`load_checkpoint`) restores all of that; the env starts a new episode,
because its state inside the episode in progress is not saved (SB3 resets the env of a loaded model). So a
resumed run is reproducible, and equals the uninterrupted run exactly when the interruption falls on an episode
end of an env whose reset draws nothing from ``np_random``; otherwise the two differ from the interruption on.
An env whose ``np_random`` is not reachable (e.g. the parallel envs) is reseeded from (seed, step) at the resume.
Also past exactness: VecNormalize updates its statistics once more at that reset, and SB3's ``learn`` resets a
stateful action noise (Ornstein-Uhlenbeck; the CLI's Gaussian noise has none) at every call.
"""

from __future__ import annotations

import base64
import json
import os
import random
import signal
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, TypeVar

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.algorithms.common.model_files import load_model, save_model, sha256_of
from eadrl.io import atomic_write, write_text_atomic

Algorithm = TypeVar("Algorithm", bound=OffPolicyAlgorithm)

#: the checkpoint's folder in a run folder
CHECKPOINT_FOLDER = "checkpoint"
#: the checkpoint's manifest, written last
MANIFEST_NAME = "manifest.json"
#: the manifest's ``format``
MANIFEST_FORMAT = "eadrl-checkpoint/1"
#: ``eadrl train --checkpoint-every``'s default [env steps]
DEFAULT_CHECKPOINT_EVERY = 10_000
#: the signals that stop a training after a checkpoint
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)
#: a checkpoint's files: role -> (file name prefix, suffix)
_FILES = {
    "model": ("model", ".zip"),
    "replay_buffer": ("replay_buffer", ".pkl"),
    "vecnormalize": ("vecnormalize", ".pkl"),
    "rng": ("rng", ".json"),
}


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed from: missing, damaged or of a finished run (one-line message)."""


@dataclass(frozen=True)
class Checkpoint:
    """A whole checkpoint, as its manifest describes it."""

    folder: Path
    #: env steps done (with several vessels: vessel-steps)
    num_timesteps: int
    #: the run's total [env steps]
    total_timesteps: int
    #: role (``model``, ``replay_buffer``, ``rng``, ``vecnormalize``) -> (file name, SHA-256)
    files: dict[str, tuple[str, str]]
    #: EADRL's stage (1 or 2) and switch; None for the other algorithms
    stage: int | None = None
    switch_step: int | None = None

    @property
    def finished(self) -> bool:
        """Whether the run had done all its steps."""
        return self.num_timesteps >= self.total_timesteps

    def path(self, role: str) -> Path | None:
        """The file of ``role``, None when the checkpoint has none."""
        return self.folder / self.files[role][0] if role in self.files else None


# ---------------------------------------------------------------------- RNG states


def _jsonable(value: Any) -> Any:
    """A bit generator's state (nested dicts of ints and arrays) as JSON values."""
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    return value.tolist() if isinstance(value, np.ndarray) else value


def _bytes_text(tensor: torch.Tensor) -> str:
    return base64.b64encode(tensor.numpy().tobytes()).decode("ascii")


def _text_bytes(text: str) -> torch.Tensor:
    return torch.frombuffer(bytearray(base64.b64decode(text)), dtype=torch.uint8)


def _env_generators(env: VecEnv) -> list[np.random.Generator] | None:
    """The sub-envs' ``np_random`` generators, None when the VecEnv does not reach them."""
    try:
        generators = env.get_attr("np_random")
    except AttributeError:
        return None
    return generators if all(isinstance(g, np.random.Generator) for g in generators) else None


def rng_state(model: BaseAlgorithm) -> dict[str, Any]:
    """The RNG states a training draws from (see the module docstring), as JSON values."""
    python_version, python_state, python_gauss = random.getstate()
    assert model.env is not None
    generators = _env_generators(model.env)
    return {
        "python": [python_version, list(python_state), python_gauss],
        "numpy": _jsonable(np.random.get_state(legacy=False)),
        "torch": _bytes_text(torch.get_rng_state()),
        "torch_cuda": [_bytes_text(s) for s in torch.cuda.get_rng_state_all()] if torch.cuda.is_available() else None,
        "action_space": _jsonable(model.action_space.np_random.bit_generator.state),
        "env": None if generators is None else [_jsonable(g.bit_generator.state) for g in generators],
    }


def _generator(state: dict[str, Any]) -> np.random.Generator:
    generator = np.random.Generator(getattr(np.random, state["bit_generator"])())
    generator.bit_generator.state = state
    return generator


def restore_rng_state(model: BaseAlgorithm, state: dict[str, Any]) -> None:
    """Put back the RNG states of :func:`rng_state` (after the model and its env are loaded).

    An env whose generators are not reachable, or not as many as saved, is reseeded from (seed, step) at its next
    reset instead, so that the resumed run is reproducible.
    """
    python_version, python_state, python_gauss = state["python"]
    random.setstate((python_version, tuple(python_state), python_gauss))
    np.random.set_state(state["numpy"])
    torch.set_rng_state(_text_bytes(state["torch"]))
    cuda = state.get("torch_cuda")
    if cuda and torch.cuda.is_available() and len(cuda) == torch.cuda.device_count():
        torch.cuda.set_rng_state_all([_text_bytes(s) for s in cuda])
    model.action_space.np_random.bit_generator.state = state["action_space"]
    env = model.env
    assert env is not None
    saved = state.get("env")
    if saved is not None and _env_generators(env) is not None and len(saved) == env.num_envs:
        for index, generator_state in enumerate(saved):
            env.set_attr("np_random", _generator(generator_state), indices=index)
    else:
        seed = np.random.SeedSequence([model.seed or 0, model.num_timesteps]).generate_state(1)[0]
        env.seed(int(seed))


# ---------------------------------------------------------------------- saving and reading


def save_checkpoint(model: BaseAlgorithm, folder: str | Path, total_timesteps: int) -> Checkpoint:
    """Save ``model``'s whole training state in ``folder`` (see the module docstring); the manifest last.

    :param total_timesteps: the run's total [env steps], kept in the manifest
    """
    if not isinstance(model, OffPolicyAlgorithm):
        raise TypeError(f"checkpoints hold an off-policy algorithm's replay buffer, got {type(model).__name__}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    step = int(model.num_timesteps)
    paths = {role: folder / f"{prefix}_{step}{suffix}" for role, (prefix, suffix) in _FILES.items()}
    save_model(model, paths["model"])
    with atomic_write(paths["replay_buffer"]) as temporary:
        model.save_replay_buffer(temporary)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is None:
        del paths["vecnormalize"]
    else:
        with atomic_write(paths["vecnormalize"]) as temporary:
            vec_normalize.save(str(temporary))
    write_text_atomic(paths["rng"], json.dumps(rng_state(model)) + "\n")
    stage, switch_step = getattr(model, "stage", None), getattr(model, "switch_step", None)
    files = {role: (path.name, sha256_of(path)) for role, path in paths.items()}
    manifest = {
        "format": MANIFEST_FORMAT,
        "algorithm": type(model).__name__,
        "num_timesteps": step,
        "total_timesteps": int(total_timesteps),
        "stage": stage,
        "switch_step": switch_step,
        "switch_reason": getattr(model, "switch_reason", None),
        "files": {role: {"name": name, "sha256": digest} for role, (name, digest) in files.items()},
    }
    write_text_atomic(folder / MANIFEST_NAME, json.dumps(manifest, indent=2) + "\n")
    kept = {MANIFEST_NAME, *(path.name for path in paths.values())}
    for stale in folder.iterdir():  # the previous checkpoint's files, and temporary files of a save cut short
        if stale.name not in kept and stale.is_file():
            stale.unlink()
    return Checkpoint(folder, step, int(total_timesteps), files, stage, switch_step)


def read_checkpoint(folder: str | Path) -> Checkpoint:
    """The checkpoint in ``folder``, each file checked against its SHA-256 in the manifest (a missing replay buffer
    is allowed: :func:`load_checkpoint` warns).

    :raises CheckpointError: no manifest, or a manifest or file damaged
    """
    folder = Path(folder)
    manifest_path = folder / MANIFEST_NAME
    if not manifest_path.is_file():
        raise CheckpointError(f"no checkpoint in {folder} ({MANIFEST_NAME} missing)")
    damaged = f"{folder}: damaged checkpoint"
    try:
        manifest = json.loads(manifest_path.read_text())
        if manifest.get("format") != MANIFEST_FORMAT:
            raise CheckpointError(f"{damaged} ({MANIFEST_NAME} is not an {MANIFEST_FORMAT} manifest)")
        files = {role: (str(entry["name"]), str(entry["sha256"])) for role, entry in manifest["files"].items()}
        step, total = int(manifest["num_timesteps"]), int(manifest["total_timesteps"])
    except (ValueError, KeyError, TypeError, AttributeError) as error:
        if isinstance(error, CheckpointError):
            raise
        raise CheckpointError(f"{damaged} ({MANIFEST_NAME} unreadable: {type(error).__name__}: {error})") from None
    for role in ("model", "rng"):
        if role not in files:
            raise CheckpointError(f"{damaged} ({MANIFEST_NAME} names no {role} file)")
    for role, (name, digest) in files.items():
        path = folder / name
        if not path.is_file():
            if role == "replay_buffer":
                continue
            raise CheckpointError(f"{damaged} ({name} is missing)")
        if sha256_of(path) != digest:
            raise CheckpointError(f"{damaged} ({name} differs from its SHA-256 in {MANIFEST_NAME}: changed after the save)")
    return Checkpoint(folder, step, total, files, manifest.get("stage"), manifest.get("switch_step"))


def resume_point(run_dir: str | Path) -> Checkpoint:
    """The checkpoint to resume the run in ``run_dir`` from.

    :raises CheckpointError: no checkpoint (the message says whether the run finished), a damaged one, or one of a
        finished run
    """
    run_dir = Path(run_dir)
    folder = run_dir / CHECKPOINT_FOLDER
    if not (folder / MANIFEST_NAME).is_file():
        if (run_dir / "model.zip").is_file():
            raise CheckpointError(f"{run_dir} is a finished run ({run_dir / 'model.zip'}): nothing to resume")
        raise CheckpointError(
            f"{run_dir}: no checkpoint to resume from ({folder / MANIFEST_NAME} missing: the run stopped before its "
            "first checkpoint, or ran with --checkpoint-every 0 and was killed)"
        )
    checkpoint = read_checkpoint(folder)
    if checkpoint.finished:
        model = run_dir / "model.zip" if (run_dir / "model.zip").is_file() else checkpoint.path("model")
        raise CheckpointError(
            f"{run_dir} is a finished run ({checkpoint.num_timesteps} of {checkpoint.total_timesteps} steps, model "
            f"{model}): nothing to resume"
        )
    return checkpoint


def load_checkpoint(checkpoint: Checkpoint, algorithm: type[Algorithm], env: Any, device: str = "auto") -> Algorithm:
    """The model of ``checkpoint`` on ``env`` (a new env of the run's kind), with its replay buffer, VecNormalize
    statistics and RNG states, ready for ``learn(..., reset_num_timesteps=False)``.

    A missing replay buffer file is warned about (for EADRL: its classic pool starts empty) and training goes on
    with an empty buffer.

    :raises ModelFileError: the model zip cannot be loaded
    """
    model_path = checkpoint.path("model")
    assert model_path is not None
    model = load_model(model_path, algorithm, device=device)
    vec_normalize = checkpoint.path("vecnormalize")
    if vec_normalize is not None:
        env = VecNormalize.load(str(vec_normalize), env if isinstance(env, VecEnv) else DummyVecEnv([lambda: env]))
    model.set_env(env)
    buffer = checkpoint.path("replay_buffer")
    if buffer is not None and buffer.is_file():
        model.load_replay_buffer(buffer)
    else:
        missing = f"{buffer} is missing" if buffer is not None else f"{checkpoint.folder} has no replay buffer file"
        pool = " (EADRL: the classic pool starts empty, without the classic behaviours seen so far)"
        classic = isinstance(model.replay_buffer, ClassicBehaviourReplayBuffer)
        warnings.warn(f"{missing}: resuming with an empty replay buffer{pool if classic else ''}", stacklevel=2)
    rng_path = checkpoint.path("rng")
    assert rng_path is not None
    restore_rng_state(model, json.loads(rng_path.read_text()))
    return model


# ---------------------------------------------------------------------- training


class StopSignals:
    """While entered, SIGINT and SIGTERM ask the training to stop (:attr:`received`) instead of ending the process;
    a second one runs the handler that was there before (SIGINT: ``KeyboardInterrupt``; SIGTERM: the process ends).

    Handlers can only be installed from the main thread; elsewhere entering installs nothing.
    """

    def __init__(self, signals: Iterable[signal.Signals] = STOP_SIGNALS) -> None:
        self.signals = tuple(signals)
        #: the first signal received (None: none)
        self.received: int | None = None
        self._previous: dict[int, Any] = {}

    def request(self, signum: int) -> None:
        """Ask the training to stop, as signal ``signum`` does."""
        self.received = signum

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.received is not None:
            self._restore()
            signal.raise_signal(signum)
            return
        self.request(signum)
        name = signal.Signals(signum).name
        message = f"{name} received: finishing the current step, then saving a checkpoint ({name} again: stop at once)\n"
        os.write(2, message.encode())  # no print: a signal handler may interrupt a print

    def _restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def __enter__(self) -> StopSignals:
        import threading

        if threading.current_thread() is threading.main_thread():
            self._previous = {signum: signal.signal(signum, self._handle) for signum in self.signals}
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, traceback: TracebackType | None) -> None:
        self._restore()


class CheckpointCallback(BaseCallback):
    """Save a checkpoint at the start of a rollout every ``every`` env steps, and when ``stop`` has received a
    signal; then stop the training (the step in progress is not stored, its state is past the checkpoint).

    :param folder: the checkpoint folder
    :param every: env steps between checkpoints (0: only on a signal)
    :param total_timesteps: the run's total [env steps], for the manifest
    :param stop: the stop requests
    """

    def __init__(self, folder: str | Path, every: int, total_timesteps: int, stop: StopSignals) -> None:
        super().__init__()
        if every < 0:
            raise ValueError(f"checkpoint every must be >= 0 env steps (0: only on a signal), got {every}")
        self.folder = Path(folder)
        self.every = every
        self.total_timesteps = total_timesteps
        self.stop = stop
        #: the newest checkpoint saved by this callback
        self.last: Checkpoint | None = None
        #: the signal the training stopped on
        self.stopped_by: int | None = None
        self._last_step = 0

    def _init_callback(self) -> None:
        self._last_step = self.model.num_timesteps  # a resumed run does not save again the checkpoint it came from

    def save(self) -> Checkpoint:
        """Save a checkpoint of the model now."""
        self.last = save_checkpoint(self.model, self.folder, self.total_timesteps)
        self._last_step = self.model.num_timesteps
        return self.last

    def _on_rollout_start(self) -> None:
        step = self.model.num_timesteps
        if self.stop.received is not None:
            if step != self._last_step:
                self.save()
            self.stopped_by = self.stop.received
        elif self.every > 0 and step - self._last_step >= self.every:
            self.save()

    def _on_step(self) -> bool:
        return self.stopped_by is None


@dataclass(frozen=True)
class TrainingResult:
    """How :func:`train` ended."""

    #: the newest checkpoint saved (None: none in this call)
    checkpoint: Checkpoint | None
    #: the signal that stopped the training (None: it did all its steps)
    signal: int | None


def train(
    model: OffPolicyAlgorithm,
    total_timesteps: int,
    folder: str | Path,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
    progress_bar: bool = False,
    callback: BaseCallback | None = None,
    stop: StopSignals | None = None,
) -> TrainingResult:
    """Train ``model`` until it has done ``total_timesteps`` env steps (its steps so far included: a resumed model
    continues), with checkpoints in ``folder`` every ``checkpoint_every`` steps and on SIGINT/SIGTERM.

    A run that ends with all its steps saves a last checkpoint when ``folder`` holds one (an earlier checkpoint of
    this run), so that the folder never describes an earlier state of a finished run; a run shorter than
    ``checkpoint_every`` leaves none.

    :param callback: more callbacks, after the checkpoint callback
    :param stop: the stop requests (default: a new :class:`StopSignals`); entered here
    """
    stop = stop if stop is not None else StopSignals()
    checkpoints = CheckpointCallback(folder, checkpoint_every, total_timesteps, stop)
    callbacks: BaseCallback = checkpoints if callback is None else CallbackList([checkpoints, callback])
    remaining = total_timesteps - model.num_timesteps
    with stop:  # the last checkpoint too
        if remaining > 0:
            model.learn(remaining, callback=callbacks, reset_num_timesteps=model.num_timesteps == 0, progress_bar=progress_bar)
        if checkpoints.stopped_by is not None:
            return TrainingResult(checkpoints.last, checkpoints.stopped_by)
        final = checkpoints.last
        if (Path(folder) / MANIFEST_NAME).is_file() and (final is None or final.num_timesteps != model.num_timesteps):
            final = save_checkpoint(model, folder, total_timesteps)
    return TrainingResult(final, None)
