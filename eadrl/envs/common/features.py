"""Declared observation features and the task's behaviour partition.

An env declares every entry of its observation vector as a :class:`Feature` (name, unit, the raw range used to
normalise it to [-1, 1]). It may also declare a :class:`BehaviourPartition`: for chosen features, the boundaries
that the task itself draws (for the sea, COLREGs bearing sectors, distance bands around the ship domain,
cross-track bands). The EADRL observed-behaviour classifier reads this partition; an env that declares none
still works (the classifier then learns its boundaries from data). Next to it the task may name its
:class:`ClassicManoeuvres` (hold course, a starboard turn, change lane left, brake, ...), the actions EADRL's
classifier snaps to; without them EADRL falls back to a grid over the action box.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray


@dataclass(frozen=True)
class Feature:
    """One observation entry.

    :param name: unique name, with the unit as suffix where useful (``cross_track_m``)
    :param unit: physical unit of the raw value (``"m"``, ``"rad"``, ``"1"`` for dimensionless)
    :param low: raw value mapped to -1 [unit]
    :param high: raw value mapped to +1 [unit]
    :param description: what it measures
    """

    name: str
    unit: str
    low: float
    high: float
    description: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high > self.low):
            raise ValueError(f"feature {self.name!r}: need finite low < high, got [{self.low}, {self.high}]")


class ObservationLayout:
    """The ordered features of an observation vector and their normalisation to [-1, 1]."""

    def __init__(self, features: Sequence[Feature]) -> None:
        names = [f.name for f in features]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate observation feature names: {duplicates}")
        if not features:
            raise ValueError("an observation layout needs at least one feature")
        self.features: tuple[Feature, ...] = tuple(features)
        self._index = {name: i for i, name in enumerate(names)}
        self.low = np.array([f.low for f in features], dtype=np.float64)
        self.high = np.array([f.high for f in features], dtype=np.float64)
        self.scale = 2.0 / (self.high - self.low)  # normalised units per raw unit
        # the normalised bounds as arrays: numpy converts a Python scalar operand anew at every call
        self._ones = np.ones(len(features))
        self._minus_ones = -self._ones

    def __len__(self) -> int:
        return len(self.features)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features)

    def index(self, name: str) -> int:
        """Position of feature ``name`` in the vector (``KeyError`` naming the valid features otherwise)."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"unknown observation feature {name!r}; features: {', '.join(self.names)}") from None

    def space(self) -> spaces.Box:
        """The normalised observation space: a float32 box [-1, 1]^D."""
        return spaces.Box(-1.0, 1.0, shape=(len(self),), dtype=np.float32)

    def normalise(self, raw: NDArray[np.float64]) -> NDArray[np.float32]:
        """Map raw values (..., D) to [-1, 1], clipping values outside the declared range."""
        scaled = raw - self.low
        scaled *= self.scale
        scaled -= self._ones
        return np.minimum(np.maximum(scaled, self._minus_ones, out=scaled), self._ones, out=scaled).astype(np.float32)

    def denormalise(self, normalised: NDArray[np.floating]) -> NDArray[np.float64]:
        """Map normalised values (..., D) back to raw units (inverse of :meth:`normalise` inside the range)."""
        return (np.asarray(normalised, dtype=np.float64) + 1.0) / self.scale + self.low


@dataclass(frozen=True)
class FeatureBins:
    """The task's own boundaries on one feature.

    :param feature: name of a feature of the layout
    :param edges: strictly increasing boundaries in the feature's raw unit
    :param labels: one name per bin (``len(edges) + 1``), e.g. COLREGs sectors
    """

    feature: str
    edges: tuple[float, ...]
    labels: tuple[str, ...]

    def __post_init__(self) -> None:
        edges = np.asarray(self.edges, dtype=np.float64)
        if edges.ndim != 1 or edges.size == 0 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
            raise ValueError(f"bins of {self.feature!r}: edges must be finite and strictly increasing, got {self.edges}")
        if len(self.labels) != len(self.edges) + 1:
            raise ValueError(f"bins of {self.feature!r}: need {len(self.edges) + 1} labels, got {len(self.labels)}")


