"""Observed-behaviour classifier of EADRL: state and action sub-spaces and their classic representatives.

The paper (Zhao et al. 2024, Methods, "Observed behavior classification technique") segments the state space
into sub-spaces, each symbolised by one representative state (a *classic state*), and likewise the action space
(*classic actions*). It leaves the partition rule open; these are our choices:

* **States, declared** (:class:`DeclaredStatePartition`): when the env declares a
  :class:`~eadrl.envs.common.features.BehaviourPartition` (the task's own boundaries, e.g. COLREGs sectors), a
  sub-space is exactly one cell of that grid, found with the partition's own normalised edges.
* **States, learned** (:class:`LearnedStatePartition`): otherwise, leader clustering (Hartigan 1975, the
  threshold variant of online k-means, cf. DP-means): an observation joins its nearest classic state when its RMS
  distance per standardised feature is at most ``radius``, else it opens a new sub-space (up to ``max_states``;
  beyond that it joins the nearest). The number of classic states adapts to the data (task-adaptive).
* **Classic state = the first observed member of its sub-space** (the leader), kept forever. The paper says
  classic states "are selected from the continuous observation states", i.e. they are observed states, not
  synthetic means. Fixed representatives also keep the classic pool exact: a stored classic state never goes
  stale (a running mean would move after the pool stored it), and the classifier costs no update per step.
* **Actions** (:class:`ActionGrid`): a regular grid of points over the scaled action box [-1, 1]^A including the
  bounds (``n`` points per dimension, nearest point wins). The bounds keep saturated (bang-bang) actions
  available and an odd ``n`` keeps the null action; a classic action is a grid point.

Per call the classifier costs a few microseconds (``benchmarks/bench_eadrl_overhead.py`` measures it). It works
on the observations the env emits (before any ``VecNormalize``), which are the coordinates of the declared
partition and of the replay buffer.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnv

from eadrl.envs.common.features import BehaviourPartition

#: sub-space id of an observation that no known sub-space holds (returned by ``classify`` only)
UNKNOWN = -1


class KeyedRows:
    """Rows of named numpy columns addressed by hashable keys; a row is created at a key's first use.

    Columns grow by doubling, so appending is amortised O(1). Key lookup is a dict lookup per key: for the few
    envs of one step this is faster than any vectorised sorted-key search (measured: ~0.3 µs per key).

    :param columns: name -> (shape of one row, dtype)
    :param capacity: initial number of rows
    """

    def __init__(self, columns: dict[str, tuple[tuple[int, ...], Any]], capacity: int = 64) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        #: name -> the whole column, capacity rows (rows from ``len(self)`` on are unused)
        self.arrays = {name: np.zeros((capacity, *shape), dtype=dtype) for name, (shape, dtype) in columns.items()}
        self.row_of: dict[Hashable, int] = {}

    def __len__(self) -> int:
        return len(self.row_of)

    def column(self, name: str) -> np.ndarray:
        """The filled rows of column ``name`` (a view: writes go to the table)."""
        return self.arrays[name][: len(self.row_of)]

    def lookup(self, keys: Iterable[Hashable]) -> NDArray[np.intp]:
        """Row of each key, :data:`UNKNOWN` for keys without a row."""
        row_of = self.row_of
        return np.array([row_of.get(key, UNKNOWN) for key in keys], dtype=np.intp)

    def rows(self, keys: Sequence[Hashable]) -> tuple[NDArray[np.intp], int]:
        """Row of each key, creating rows (zero-filled) for new keys.

        :param keys: the keys (a key repeated in ``keys`` gets one row)
        :return: rows, and the number of rows before the call (rows at or above it were created by this call)
        """
        row_of = self.row_of
        n_before = len(row_of)
        rows = np.array([row_of.setdefault(key, len(row_of)) for key in keys], dtype=np.intp)
        if len(row_of) > n_before:
            self._reserve(len(row_of))
        return rows, n_before

    def _reserve(self, n_rows: int) -> None:
        capacity = next(iter(self.arrays.values())).shape[0]
        if n_rows <= capacity:
            return
        while capacity < n_rows:
            capacity *= 2
        for name, array in self.arrays.items():
            grown = np.zeros((capacity, *array.shape[1:]), dtype=array.dtype)
            grown[: array.shape[0]] = array
            self.arrays[name] = grown


class StatePartition(Protocol):
    """What the classifier needs from a state partition."""

    @property
    def n_states(self) -> int:
        """Number of sub-spaces opened so far."""
        ...

    def observe(self, obs: NDArray[np.floating], update: NDArray[np.bool_] | None = None) -> NDArray[np.intp]:
        """Sub-space id of each observation (n, D), opening sub-spaces for the rows where ``update`` is True."""
        ...

    def classify(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Sub-space id of each observation without changing anything (:data:`UNKNOWN` if none holds it)."""
        ...

    def classic_states(self, ids: NDArray[np.intp], obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """Classic state of each id; the observation itself where the id has no classic state yet."""
        ...


class DeclaredStatePartition:
    """The env's declared behaviour partition as state sub-spaces: one sub-space per cell, ids = flat cell index.

    The edges are copied from the partition (no reference to the env is kept, so the classifier pickles on its
    own) and applied with the same ``searchsorted(side="right")`` as
    :meth:`~eadrl.envs.common.features.BehaviourPartition.cell_indices`, so the mapping is exact.

    :param partition: the env's declared partition
    :param obs_dim: length of the observation vector
    """

    def __init__(self, partition: BehaviourPartition, obs_dim: int) -> None:
        indices = np.asarray(partition.feature_indices, dtype=np.intp)
        if indices.size == 0:
            raise ValueError("the declared behaviour partition lists no feature")
        if indices.max() >= obs_dim:
            raise ValueError(
                f"the declared behaviour partition uses feature index {int(indices.max())}, but observations have "
                f"{obs_dim} entries (is the env wrapped in an observation wrapper? use state_partition='learned')"
            )
        self.feature_indices = indices
        self.edges = tuple(np.array(e, dtype=np.float32) for e in partition.normalised_edges)
        self.shape = tuple(int(s) for s in partition.shape)
        # Edges padded with +inf to one (features, most edges) array: the bin of value v is the number of edges
        # <= v, i.e. searchsorted(edges, v, side="right") as BehaviourPartition.cell_indices computes it.
        self._padded_edges = np.full((indices.size, max(e.size for e in self.edges)), np.inf, dtype=np.float32)
        for row, edges in zip(self._padded_edges, self.edges, strict=True):
            row[: edges.size] = edges
        self._strides = np.array([int(np.prod(self.shape[i + 1 :])) for i in range(len(self.shape))], dtype=np.intp)
        self.obs_dim = obs_dim
        self.table = KeyedRows({"state": ((obs_dim,), np.float32)})

    @property
    def n_states(self) -> int:
        return len(self.table)

    @property
    def n_cells(self) -> int:
        """Number of cells of the declared grid."""
        return int(np.prod(self.shape))

    def cell_ids(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Flat cell index of each observation (n, D) -> (n,)."""
        bins = (obs[:, self.feature_indices, None] >= self._padded_edges).sum(axis=2)
        return bins @ self._strides

    def observe(self, obs: NDArray[np.floating], update: NDArray[np.bool_] | None = None) -> NDArray[np.intp]:
        ids = self.cell_ids(obs)
        opening = ids if update is None else ids[update]
        rows, n_before = self.table.rows(opening.tolist())
        if len(self.table) > n_before:
            created = rows >= n_before
            opening_obs = obs if update is None else obs[update]
            self.table.column("state")[rows[created]] = opening_obs[created]  # first member of a new cell
        return ids

    def classify(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        return self.cell_ids(obs)

    def classic_states(self, ids: NDArray[np.intp], obs: NDArray[np.floating]) -> NDArray[np.float32]:
        rows = self.table.lookup(ids.tolist())
        known = rows != UNKNOWN
        if known.all():
            return self.table.arrays["state"][rows]
        states = np.array(obs, dtype=np.float32)
        states[known] = self.table.arrays["state"][rows[known]]
        return states


class LearnedStatePartition:
    """Leader clustering on standardised observations: sub-spaces are learned from the data.

    Features are standardised by the half-width of the observation box where the box is finite, and by a running
    standard deviation (Welford) where it is not. Ids are 0, 1, ... in order of opening and never change.

    :param low: lower bounds of the observation box (D,)
    :param high: upper bounds of the observation box (D,)
    :param radius: RMS distance per standardised feature within which an observation joins a classic state
    :param max_states: most sub-spaces; once reached, every observation joins its nearest classic state
    """

    def __init__(self, low: NDArray[np.floating], high: NDArray[np.floating], radius: float, max_states: int) -> None:
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"state_radius must be a positive finite number, got {radius}")
        if max_states < 1:
            raise ValueError(f"max_classic_states must be at least 1, got {max_states}")
        low = np.asarray(low, dtype=np.float64)
        high = np.asarray(high, dtype=np.float64)
        self.obs_dim = low.size
        self.radius = float(radius)
        self.max_states = int(max_states)
        self.bounded = np.isfinite(low) & np.isfinite(high) & (high > low)
        half_range = np.where(self.bounded, (high - low) / 2.0, 1.0)
        self._fixed_inv_scale = 1.0 / half_range
        self.inv_scale = self._fixed_inv_scale.copy()
        # Welford accumulators of the unbounded features
        self._count = 0
        self._mean = np.zeros(self.obs_dim)
        self._m2 = np.zeros(self.obs_dim)
        self.threshold_sq = self.radius**2 * self.obs_dim
        self.states = np.zeros((0, self.obs_dim), dtype=np.float32)
        self._rescale()

    @property
    def n_states(self) -> int:
        return self.states.shape[0]

    def _rescale(self) -> None:
        """Standardised classic states, transposed, and their squared norms (for :meth:`_nearest`)."""
        scaled = self.states * self.inv_scale
        self._scaled_states_t = np.ascontiguousarray(scaled.T)
        self._scaled_sq = (scaled * scaled).sum(axis=1)

    def _nearest(self, obs: NDArray[np.floating]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Nearest classic state and squared standardised distance to it, per observation."""
        scaled = obs * self.inv_scale
        # |c - x|^2 = |c|^2 - 2 c.x + |x|^2: one matrix product, cheaper than broadcasting differences for any K, D
        partial = self._scaled_sq - 2.0 * (scaled @ self._scaled_states_t)
        nearest = partial.argmin(axis=1)
        dist_sq = partial[np.arange(obs.shape[0]), nearest] + np.einsum("nd,nd->n", scaled, scaled)
        return nearest, np.maximum(dist_sq, 0.0)

    def _update_scale(self, obs: NDArray[np.floating]) -> None:
        for row in obs:  # Welford per observation; only envs with unbounded features pay for it
            self._count += 1
            delta = row - self._mean
            self._mean += delta / self._count
            self._m2 += delta * (row - self._mean)
        if self._count > 1:
            std = np.sqrt(self._m2 / (self._count - 1))
            self.inv_scale = np.where(self.bounded, self._fixed_inv_scale, 1.0 / np.maximum(std, 1e-6))
            self._rescale()

    def observe(self, obs: NDArray[np.floating], update: NDArray[np.bool_] | None = None) -> NDArray[np.intp]:
        if not self.bounded.all():
            self._update_scale(obs if update is None else obs[update])
        if self.n_states:
            ids, dist_sq = self._nearest(obs)
        else:
            ids, dist_sq = np.full(obs.shape[0], UNKNOWN, dtype=np.intp), np.full(obs.shape[0], np.inf)
        far = dist_sq > self.threshold_sq
        if update is not None:
            far &= update
        if far.any() and self.n_states < self.max_states:
            ids = ids.copy()
            for i in np.flatnonzero(far):  # rare after the first steps; later rows may join a leader opened here
                if self.n_states:
                    nearest, nearest_sq = self._nearest(obs[i : i + 1])
                    if nearest_sq[0] <= self.threshold_sq or self.n_states >= self.max_states:
                        ids[i] = nearest[0]
                        continue
                self.states = np.concatenate([self.states, obs[i : i + 1].astype(np.float32)])
                self._rescale()
                ids[i] = self.n_states - 1
        return ids

    def classify(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        if not self.n_states:
            return np.full(obs.shape[0], UNKNOWN, dtype=np.intp)
        return self._nearest(obs)[0]

    def classic_states(self, ids: NDArray[np.intp], obs: NDArray[np.floating]) -> NDArray[np.float32]:
        known = ids != UNKNOWN
        if known.all():
            return self.states[ids]
        states = np.array(obs, dtype=np.float32)
        states[known] = self.states[ids[known]]
        return states


class ActionGrid:
    """Classic actions: a grid of points over the scaled action box [-1, 1]^A, bounds included.

    :param n_bins: points per action dimension (one int for all, or one per dimension), each at least 2
    :param action_dim: number of action dimensions
    """

    def __init__(self, n_bins: int | Sequence[int], action_dim: int) -> None:
        bins = [int(n_bins)] * action_dim if isinstance(n_bins, int | np.integer) else [int(b) for b in n_bins]
        if len(bins) != action_dim:
            raise ValueError(f"n_action_bins needs one entry per action dimension ({action_dim}), got {list(bins)}")
        if min(bins) < 2:
            raise ValueError(f"n_action_bins must be at least 2 per dimension (the grid includes both bounds), got {bins}")
        self.shape = tuple(bins)
        self._steps = np.array([b - 1 for b in bins], dtype=np.float64)
        self._half_steps = 0.5 * self._steps
        self._strides = np.array([int(np.prod(bins[i + 1 :])) for i in range(len(bins))], dtype=np.float64)
        grids = np.meshgrid(*[np.linspace(-1.0, 1.0, b) for b in bins], indexing="ij")
        self.points = np.stack([g.ravel() for g in grids], axis=-1).astype(np.float32)  # (n_cells, A), C order
        self.counts = np.zeros(len(self.points), dtype=np.int64)

    @property
    def n_cells(self) -> int:
        return len(self.points)

    @property
    def n_used(self) -> int:
        """Number of classic actions executed so far."""
        return int(np.count_nonzero(self.counts))

    def classify(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """Id of the nearest grid point of each scaled action (n, A) -> (n,)."""
        index = np.rint((scaled_actions + 1.0) * self._half_steps).clip(0.0, self._steps)
        return (index @ self._strides).astype(np.intp)

    def observe(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """:meth:`classify` and count the ids as executed."""
        ids = self.classify(scaled_actions)
        if ids.size == 1:
            self.counts[ids] += 1
        else:
            np.add.at(self.counts, ids, 1)
        return ids


class ObservedBehaviourClassifier:
    """State sub-spaces (declared or learned) and action sub-spaces with their classic representatives.

    :param observation_space: flat Box observation space
    :param action_dim: number of (scaled) action dimensions
    :param partition: the env's declared behaviour partition, or None to learn the state sub-spaces
    :param n_action_bins: grid points per action dimension (see :class:`ActionGrid`)
    :param state_radius: leader-clustering radius (learned states only, see :class:`LearnedStatePartition`)
    :param max_classic_states: most learned state sub-spaces
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        action_dim: int,
        partition: BehaviourPartition | None = None,
        n_action_bins: int | Sequence[int] = 5,
        state_radius: float = 0.1,
        max_classic_states: int = 512,
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"the classifier needs a flat Box observation space, got {observation_space}")
        obs_dim = observation_space.shape[0]
        self.states: DeclaredStatePartition | LearnedStatePartition
        if partition is not None:
            self.states = DeclaredStatePartition(partition, obs_dim)
        else:
            low, high = observation_space.low.astype(np.float64), observation_space.high.astype(np.float64)
            self.states = LearnedStatePartition(low, high, state_radius, max_classic_states)
        self.actions = ActionGrid(n_action_bins, action_dim)

    @property
    def declared(self) -> bool:
        """True when the state sub-spaces come from the env's declared partition."""
        return isinstance(self.states, DeclaredStatePartition)

    @property
    def n_classic_states(self) -> int:
        return self.states.n_states

    @property
    def n_classic_actions(self) -> int:
        """Classic actions executed so far (the grid has ``actions.n_cells``)."""
        return self.actions.n_used

    def observe_states(self, obs: NDArray[np.floating], update: NDArray[np.bool_] | None = None) -> NDArray[np.intp]:
        """Sub-space ids of observed states (n, D), opening new sub-spaces where ``update`` (default all) is True."""
        return self.states.observe(np.asarray(obs), update)

    def classify_states(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Sub-space ids without changing the classifier (:data:`UNKNOWN` where none is known)."""
        return self.states.classify(np.asarray(obs))

    def classic_states(self, ids: NDArray[np.intp], obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """Classic state of each id (n, D); the observation itself where the sub-space has none yet."""
        return self.states.classic_states(ids, np.asarray(obs))

    def observe_actions(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """Action sub-space ids of executed scaled actions (n, A), counted as used."""
        return self.actions.observe(scaled_actions)

    def classify_actions(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """Action sub-space ids (n, A) -> (n,) without counting them."""
        return self.actions.classify(scaled_actions)

    def classic_actions(self, ids: NDArray[np.intp]) -> NDArray[np.float32]:
        """Scaled classic action of each action id (n,) -> (n, A)."""
        return self.actions.points[ids]


def declared_partition(env: VecEnv | None) -> BehaviourPartition | None:
    """The behaviour partition declared by the first sub-env of ``env``, or None if it declares none.

    :param env: the training VecEnv (its sub-envs may lack the attribute)
    :raise ValueError: the attribute exists but is not a :class:`BehaviourPartition`
    """
    if env is None:
        return None
    try:
        partition = env.get_attr("behaviour_partition", indices=[0])[0]
    except AttributeError:
        return None
    if partition is not None and not isinstance(partition, BehaviourPartition):
        raise ValueError(f"env.behaviour_partition must be a BehaviourPartition or None, got {type(partition).__name__}")
    return partition
