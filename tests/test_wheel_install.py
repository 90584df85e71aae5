"""The wheel installed in a fresh virtual environment works from a folder outside the checkout.

Slow (it builds the wheel and installs the dependencies into a new venv, a few minutes): ``pytest -m slow
tests/test_wheel_install.py``; CI runs ``scripts/check_wheel.sh`` itself after the test suite (``.ci/run``).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
from pathlib import Path

import pytest

from eadrl.data_paths import CHECKOUT_DIR, DATA_DIR_ENV

SCRIPT = CHECKOUT_DIR / "scripts" / "check_wheel.sh"


def test_wheel_contents_check_names_missing_and_stray_files() -> None:
    spec = importlib.util.spec_from_file_location("wheel_contents", CHECKOUT_DIR / "scripts" / "wheel_contents.py")
    assert spec is not None and spec.loader is not None
    wheel_contents = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(wheel_contents)
    found = wheel_contents.problems(
        ["eadrl/cli.py", "tests/test_cli.py", "eadrl/__pycache__/cli.cpython-311.pyc", "eadrl-0.1.0.dist-info/RECORD"]
    )
    assert "missing eadrl/_data/models/SHA256SUMS" in found and "missing eadrl/cli.py" not in found
    assert "stray tests/test_cli.py (outside the package)" in found
    assert "stray eadrl/__pycache__/cli.cpython-311.pyc (a cache)" in found
    assert not any("RECORD" in problem for problem in found)


@pytest.mark.slow
def test_the_wheel_runs_the_main_job_and_a_road_episode_outside_the_checkout(tmp_path: Path) -> None:
    env = {key: value for key, value in os.environ.items() if key != DATA_DIR_ENV} | {"TMPDIR": str(tmp_path)}
    result = subprocess.run(["bash", str(SCRIPT)], capture_output=True, text=True, env=env, timeout=1800, check=False)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "check_wheel: main job" in result.stdout and "check_wheel: road episode" in result.stdout
    assert result.stdout.rstrip().splitlines()[-1].startswith("check_wheel: ok")
