"""Policies of EADRL, DRL and D2RL-style: TD3's own (the stages change the data, never the networks).

Only flat Box observations are supported (the observed-behaviour classifier works on feature vectors), hence
``MlpPolicy`` only -- the precedent is sb3-contrib's CrossQ.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.td3 import policies as td3_policies
from stable_baselines3.td3.policies import Actor
from torch import Tensor

__all__ = ["MlpPolicy", "TD3Policy"]


class TD3Policy(td3_policies.TD3Policy):
    """TD3's policy, acting with :attr:`deployed_actor` when the algorithm keeps one.

    The deployed actor is a running average of the actor's weights (DRL's ``deployed_actor_tau``); without it,
    the default, the policy is SB3's own. EADRL's explorer (``release_explorer``) is a second actor that only its
    rollouts use; its stage-one actor (``deployment_gate_episodes``) a frozen copy of what acted in stage 1.
    """

    deployed_actor: Actor | None
    explorer_actor: Actor | None
    stage_one_actor: Actor | None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.deployed_actor = None
        self.explorer_actor = None
        self.stage_one_actor = None

    def _frozen_copy(self, source: Actor) -> Actor:
        copy = self.make_actor(features_extractor=None)
        copy.load_state_dict(source.state_dict())
        copy.requires_grad_(False)
        copy.set_training_mode(False)
        return copy

    def add_deployed_actor(self) -> Actor:
        """Give the policy a deployed actor, a frozen copy of the actor that acting uses from now on."""
        self.deployed_actor = self._frozen_copy(self.actor)
        return self.deployed_actor

    def add_stage_one_actor(self) -> Actor:
        """Keep a frozen copy of the network that acts now (the deployed actor, else the actor) as
        :attr:`stage_one_actor` (EADRL's ``deployment_gate_episodes``); a second call replaces it."""
        self.stage_one_actor = self._frozen_copy(self.actor if self.deployed_actor is None else self.deployed_actor)
        return self.stage_one_actor

    def add_explorer_actor(self) -> Actor:
        """Give the policy an explorer (EADRL's ``release_explorer``), a trainable copy of the actor with an optimiser
        of its own (fresh), which ``predict`` does not use; a second call replaces it with a new copy."""
        explorer = self.make_actor(features_extractor=None)
        explorer.load_state_dict(self.actor.state_dict())
        explorer.optimizer = self.optimizer_class(  # type: ignore[call-arg]  # as SB3's _build
            explorer.parameters(), lr=self.actor.optimizer.param_groups[0]["lr"], **self.optimizer_kwargs
        )
        self.explorer_actor = explorer
        return explorer

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> Tensor:
        actor = self.actor if self.deployed_actor is None else self.deployed_actor
        return actor(observation)


class MlpPolicy(TD3Policy):
    """:class:`TD3Policy` with SB3's MLP feature extractor (SB3's ``MlpPolicy`` for TD3)."""
