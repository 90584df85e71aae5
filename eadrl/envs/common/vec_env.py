"""SB3 :class:`VecEnv` s over the project's many-agent and many-scene envs.

* :class:`SharedPolicyVecEnv`: one SB3 policy for all agents of a PettingZoo parallel env, each agent one slot.
  ``TD3("MlpPolicy", SharedPolicyVecEnv(parallel_env), replay_buffer_class=ActiveTransitionReplayBuffer)`` trains
  every controlled vehicle with one network. An agent that finishes before the others leaves its slot *inactive*
  until the whole episode ends; ``infos[i]["active"]`` marks the transitions that are real, and
  :class:`~eadrl.algorithms.common.buffers.ActiveTransitionReplayBuffer` samples only those.
* :class:`VectorEnvAdapter`: a gymnasium ``VectorEnv`` that autoresets in the same step (such as
  :class:`~eadrl.envs.maritime.batched.BatchedSeaEnv`) as an SB3 VecEnv.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.wrappers.vector import DictInfoToList
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn


def _shared_box_space(agents: Sequence[Any], space_of: Callable[[Any], spaces.Space], kind: str) -> spaces.Box:
    """The one Box space every agent has.

    :param agents: agent ids, the first is the reference
    :param space_of: ``parallel_env.observation_space`` or ``parallel_env.action_space``
    :param kind: ``"observation"`` or ``"action"`` (for the error message)
    :return: the reference agent's space
    """
    agent_spaces = {agent: space_of(agent) for agent in agents}
    not_box = {agent: space for agent, space in agent_spaces.items() if not isinstance(space, spaces.Box)}
    if not_box:
        raise ValueError(
            f"SharedPolicyVecEnv needs Box {kind} spaces, but agent(s) {list(not_box)} have {list(not_box.values())}"
        )
    reference = agent_spaces[agents[0]]
    differing = [agent for agent, space in agent_spaces.items() if space != reference]
    if differing:
        raise ValueError(
            f"all agents must share one {kind} space to share one policy, but agent(s) {differing} have "
            f"{[agent_spaces[a] for a in differing]} while agent {agents[0]!r} has {reference}"
        )
    assert isinstance(reference, spaces.Box)
    return reference


class SharedPolicyVecEnv(VecEnv):
    """SB3 :class:`VecEnv` over ONE PettingZoo parallel env, one slot per possible agent (``possible_agents`` order).

    Per step, only the live agents receive their slot's action (actions of other slots are ignored). A slot whose
    agent terminates or truncates returns its real final transition: ``dones[i]=True``, its reward, its final
    observation as ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"] = truncated and not
    terminated`` (an agent removed from ``agents`` without either flag counts as truncated). Until the episode ends,
    that slot is *inactive*: it returns its last observation (frozen), reward 0, done False. Every info carries
    ``"active"``: True when the slot's agent acted in this step (its transition is real), False otherwise. When no
    agent is left, the parallel env is reset and all slots return their new first observation (the slots done in
    this step carry ``terminal_observation``). When an agent's episode ends, ``infos[i]["episode"] = {"r", "l",
    "t"}`` as SB3's ``Monitor`` writes it (return, length [steps], time since this VecEnv was built [s]).

    Because the slots share one env, calls that SB3 addresses to per-slot sub-envs act on that single env once:
    ``get_attr``/``env_method`` return the one result for every requested slot, ``set_attr`` sets it once, the
    parallel env is seeded with the first slot's seed (``seed(s)`` -> ``reset(seed=s)``) and per-slot reset options
    must be identical. SB3 counts ``num_timesteps`` per slot, inactive slots included. Do not wrap it in
    ``VecMonitor`` (it would count the inactive steps in the episode lengths).

    :param parallel_env: the PettingZoo parallel env; all agents need identical Box observation and action spaces
    """

    def __init__(self, parallel_env: ParallelEnv) -> None:
        self.parallel_env = parallel_env
        self.agent_ids: tuple[Any, ...] = tuple(parallel_env.possible_agents)
        if not self.agent_ids:
            raise ValueError("the parallel env has no possible_agents; SharedPolicyVecEnv needs at least one agent")
        observation_space = _shared_box_space(self.agent_ids, parallel_env.observation_space, "observation")
        action_space = _shared_box_space(self.agent_ids, parallel_env.action_space, "action")
        super().__init__(len(self.agent_ids), observation_space, action_space)
        if hasattr(parallel_env, "metadata"):
            self.metadata = parallel_env.metadata  # as DummyVecEnv does (render_fps for video recorders)
        self._slot_of = {agent: slot for slot, agent in enumerate(self.agent_ids)}
        self._obs = np.zeros((self.num_envs, *observation_space.shape), dtype=observation_space.dtype)
        self._actions = np.zeros((self.num_envs, *action_space.shape), dtype=action_space.dtype)
        self._episode_return = np.zeros(self.num_envs, dtype=np.float64)
        self._episode_length = np.zeros(self.num_envs, dtype=np.int64)
        self._t_start_s = time.time()

    def reset(self) -> np.ndarray:
        """Reset the parallel env with the pending seed/options (used once, as in DummyVecEnv).

        :return: (num_envs, *obs_shape) first observations; slots of agents absent at reset keep their last obs
        """
        options = self._options[0]
        if any(slot_options != options for slot_options in self._options):
            raise ValueError(
                f"the slots share one parallel env, so their reset options must be identical, got {self._options}"
            )
        obs, infos = self.parallel_env.reset(seed=self._seeds[0], options=options or None)
        self._reset_seeds()
        self._reset_options()
        self._start_episode(obs, infos)
        return self._obs.copy()

    def _start_episode(self, obs: dict[Any, Any], infos: dict[Any, dict[str, Any]]) -> None:
        """Load the first observations of a new episode and clear the episode statistics."""
        if not self.parallel_env.agents:
            raise ValueError("the parallel env has no live agent after reset(); nothing to step")
        for agent in self.parallel_env.agents:
            self._obs[self._slot_of[agent]] = obs[agent]
        self.reset_infos = [dict(infos.get(agent, {})) for agent in self.agent_ids]
        self._episode_return[:] = 0.0
        self._episode_length[:] = 0

    def step_async(self, actions: np.ndarray) -> None:
        """Store the slots' actions for :meth:`step_wait`.

        :param actions: (num_envs, *action_shape) actions; rows of inactive slots are ignored
        """
        actions = np.asarray(actions)
        if actions.size != self._actions.size:
            raise ValueError(f"expected actions of shape {self._actions.shape}, got shape {actions.shape}")
        # A fresh array each step: the env may keep references to the rows it receives.
        self._actions = actions.reshape(self._actions.shape).astype(self.action_space.dtype)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step the live agents; see the class docstring for the per-slot semantics.

        :return: observations (num_envs, *obs_shape), rewards (num_envs,), dones (num_envs,), infos (num_envs dicts)
        """
        acting = list(self.parallel_env.agents)
        obs, rewards, terminations, truncations, env_infos = self.parallel_env.step(
            {agent: self._actions[self._slot_of[agent]] for agent in acting}
        )
        live = set(self.parallel_env.agents)
        step_rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{"active": False, "TimeLimit.truncated": False} for _ in range(self.num_envs)]
        for agent in acting:
            slot = self._slot_of[agent]
            if agent in obs:
                self._obs[slot] = obs[agent]
            terminated = bool(terminations.get(agent, False))
            done = terminated or bool(truncations.get(agent, False)) or agent not in live
            reward = float(rewards.get(agent, 0.0))
            info = dict(env_infos.get(agent, {}))
            info["active"] = True
            info["TimeLimit.truncated"] = done and not terminated
            self._episode_return[slot] += reward
            self._episode_length[slot] += 1
            if done:
                info["terminal_observation"] = self._obs[slot].copy()
                info["episode"] = {
                    "r": round(float(self._episode_return[slot]), 6),
                    "l": int(self._episode_length[slot]),
                    "t": round(time.time() - self._t_start_s, 6),
                }
            step_rewards[slot] = reward
            dones[slot] = done
            infos[slot] = info
        for agent in live.difference(acting):  # agents that joined during this step
            if agent in obs:
                self._obs[self._slot_of[agent]] = obs[agent]
        if not live:
            self._start_episode(*self.parallel_env.reset())
        return self._obs.copy(), step_rewards, dones, infos

    def close(self) -> None:
        """Close the parallel env."""
        self.parallel_env.close()

    def _slots(self, indices: VecEnvIndices) -> list[int]:
        """The requested slot indices, checked to be in range."""
        slots = list(self._get_indices(indices))
        out_of_range = [i for i in slots if not 0 <= i < self.num_envs]
        if out_of_range:
            raise ValueError(f"slot indices {out_of_range} out of range for {self.num_envs} slots")
        return slots

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The parallel env's attribute, once per requested slot (all slots share that env).

        :raise AttributeError: if the parallel env has no such attribute
        """
        slots = self._slots(indices)
        value = getattr(self.parallel_env, attr_name)
        return [value] * len(slots)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the attribute on the parallel env, once whatever the slots (all slots share that env)."""
        self._slots(indices)
        setattr(self.parallel_env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call the parallel env's method ONCE and return its result for every requested slot."""
        slots = self._slots(indices)
        result = getattr(self.parallel_env, method_name)(*method_args, **method_kwargs)
        return [result] * len(slots)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """Whether the parallel env or one of the PettingZoo parallel wrappers around it is a ``wrapper_class``.

        True for SB3's ``Monitor``: this VecEnv writes Monitor's per-agent ``"episode"`` infos itself, so that
        ``evaluate_policy`` reads the agents' returns and lengths from them (its own counters would add the inactive
        steps to the lengths) and ``VecMonitor`` warns that it overwrites them.
        """
        slots = self._slots(indices)
        env: Any = self.parallel_env
        wrapped = wrapper_class is Monitor or isinstance(env, wrapper_class)
        while not wrapped and isinstance(env, BaseParallelWrapper):
            env = env.env
            wrapped = isinstance(env, wrapper_class)
        return [wrapped] * len(slots)

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The parallel env's one ``rgb_array`` frame (rendered once), for every slot."""
        if self.render_mode != "rgb_array":
            warnings.warn(f"The render mode is {self.render_mode}, but get_images() needs 'rgb_array'.", stacklevel=2)
            return [None] * self.num_envs
        return [self.parallel_env.render()] * self.num_envs

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """Render the shared scene once (not a tiling of per-slot copies).

        :param mode: None or the env's ``render_mode``
        :return: the frame in ``rgb_array`` mode, else None
        """
        if self.render_mode is None or (mode is not None and mode != self.render_mode):
            warnings.warn(
                f"render(mode={mode!r}) needs the parallel env's render_mode, which is {self.render_mode!r}.", stacklevel=2
            )
            return None
        frame = self.parallel_env.render()
        return frame if isinstance(frame, np.ndarray) else None


class VectorEnvAdapter(VecEnv):
    """SB3 :class:`VecEnv` over a gymnasium ``VectorEnv`` whose ``metadata["autoreset_mode"]`` is ``SAME_STEP``.

    It behaves as SB3's ``DummyVecEnv`` over the single envs: ``seed(s)`` seeds sub-env i with ``s + i`` at the next
    :meth:`reset`; a sub-env whose episode ends returns ``dones[i] = True`` and the first observation of its next
    episode, with its final observation as ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]
    = truncated and not terminated``; the other infos are the vector env's, one dict per sub-env (of the final step
    for those whose episode ended). Rewards are float32, as ``DummyVecEnv`` returns them.

    The sub-envs are one object, so calls addressed to sub-envs act on the vector env: ``get_attr`` returns its
    attribute for every requested index, ``set_attr`` sets it once, ``env_method`` calls it once and returns the result
    for every index, and per-sub-env reset options must be identical (the vector env resets with one dict).

    :param env: the vector env
    :raises ValueError: on another autoreset mode
    """

    def __init__(self, env: VectorEnv) -> None:
        mode = env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"VectorEnvAdapter needs a vector env that autoresets in the same step, got {mode!r}")
        self.env = env
        self._listed = DictInfoToList(env)
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray  # set by step_async

    def reset(self) -> np.ndarray:
        """Reset every sub-env with the pending seeds and options (used once, as in DummyVecEnv).

        :return: (num_envs, *obs_shape) first observations
        """
        options = self._options[0]
        if any(env_options != options for env_options in self._options):
            raise ValueError(f"the sub-envs are one vector env, so their reset options must be identical, got {self._options}")
        observations, self.reset_infos = self._listed.reset(seed=self._seeds, options=options or None)  # type: ignore[arg-type]
        self._reset_seeds()
        self._reset_options()
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for :meth:`step_wait`.

        :param actions: (num_envs, *action_shape) actions
        """
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step the vector env; see the class docstring for the infos of sub-envs whose episode ended.

        :return: observations, rewards (float32), dones, infos (one dict per sub-env)
        """
        observations, rewards, terminated, truncated, infos = self._listed.step(self._actions)
        dones = np.logical_or(terminated, truncated)
        for i in np.flatnonzero(dones).tolist():
            info = infos[i]
            final_observation = info.pop("final_obs")
            infos[i] = {
                **info.pop("final_info", info),
                "terminal_observation": final_observation,
                "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
            }
        return observations, np.asarray(rewards, dtype=np.float32), dones, infos

    def close(self) -> None:
        """Close the vector env."""
        self.env.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per requested index.

        :raise AttributeError: if it has no such attribute
        """
        value = getattr(self.env, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the vector env's attribute (once, whatever the indices)."""
        setattr(self.env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call the vector env's method ONCE and return its result for every requested index."""
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """False for every index: the sub-envs are no gymnasium envs that could be wrapped (wrap this VecEnv in
        ``VecMonitor`` for SB3's episode statistics)."""
        return [False for _ in self._get_indices(indices)]
