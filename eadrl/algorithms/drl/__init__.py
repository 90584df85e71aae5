"""General DRL (the paper's baseline): TD3 with Gaussian exploration noise."""

from eadrl.algorithms.common.policies import MlpPolicy
from eadrl.algorithms.drl.drl import DRL

__all__ = ["DRL", "MlpPolicy"]
