"""Neighbour lists: cell lists with ghost images equal all-pairs minimum-image search."""

from __future__ import annotations

import numpy as np
import pytest
from sdpd_reference import brute_force

from sdpd import cells


@pytest.mark.parametrize(
    "periodic", [(True, True, True), (True, False, True), (False, True, False), (False,) * 3]
)
@pytest.mark.parametrize("cutoff", [0.7, 1.3, 1.95])
def test_build_equals_brute_force(periodic, cutoff):
    rng = np.random.default_rng(1)
    box = np.array([4.0, 5.0, 6.0])
    per = np.array(periodic)
    pos = rng.random((1500, 3)) * box + rng.integers(-3, 4, (1500, 3)) * box * per
    nl = cells.build(pos, box, per, cutoff)
    start, index = brute_force(pos, box, per, cutoff)
    np.testing.assert_array_equal(nl.start, start)
    for i in range(nl.n):  # rows in the scan's order: the same sets, each neighbour once
        row = nl.row(i)
        np.testing.assert_array_equal(np.sort(row), index[start[i] : start[i + 1]])
        assert len(np.unique(row)) == len(row)
    assert nl.n_pairs * 2 == len(index)
    assert_half_rows_owned(nl, every=7)


def owns_reference(i: int, j: int) -> bool:
    """The ownership rule of the half list, written out: j > i and i + j even, or j < i and
    i + j odd."""
    return (j > i and (i + j) % 2 == 0) or (j < i and (i + j) % 2 == 1)


def assert_half_rows_owned(nl: cells.NeighbourList, every: int = 1) -> None:
    """The half row of i is its full row's entries that i owns, in the full row's order."""
    for i in range(0, nl.n, every):
        full = nl.index[nl.start[i] : nl.start[i + 1]]
        owned = full[[owns_reference(i, int(nl.ext_src[e])) for e in full]]
        np.testing.assert_array_equal(nl.half_index[nl.half_start[i] : nl.half_start[i + 1]], owned)


def test_rows_longer_than_the_first_guess_are_rescanned(monkeypatch):
    """Rows that overflow the first guess of the row length (shrunk here to 16) are rescanned at
    their length; with the scan blocks shrunk to 64 rows the list still equals the brute-force
    one, with a dense clump among the rows."""
    from sdpd import binning

    rng = np.random.default_rng(6)
    box = np.array([6.0, 6.0, 6.0])
    per = np.array([True, False, True])
    pos = np.concatenate([rng.random((900, 3)) * box, 3.0 + 0.25 * rng.random((400, 3))])
    monkeypatch.setattr(binning, "_BLOCK", 64)
    monkeypatch.setattr(binning, "_row_capacity", lambda *a: 16)
    calls = []
    scan = binning._scan_block
    monkeypatch.setattr(binning, "_scan_block", lambda i0, *a: calls.append(i0) or scan(i0, *a))
    nl = cells.build(pos, box, per, 1.0)
    assert len(calls) > len(set(calls))  # some block was scanned twice
    start, index = brute_force(pos, box, per, 1.0)
    np.testing.assert_array_equal(nl.start, start)
    for i in range(nl.n):
        np.testing.assert_array_equal(np.sort(nl.row(i)), index[start[i] : start[i + 1]])
    assert nl.half_start[-1] == nl.n_pairs
    assert_half_rows_owned(nl)


