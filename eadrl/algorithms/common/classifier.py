"""Observed-behaviour classifier of EADRL: state and action sub-spaces and their classic representatives.

The paper (Zhao et al. 2024, Methods, "Observed behavior classification technique") segments the state space
into sub-spaces, each symbolised by one representative state (a *classic state*), and likewise the action space
(*classic actions*). It leaves the partition rule open; these are our choices (:class:`StatePartition`):

* **Declared cells**: when the env declares a :class:`~eadrl.envs.common.features.BehaviourPartition` (the task's
  own boundaries, e.g. COLREGs sectors), an observation first falls into one cell of that grid, found with the
  partition's own normalised edges.
* **Leaders over the whole observation** (leader clustering, Hartigan 1975, the threshold variant of online
  k-means, cf. DP-means): within its cell (or among all observations when no cell is declared) an observation
  joins its nearest classic state when its RMS distance per standardised feature is at most ``radius``, else it
  opens a new sub-space (up to ``max_states``; beyond that it joins its cell's nearest). ``"refined"`` mode (cells
  refined by leaders) uses every feature, where the cells alone use three of the sea's 39 and leave the rest at the
  first visitor's values; ``"declared"`` (one leader per cell, radius infinite) and ``"learned"`` (no cells) are
  the two ends. The measurement behind the default is ``benchmarks/classic_states.py``.
* **Classic state = the first observed member of its sub-space** (the leader), kept forever: the paper says
  classic states "are selected from the continuous observation states", i.e. they are observed states, not
  synthetic means. Sub-space ids are 0, 1, ... in order of opening and never change, so the classic-behaviour pool
  stores ids and looks the classic states up when it samples.
* **Actions**: the env's declared classic manoeuvres (:class:`DeclaredActions`, nearest manoeuvre wins), or, for
  an env that declares none, a regular grid over the scaled action box [-1, 1]^A including the bounds
  (:class:`ActionGrid`, ``n`` points per dimension; the bounds keep saturated actions, an odd ``n`` the null one).

Per call the classifier costs a few microseconds (``benchmarks/bench_eadrl_overhead.py`` measures it). It works
on the observations the env emits (before any ``VecNormalize``), which are the coordinates of the declared
partition and of the replay buffer.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from typing import Any, TypeVar

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnv

from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres

_Declared = TypeVar("_Declared", BehaviourPartition, ClassicManoeuvres)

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


class DeclaredCells:
    """The env's declared behaviour partition as a cell index per observation (flat index of its grid cell).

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
        self.shape = tuple(int(s) for s in partition.shape)
        edges = [np.array(e, dtype=np.float32) for e in partition.normalised_edges]
        # Edges padded with +inf to one (features, most edges) array: the bin of value v is the number of edges
        # <= v, i.e. searchsorted(edges, v, side="right") as BehaviourPartition.cell_indices computes it.
        self._padded_edges = np.full((indices.size, max(e.size for e in edges)), np.inf, dtype=np.float32)
        for row, feature_edges in zip(self._padded_edges, edges, strict=True):
            row[: feature_edges.size] = feature_edges
        self._strides = np.array([int(np.prod(self.shape[i + 1 :])) for i in range(len(self.shape))], dtype=np.intp)

    @property
    def n_cells(self) -> int:
        """Number of cells of the declared grid."""
        return int(np.prod(self.shape))

    def cell_ids(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Flat cell index of each observation (n, D) -> (n,)."""
        bins = (obs[:, self.feature_indices, None] >= self._padded_edges).sum(axis=2)
        return bins @ self._strides


class StatePartition:
    """State sub-spaces: declared cells, leaders over the standardised observation, or leaders within cells.

    Features are standardised by the half-width of the observation box where the box is finite, and by a running
    standard deviation (Welford) where it is not. Ids are 0, 1, ... in order of opening and never change.

    :param low: lower bounds of the observation box (D,)
    :param high: upper bounds of the observation box (D,)
    :param radius: RMS distance per standardised feature within which an observation joins a classic state of its
        cell (``math.inf``: one classic state per cell)
    :param max_states: most sub-spaces; once reached, an observation joins its cell's nearest classic state (a cell
        without one still opens one)
    :param cells: the declared cells, or None (all observations in one cell)
    """

    def __init__(
        self,
        low: NDArray[np.floating],
        high: NDArray[np.floating],
        radius: float,
        max_states: int,
        cells: DeclaredCells | None = None,
    ) -> None:
        if not (radius > 0 and not np.isnan(radius)):
            raise ValueError(f"state_radius must be a positive number, got {radius}")
        if cells is None and not np.isfinite(radius):
            raise ValueError("an infinite state_radius needs declared cells (else every observation is one state)")
        if max_states < 1:
            raise ValueError(f"max_classic_states must be at least 1, got {max_states}")
        low = np.asarray(low, dtype=np.float64)
        high = np.asarray(high, dtype=np.float64)
        self.obs_dim = low.size
        self.cells = cells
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
        #: classic states (n_states, D), row = id
        self.states = np.zeros((0, self.obs_dim), dtype=np.float32)
        #: cell of each classic state (n_states,)
        self.state_cells = np.zeros(0, dtype=np.intp)
        self._rescale()

    @property
    def declared(self) -> bool:
        """True when the sub-spaces lie inside the env's declared cells."""
        return self.cells is not None

    @property
    def n_states(self) -> int:
        """Number of sub-spaces opened so far."""
        return self.states.shape[0]

    def _cell_ids(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        return self.cells.cell_ids(obs) if self.cells is not None else np.zeros(obs.shape[0], dtype=np.intp)

    def _rescale(self) -> None:
        """Standardised classic states, transposed, and their squared norms (for :meth:`_nearest`)."""
        scaled = self.states * self.inv_scale
        self._scaled_states_t = np.ascontiguousarray(scaled.T)
        self._scaled_sq = (scaled * scaled).sum(axis=1)

    def _nearest(self, obs: NDArray[np.floating], cells: NDArray[np.intp]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Nearest classic state of the same cell and the squared standardised distance to it (inf: none)."""
        if not self.n_states:
            return np.full(obs.shape[0], UNKNOWN, dtype=np.intp), np.full(obs.shape[0], np.inf)
        scaled = obs * self.inv_scale
        # |c - x|^2 = |c|^2 - 2 c.x + |x|^2: one matrix product, cheaper than broadcasting differences for any K, D
        partial = self._scaled_sq - 2.0 * (scaled @ self._scaled_states_t)
        if self.cells is not None:
            partial = np.where(self.state_cells[None, :] == cells[:, None], partial, np.inf)
        nearest = partial.argmin(axis=1)
        rows = np.arange(obs.shape[0])
        dist_sq = partial[rows, nearest] + np.einsum("nd,nd->n", scaled, scaled)
        found = np.isfinite(partial[rows, nearest])
        return np.where(found, nearest, UNKNOWN), np.where(found, np.maximum(dist_sq, 0.0), np.inf)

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
        """Sub-space id of each observation (n, D), opening sub-spaces for the rows where ``update`` is True."""
        if not self.bounded.all():
            self._update_scale(obs if update is None else obs[update])
        cells = self._cell_ids(obs)
        ids, dist_sq = self._nearest(obs, cells)
        far = (ids == UNKNOWN) | (dist_sq > self.threshold_sq)
        if update is not None:
            far &= update
        if far.any():
            ids = ids.copy()
            for i in np.flatnonzero(far):  # rare after the first steps; later rows may join a leader opened here
                nearest, nearest_sq = self._nearest(obs[i : i + 1], cells[i : i + 1])
                if nearest[0] != UNKNOWN and (nearest_sq[0] <= self.threshold_sq or self.n_states >= self.max_states):
                    ids[i] = nearest[0]
                    continue
                self.states = np.concatenate([self.states, obs[i : i + 1].astype(np.float32)])
                self.state_cells = np.append(self.state_cells, cells[i])
                self._rescale()
                ids[i] = self.n_states - 1
        return ids

    def classify(self, obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Sub-space id of each observation without changing anything (:data:`UNKNOWN` where its cell has none)."""
        return self._nearest(obs, self._cell_ids(obs))[0]

    def classic_states(self, ids: NDArray[np.intp], obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """Classic state of each id; the observation itself where the id is :data:`UNKNOWN`."""
        known = ids != UNKNOWN
        if known.all():
            return self.states[ids]
        states = np.array(obs, dtype=np.float32)
        states[known] = self.states[ids[known]]
        return states

    def quantisation_error(self, obs: NDArray[np.floating]) -> NDArray[np.float64]:
        """RMS standardised distance per feature between each observation and its classic state (nan: none)."""
        ids = self.classify(obs)
        error = np.full(obs.shape[0], np.nan)
        known = ids != UNKNOWN
        diff = (obs[known] - self.states[ids[known]]) * self.inv_scale
        error[known] = np.sqrt((diff * diff).mean(axis=1))
        return error


class ClassicActionSet:
    """Classic actions: points in the scaled action box [-1, 1]^A; an action's sub-space is its nearest point.

    :param points: the classic actions (M, A), scaled
    :param names: one name per point (empty: unnamed)
    """

    def __init__(self, points: NDArray[np.floating], names: Sequence[str] = ()) -> None:
        self.points = np.array(points, dtype=np.float32).reshape(len(points), -1)
        self.names = tuple(names)
        self.counts = np.zeros(len(self.points), dtype=np.int64)

    @property
    def n_cells(self) -> int:
        return len(self.points)

    @property
    def n_used(self) -> int:
        """Number of classic actions executed so far."""
        return int(np.count_nonzero(self.counts))

    def classify(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """Id of the nearest point of each scaled action (n, A) -> (n,)."""
        diff = np.asarray(scaled_actions)[:, None, :] - self.points[None, :, :]
        return np.einsum("nma,nma->nm", diff, diff).argmin(axis=1).astype(np.intp)

    def observe(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """:meth:`classify` and count the ids as executed."""
        ids = self.classify(scaled_actions)
        if ids.size == 1:
            self.counts[ids] += 1
        else:
            np.add.at(self.counts, ids, 1)
        return ids


class DeclaredActions(ClassicActionSet):
    """The env's declared classic manoeuvres as classic actions (scaled to [-1, 1]^A by the caller).

    :param points: the manoeuvres' scaled actions (M, A)
    :param names: the manoeuvres' names
    """

    def __init__(self, points: NDArray[np.floating], names: Sequence[str]) -> None:
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or len(points) < 2 or not np.all(np.isfinite(points)) or np.abs(points).max() > 1.0 + 1e-6:
            raise ValueError(f"declared classic actions must be at least 2 finite scaled actions in [-1, 1], got {points}")
        super().__init__(points, names)


class ActionGrid(ClassicActionSet):
    """Classic actions of an env that declares none: a grid over the scaled action box [-1, 1]^A, bounds included.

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
        super().__init__(np.stack([g.ravel() for g in grids], axis=-1))  # (n_cells, A), C order

    def classify(self, scaled_actions: NDArray[np.floating]) -> NDArray[np.intp]:
        """Id of the nearest grid point of each scaled action (n, A) -> (n,), by rounding."""
        index = np.rint((scaled_actions + 1.0) * self._half_steps).clip(0.0, self._steps)
        return (index @ self._strides).astype(np.intp)


class ObservedBehaviourClassifier:
    """State sub-spaces (:class:`StatePartition`) and classic actions with their classic representatives.

    :param observation_space: flat Box observation space
    :param action_dim: number of (scaled) action dimensions
    :param partition: the env's declared behaviour partition, or None (leaders over the whole observation)
    :param state_radius: leader radius (see :class:`StatePartition`); ``math.inf`` with a partition: its cells only
    :param max_classic_states: most state sub-spaces
    :param manoeuvres: the env's classic manoeuvres as scaled actions (M, A) and their names, or None (a grid)
    :param n_action_bins: grid points per action dimension without manoeuvres (see :class:`ActionGrid`)
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        action_dim: int,
        partition: BehaviourPartition | None = None,
        state_radius: float = 0.1,
        max_classic_states: int = 512,
        manoeuvres: tuple[NDArray[np.floating], Sequence[str]] | None = None,
        n_action_bins: int | Sequence[int] = 5,
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"the classifier needs a flat Box observation space, got {observation_space}")
        obs_dim = observation_space.shape[0]
        cells = DeclaredCells(partition, obs_dim) if partition is not None else None
        low, high = observation_space.low.astype(np.float64), observation_space.high.astype(np.float64)
        self.states = StatePartition(low, high, state_radius, max_classic_states, cells)
        self.actions: ClassicActionSet
        if manoeuvres is not None:
            points, names = manoeuvres
            if np.shape(points)[-1] != action_dim:
                raise ValueError(f"classic manoeuvres have {np.shape(points)[-1]} action entries, the env {action_dim}")
            self.actions = DeclaredActions(points, names)
        else:
            self.actions = ActionGrid(n_action_bins, action_dim)

    @property
    def declared(self) -> bool:
        """True when the state sub-spaces lie in the env's declared partition cells."""
        return self.states.declared

    @property
    def declared_actions(self) -> bool:
        """True when the classic actions are the env's declared manoeuvres."""
        return isinstance(self.actions, DeclaredActions)

    @property
    def n_classic_states(self) -> int:
        return self.states.n_states

    @property
    def n_classic_actions(self) -> int:
        """Classic actions executed so far (the set has ``actions.n_cells``)."""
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


def _declared(env: VecEnv | None, attribute: str, kind: type[_Declared]) -> _Declared | None:
    """``attribute`` of the first sub-env of ``env`` if it is a ``kind``; None if the env or the attribute is absent.

    :raise ValueError: the attribute exists but is neither a ``kind`` nor None
    """
    if env is None:
        return None
    try:
        value = env.get_attr(attribute, indices=[0])[0]
    except AttributeError:
        return None
    if value is not None and not isinstance(value, kind):
        raise ValueError(f"env.{attribute} must be a {kind.__name__} or None, got {type(value).__name__}")
    return value


def declared_partition(env: VecEnv | None) -> BehaviourPartition | None:
    """The behaviour partition declared by the first sub-env of ``env`` (the training VecEnv), or None."""
    return _declared(env, "behaviour_partition", BehaviourPartition)


def declared_manoeuvres(env: VecEnv | None) -> ClassicManoeuvres | None:
    """The classic manoeuvres declared by the first sub-env of ``env`` (the training VecEnv), or None."""
    return _declared(env, "classic_manoeuvres", ClassicManoeuvres)
