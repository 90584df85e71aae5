"""One interface for every policy an evaluation or a replay runs: saved models, classical controllers, constants.

A :class:`Policy` maps the normalised observations of the controlled vehicles of a scene, one row per vehicle,
to their normalised actions. It may also read the simulator's state through the task (classical controllers
do: LOS needs the path, APF the other vessels, IDM the leader); learned policies see only the observations.
"""

from __future__ import annotations

import importlib
import json
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.task import NavigationTask


class Policy(ABC):
    """A deterministic navigation policy.

    :attr:`env_overrides` are config settings an env must have for this policy to mean what it says (SUMO's own
    driver needs ``ego_driver="sumo"``); the evaluation applies them to every env of a suite.
    """

    #: short name used in tables and figures
    name: str = "policy"
    #: config settings the env needs for this policy
    env_overrides: ClassVar[Mapping[str, Any]] = {}
    #: whether :meth:`predict` reads the simulator's live state through ``task`` (classical controllers do); a policy
    #: that reads only the observations and the task's declarations can drive the scenes of a batched env, whose
    #: per-scene tasks are not updated step by step
    reads_simulator: ClassVar[bool] = True

    def reset(self, task: NavigationTask) -> None:  # noqa: B027 - optional hook: most policies keep no episode state
        """Called after every env reset, before the first :meth:`predict` of the episode."""

    @abstractmethod
    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        """Actions (n_agents, action_dim) in [-1, 1] for the observations (n_agents, obs_dim) of all controlled
        vehicles of ``task`` (rows of vehicles that finished are ignored by the env)."""


class ConstantPolicy(Policy):
    """The same normalised action for every vehicle at every step (``const:a1,a2,...``), for sanity checks.

    :param action: the action, every entry in [-1, 1]
    """

    reads_simulator = False

    def __init__(self, action: NDArray[np.float64] | list[float]) -> None:
        self.action = np.asarray(action, dtype=np.float64)
        if self.action.ndim != 1 or not self.action.size or not np.all(np.abs(self.action) <= 1.0):
            raise ValueError(f"a constant action must be a list of values in [-1, 1], got {self.action.tolist()}")
        self.name = "const:" + ",".join(f"{a:g}" for a in self.action)

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        if len(self.action) != len(task.action_features):
            raise ValueError(
                f"{self.name}: the env's action has {len(task.action_features)} entries, the constant {len(self.action)}"
            )
        return np.tile(self.action, (len(observations), 1))


class ModelSpaceMismatch(ValueError):
    """A saved model's observation or action size differs from the env's (the task changed since it was trained)."""


class ModelPolicy(Policy):
    """A saved stable-baselines3 model's deterministic policy (one row per vehicle: a shared policy).

    :meth:`reset` checks the model's observation and action sizes against the env's task and raises
    :class:`ModelSpaceMismatch` with one message (sizes, the env's feature names, how to retrain) when they differ.

    :param model: a loaded model (anything with SB3's ``predict``; ``observation_space`` / ``action_space`` are checked
        where it has them)
    :param name: name in tables
    :param source: where the model came from (the path), for messages
    :param retrain: the command that trains a replacement, for messages (None: a generic hint)
    """

    reads_simulator = False

    def __init__(self, model: Any, name: str, source: str | None = None, retrain: str | None = None) -> None:
        self.model = model
        self.name = name
        self.source = source or name
        self.retrain = retrain

    def reset(self, task: NavigationTask) -> None:
        check_model_spaces(self.model, task, self.source, self.retrain)

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        actions, _ = self.model.predict(observations, deterministic=True)
        return np.asarray(actions, dtype=np.float64).reshape(len(observations), -1)


def _space_size(space: Any) -> int | None:
    shape = getattr(space, "shape", None)
    return int(np.prod(shape)) if shape is not None else None


def check_model_spaces(model: Any, task: NavigationTask, source: str, retrain: str | None = None) -> None:
    """Refuse a saved model whose observation or action size is not the task's, in one message saying what changed.

    :param model: the loaded model
    :param task: the env's task (its :attr:`~eadrl.envs.common.task.NavigationTask.layout` names the features)
    :param source: the model's path, for the message
    :param retrain: the command that trains a replacement (None: a generic ``eadrl train`` hint)
    :raises ModelSpaceMismatch: the sizes differ
    """
    model_obs = _space_size(getattr(model, "observation_space", None))
    model_act = _space_size(getattr(model, "action_space", None))
    env_obs, env_act = len(task.layout), len(task.action_features)
    changes = []
    if model_obs is not None and model_obs != env_obs:
        changes.append(f"the model reads observations of {model_obs} entries, the env now gives {env_obs}")
    if model_act is not None and model_act != env_act:
        changes.append(f"the model outputs actions of {model_act} entries, the env now takes {env_act}")
    if not changes:
        return
    features = ", ".join(task.layout.names)
    actions = ", ".join(f.name for f in task.action_features)
    hint = retrain or "eadrl train --env <the env> --algorithm <algorithm> --steps <N> --out <run folder>"
    raise ModelSpaceMismatch(
        f"{source} does not fit this env: {'; '.join(changes)}. The task's observation or action changed since the "
        f"model was trained (or it was trained for another env), so it cannot drive it. The env's observation "
        f"features now are ({env_obs}): {features}; its action ({env_act}): {actions}. "
        f"Retrain the model on the current task: {hint}"
    )