def test_build_is_a_function_of_the_positions():
    """Two builds of the same positions give the same rows in the same order (the force loops'
    summation order), and so does a build after the particles' images shift by box vectors."""
    rng = np.random.default_rng(5)
    box = np.array([4.0, 5.0, 6.0])
    per = np.array([True, True, True])
    pos = rng.random((1200, 3)) * box
    a = cells.build(pos, box, per, 1.2)
    b = cells.build(pos.copy(), box, per, 1.2)
    for f in ("start", "index", "half_start", "half_index", "ext_src"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    c = cells.build(pos + rng.integers(-2, 3, (1200, 3)) * box, box, per, 1.2)
    np.testing.assert_array_equal(a.half_start, c.half_start)
    for i in range(0, 1200, 11):
        np.testing.assert_array_equal(
            a.ext_src[a.half_index[a.half_start[i] : a.half_start[i + 1]]],
            c.ext_src[c.half_index[c.half_start[i] : c.half_start[i + 1]]],
        )


def test_extended_positions_are_images():
    rng = np.random.default_rng(2)
    box = np.array([3.0, 3.0, 3.0])
    per = np.array([True, True, False])
    pos = rng.random((500, 3)) * box + 7.0
    nl = cells.build(pos, box, per, 1.2)
    x = cells.extended_positions(nl, pos)
    shift = x - pos[nl.ext_src]
    assert np.allclose(shift[:, 2], 0.0)
    k = shift[:, :2] / box[:2]
    np.testing.assert_allclose(k, np.rint(k), atol=1e-12)
    assert nl.n_ghosts > 0
    # the real particles, wrapped, lie in the box
    assert np.all((x[:500, :2] >= 0) & (x[:500, :2] < box[:2]))


def test_needs_rebuild_after_half_skin():
    rng = np.random.default_rng(3)
    box = np.array([4.0, 4.0, 4.0])
    pos = rng.random((200, 3)) * box
    nl = cells.build(pos, box, np.array([True] * 3), 1.2)
    assert cells.needs_rebuild(None, pos, 0.2)
    assert not cells.needs_rebuild(nl, pos, 0.2)
    moved = pos.copy()
    moved[17, 0] += 0.099
    assert not cells.needs_rebuild(nl, moved, 0.2)
    moved[17, 0] += 0.002
    assert cells.needs_rebuild(nl, moved, 0.2)


def test_rejects_small_periodic_box_and_bad_cutoff():
    pos = np.zeros((3, 3))
    with pytest.raises(ValueError, match=r"box\[1\]=2 must be >= 2 x list cutoff"):
        cells.build(pos, np.array([5.0, 2.0, 5.0]), np.array([True] * 3), 1.2)
    with pytest.raises(ValueError, match="cutoff must be > 0"):
        cells.build(pos, np.ones(3) * 5, np.array([True] * 3), 0.0)
    bad = np.array([[0.0, np.nan, 0.0]])
    with pytest.raises(FloatingPointError, match="particle 0"):
        cells.build(bad, np.ones(3) * 5, np.array([True] * 3), 1.0)


@pytest.mark.parametrize("periodic", [(True, True, True), (False, True, False)])
def test_half_list_holds_every_pair_once_and_balances_rows(periodic):
    """The half list is the full list with each unordered pair once; on a
    lattice numbered along x (as the flows build them) the particles of every slab own about
    half of their neighbours, so the colour phases are balanced across threads."""
    box = np.array([8.0, 4.0, 4.0])
    per = np.array(periodic)
    g = [np.arange(0.0, L, 0.33) + 0.1 for L in box]
    pos = np.stack(np.meshgrid(*g, indexing="ij"), axis=-1).reshape(-1, 3)
    pos += np.random.default_rng(4).normal(scale=0.05, size=pos.shape)
    nl = cells.build(pos, box, per, 1.2)
    n = nl.n
    full = {(i, int(j)) for i in range(n) for j in nl.row(i)}
    half = [
        (i, int(nl.ext_src[e]))
        for i in range(n)
        for e in nl.half_index[nl.half_start[i] : nl.half_start[i + 1]]
    ]
    assert len(half) == len(set(half)) == nl.n_pairs
    assert {(min(a, b), max(a, b)) for a, b in half} == {(min(a, b), max(a, b)) for a, b in full}
    for i in range(n):
        row = nl.ext_src[nl.half_index[nl.half_start[i] : nl.half_start[i + 1]]]
        assert len(np.unique(row)) == len(row)
    own = np.diff(nl.half_start) / np.maximum(np.diff(nl.start), 1)
    S = len(nl.slab_start) - 1
    per_slab = [
        own[nl.slab_members[nl.slab_start[s] : nl.slab_start[s + 1]]].mean() for s in range(S)
    ]
    assert S >= 5 and np.allclose(per_slab, 0.5, atol=0.03)
