"""D2RL-style baseline: dense learning from critical states on the DRL (TD3) base."""

from eadrl.algorithms.common.policies import MlpPolicy
from eadrl.algorithms.d2rl.d2rl import D2RLStyle, ObservedCriticality, ReconnectedReplayBuffer

__all__ = ["D2RLStyle", "MlpPolicy", "ObservedCriticality", "ReconnectedReplayBuffer"]
