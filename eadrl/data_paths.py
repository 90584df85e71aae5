"""Where the project's data folders are: ``sumo_nets/``, ``maritime_scenarios/``, ``models/`` and ``hyperparams/``.

They sit at the top of the source checkout, where a newcomer sees them, and a wheel carries copies of them in the
package as ``eadrl/_data/<folder>`` (``setup.py``), so a non-editable install works from any folder. The data root,
the folder that holds all four, is the first of:

1. ``$EADRL_DATA_DIR``, a folder of your own (e.g. a copy of :data:`DATA_ROOT` with your own nets); when it is set it
   must hold the four folders, there is no silent fallback to the bundled ones;
2. the checkout's top folder (an editable install, ``scripts/install.sh``);
3. ``eadrl/_data`` of the installed package (a wheel, ``pip install .``).

The root is found when this module is imported; if none of these holds the folders, :class:`DataFolderError` says
where it looked and what each place lacks.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

#: environment variable naming a data root of the user's own
DATA_DIR_ENV = "EADRL_DATA_DIR"
#: the folders a data root holds (``setup.py`` copies the same ones into the wheel)
DATA_FOLDERS: tuple[str, ...] = ("sumo_nets", "maritime_scenarios", "models", "hyperparams")
#: the eadrl package
PACKAGE_DIR = Path(__file__).resolve().parent
#: the top of the source checkout, if the package is imported from one (else site-packages)
CHECKOUT_DIR = PACKAGE_DIR.parent
#: where a wheel puts the data folders
INSTALLED_DATA_DIR = PACKAGE_DIR / "_data"


class DataFolderError(FileNotFoundError):
    """No data root holds the data folders; the message names every place looked in and what it lacks."""


def missing_folders(root: Path) -> list[str]:
    """The :data:`DATA_FOLDERS` that ``root`` lacks (all of them if ``root`` is no folder)."""
    return [name for name in DATA_FOLDERS if not (root / name).is_dir()]


def _lacks(root: Path, missing: list[str]) -> str:
    return f"{root} (no {', '.join(f'{name}/' for name in missing)})"


def find_data_root(
    environ: Mapping[str, str] | None = None, checkout: Path = CHECKOUT_DIR, installed: Path = INSTALLED_DATA_DIR
) -> Path:
    """The data root: ``$EADRL_DATA_DIR`` if set, else ``checkout`` or ``installed``, whichever holds the folders.

    :param environ: the environment (default ``os.environ``)
    :raises DataFolderError: ``$EADRL_DATA_DIR`` lacks a folder, or neither ``checkout`` nor ``installed`` holds them
    """
    environ = os.environ if environ is None else environ
    wanted = ", ".join(f"{name}/" for name in DATA_FOLDERS)
    own = environ.get(DATA_DIR_ENV, "")
    if own:
        root = Path(own).expanduser().resolve()
        missing = missing_folders(root)
        if missing:
            bundled = next((place for place in (checkout, installed) if not missing_folders(place)), None)
            copy = f" (e.g. a copy of the bundled ones in {bundled})" if bundled else ""
            raise DataFolderError(
                f"{DATA_DIR_ENV}={own}: looked in {_lacks(root, missing)}; point it at a folder holding {wanted}{copy}, "
                "or unset it to use the bundled ones"
            )
        return root
    looked = []
    for root in (checkout, installed):
        missing = missing_folders(root)
        if not missing:
            return root
        looked.append(_lacks(root, missing))
    raise DataFolderError(
        f"eadrl's data folders ({wanted}) were not found: looked in the source checkout {looked[0]} and the installed "
        f"package {looked[1]}. Reinstall eadrl (its wheel carries them in eadrl/_data), or set {DATA_DIR_ENV} to a "
        "folder that holds them"
    )


#: the folder holding :data:`DATA_FOLDERS` (:func:`find_data_root`)
DATA_ROOT = find_data_root()
#: the data root under its older name (read by ``eadrl.algorithms.common.model_files`` for ``models/``)
PROJECT_ROOT = DATA_ROOT
SUMO_NETS_DIR = DATA_ROOT / "sumo_nets"
MARITIME_SCENARIOS_DIR = DATA_ROOT / "maritime_scenarios"
MODELS_DIR = DATA_ROOT / "models"
HYPERPARAMS_DIR = DATA_ROOT / "hyperparams"
