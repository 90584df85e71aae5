"""Learning algorithms: EADRL and the baselines DRL (TD3) and D2RL-style, all stable-baselines3 algorithms.

:data:`ALGORITHMS` is the one table of algorithm names that every command accepts (``eadrl train``, ``compare``,
``evaluate``, ``replay``); the classes load torch and stable-baselines3 on first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    from eadrl.algorithms.d2rl import D2RLStyle
    from eadrl.algorithms.drl import DRL
    from eadrl.algorithms.eadrl import EADRL

#: algorithm name -> "module:class" of every algorithm the commands train and load
ALGORITHMS: dict[str, str] = {
    "EADRL": "eadrl.algorithms.eadrl:EADRL",
    "DRL": "eadrl.algorithms.drl:DRL",
    "D2RL-style": "eadrl.algorithms.d2rl:D2RLStyle",
    "TD3": "stable_baselines3:TD3",
    "SAC": "stable_baselines3:SAC",
}

__all__ = ["ALGORITHMS", "DRL", "EADRL", "D2RLStyle", "algorithm_class"]


def algorithm_class(name: str) -> type[OffPolicyAlgorithm]:
    """The class of algorithm ``name`` (a key of :data:`ALGORITHMS`).

    :raises ValueError: unknown name
    """
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; algorithms: {', '.join(ALGORITHMS)}")
    module, attribute = ALGORITHMS[name].split(":")
    return getattr(importlib.import_module(module), attribute)


def __getattr__(name: str) -> Any:
    classes = {"EADRL": "EADRL", "DRL": "DRL", "D2RLStyle": "D2RL-style"}
    if name in classes:
        return algorithm_class(classes[name])
    raise AttributeError(f"module 'eadrl.algorithms' has no attribute {name!r}")
