"""Check a built eadrl wheel: it carries the data folders in ``eadrl/_data`` and nothing but the package.

Usage: ``python scripts/wheel_contents.py dist/eadrl-*.whl`` prints the number of data files, or exits non-zero
naming what is missing or stray (``scripts/check_wheel.sh`` runs it).
"""

from __future__ import annotations

import sys
import zipfile

#: files a working install needs (the main job's scenario and model, a road net, the protocol's hyper-parameters)
NEEDED = (
    "eadrl/_data/models/SHA256SUMS",
    "eadrl/_data/models/eadrl_singapore_ebg.zip",
    "eadrl/_data/maritime_scenarios/singapore_ebg.yaml",
    "eadrl/_data/maritime_scenarios/singapore_ebg.nmea",
    "eadrl/_data/sumo_nets/highway.net.xml",
    "eadrl/_data/sumo_nets/vtypes.add.xml",
    "eadrl/_data/hyperparams/common.yml",
    "eadrl/cli.py",
    "eadrl/py.typed",
)


def problems(names: list[str]) -> list[str]:
    """What is wrong with a wheel of these member names (empty if nothing)."""
    found = [f"missing {name}" for name in NEEDED if name not in names]
    for name in names:
        top = name.split("/")[0]
        if not (top == "eadrl" or (top.startswith("eadrl-") and top.endswith(".dist-info"))):
            found.append(f"stray {name} (outside the package)")
        elif "__pycache__" in name.split("/") or name.endswith((".pyc", ".pyo")):
            found.append(f"stray {name} (a cache)")
    return found


def main(path: str) -> int:
    names = zipfile.ZipFile(path).namelist()
    found = problems(names)
    for problem in found:
        print(f"{path}: {problem}", file=sys.stderr)
    if not found:
        print(sum(name.startswith("eadrl/_data/") for name in names))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
