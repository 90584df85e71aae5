"""Where the data folders are found (``eadrl.data_paths``) and what the wheel carries (``setup.py``)."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
from pathlib import Path
from types import ModuleType

import pytest

from eadrl import data_paths
from eadrl.data_paths import DATA_DIR_ENV, DATA_FOLDERS, DataFolderError, find_data_root

SETUP_PY = data_paths.CHECKOUT_DIR / "setup.py"


def _data_root(folder: Path, names: tuple[str, ...] = DATA_FOLDERS) -> Path:
    for name in names:
        (folder / name).mkdir(parents=True)
    return folder


def _site_packages(tmp_path: Path) -> tuple[Path, Path]:
    """A simulated wheel install: ``site-packages/eadrl/_data`` holds the folders, ``site-packages`` does not."""
    site = tmp_path / "site-packages"
    (site / "eadrl").mkdir(parents=True)
    return site, _data_root(site / "eadrl" / "_data")


def test_eadrl_data_dir_is_used_before_the_checkout_and_the_package(tmp_path: Path) -> None:
    own = _data_root(tmp_path / "own")
    checkout, installed = _data_root(tmp_path / "checkout"), _data_root(tmp_path / "installed")
    assert find_data_root({DATA_DIR_ENV: str(own)}, checkout, installed) == own.resolve()
    assert find_data_root({DATA_DIR_ENV: ""}, checkout, installed) == checkout  # empty is unset


def test_eadrl_data_dir_without_the_folders_is_refused_naming_where_it_looked(tmp_path: Path) -> None:
    own = _data_root(tmp_path / "own", ("sumo_nets",))
    checkout = _data_root(tmp_path / "checkout")
    with pytest.raises(DataFolderError) as error:
        find_data_root({DATA_DIR_ENV: str(own)}, checkout, tmp_path / "installed")  # no fallback to the checkout
    message = str(error.value)
    assert message.startswith(f"{DATA_DIR_ENV}={own}: looked in {own.resolve()} ")
    assert "(no maritime_scenarios/, models/, hyperparams/)" in message and "unset it" in message
    assert f"a copy of the bundled ones in {checkout})" in message


def test_the_installed_package_is_found_when_the_checkout_folders_are_absent(tmp_path: Path) -> None:
    site, installed = _site_packages(tmp_path)
    assert find_data_root({}, checkout=site, installed=installed) == installed
    # a checkout that holds the folders wins (an editable install reads the data in place)
    assert find_data_root({}, checkout=_data_root(site, DATA_FOLDERS), installed=installed) == site


def test_a_missing_data_folder_names_every_place_looked_in(tmp_path: Path) -> None:
    site, installed = _site_packages(tmp_path)
    (installed / "models").rmdir()
    with pytest.raises(DataFolderError, match=DATA_DIR_ENV) as error:
        find_data_root({}, checkout=site, installed=installed)
    message = str(error.value)
    assert f"{site} (no sumo_nets/, maritime_scenarios/, models/, hyperparams/)" in message
    assert f"{installed} (no models/)" in message
    assert isinstance(error.value, FileNotFoundError)


@pytest.mark.skipif(bool(os.environ.get(DATA_DIR_ENV)), reason=f"{DATA_DIR_ENV} is set")
def test_this_checkout_is_its_own_data_root_and_every_user_reads_it() -> None:
    from eadrl.ais.envs import SINGAPORE_EBG_FILE
    from eadrl.cli import BUNDLED_EBG_MODEL
    from eadrl.envs.road.networks import NETS_DIR

    assert data_paths.DATA_ROOT == data_paths.PROJECT_ROOT == data_paths.CHECKOUT_DIR == find_data_root({})
    assert data_paths.INSTALLED_DATA_DIR == data_paths.PACKAGE_DIR / "_data"
    assert NETS_DIR == data_paths.SUMO_NETS_DIR and (NETS_DIR / "vtypes.add.xml").is_file()
    assert SINGAPORE_EBG_FILE.parent == data_paths.MARITIME_SCENARIOS_DIR and SINGAPORE_EBG_FILE.is_file()
    assert BUNDLED_EBG_MODEL.parent == data_paths.MODELS_DIR and (data_paths.MODELS_DIR / "SHA256SUMS").is_file()
    assert (data_paths.HYPERPARAMS_DIR / "common.yml").is_file()


def _setup_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("eadrl_setup_py", SETUP_PY)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # setup() runs only as __main__
    return module


def test_setup_py_ships_the_data_folders_where_data_paths_looks() -> None:
    tree = ast.parse(SETUP_PY.read_text())
    values = {
        node.targets[0].id: node.value
        for node in tree.body
        if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name)
    }
    assert ast.literal_eval(values["DATA_FOLDERS"]) == DATA_FOLDERS
    installed = values["INSTALLED_DATA"]
    assert isinstance(installed, ast.Call)
    assert Path(*(ast.literal_eval(arg) for arg in installed.args)) == Path("eadrl", "_data")


def test_setup_py_copies_every_data_file_but_caches(tmp_path: Path) -> None:
    setup = _setup_module()
    root = _data_root(tmp_path / "checkout")
    for name in ("sumo_nets/a.net.xml", "hyperparams/env_configs/b.yaml", "maritime_scenarios/c.py", "models/SHA256SUMS"):
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text("x")
    for name in ("maritime_scenarios/__pycache__/c.cpython-311.pyc", "models/.hidden", "models/d.pyc"):
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text("x")
    assert [str(path) for path in setup.data_files(root)] == [
        "sumo_nets/a.net.xml",
        "maritime_scenarios/c.py",
        "models/SHA256SUMS",
        "hyperparams/env_configs/b.yaml",
    ]
    (root / "models" / "SHA256SUMS").unlink()
    (root / "models" / "d.pyc").unlink()
    (root / "models" / ".hidden").unlink()
    (root / "models").rmdir()
    with pytest.raises(FileNotFoundError, match=re.escape(f"{root / 'models'}: data folder missing")):
        setup.data_files(root)
    # the real checkout: the main job's files are among those shipped
    shipped = {str(path) for path in setup.data_files()}
    assert {"models/SHA256SUMS", "models/eadrl_singapore_ebg.zip", "maritime_scenarios/singapore_ebg.yaml"} <= shipped
