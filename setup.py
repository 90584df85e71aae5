"""Build hook: the wheel carries the data folders of the checkout's top as ``eadrl/_data/<folder>``.

The folders stay at the top of the repository, the layout users see; ``eadrl.data_paths`` reads them there in a
checkout (editable install) and from ``eadrl/_data`` once installed from a wheel. Everything else is in
``pyproject.toml``; ``MANIFEST.in`` puts the same folders in the sdist.
"""

from __future__ import annotations

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

#: the same tuple as ``eadrl.data_paths.DATA_FOLDERS`` (tests/test_data_paths.py checks)
DATA_FOLDERS = ("sumo_nets", "maritime_scenarios", "models", "hyperparams")
#: where they go in the built package
INSTALLED_DATA = Path("eadrl", "_data")
#: the checkout (the sdist's top folder when a wheel is built from an sdist)
_ROOT = Path(__file__).resolve().parent


def data_files(root: Path = _ROOT) -> list[Path]:
    """Every file of :data:`DATA_FOLDERS` under ``root``, relative to it (no caches, no hidden files).

    :raises FileNotFoundError: a data folder is missing (the wheel would not work)
    """
    files = []
    for folder in DATA_FOLDERS:
        if not (root / folder).is_dir():
            raise FileNotFoundError(f"{root / folder}: data folder missing, the wheel would lack it")
        for path in sorted((root / folder).rglob("*")):
            relative = path.relative_to(root)
            cache = any(part.startswith(".") or part == "__pycache__" for part in relative.parts) or path.suffix == ".pyc"
            if path.is_file() and not cache:
                files.append(relative)
    return files


class BuildPyWithData(build_py):
    """``build_py`` that also copies the data folders into the built package (not in editable mode: an editable
    install reads them in place)."""

    def _data_targets(self) -> list[tuple[Path, Path]]:
        return [(_ROOT / file, Path(self.build_lib, INSTALLED_DATA, file)) for file in data_files()]

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return
        for source, target in self._data_targets():
            self.mkpath(str(target.parent))
            self.copy_file(str(source), str(target))

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:
        outputs = super().get_outputs(include_bytecode)
        return outputs if self.editable_mode else [*outputs, *(str(target) for _, target in self._data_targets())]


if __name__ == "__main__":  # as setuptools runs it; tests import the module for data_files()
    setup(cmdclass={"build_py": BuildPyWithData})
