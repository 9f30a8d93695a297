"""Strongly connected components of a digraph given by its edge list (and the connected
components of an undirected one).

scipy's ``connected_components`` does the work; the sparse matrix it reads is built here
directly in the form it wants (CSR, float64 data, int32 indices), which costs a fifth of
going through a COO matrix of int8 ones: a part's analysis asks this of dozens of small
graphs.  The matrix is in canonical form (each row's columns sorted, no repeats), the one
the COO route's conversion makes, so the labels are the same too.  It must be: scipy 1.17
reads a CSR matrix as given, and repeated columns in a row made its strong components
loop forever or put vertices of different components together (tests/test_digraph.py).
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components


def strong_components(n: int, src, dst) -> tuple[int, np.ndarray]:
    """(number of components, (n,) component label per vertex) of the digraph on
    vertices 0..n-1 with edges src[e] -> dst[e]."""
    return connected_components(adjacency(n, src, dst), directed=True, connection="strong")


def components(n: int, src, dst) -> tuple[int, np.ndarray]:
    """(number of components, (n,) component label per vertex) of the undirected graph
    on vertices 0..n-1 with edges {src[e], dst[e]}; labels numbered by smallest vertex."""
    return connected_components(adjacency(n, src, dst), directed=False)


def unique_keys(keys) -> np.ndarray:
    """The sorted distinct values of an integer array: ``np.unique``'s result, by a sort.
    (numpy 2.3's ``np.unique`` dedupes integers through a hash table first, which is
    several times slower than sorting at the sizes here: 16 times at 7,000 keys.)"""
    key = np.sort(np.asarray(keys).ravel())
    return key[np.concatenate([[True], key[1:] != key[:-1]])] if len(key) else key


def unique_inverse(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(values, return_inverse=True)`` of non-negative int64 values, by one sort
    of the values with their positions packed into the low bits (numpy sorts int64 several
    times faster than it argsorts them, which np.unique does; values too large to pack
    leave it to np.unique)."""
    shift = max(len(values) - 1, 1).bit_length()
    if not len(values) or int(values.max()) >= 1 << (62 - shift):
        return np.unique(values, return_inverse=True)
    packed = np.sort((values << shift) | np.arange(len(values)))
    key = packed >> shift
    first = np.empty(len(key), dtype=bool)
    first[0] = True
    np.not_equal(key[1:], key[:-1], out=first[1:])
    inverse = np.empty(len(values), dtype=np.int64)
    inverse[packed & ((1 << shift) - 1)] = np.cumsum(first) - 1
    return key[first], inverse


def adjacency(n: int, src, dst) -> csr_array:
    """The adjacency matrix (float64 ones) in canonical form: edges sorted by (src, dst),
    each once; also what scipy's other graph searches read fastest."""
    key = unique_keys(np.asarray(src, dtype=np.int64) * n + np.asarray(dst, dtype=np.int64))
    src, dst = np.divmod(key, n) if n else (key, key)
    indptr = np.searchsorted(src, np.arange(n + 1)).astype(np.int32)
    return csr_array((np.ones(len(key)), dst.astype(np.int32), indptr), shape=(n, n))
