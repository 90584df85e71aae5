"""Model files: no code from a model zip runs on load, the bundled model's digest, damaged zips, atomic saves."""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from stable_baselines3.common import save_util
from stable_baselines3.common.base_class import BaseAlgorithm

from eadrl.algorithms import algorithm_class
from eadrl.algorithms.common import model_files
from eadrl.algorithms.common.model_files import ModelFileError, load_model, safe_custom_objects, save_model, sha256_of
from eadrl.cli import BUNDLED_EBG_MODEL, main
from eadrl.evaluation.compare import build_model, make_training_env
from eadrl.evaluation.policy import make_policy
from eadrl.io import atomic_write, write_text_atomic
from tests.algorithms.test_d2rl import RiskObsEnv, tiny_d2rl

TINY = {"learning_starts": 100, "batch_size": 32, "policy_kwargs": {"net_arch": [8]}, "noise_std": 0.1}
OBSERVATIONS = np.random.default_rng(0).uniform(-1.0, 1.0, (16, 3)).astype(np.float32)


def train_tiny(algorithm: str, path: Path) -> Path:
    """``algorithm`` trained 300 steps on Pendulum-v1 (net [8]) the way ``eadrl train`` builds it, saved at ``path``."""
    model = build_model(algorithm, make_training_env("Pendulum-v1", 2, None), TINY, seed=0)
    model.learn(300)
    model.save(path)
    return path


@pytest.fixture(scope="module")
def eadrl_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny("EADRL", tmp_path_factory.mktemp("eadrl") / "model.zip")


