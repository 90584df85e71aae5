"""EADRL, a TD3 subclass with a function learning stage on classic behaviours."""

from eadrl.algorithms.common.policies import MlpPolicy
from eadrl.algorithms.eadrl.eadrl import EADRL, SWITCH_REASONS

__all__ = ["EADRL", "SWITCH_REASONS", "MlpPolicy"]
