"""Module names of models saved before the algorithm-side helpers moved to :mod:`eadrl.algorithms.common`.

A model zip pickles its classifier and replay-buffer class by module path (``eadrl.common.classifier`` in models
saved before the move); :func:`register_legacy_modules` makes those paths name the new modules, so such models
load unchanged (``tests/algorithms/test_legacy_models.py``).
"""

from __future__ import annotations

import sys
import types

#: old module path -> new module path
LEGACY_MODULES: dict[str, str] = {
    "eadrl.common.buffers": "eadrl.algorithms.common.buffers",
    "eadrl.common.classic_buffer": "eadrl.algorithms.common.classic_buffer",
    "eadrl.common.classifier": "eadrl.algorithms.common.classifier",
    "eadrl.algorithms.eadrl.policies": "eadrl.algorithms.common.policies",
}


def register_legacy_modules() -> None:
    """Register the old module paths in ``sys.modules`` (modules load on first use by an unpickler)."""
    import importlib

    if "eadrl.common" not in sys.modules:
        package = types.ModuleType("eadrl.common", "old home of eadrl.algorithms.common (models saved before the move)")
        package.__path__ = []
        sys.modules["eadrl.common"] = package
    for old, new in LEGACY_MODULES.items():
        if old not in sys.modules:
            module = importlib.import_module(new)
            sys.modules[old] = module
            parent, _, name = old.rpartition(".")
            setattr(sys.modules.get(parent) or importlib.import_module(parent), name, module)
