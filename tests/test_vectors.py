"""analyzer.vectors' row helpers against numpy's own (they replace it for speed, and every
part document must stay byte-identical)."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from analyzer.vectors import unique_rows

# Few distinct values, so that rows repeat and tie in leading columns.
values = st.sampled_from([-2.5, -1.0, 0.0, 1e-300, 0.5, 3.0, 1e12])


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 40), st.integers(1, 4)), elements=values))
def test_unique_rows_is_numpys_unique_along_rows(a):
    rows, inverse = unique_rows(a)
    want_rows, want_inverse = np.unique(a, axis=0, return_inverse=True)
    assert np.array_equal(rows, want_rows)
    assert np.array_equal(inverse, want_inverse.ravel())
    assert np.array_equal(rows[inverse], a)


def test_unique_rows_orders_rows_by_first_column_first():
    a = np.array([[1.0, 0.0], [0.0, 5.0], [1.0, 0.0], [0.0, -1.0]])
    rows, inverse = unique_rows(a)
    assert rows.tolist() == [[0.0, -1.0], [0.0, 5.0], [1.0, 0.0]]
    assert inverse.tolist() == [2, 1, 2, 0]
