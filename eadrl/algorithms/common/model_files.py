"""Model files: the bundled models' SHA-256 check, loading a model zip without running code from it, atomic saves.

A stable-baselines3 model zip holds its networks as ``.pth`` files, which SB3 reads with
``torch.load(weights_only=True)`` (tensors only), and its other attributes in the ``data`` JSON, where anything
that is not plain JSON is a base64 cloudpickle. Unpickling runs whatever callables the pickle names, so
:func:`load_model` reads none of those fields with cloudpickle: it rebuilds each one and hands it to the class's
own ``load`` through SB3's ``custom_objects`` (a key there replaces the field's deserialisation), so
:meth:`EADRL.load <eadrl.algorithms.eadrl.eadrl.EADRL.load>` and ``DRL.load`` keep their legacy handling.

What the models of this project pickle, and how each field is rebuilt (:data:`FIELD_GLOBALS`):

* ``policy_class``, ``replay_buffer_class``: a bare reference to a class (no call in the pickle), which must be a
  ``BasePolicy`` / ``ReplayBuffer`` subclass defined in ``stable_baselines3`` or ``eadrl`` (module names of models
  saved before the helpers moved to :mod:`eadrl.algorithms.common` map to the new ones);
* ``lr_schedule``: not read; ``_setup_model`` rebuilds it from ``learning_rate`` (a constant in this project's
  models; a schedule pickled there is read like the fields below, SB3's schedule classes only);
* ``observation_space``, ``action_space``, ``action_noise``, ``train_freq``, EADRL's ``classifier`` (an
  ``ObservedBehaviourClassifier`` of numpy arrays), D2RL-style's ``observed_criticality``, and numpy arrays and
  deques (``_last_obs``, ``_last_episode_starts``, ``_last_original_obs``, ``ep_info_buffer``,
  ``ep_success_buffer``, EADRL's ``observation_normalisation``): a restricted unpickler that may create only numpy
  arrays, numpy scalars and dtypes, ``collections.deque`` and the field's own classes (gymnasium's ``Box`` and numpy's
  random generator state for spaces, SB3's noise classes, ``TrainFreq``, the classifier module's classes,
  ``ObservedCriticality``); none of them runs code from its arguments;
* anything else, D2RL-style's ``default_controller`` included (a function: code): refused unless ``trust_model``
  (``--trust-model``), which loads the file as SB3 does.

EADRL's ``classifier`` in the layout of models saved before the classic pool kept raw transitions is not read:
``EADRL.load`` rebuilds it empty, as it does for every load.

Bundled models (``models/``) are checked against the SHA-256 digests in ``models/SHA256SUMS`` before loading.
:func:`save_model` writes a model through :func:`eadrl.io.atomic_write`.
"""

from __future__ import annotations

import base64
import hashlib
import importlib
import io
import json
import pickle
import pickletools
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from eadrl.algorithms.common.legacy import LEGACY_MODULES
from eadrl.data_paths import PROJECT_ROOT
from eadrl.io import atomic_write

Algorithm = TypeVar("Algorithm", bound=BaseAlgorithm)

#: the bundled models' folder; its :data:`MANIFEST_NAME` lists their digests
MODELS_DIR = PROJECT_ROOT / "models"
#: ``sha256sum`` format (``<hex digest>  <file name>``, one model a line): ``cd models && sha256sum -c SHA256SUMS``
MANIFEST_NAME = "SHA256SUMS"

