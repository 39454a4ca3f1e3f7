"""Grasps and ContactSets built and indexed as a script does (audit A8): columns from
lists become arrays, a column of the wrong shape or a force_closure that is not a mask is
refused by name, and an index that does not pick rows (a 2-D index array, None) is an
IndexError, not a container whose columns have a second row axis."""

import numpy as np
import pytest

from meshgrasp import ContactSets, Grasps


def _columns(n=4):
    rng = np.random.default_rng(3)
    return dict(poses=np.tile(np.eye(4), (n, 1, 1)), widths=rng.random(n) * 0.08,
                contacts=rng.random((n, 2, 3)), normals=rng.random((n, 2, 3)),
                force_closure=np.array([True, False, True, False][:n]),
                epsilon=rng.random(n), tcp_offsets=np.full(n, 0.1034))


def test_columns_given_as_lists_are_stored_as_arrays():
    arrays = Grasps(**_columns())
    lists = Grasps(**{k: v.tolist() for k, v in _columns().items()})
    assert all(isinstance(c, np.ndarray) for c in lists._columns().values())
    assert lists == arrays
    assert repr(lists) == repr(arrays)
    assert lists.force_closure.dtype == bool


def test_a_column_of_the_wrong_shape_is_refused_by_name():
    with pytest.raises(ValueError, match=r"poses must have shape \(n, 4, 4\), got \(4, 3, 4\)"):
        Grasps(**{**_columns(), "poses": np.tile(np.eye(4)[:3], (4, 1, 1))})
    with pytest.raises(ValueError, match=r"widths must have shape \(n\), got \(4, 1\)"):
        Grasps(**{**_columns(), "widths": np.zeros((4, 1))})
    with pytest.raises(ValueError, match=r"contacts must have shape \(n, k, 3\)"):
        ContactSets(contacts=np.zeros((2, 3, 2)), normals=np.zeros((2, 3, 2)),
                    force_closure=np.zeros(2, bool), epsilon=np.zeros(2))
    with pytest.raises(ValueError, match="same number of contacts per row, got \\[3, 4\\]"):
        ContactSets(contacts=np.zeros((2, 3, 3)), normals=np.zeros((2, 4, 3)),
                    force_closure=np.zeros(2, bool), epsilon=np.zeros(2))


def test_force_closure_of_zeros_and_ones_masks_rows_and_other_numbers_are_refused():
    ints = Grasps(**{**_columns(), "force_closure": np.array([1, 0, 1, 0])})
    # as an int array, g[g.force_closure] picked rows 1, 0, 1, 0
    assert np.array_equal(ints[ints.force_closure].widths, _columns()["widths"][[0, 2]])
    with pytest.raises(ValueError, match="force_closure must be bool"):
        Grasps(**{**_columns(), "force_closure": _columns()["epsilon"]})


@pytest.mark.parametrize("index", [np.zeros((2, 2), dtype=int), None], ids=["2-D", "None"])
def test_an_index_that_does_not_pick_rows_is_an_index_error(index):
    g = Grasps(**_columns())
    with pytest.raises(IndexError, match="a grasp index must pick rows"):
        g[index]


def test_every_way_of_picking_rows_gives_the_rows_numpy_picks():
    g = Grasps(**_columns())
    for index in ([0, 2], np.array([3, 1]), [True, False, False, True], slice(None, None, -1),
                  (), Ellipsis):
        assert np.array_equal(g[index].widths, g.widths[index])
        assert g[index].poses.shape[1:] == (4, 4)


def test_one_row_prints_in_the_singular():
    g = Grasps(**_columns())
    assert repr(g[0]).startswith("Grasps(1 grasp, 1 force closure; poses (1, 4, 4)")
    assert repr(g[:2]).startswith("Grasps(2 grasps, 1 force closure;")
    sets = ContactSets(contacts=np.zeros((1, 3, 3)), normals=np.zeros((1, 3, 3)),
                       force_closure=np.ones(1, bool), epsilon=np.ones(1))
    assert repr(sets).startswith("ContactSets(1 set, 1 force closure;")