def _retrain_command(path: Path) -> str | None:
    """The command that trained the model at ``path``: its run folder's ``command.txt``, else one rebuilt from
    ``job.json`` / ``args.json``; None without a run folder."""
    command = path.parent / "command.txt"
    if command.is_file() and command.read_text().strip():
        return f"{command.read_text().strip()} (the command that trained it)"
    for name in _RUN_FILES:
        record = path.parent / name
        if record.is_file():
            job = json.loads(record.read_text())
            if "env" in job and "algorithm" in job:
                vessels = f" --vessels {job['n_vessels']}" if job.get("n_vessels") else ""
                steps = f" --steps {job['steps']}" if job.get("steps") else " --steps <N>"
                return (
                    f"eadrl train --env {job['env']} --algorithm {job['algorithm']}{steps} --seed {job.get('seed', 0)}"
                    f"{vessels} --out <run folder>, then use <run folder>/model.zip"
                )
    return None


#: classical controllers: name -> (world, "module:class")
CLASSICAL_POLICIES: dict[str, tuple[str, str]] = {
    "los": ("sea", "eadrl.baselines.maritime:LineOfSight"),
    "pp": ("sea", "eadrl.baselines.maritime:PurePursuit"),
    "apf": ("sea", "eadrl.baselines.maritime:ArtificialPotentialField"),
    "colregs-rules": ("sea", "eadrl.baselines.maritime:ColregsRules"),
    "sumo": ("road", "eadrl.baselines.road:SumoDriver"),
    "idm-mobil": ("road", "eadrl.baselines.road:IdmMobil"),
    "keep-lane": ("road", "eadrl.baselines.road:KeepLane"),
    "follow-lane": ("road", "eadrl.baselines.road:FollowLane"),
}
#: the run-folder files that name the algorithm of a saved model (written by ``eadrl train`` and ``eadrl compare``)
_RUN_FILES = ("job.json", "args.json")


def policy_world(spec: str) -> str | None:
    """The world (``"sea"`` / ``"road"``) a classical policy is for, None for models and constants."""
    return CLASSICAL_POLICIES[spec][0] if spec in CLASSICAL_POLICIES else None


def model_algorithm(path: Path, algorithm: str | None = None) -> str:
    """The algorithm name of the model saved at ``path``: ``algorithm`` if given, else the one its run folder's
    ``job.json`` / ``args.json`` names.

    :raises ValueError: neither names one
    """
    if algorithm is not None:
        return algorithm
    for name in _RUN_FILES:
        record = path.parent / name
        if record.is_file():
            found = json.loads(record.read_text()).get("algorithm")
            if found:
                return str(found)
    raise ValueError(f"{path}: no job.json or args.json beside the model names its algorithm; give --algorithm")


def make_policy(spec: str, algorithm: str | None = None, retrain: str | None = None, trust_model: bool = False) -> Policy:
    """The policy a command-line spec names: a classical controller (:data:`CLASSICAL_POLICIES`), ``const:a1,a2,...``
    or the path of a saved model (its class from ``algorithm``, else from its run folder).

    A saved model is loaded by :func:`~eadrl.algorithms.common.model_files.load_model`: a bundled one is checked by
    digest, and no pickled field of the file is unpickled unless ``trust_model`` (``--trust-model``).

    A saved model is checked against the env when an episode starts (:func:`check_model_spaces`); ``retrain`` is the
    command its error message gives (default: from the run folder's ``command.txt``, ``job.json`` or ``args.json``).

    :raises ValueError: unknown name, a malformed constant, an unknown algorithm, or a model file refused
        (:class:`~eadrl.algorithms.common.model_files.ModelFileError`)
    :raises FileNotFoundError: no model at the path
    """
    if spec in CLASSICAL_POLICIES:
        module, attribute = CLASSICAL_POLICIES[spec][1].split(":")
        return getattr(importlib.import_module(module), attribute)()
    if spec.startswith("const:"):
        try:
            values = [float(v) for v in spec.removeprefix("const:").split(",")]
        except ValueError:
            raise ValueError(f"--policy {spec!r}: expected const:a1,a2,... with numbers in [-1, 1]") from None
        return ConstantPolicy(values)
    path = Path(spec)
    if path.suffix != ".zip" and not path.is_file():
        names = ", ".join(CLASSICAL_POLICIES)
        raise ValueError(f"--policy {spec!r}: not a saved model (.zip), a classical policy ({names}) or const:a1,a2,...")
    if not path.is_file():
        raise FileNotFoundError(f"--policy: no saved model at {path}")
    from eadrl.algorithms import algorithm_class
    from eadrl.algorithms.common.model_files import load_model

    name = model_algorithm(path, algorithm)
    model = load_model(path, algorithm_class(name), device="cpu", trust_model=trust_model)
    return ModelPolicy(model, f"{name}:{path.parent.name}/{path.name}", str(path), retrain or _retrain_command(path))