_NUMPY_GLOBALS = frozenset(
    f"numpy.{core}.{name}"
    for core in ("core", "_core")
    for name in ("numeric._frombuffer", "multiarray._reconstruct", "multiarray.scalar")
) | {"numpy.dtype", "numpy.ndarray", "collections.deque", "collections.OrderedDict"}
_SPACE_GLOBALS = frozenset(
    {
        "gymnasium.spaces.box.Box",
        "numpy.random._pickle.__generator_ctor",
        "numpy.random._pickle.__bit_generator_ctor",
        "numpy.random.bit_generator.SeedSequence",
        "numpy.random.bit_generator.__pyx_unpickle_SeedSequence",
        "numpy.random._pcg64.PCG64",
        "numpy.random._pcg64.PCG64DXSM",
        "numpy.random._mt19937.MT19937",
        "numpy.random._philox.Philox",
        "numpy.random._sfc64.SFC64",
    }
)
_SCHEDULE_GLOBALS = frozenset(
    f"stable_baselines3.common.utils.{name}" for name in ("FloatSchedule", "ConstantSchedule", "LinearSchedule")
)
_CLASSIFIER_CLASSES = (
    "ObservedBehaviourClassifier",
    "StatePartition",
    "DeclaredCells",
    "KeyedRows",
    "ClassicActionSet",
    "DeclaredActions",
    "ActionGrid",
)
#: pickled field -> the globals (``module.name``) its pickle may name besides numpy arrays, scalars and deques
FIELD_GLOBALS: dict[str, frozenset[str]] = {
    "observation_space": _SPACE_GLOBALS,
    "action_space": _SPACE_GLOBALS,
    "action_noise": frozenset(
        f"stable_baselines3.common.noise.{name}"
        for name in ("NormalActionNoise", "OrnsteinUhlenbeckActionNoise", "VectorizedActionNoise")
    ),
    "train_freq": frozenset(
        {"stable_baselines3.common.type_aliases.TrainFreq", "stable_baselines3.common.type_aliases.TrainFrequencyUnit"}
    ),
    "learning_rate": _SCHEDULE_GLOBALS,
    "classifier": frozenset(f"eadrl.algorithms.common.classifier.{name}" for name in _CLASSIFIER_CLASSES),
    "observed_criticality": frozenset({"eadrl.algorithms.d2rl.d2rl.ObservedCriticality"}),
}
#: pickled class-valued field -> ("module", "class") of the base class it must name a subclass of
CLASS_FIELDS: dict[str, tuple[str, str]] = {
    "policy_class": ("stable_baselines3.common.policies", "BasePolicy"),
    "replay_buffer_class": ("stable_baselines3.common.buffers", "ReplayBuffer"),
}
#: pickled fields not read: ``_setup_model`` rebuilds them
REBUILT_FIELDS = frozenset({"lr_schedule"})
_CALL_OPCODES = frozenset({"REDUCE", "NEWOBJ", "NEWOBJ_EX", "INST", "OBJ", "BUILD"})
_CLASS_MODULES = ("stable_baselines3.", "eadrl.")


class ModelFileError(ValueError):
    """A model file that cannot be loaded: damaged, not the bundled file, or unsafe to unpickle (one-line message)."""


class _Refused(Exception):
    """The reason a pickled field is not rebuilt."""


class _FieldUnpickler(pickle.Unpickler):
    """An unpickler that resolves only the globals ``allowed`` accepts (legacy module names mapped first)."""

    def __init__(self, blob: bytes, allowed: Callable[[str, str], bool]) -> None:
        super().__init__(io.BytesIO(blob))
        self.allowed = allowed

    def find_class(self, module: str, name: str) -> Any:
        module = LEGACY_MODULES.get(module, module)
        if not self.allowed(module, name):
            raise _Refused(f"it names {module}.{name}")
        return super().find_class(module, name)


def _is_numpy_value(module: str, name: str) -> bool:
    """numpy arrays, dtypes, scalar types and deques."""
    if f"{module}.{name}" in _NUMPY_GLOBALS:
        return True
    kind = getattr(np, name, None) if module == "numpy" else None
    return isinstance(kind, type) and issubclass(kind, np.generic)


def _read_value(field: str, blob: bytes) -> Any:
    """The field's value through the restricted unpickler of :data:`FIELD_GLOBALS`."""
    extra = FIELD_GLOBALS.get(field, frozenset())
    unpickler = _FieldUnpickler(blob, lambda module, name: _is_numpy_value(module, name) or f"{module}.{name}" in extra)
    return unpickler.load()


def _read_class(field: str, blob: bytes) -> type:
    """The class a class-valued field names, from a pickle that only references it."""
    if _CALL_OPCODES & {op.name for op, _, _ in pickletools.genops(blob)}:
        raise _Refused("its pickle builds an object instead of naming a class")
    base_module, base_name = CLASS_FIELDS[field]
    base = getattr(importlib.import_module(base_module), base_name)
    found = _FieldUnpickler(blob, lambda module, name: module.startswith(_CLASS_MODULES) and "." not in name).load()
    if not (isinstance(found, type) and issubclass(found, base)):
        raise _Refused(f"it names {found!r}, not a {base_name} subclass")
    return found