def forbid_cloudpickle(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make SB3's unpickling of a ``data`` field fail the test (an AssertionError, which SB3 does not catch)."""

    def refuse(*_: Any, **__: Any) -> None:
        raise AssertionError("cloudpickle.loads was called on a model field")

    monkeypatch.setattr(save_util.cloudpickle, "loads", refuse)


@pytest.fixture
def no_cloudpickle(monkeypatch: pytest.MonkeyPatch) -> None:
    forbid_cloudpickle(monkeypatch)


def pickled_fields(path: Path) -> set[str]:
    data = json.loads(zipfile.ZipFile(path).read("data"))
    return {key for key, value in data.items() if isinstance(value, dict) and ":serialized:" in value}


def assert_same_model(safe: BaseAlgorithm, trusted: BaseAlgorithm, observations: np.ndarray) -> None:
    np.testing.assert_array_equal(
        safe.predict(observations, deterministic=True)[0], trusted.predict(observations, deterministic=True)[0]
    )
    assert safe.observation_space == trusted.observation_space and safe.action_space == trusted.action_space
    assert type(safe.replay_buffer) is type(trusted.replay_buffer) and safe.policy_class is trusted.policy_class
    assert safe.lr_schedule(1.0) == trusted.lr_schedule(1.0)
    for name in ("classifier", "observed_criticality", "action_noise", "train_freq"):
        assert pickle.dumps(getattr(safe, name, None)) == pickle.dumps(getattr(trusted, name, None)), name


@pytest.mark.parametrize("algorithm", ["EADRL", "DRL", "TD3"])
def test_a_fresh_model_loads_without_unpickling_and_acts_as_sb3_loads_it(
    algorithm: str, tmp_path: Path, eadrl_zip: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = eadrl_zip if algorithm == "EADRL" else train_tiny(algorithm, tmp_path / "model.zip")
    cls = algorithm_class(algorithm)
    trusted = cls.load(path, device="cpu")
    data = json.loads(zipfile.ZipFile(path).read("data"))
    assert set(safe_custom_objects(path, data, cls)) == pickled_fields(path)  # every pickled field is replaced
    forbid_cloudpickle(monkeypatch)
    assert_same_model(load_model(path, cls), trusted, OBSERVATIONS)


def test_a_d2rl_model_loads_safely_and_its_default_controller_needs_trust(tmp_path: Path) -> None:
    D2RL = algorithm_class("D2RL-style")
    for name, controller in (("none", {"default_controller": None}), ("function", {})):  # tiny_d2rl's: a function
        model = tiny_d2rl(RiskObsEnv(), learning_starts=20, **controller)
        model.learn(50)
        model.save(tmp_path / f"{name}.zip")
    obs = np.array([[0.0, 1.0], [0.3, 0.0]], dtype=np.float32)
    assert "observed_criticality" in pickled_fields(tmp_path / "none.zip")
    assert_same_model(load_model(tmp_path / "none.zip", D2RL), D2RL.load(tmp_path / "none.zip", device="cpu"), obs)
    with pytest.raises(ModelFileError, match=r"refused to unpickle default_controller \(it names tests\.algorithms"):
        load_model(tmp_path / "function.zip", D2RL)
    assert load_model(tmp_path / "function.zip", D2RL, trust_model=True).default_controller is not None


def test_the_bundled_model_is_listed_in_the_manifest_and_acts_as_sb3_loads_it(monkeypatch: pytest.MonkeyPatch) -> None:
    assert model_files.bundled_digests()[BUNDLED_EBG_MODEL.name] == sha256_of(BUNDLED_EBG_MODEL)
    EADRL = algorithm_class("EADRL")
    trusted = EADRL.load(BUNDLED_EBG_MODEL, device="cpu")
    obs = np.random.default_rng(1).uniform(-1.0, 1.0, (8, *trusted.observation_space.shape)).astype(np.float32)
    forbid_cloudpickle(monkeypatch)
    safe = load_model(BUNDLED_EBG_MODEL, EADRL)
    assert_same_model(safe, trusted, obs)
    assert safe.switch_step == 13_000 and safe.stage == 2  # as models/README.md says


def test_a_bundled_model_with_another_digest_or_unlisted_is_refused(
    tmp_path: Path, eadrl_zip: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(model_files, "MODELS_DIR", tmp_path)
    model = tmp_path / "bundled.zip"
    shutil.copy(eadrl_zip, model)
    with pytest.raises(ModelFileError, match=r"SHA256SUMS is missing"):
        load_model(model, algorithm_class("EADRL"))
    (tmp_path / "SHA256SUMS").write_text(f"{'1' * 64}  other.zip\n")
    with pytest.raises(ModelFileError, match=r"bundled\.zip: a bundled model must be listed in .*SHA256SUMS"):
        load_model(model, algorithm_class("EADRL"))
    listed = "0" * 64
    (tmp_path / "SHA256SUMS").write_text(f"{listed}  bundled.zip\n")
    with pytest.raises(ModelFileError) as caught:
        load_model(model, algorithm_class("EADRL"))
    message = str(caught.value)
    assert str(model) in message and sha256_of(model) in message and listed in message
    (tmp_path / "SHA256SUMS").write_text(f"{sha256_of(model)}  bundled.zip\n")
    assert load_model(model, algorithm_class("EADRL")).num_timesteps == 300


class Payload:
    """Unpickles into a call that creates ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return exec, (f"open({str(self.marker)!r}, 'w').close()",)


def with_payload(source: Path, target: Path, field: str, payload: object) -> Path:
    """A copy of the model zip ``source`` at ``target`` with the pickle of ``field`` replaced by ``payload``'s."""
    with zipfile.ZipFile(source) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    data[field] = {":type:": "<class 'object'>", ":serialized:": base64.b64encode(pickle.dumps(payload)).decode()}
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    return target


def test_the_payload_is_real_it_runs_when_the_model_is_trusted(tmp_path: Path, eadrl_zip: Path) -> None:
    marker = tmp_path / "ran"
    path = with_payload(eadrl_zip, tmp_path / "model.zip", "_last_obs", Payload(marker))
    load_model(path, algorithm_class("EADRL"), trust_model=True)
    assert marker.exists()


@pytest.mark.parametrize(
    "field", ["observation_space", "action_space", "classifier", "action_noise", "_last_obs", "policy_class", "new_field"]
)
def test_a_payload_in_a_pickled_field_does_not_run(field: str, tmp_path: Path, eadrl_zip: Path, no_cloudpickle: None) -> None:
    marker = tmp_path / "ran"
    path = with_payload(eadrl_zip, tmp_path / "model.zip", field, Payload(marker))
    with pytest.raises(ModelFileError, match=rf"{path}: refused to unpickle {field} \(.*--trust-model"):
        load_model(path, algorithm_class("EADRL"))
    with pytest.raises(ModelFileError, match=f"refused to unpickle {field}"):
        make_policy(str(path), "EADRL")
    assert not marker.exists()


@pytest.mark.parametrize(
    ("payload", "reason"),
    [(os.system, r"it names posix\.system"), (main, r"it names <function main .*>, not a BasePolicy subclass")],
)
def test_a_class_field_must_name_a_policy_class(payload: object, reason: str, tmp_path: Path, eadrl_zip: Path) -> None:
    path = with_payload(eadrl_zip, tmp_path / "model.zip", "policy_class", payload)
    with pytest.raises(ModelFileError, match=rf"refused to unpickle policy_class \({reason}\)"):
        load_model(path, algorithm_class("EADRL"))


def test_a_classifier_of_the_old_layout_is_rebuilt_empty_not_read(
    tmp_path: Path, eadrl_zip: Path, no_cloudpickle: None
) -> None:
    marker = tmp_path / "ran"  # EADRL.load replaces a classifier naming the old module without unpickling it
    path = with_payload(eadrl_zip, tmp_path / "model.zip", "classifier", (Payload(marker), "eadrl.common.classifier"))
    assert load_model(path, algorithm_class("EADRL")).classifier.n_classic_states == 0 and not marker.exists()


def test_the_learning_rate_schedule_is_rebuilt_not_read(tmp_path: Path, eadrl_zip: Path, no_cloudpickle: None) -> None:
    marker = tmp_path / "ran"
    path = with_payload(eadrl_zip, tmp_path / "model.zip", "lr_schedule", Payload(marker))
    assert load_model(path, algorithm_class("EADRL")).lr_schedule(0.5) == 0.001 and not marker.exists()


def test_replay_and_evaluate_refuse_a_payload_in_one_line(
    tmp_path: Path, eadrl_zip: Path, capsys: pytest.CaptureFixture[str], no_cloudpickle: None
) -> None:
    marker = tmp_path / "ran"
    path = with_payload(eadrl_zip, tmp_path / "model.zip", "classifier", Payload(marker))
    replay = ["replay", "--model", str(path), "--algorithm", "EADRL", "--suite-episodes", "0", "--out", str(tmp_path / "r")]
    evaluate = ["evaluate", "--policy", str(path), "--algorithm", "EADRL", "--suite", "imazu", "--episodes", "1"]
    for argv, command in ((replay, "replay"), ([*evaluate, "--out", str(tmp_path / "e")], "evaluate")):
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"eadrl {command}: {path}: refused to unpickle classifier")
    assert not marker.exists() and not (tmp_path / "r").exists() and not (tmp_path / "e").exists()


def fail_midway(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make the second ``torch.save`` of a model save write part of its entry, then fail (a full disk)."""
    real, calls = torch.save, []

    def save(obj: Any, file: Any, *args: Any, **kwargs: Any) -> None:
        calls.append(obj)
        if len(calls) == 2:
            file.write(b"\0" * 1000)
            raise OSError(28, "No space left on device")
        real(obj, file, *args, **kwargs)

    monkeypatch.setattr(torch, "save", save)


def test_a_half_written_model_is_refused_with_a_clear_message(
    tmp_path: Path, eadrl_zip: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    EADRL = algorithm_class("EADRL")
    model = EADRL.load(eadrl_zip, device="cpu")
    half = tmp_path / "half.zip"
    with monkeypatch.context() as patch:
        fail_midway(patch)
        with pytest.raises(OSError, match="No space left"):
            model.save(half)  # SB3's own save: no temporary file
    with pytest.raises(ModelFileError, match=rf"{half}: not a readable EADRL model .*stopped midway"):
        load_model(half, EADRL)
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(eadrl_zip.read_bytes()[:20_000])
    with pytest.raises(ModelFileError, match=rf"{truncated}: not a readable model zip"):
        load_model(truncated, EADRL)
    assert main(["replay", "--model", str(half), "--algorithm", "EADRL", "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_save_failing_midway_leaves_the_old_model(tmp_path: Path, eadrl_zip: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    EADRL = algorithm_class("EADRL")
    path = tmp_path / "model.zip"
    save_model(EADRL.load(eadrl_zip, device="cpu"), path)
    good = path.read_bytes()
    fail_midway(monkeypatch)
    with pytest.raises(OSError, match="No space left"):
        save_model(EADRL.load(eadrl_zip, device="cpu"), path)
    assert path.read_bytes() == good and sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]


def test_train_keeps_the_old_model_when_its_save_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    argv = ["train", "--env", "Pendulum-v1", "--steps", "100", "--learning-starts", "50", "--net-arch", "8", "--quiet"]
    assert main([*argv, "--out", str(run)]) == 0
    good = (run / "model.zip").read_bytes()
    fail_midway(monkeypatch)
    with pytest.raises(OSError, match="No space left"):
        main([*argv, "--seed", "1", "--out", str(run)])
    assert (run / "model.zip").read_bytes() == good and not [p for p in run.iterdir() if ".tmp" in p.name]


def test_atomic_write_replaces_the_file_only_when_the_writer_finishes(tmp_path: Path) -> None:
    path = tmp_path / "metrics.json"
    write_text_atomic(path, "old\n")
    with pytest.raises(RuntimeError), atomic_write(path) as temporary:
        assert temporary.parent == tmp_path and temporary.suffix == ".json"
        temporary.write_text("half")
        raise RuntimeError("the writer stopped")
    assert path.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["metrics.json"]
    write_text_atomic(path, "new\n")
    assert path.read_text() == "new\n"
    with pytest.raises(FileNotFoundError, match="nothing was written"), atomic_write(path):
        pass
    assert path.read_text() == "new\n"
