"""Strongly connected components of a digraph given by its edge list (and the connected
components of an undirected one).

scipy's ``connected_components`` does the work; the sparse matrix it reads is built here
directly in the form it wants (CSR, float64 data, int32 indices), which costs a fifth of
going through a COO matrix of int8 ones: a part's analysis asks this of dozens of small
graphs.  The matrix is in canonical form (each row's columns sorted, no repeats), the one
the COO route's conversion makes, so the labels are the same too.  It must be: scipy 1.17
reads a CSR matrix as given, and repeated columns in a row made its strong components
loop forever or put vertices of different components together (tests/test_digraph.py).

Strong components and reachability skip the matrix altogether when scipy has the
routines its ``connected_components`` and ``breadth_first_order`` hand the CSR arrays to
(``_connected_components_directed`` and ``_breadth_first_directed``, there since scipy
0.11): building and checking a ``csr_array``, and validating it again, cost four times the
search on the small graphs of a part (tests/test_fixed_cost_paths.py checks both routes
give the same answers).
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import breadth_first_order, connected_components

try:  # scipy's searches on CSR arrays (what connected_components and breadth_first_order call)
    from scipy.sparse.csgraph._traversal import _breadth_first_directed, _connected_components_directed
except ImportError:  # a scipy without them: through the public functions
    _breadth_first_directed = _connected_components_directed = None

#: scipy's mark of a vertex not yet reached (its ``NULL_IDX``), which its breadth-first
#: search expects in the arrays it fills.
_UNREACHED = -9999


def strong_components(n: int, src, dst) -> tuple[int, np.ndarray]:
    """(number of components, (n,) component label per vertex) of the digraph on
    vertices 0..n-1 with edges src[e] -> dst[e]."""
    if _connected_components_directed is None:
        return connected_components(adjacency(n, src, dst), directed=True, connection="strong")
    indices, indptr = _csr_arrays(n, src, dst)
    labels = np.empty(n, dtype=np.int32)  # connected_components' label type
    return _connected_components_directed(indices, indptr, labels), labels


def reached(n: int, src, dst, start) -> np.ndarray:
    """(n,) bool: the vertices reachable from any of ``start`` (themselves included)
    along the edges src[e] -> dst[e]: one breadth-first search from an extra vertex n with
    an edge to each start vertex."""
    start = np.asarray(start, dtype=np.int64)
    rows = np.concatenate([np.asarray(src, dtype=np.int64), np.full(len(start), n, dtype=np.int64)])
    cols = np.concatenate([np.asarray(dst, dtype=np.int64), start])
    mask = np.zeros(n + 1, dtype=bool)
    if _breadth_first_directed is None:
        mask[breadth_first_order(adjacency(n + 1, rows, cols), n, directed=True, return_predecessors=False)] = True
    else:
        indices, indptr = _csr_arrays(n + 1, rows, cols)
        order = np.full(n + 1, _UNREACHED, dtype=np.int32)
        before = np.full(n + 1, _UNREACHED, dtype=np.int32)
        mask[order[:_breadth_first_directed(n, indices, indptr, order, before)]] = True
    return mask[:n]


def components(n: int, src, dst) -> tuple[int, np.ndarray]:
    """(number of components, (n,) component label per vertex) of the undirected graph
    on vertices 0..n-1 with edges {src[e], dst[e]}; labels numbered by smallest vertex."""
    return connected_components(adjacency(n, src, dst), directed=False)


def unique_keys(keys) -> np.ndarray:
    """The sorted distinct values of an integer array: ``np.unique``'s result, by a sort.
    (numpy 2.3's ``np.unique`` dedupes integers through a hash table first, which is
    several times slower than sorting at the sizes here: 16 times at 7,000 keys.)"""
    key = np.array(keys).ravel()  # a copy, sorted in place (np.sort's wrapper copies again)
    key.sort()
    if not len(key):
        return key
    first = np.empty(len(key), dtype=bool)
    first[0] = True
    np.not_equal(key[1:], key[:-1], out=first[1:])
    return key[first]


def unique_inverse(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(values, return_inverse=True)`` of non-negative int64 values, by one sort
    of the values with their positions packed into the low bits (numpy sorts int64 several
    times faster than it argsorts them, which np.unique does; values too large to pack
    leave it to np.unique)."""
    shift = max(len(values) - 1, 1).bit_length()
    if not len(values) or int(values.max()) >= 1 << (62 - shift):
        return np.unique(values, return_inverse=True)
    packed = (values << shift) | np.arange(len(values))
    packed.sort()
    key = packed >> shift
    first = np.empty(len(key), dtype=bool)
    first[0] = True
    np.not_equal(key[1:], key[:-1], out=first[1:])
    inverse = np.empty(len(values), dtype=np.int64)
    inverse[packed & ((1 << shift) - 1)] = first.cumsum() - 1
    return key[first], inverse


def adjacency(n: int, src, dst) -> csr_array:
    """The adjacency matrix (float64 ones) in canonical form: edges sorted by (src, dst),
    each once; also what scipy's other graph searches read fastest."""
    indices, indptr = _csr_arrays(n, src, dst)
    return csr_array((np.ones(len(indices)), indices, indptr), shape=(n, n))


def _csr_arrays(n: int, src, dst) -> tuple[np.ndarray, np.ndarray]:
    """(indices, indptr), int32, of ``adjacency``'s matrix."""
    key = unique_keys(np.asarray(src, dtype=np.int64) * n + np.asarray(dst, dtype=np.int64))
    row = key // n if n else key
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.bincount(row, minlength=n), out=indptr[1:])  # row starts: the keys are sorted
    return (key - row * n).astype(np.int32), indptr
