"""Policies of EADRL, DRL and D2RL-style: TD3's own (the stages change the data, never the networks).

Only flat Box observations are supported (the observed-behaviour classifier works on feature vectors), hence
``MlpPolicy`` only -- the precedent is sb3-contrib's CrossQ.
"""

from __future__ import annotations

from stable_baselines3.td3.policies import MlpPolicy, TD3Policy

__all__ = ["MlpPolicy", "TD3Policy"]
