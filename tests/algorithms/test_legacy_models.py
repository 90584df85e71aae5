"""Models saved before the algorithm-side helpers moved from ``eadrl.common`` to ``eadrl.algorithms.common``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eadrl.algorithms import EADRL

FIXTURE = Path(__file__).parents[1] / "fixtures" / "models" / "eadrl_pendulum_before_algorithms_common.zip"


def test_a_model_saved_before_the_move_loads_and_acts_as_it_did() -> None:
    # Saved by the code of commit 601d534 (EADRL, Pendulum-v1, net [8], 300 steps, seed 0, stage 2 from step 200);
    # the actions were printed by that code for these observations.
    model = EADRL.load(FIXTURE, device="cpu")
    assert model.stage == 2 and model.switch_step == 200
    obs = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, -2.0]], dtype=np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(actions[:, 0], [-0.6720926761627197, -1.676117181777954], rtol=1e-6)


def test_the_old_classifier_layout_is_rebuilt_without_a_warning_in_stage_2(recwarn: pytest.WarningsRecorder) -> None:
    model = EADRL.load(FIXTURE, device="cpu")
    assert model.classifier is not None and model.classifier.n_classic_states == 0  # rebuilt, empty
    assert not [w for w in recwarn if "deserialize" in str(w.message) or "stage-1" in str(w.message)]