class BehaviourPartition:
    """A grid over chosen features, given by the task: each observation falls into one cell.

    :param layout: the observation layout the bins refer to
    :param bins: boundaries per feature (features not listed are not partitioned)
    """

    def __init__(self, layout: ObservationLayout, bins: Sequence[FeatureBins]) -> None:
        features = [b.feature for b in bins]
        if len(set(features)) != len(features):
            raise ValueError(f"behaviour partition lists a feature twice: {features}")
        self.layout = layout
        self.bins = tuple(bins)
        self.feature_indices = np.array([layout.index(b.feature) for b in bins], dtype=np.intp)
        # Edges in the normalised float32 coordinates of the observation the policy sees, computed with the
        # layout's own arithmetic so that a raw value on an edge falls in the same bin after normalisation.
        self.normalised_edges: tuple[NDArray[np.float32], ...] = tuple(
            np.clip((np.asarray(b.edges, dtype=np.float64) - layout.low[i]) * layout.scale[i] - 1.0, -1.0, 1.0).astype(
                np.float32
            )
            for b, i in zip(self.bins, self.feature_indices, strict=True)
        )
        self.shape = tuple(len(b.labels) for b in self.bins)

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    def cell_indices(self, normalised_obs: NDArray[np.floating]) -> NDArray[np.intp]:
        """Bin index per partitioned feature for normalised observations (..., D) -> (..., n_features)."""
        obs = np.asarray(normalised_obs)
        columns = [
            np.searchsorted(edges, obs[..., i], side="right")
            for edges, i in zip(self.normalised_edges, self.feature_indices, strict=True)
        ]
        return np.stack(columns, axis=-1).astype(np.intp)

    def cell_labels(self, normalised_obs: NDArray[np.floating]) -> tuple[str, ...]:
        """Human-readable cell of one observation, one label per partitioned feature."""
        idx = self.cell_indices(normalised_obs)
        return tuple(b.labels[int(k)] for b, k in zip(self.bins, idx, strict=True))


@dataclass(frozen=True, eq=False)
class ClassicManoeuvres:
    """The task's classic manoeuvres: named actions in the env's action units (what EADRL's classifier snaps to).

    :param names: one unique, non-empty name per manoeuvre (``"hold_course"``, ``"change_left"``), at least two
    :param actions: (M, A) one action per name, in the env's action units (inside its action box); stored as a
        read-only float32 copy
    :param descriptions: what each manoeuvre does, in physical units; empty or one per name
    """

    names: tuple[str, ...]
    actions: NDArray[np.float32]
    descriptions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = tuple(self.names)
        if len(names) < 2:
            raise ValueError(f"classic manoeuvres: need at least 2, got {len(names)} ({list(names)})")
        if not all(isinstance(n, str) and n for n in names):
            raise ValueError(f"classic manoeuvres: names must be non-empty strings, got {list(names)}")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"classic manoeuvres: duplicate names {duplicates}")
        try:
            actions = np.array(self.actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"classic manoeuvres: actions must be a 2-D float array, got {self.actions!r}") from None
        if actions.ndim != 2 or actions.shape[1] == 0:
            raise ValueError(f"classic manoeuvres: actions must be a 2-D array (M, A) with A >= 1, got shape {actions.shape}")
        if actions.shape[0] != len(names):
            raise ValueError(f"classic manoeuvres: {len(names)} names but {actions.shape[0]} action rows")
        if not np.all(np.isfinite(actions)):
            bad = [n for n, row in zip(names, actions, strict=True) if not np.all(np.isfinite(row))]
            raise ValueError(f"classic manoeuvres: non-finite action of {bad}")
        descriptions = tuple(self.descriptions)
        if descriptions and len(descriptions) != len(names):
            raise ValueError(f"classic manoeuvres: {len(names)} names but {len(descriptions)} descriptions (none or one each)")
        stored = actions.astype(np.float32)
        stored.flags.writeable = False
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "actions", stored)
        object.__setattr__(self, "descriptions", descriptions)

    def __len__(self) -> int:
        return len(self.names)

    def check(self, action_space: spaces.Box | spaces.Discrete) -> None:
        """Check that every manoeuvre is an action of ``action_space``.

        A Box: one entry per dimension, inside [low, high]; a Discrete (the road's meta actions, an (M, 1) column of
        indices): an integer in [start, start + n).

        :raises ValueError: naming the manoeuvre, the entry and the bound it breaks
        """
        if isinstance(action_space, spaces.Discrete):
            shape: tuple[int, ...] = (1,)
            low = np.array([action_space.start], dtype=np.float64)
            high = low + (action_space.n - 1)
        elif isinstance(action_space, spaces.Box):
            shape = action_space.shape
            low, high = action_space.low.astype(np.float64), action_space.high.astype(np.float64)
        else:
            raise ValueError(f"classic manoeuvres: need a Box or Discrete action space, got {action_space}")
        width = self.actions.shape[1]
        if shape != (width,):
            raise ValueError(f"classic manoeuvres: actions have {width} entries, the action space has shape {shape}")
        for name, action in zip(self.names, self.actions.astype(np.float64), strict=True):
            for i, value in enumerate(action.tolist()):
                if value < low[i]:
                    raise ValueError(f"classic manoeuvre {name!r}: entry {i} = {value:g} is below the low bound {low[i]:g}")
                if value > high[i]:
                    raise ValueError(f"classic manoeuvre {name!r}: entry {i} = {value:g} is above the high bound {high[i]:g}")
                if isinstance(action_space, spaces.Discrete) and not value.is_integer():
                    raise ValueError(f"classic manoeuvre {name!r}: {value:g} is not an index of {action_space}")
