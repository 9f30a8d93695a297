"""Row-wise vector products for (k, 3) arrays: numpy's ``cross`` spends tens of
microseconds per call on axis handling, which dominates on the few-row arrays of a small
part's probabilities."""
from __future__ import annotations

import math

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross products of corresponding rows (broadcasting a single vector).  Each
    column is written into one output array (``np.stack`` of three columns costs as
    much as their arithmetic on a few rows)."""
    a, b = np.asarray(a), np.asarray(b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    shape = a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape, dtype=a.dtype if a.dtype == b.dtype else np.result_type(a, b))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def norms(x: np.ndarray) -> np.ndarray:
    """The lengths of the vectors along the last axis (of length 3), summed as
    ``np.linalg.norm(x, axis=-1)`` sums them, (x0^2 + x1^2) + x2^2: numpy's reduction over so
    short an axis costs several times the columns' two additions
    (tests/test_fixed_cost_paths.py checks the bits)."""
    sq = x * x
    return np.sqrt((sq[..., 0] + sq[..., 1]) + sq[..., 2])


def norm(v) -> float:
    """``float(np.linalg.norm(v))`` of one vector: the square root of numpy's own dot product
    of v with itself, which is what that function computes, without its dispatch."""
    v = np.asarray(v, dtype=np.float64).ravel()
    return math.sqrt(float(v.dot(v)))


def dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot products of corresponding rows."""
    return np.einsum("ij,ij->i", a, b)


def unique_rows(a: np.ndarray) -> tuple:
    """(the distinct rows of a (k, d) array in lexicographic order, the index of each row's
    distinct row): ``np.unique(a, axis=0, return_inverse=True)``'s result, several times
    faster (numpy sorts rows as structured records)."""
    a = np.asarray(a)
    order = np.lexsort(a.T[::-1])
    s = a[order]
    new = np.ones(len(s), dtype=bool)
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    inverse = np.empty(len(s), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    return s[new], inverse
