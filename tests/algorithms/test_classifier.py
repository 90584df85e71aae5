"""Observed-behaviour classifier: declared cells mapped exactly, leaders (alone or within cells), classic actions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env

from eadrl.algorithms.common.classifier import (
    UNKNOWN,
    ActionGrid,
    DeclaredActions,
    KeyedRows,
    ObservedBehaviourClassifier,
    StatePartition,
    declared_manoeuvres,
    declared_partition,
)
from tests.algorithms.envs import PartitionedEnv, RiskCountEnv, demo_layout, demo_partition

BOX3 = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)


def declared(partition_radius: float = math.inf) -> ObservedBehaviourClassifier:
    return ObservedBehaviourClassifier(BOX3, 1, partition=demo_partition(demo_layout()), state_radius=partition_radius)


def test_declared_partition_is_mapped_exactly() -> None:
    partition = demo_partition(demo_layout())
    classifier = declared()
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, size=(2000, 3)).astype(np.float32)
    # values exactly on the edges and one float32 step either side of them
    edges = np.array([-0.5, 0.5, 0.0], dtype=np.float32)
    for edge in edges:
        for value in (np.nextafter(edge, np.float32(-2)), edge, np.nextafter(edge, np.float32(2))):
            obs = np.vstack([obs, [value, 0.3, value], [0.2, -0.7, value], [value, 0.0, -0.9]]).astype(np.float32)
    ids = classifier.observe_states(obs)
    expected_cells = np.ravel_multi_index(tuple(partition.cell_indices(obs).T), partition.shape)
    # one classic state per cell: ids follow the cells one to one (ids in order of first visit)
    np.testing.assert_array_equal(classifier.states.state_cells[ids], expected_cells)
    np.testing.assert_array_equal(classifier.classify_states(obs), ids)
    assert classifier.declared and classifier.n_classic_states == partition.n_cells == 6
    # hand-solved: bearing -0.5 is the first edge (side "right": on the edge -> upper bin), cross-track 0 likewise
    cells = classifier.states.state_cells[classifier.classify_states(np.array([[-0.5, 0.0, 0.0], [-0.51, 0.9, -0.01]]))]
    assert cells.tolist() == [3, 0]


def test_refined_cells_split_by_the_other_features_and_never_cross_a_cell() -> None:
    classifier = declared(partition_radius=0.1)
    # same cell (bearing < -0.5, cross-track < 0), 0.5 apart in the free feature: two classic states
    obs = np.array([[-0.9, -0.5, -0.4], [-0.9, 0.0, -0.4], [-0.9, 0.02, -0.4]], dtype=np.float32)
    assert classifier.observe_states(obs).tolist() == [0, 1, 1]
    # nearest overall (distance 0.01 from state 1) but in another cell: opens its own
    other_cell = np.array([[-0.49, 0.0, -0.4]], dtype=np.float32)
    assert classifier.classify_states(other_cell).tolist() == [UNKNOWN]
    assert classifier.observe_states(other_cell).tolist() == [2]
    error = classifier.states.quantisation_error(np.array([[-0.9, 0.03, -0.4]], dtype=np.float32))
    np.testing.assert_allclose(error, [0.03 / math.sqrt(3)], rtol=1e-5)


def test_declared_classic_state_is_the_first_member_of_its_cell() -> None:
    classifier = declared()
    first = np.array([[0.1, 0.2, 0.3], [-0.9, 0.0, -0.4]], dtype=np.float32)
    later = np.array([[0.4, -0.8, 0.9], [-0.6, 0.5, -0.1]], dtype=np.float32)  # same cells as ``first``
    ids = classifier.observe_states(first)
    assert classifier.observe_states(later).tolist() == ids.tolist()
    np.testing.assert_array_equal(classifier.classic_states(ids, later), first)
    # a classic state lies in its own cell
    np.testing.assert_array_equal(classifier.classify_states(classifier.classic_states(ids, later)), ids)
    # a cell never observed has no classic state: the observation stands for itself; classify opens nothing
    unseen = np.array([[0.9, 0.0, -0.9]], dtype=np.float32)
    np.testing.assert_array_equal(classifier.classic_states(classifier.classify_states(unseen), unseen), unseen)
    assert classifier.n_classic_states == 2


def test_update_mask_opens_only_masked_rows() -> None:
    classifier = declared()
    obs = np.array([[0.1, 0.0, 0.3], [-0.9, 0.0, -0.4]], dtype=np.float32)
    classifier.observe_states(obs, update=np.array([False, True]))
    assert classifier.n_classic_states == 1


def test_partition_with_more_features_than_observations_is_rejected() -> None:
    with pytest.raises(ValueError, match="feature index 2, but observations have 2 entries"):
        ObservedBehaviourClassifier(spaces.Box(-1, 1, (2,)), 1, partition=demo_partition(demo_layout()))


def test_leader_clustering_hand_solved() -> None:
    # 1-D box [-1, 1] (scale 1): radius 0.1 -> joins within distance 0.1 of a leader
    states = StatePartition(np.array([-1.0]), np.array([1.0]), radius=0.1, max_states=3)
    assert states.classify(np.array([[0.0]])).tolist() == [UNKNOWN]
    ids = states.observe(np.array([[0.0], [0.05], [0.5], [0.55], [0.3], [-0.5], [0.31]]))
    # 0.0 opens 0; 0.05 joins it; 0.5 opens 1 (within the same call); 0.55 joins 1; 0.3 opens 2; then the cap:
    # -0.5 joins its nearest (0) and 0.31 joins 2
    assert ids.tolist() == [0, 0, 1, 1, 2, 0, 2]
    np.testing.assert_array_equal(states.states[:, 0], np.array([0.0, 0.5, 0.3], dtype=np.float32))
    assert states.classify(np.array([[0.42]])).tolist() == [1]


def test_leader_radius_is_per_standardised_feature() -> None:
    # 2-D box of half-widths 1 and 10: a step of 1.0 in feature 1 is 0.1 standardised
    states = StatePartition(np.array([-1.0, -10.0]), np.array([1.0, 10.0]), radius=0.1, max_states=10)
    ids = states.observe(np.array([[0.0, 0.0], [0.0, 1.4], [0.0, 1.5]]))
    # RMS distance: sqrt((0.14^2) / 2) = 0.099 joins, sqrt(0.15^2 / 2) = 0.106 opens
    assert ids.tolist() == [0, 0, 1]


def test_unbounded_features_use_a_running_std() -> None:
    states = StatePartition(np.array([-np.inf]), np.array([np.inf]), radius=0.5, max_states=100)
    rng = np.random.default_rng(1)
    states.observe(rng.normal(0.0, 100.0, size=(500, 1)))
    assert 1 / 130 < states.inv_scale[0] < 1 / 70  # ~1/std
    assert states.n_states < 20  # standardised: a few clusters cover +-3 std, not thousands


def test_action_grid_hand_solved() -> None:
    grid = ActionGrid(5, 1)
    np.testing.assert_array_equal(grid.points[:, 0], [-1.0, -0.5, 0.0, 0.5, 1.0])
    ids = grid.classify(np.array([[-1.0], [-0.74], [0.2], [0.26], [1.3]]))
    assert ids.tolist() == [0, 1, 2, 3, 4]
    grid2 = ActionGrid((3, 2), 2)
    assert grid2.n_cells == 6
    ids2 = grid2.observe(np.array([[0.1, -0.9], [0.9, 0.9], [0.9, 0.8]]))
    assert ids2.tolist() == [2, 5, 5]
    np.testing.assert_array_equal(grid2.points[ids2], [[0.0, -1.0], [1.0, 1.0], [1.0, 1.0]])
    assert grid2.n_used == 2 and grid2.counts[5] == 2


@pytest.mark.parametrize(
    ("n_bins", "dim", "message"),
    [(1, 1, "at least 2"), ((3, 3), 1, "one entry per action dimension"), ((3, 1), 2, "at least 2")],
)
def test_action_grid_rejects_bad_bins(n_bins: int | tuple[int, ...], dim: int, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ActionGrid(n_bins, dim)


def test_declared_actions_snap_to_the_nearest_manoeuvre() -> None:
    actions = DeclaredActions(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, -1.0]]), ("hold", "right", "down"))
    assert actions.observe(np.array([[0.1, 0.1], [0.6, 0.0], [0.3, -0.6], [0.0, -0.49]])).tolist() == [0, 1, 2, 0]
    assert actions.n_used == 3 and actions.names[1] == "right"
    with pytest.raises(ValueError, match="at least 2 finite scaled actions"):
        DeclaredActions(np.array([[0.0, 2.0], [0.0, 0.0]]), ("a", "b"))
    with pytest.raises(ValueError, match="1 action entries, the env 2"):
        ObservedBehaviourClassifier(BOX3, 2, manoeuvres=(np.array([[0.0], [1.0]]), ("a", "b")))


def test_bad_classifier_arguments() -> None:
    with pytest.raises(ValueError, match="flat Box observation space"):
        ObservedBehaviourClassifier(spaces.Box(-1, 1, (2, 2)), 1)
    with pytest.raises(ValueError, match="state_radius must be a positive"):
        ObservedBehaviourClassifier(BOX3, 1, state_radius=0.0)
    with pytest.raises(ValueError, match="max_classic_states must be at least 1"):
        ObservedBehaviourClassifier(BOX3, 1, max_classic_states=0)
    with pytest.raises(ValueError, match="infinite state_radius needs declared cells"):
        ObservedBehaviourClassifier(BOX3, 1, state_radius=math.inf)


def test_keyed_rows_grow_and_deduplicate() -> None:
    table = KeyedRows({"x": ((2,), np.float32)}, capacity=1)
    rows, n_before = table.rows([(0, 1), (2, 3), (0, 1)])
    assert rows.tolist() == [0, 1, 0] and n_before == 0
    rows, n_before = table.rows([(2, 3), (4, 4)])
    assert rows.tolist() == [1, 2] and n_before == 2
    assert len(table) == 3 and table.column("x").shape == (3, 2)
    assert table.lookup([(4, 4), (9, 9)]).tolist() == [2, UNKNOWN]


def test_declared_partition_is_read_from_a_vec_env() -> None:
    vec_env = make_vec_env(PartitionedEnv, n_envs=2)
    partition = declared_partition(vec_env)
    assert partition is not None and partition.shape == (3, 2)
    assert declared_partition(make_vec_env(RiskCountEnv)) is None  # no such attribute
    assert declared_partition(None) is None
    assert declared_manoeuvres(vec_env) is None and declared_manoeuvres(None) is None


def test_a_declared_attribute_of_the_wrong_type_is_a_clear_error() -> None:
    class Wrong(PartitionedEnv):
        classic_manoeuvres = "hold course"

    with pytest.raises(ValueError, match=r"env\.classic_manoeuvres must be a ClassicManoeuvres or None, got str"):
        declared_manoeuvres(make_vec_env(Wrong))
