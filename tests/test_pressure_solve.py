"""The split of a rank's PPE rows into PETSc's diagonal and off-diagonal blocks."""
import numpy as np

from pisph.pressure_solve import split_rows, split_sorted_rows


def test_split_rows_keeps_every_entry_in_its_block_sorted():
    rng = np.random.default_rng(3)
    n_rows, lo = 50, 100  # this rank owns global rows and columns 100..149
    counts = rng.integers(1, 25, n_rows)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    columns = np.concatenate([rng.choice(400, c, replace=False) for c in counts]).astype(np.int32)
    values = rng.standard_normal(columns.size)
    (d_ptr, d_col, d_val), (o_ptr, o_col, o_val) = split_rows(indptr, columns, values, np.int32(lo),
                                                              np.int32(lo + n_rows))
    for i in range(n_rows):
        row = dict(zip(columns[indptr[i]:indptr[i + 1]], values[indptr[i]:indptr[i + 1]]))
        d = slice(d_ptr[i], d_ptr[i + 1])
        o = slice(o_ptr[i], o_ptr[i + 1])
        assert np.all(np.diff(d_col[d]) > 0) and np.all(np.diff(o_col[o]) > 0)
        assert np.all((d_col[d] >= 0) & (d_col[d] < n_rows))
        assert np.all((o_col[o] < lo) | (o_col[o] >= lo + n_rows))
        rebuilt = {**{int(c) + lo: v for c, v in zip(d_col[d], d_val[d])}, **dict(zip(o_col[o].tolist(), o_val[o]))}
        assert rebuilt == {int(c): v for c, v in row.items()}


def test_split_sorted_rows_equals_the_general_split():
    # The fast split of `assemble_ppe`'s sorted rows must give exactly the blocks of `split_rows`,
    # with the indices in the requested dtype; also when [lo, hi) holds every column (no off block).
    rng = np.random.default_rng(4)
    n_rows = 60
    counts = rng.integers(1, 25, n_rows)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    columns = np.concatenate([np.sort(rng.choice(300, c, replace=False)) for c in counts]).astype(np.int64)
    values = rng.standard_normal(columns.size)
    for lo, hi in ((120, 180), (0, 300)):
        fast = split_sorted_rows(indptr, columns, values, lo, hi, np.zeros(0, np.int32))
        general = split_rows(indptr.astype(np.int32), columns.astype(np.int32), values, np.int32(lo), np.int32(hi))
        for block_fast, block_general in zip(fast, general):
            assert block_fast[0].dtype == np.int32 and block_fast[1].dtype == np.int32
            for a, b in zip(block_fast, block_general):
                assert np.array_equal(a, b)
    assert fast[1][1].size == 0