def sha256_of(path: str | Path) -> str:
    """The hex SHA-256 digest of the file at ``path``."""
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for chunk in iter(lambda: file.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def bundled_digests() -> dict[str, str]:
    """File name -> expected SHA-256 of every model listed in ``models/SHA256SUMS``.

    :raises ModelFileError: no manifest
    """
    manifest = MODELS_DIR / MANIFEST_NAME
    if not manifest.is_file():
        raise ModelFileError(f"{manifest} is missing: it lists the SHA-256 digests the bundled models are checked against")
    digests = {}
    for line in manifest.read_text().splitlines():
        if line.strip():
            digest, name = line.split(maxsplit=1)
            digests[name.lstrip("*")] = digest.lower()
    return digests


def check_bundled_model(path: str | Path) -> None:
    """Check a model in ``models/`` against its digest in ``models/SHA256SUMS`` (other paths: nothing to check).

    :raises ModelFileError: the model is not listed, or its digest differs (both digests in the message)
    """
    path = Path(path)
    if path.resolve().parent != MODELS_DIR.resolve():
        return
    manifest = MODELS_DIR / MANIFEST_NAME
    expected = bundled_digests().get(path.name)
    if expected is None:
        raise ModelFileError(f"{path}: a bundled model must be listed in {manifest} (sha256sum {path.name} >> {manifest})")
    actual = sha256_of(path)
    if actual != expected:
        raise ModelFileError(
            f"{path}: SHA-256 {actual} differs from {expected} listed in {manifest}: the file is not the bundled model "
            f"(damaged or replaced). Restore it (git checkout -- {path}), or, for a model you trained and copied there, "
            f"update its line in {manifest} (sha256sum {path.name})"
        )


def _model_data(path: Path) -> dict[str, Any]:
    """The ``data`` JSON of the model zip at ``path``, after checking that the zip is whole."""
    damaged = f"{path}: not a readable model zip"
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            missing = sorted({"data", "policy.pth"} - names)
            if missing:
                raise ModelFileError(f"{damaged}: it has no {' or '.join(missing)} (a save that stopped midway?)")
            corrupt = archive.testzip()
            if corrupt is not None:
                raise ModelFileError(f"{damaged}: its entry {corrupt} is corrupt")
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, zlib.error, EOFError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ModelFileError(f"{damaged} ({type(error).__name__}: {error})") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"{damaged}: its data entry is not a JSON object")
    return data


def safe_custom_objects(path: str | Path, data: dict[str, Any], algorithm: type[BaseAlgorithm]) -> dict[str, Any]:
    """SB3 ``custom_objects`` that replace every pickled field of ``data`` (the model's ``data`` JSON) with a value
    rebuilt without running code from the file (see the module docstring).

    :raises ModelFileError: a field that cannot be rebuilt so (all of them named, with the reason)
    """
    from eadrl.algorithms.eadrl.eadrl import EADRL, _has_legacy_classifier

    custom: dict[str, Any] = {}
    refused = []
    for field, entry in data.items():
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        if field in REBUILT_FIELDS:
            custom[field] = None
            continue
        if field == "classifier" and issubclass(algorithm, EADRL) and _has_legacy_classifier(path):
            continue  # EADRL.load replaces it without reading it
        try:
            blob = base64.b64decode(entry[":serialized:"])
            custom[field] = _read_class(field, blob) if field in CLASS_FIELDS else _read_value(field, blob)
        except _Refused as reason:
            refused.append(f"{field} ({reason})")
        except Exception as error:  # a malformed pickle, or a constructor refusing its arguments
            refused.append(f"{field} (unreadable: {type(error).__name__}: {error})")
    if refused:
        raise ModelFileError(
            f"{path}: refused to unpickle {'; '.join(refused)}. Unpickling that runs code the file names; pass "
            "--trust-model (trust_model=True) to load it as stable-baselines3 does, only for a model file you trust"
        )
    return custom


def load_model(path: str | Path, algorithm: type[Algorithm], device: str = "cpu", trust_model: bool = False) -> Algorithm:
    """Load the model zip at ``path`` with ``algorithm``'s own ``load``, its pickled fields rebuilt by
    :func:`safe_custom_objects` (no code from the file runs) unless ``trust_model``; a bundled model's digest is
    checked first.

    :raises FileNotFoundError: no file at ``path``
    :raises ModelFileError: a damaged zip, a bundled model whose digest differs, or a field refused
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no saved model at {path}")
    check_bundled_model(path)
    data = _model_data(path)
    custom = None if trust_model else safe_custom_objects(path, data, algorithm)
    try:
        return algorithm.load(path, device=device, custom_objects=custom)
    except (EOFError, pickle.UnpicklingError, zipfile.BadZipFile, zlib.error, KeyError, RuntimeError) as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else ""
        raise ModelFileError(
            f"{path}: not a readable {algorithm.__name__} model ({type(error).__name__}: {reason}); a save that stopped "
            "midway leaves such a file: restore or retrain it"
        ) from None


def save_model(model: BaseAlgorithm, path: str | Path) -> None:
    """``model.save(path)`` through a temporary file renamed over ``path``: a save that fails leaves the old file."""
    with atomic_write(path) as temporary:
        model.save(temporary)
