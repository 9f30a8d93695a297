"""Repeated wobbles as a Markov chain: where the part goes, and how long it takes to settle.

One action repeats one wobble, so the face after n wobbles is a Markov chain with the wobble
kernel P (``wobble.kernel``) as transition matrix.  Its recurrent states (the closed
communicating classes of P's support) are where the part ends up; until then it is
*unsettled*.  For a start distribution pi over faces:

* the distribution after n wobbles is pi P^n;
* the expected number of wobbles to settle is pi_T (I - Q)^-1 1, with Q the block of P
  among the transient states T (the fundamental matrix of an absorbing chain);
* N_q, the fewest wobbles after which the part has settled with probability at least q,
  is the first n with pi_T Q^n 1 <= 1 - q (that sum never grows).  ``worst`` asks the
  same of every single start face at once: the first n with max(Q^n 1) <= 1 - q.

Powers are applied one product at a time for the first ``SQUARE_FROM`` wobbles (dense
chains; ``SPARSE_ITERATE`` for sparse ones), then by squaring the matrix and bisecting on
the powers (a chain with a face it leaves with tiny
probability takes millions of wobbles); past ``LIMIT`` wobbles the answer is None.
Distributions are (n,) arrays over face ids.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix, identity
from scipy.sparse.linalg import spsolve

from .digraph import strong_components

try:  # scipy's private kernel behind ``csr_matrix @ vector`` (see ``_stepper``)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # a scipy that moved it: its public product, the same sums
    _csr_matvec = None

#: Wobbles applied one product at a time before squaring takes over.
SQUARE_FROM = 64
LIMIT = 2 ** 40
#: Chains at most this large are handled as dense matrices (faster than sparse ones).
DENSE = 400
#: Sparse chains: wobbles applied one product at a time before squaring takes over.
SPARSE_ITERATE = 4096


@dataclass(frozen=True, eq=False)
class Settling:
    """How a start distribution settles under one repeated wobble.

    repetitions: N_q, the fewest wobbles after which it has settled with probability >= q
                 (None: more than LIMIT).
    expected:    the expected number of wobbles until it settles.
    after:       the distribution after ``max(repetitions, at_least)`` wobbles (None for
                 ``worst``, or when repetitions is None).
    """

    repetitions: int | None
    expected: float
    after: np.ndarray | None = None


def _sub(p, idx: np.ndarray):
    """The chain among the states ``idx`` (dense if small)."""
    if isinstance(p, np.ndarray):
        return p[np.ix_(idx, idx)]
    sub = p[idx][:, idx]
    return sub.toarray() if len(idx) <= DENSE else sub.tocsr()


class Chain:
    """A kernel p restricted to ``states`` (a set of faces closed under p, e.g. the stable
    faces), with its structure found once for every question asked of it: its support's
    strongly connected components, which states are recurrent, and (when asked) the
    transient block and the expected wobbles to settle from each transient state.

    idx:   the states' face ids; sub: the chain among them (dense up to DENSE states).
    label: (len(idx),) strongly connected component of each state (support of sub).
    rec:   (len(idx),) whether each lies in a closed communicating class.
    rows, cols: sub's support (the edges of its graph).

    ``block``: the chain among the states already, as ``_sub`` makes it (then p may be
    None: a caller that can make the block without the n x n kernel)."""

    def __init__(self, p, states: np.ndarray, block=None):
        self.n = len(states) if p is None else p.shape[0]
        self.idx = np.flatnonzero(states)
        self.sub = _sub(p, self.idx) if block is None else block
        self.rows, self.cols, data = _support(self.sub)
        self.label, self.rec = _recurrent(len(self.idx), self.rows, self.cols, data)
        self._block = self._solved = self._steppers = self._limits = None
        # Answers already given (a part planned again for another feeder shares its chains,
        # advice.py, and asks them again): pure functions of the question.
        self._settled, self._worst, self._powers = {}, {}, {}

    def recurrent_states(self) -> np.ndarray:
        """(n,) the faces of ``states`` in a closed communicating class of the chain."""
        out = np.zeros(self.n, dtype=bool)
        out[self.idx] = self.rec
        return out

    def block(self):
        """Q: the chain among its transient states."""
        if self._block is None:
            self._block = _block(self.sub, ~self.rec)
        return self._block

    def solved(self) -> np.ndarray:
        """(I - Q)^-1 1: the expected wobbles to settle from each transient state."""
        if self._solved is None:
            self._solved = _solve(self.block())
        return self._solved

    def settling(self, start: np.ndarray, q: float, at_least: int = 0) -> Settling:
        """How ``start`` (n,) settles (its support among the states), and the distribution
        after N_q wobbles, or ``at_least`` if more."""
        start = np.asarray(start, dtype=np.float64)
        key = (start.tobytes(), q, at_least)
        if key not in self._settled:
            done = self._settled[key] = self._settling(start, q, at_least)
            if done.after is not None:
                done.after.setflags(write=False)  # shared by whoever asks again
        return self._settled[key]

    def _settling(self, start: np.ndarray, q: float, at_least: int) -> Settling:
        t = ~self.rec
        pi = np.asarray(start, dtype=np.float64)[self.idx]
        full = np.zeros(len(start))
        sub = _dense(self.sub)
        if not t.any() or pi[t].sum() <= 0:
            n = at_least
            v = _power_apply(sub, pi, n) if n else pi
            full[self.idx] = v
            return Settling(0, 0.0, full)
        expected = float(pi[t] @ self.solved())
        n, v = _first(sub, pi, 1 - q, rows=True, mask=t)
        if n is None:
            return Settling(None, expected, None)
        if n < at_least:
            v = _power_apply(sub, v, at_least - n)
        full[self.idx] = v
        return Settling(n, expected, full)

    def limit(self, start: np.ndarray) -> np.ndarray:
        """(n,) where ``start`` (n,) ends after a step repeated without end: the mass it
        sends into each closed class, spread by that class's stationary distribution (the
        Cesaro limit of start P^n, which also holds for a periodic class).  ``start`` may
        also be (m, n): m distributions at once."""
        absorb, stationary = self._limit_parts()
        x = np.asarray(start, dtype=np.float64)
        rows = np.atleast_2d(x)
        pi = rows[:, self.idx]
        rec = np.flatnonzero(self.rec)
        # Each class's mass: its states' columns summed (``_limit_parts`` orders them by class).
        mass = np.add.reduceat(pi[:, rec[self._by_class]], self._class_starts, axis=1)
        t = ~self.rec
        if t.any():
            mass += pi[:, t] @ absorb
        full = np.zeros_like(rows)
        full[:, self.idx[rec]] = mass[:, self._class[rec]] * stationary[rec]
        return full[0] if x.ndim == 1 else full

    def limit_values(self, values: np.ndarray) -> np.ndarray:
        """(n, k) the expected ``values`` (n, k) of the face a part ends on after the
        step repeated without end, from each start face: ``limit`` applied to columns
        (faces outside the states get 0)."""
        absorb, stationary = self._limit_parts()
        v = np.asarray(values, dtype=np.float64)[self.idx]
        per_class = np.zeros((absorb.shape[1], v.shape[1]))
        np.add.at(per_class, self._class[self.rec], stationary[self.rec, None] * v[self.rec])
        out = np.zeros((self.n, v.shape[1]))
        inner = per_class[self._class]
        t = ~self.rec
        if t.any():
            inner[t] = absorb @ per_class
        out[self.idx] = inner
        return out

    def after(self, start: np.ndarray, wobbles: int) -> np.ndarray:
        """(n,) or (m, n): where ``start`` (n,) or (m, n) is after exactly ``wobbles``
        wobbles, start P^wobbles (faces outside the states get 0): a feeder that gives
        the step a fixed number of wobbles, settled or not."""
        x = np.asarray(start, dtype=np.float64)
        rows = np.atleast_2d(x)
        full = np.zeros_like(rows)
        full[:, self.idx] = self._powered(rows[:, self.idx], wobbles, rows=True)
        return full[0] if x.ndim == 1 else full

    def values_after(self, values: np.ndarray, wobbles: int) -> np.ndarray:
        """(n, k) the expected ``values`` (n, k) of the face a part is on after exactly
        ``wobbles`` wobbles, from each start face: P^wobbles values (``after`` applied
        to columns; faces outside the states get 0)."""
        v = np.asarray(values, dtype=np.float64)
        out = np.zeros((self.n, v.shape[1]))
        out[self.idx] = self._powered(v[self.idx], wobbles, rows=False)
        return out

    def _powered(self, x: np.ndarray, wobbles: int, rows: bool) -> np.ndarray:
        """x sub^wobbles (rows) or sub^wobbles x (columns), x 2-D: a dense chain's power
        made once per count (squaring) and kept, a sparse chain's products one at a time."""
        if isinstance(self.sub, np.ndarray):
            if wobbles not in self._powers:
                self._powers[wobbles] = np.linalg.matrix_power(self.sub, wobbles)
            power = self._powers[wobbles]
            return x @ power if rows else power @ x
        m = self.sub.T.tocsr() if rows else self.sub
        y = x.T if rows else x
        for _ in range(wobbles):
            y = m @ y
        return np.ascontiguousarray(y.T) if rows else y

    def _limit_parts(self) -> tuple:
        """(absorb, stationary): (transient states, closed classes) the probability of
        ending in each class from each transient state, (I - Q)^-1 R; and per state of a
        closed class its stationary probability within the class (0 elsewhere).  Classes
        are numbered 0.. in ``self._class`` (per state; transient states get 0)."""
        if self._limits is None:
            label, rec = self.label, self.rec
            classes, cls = np.unique(label[rec], return_inverse=True)
            self._class = np.zeros(len(label), dtype=np.int64)
            self._class[rec] = cls
            # The recurrent states in class order, and where each class starts among them.
            self._by_class = np.argsort(cls, kind="stable")
            self._class_starts = np.searchsorted(cls[self._by_class], np.arange(len(classes)))
            sub = _dense(self.sub)
            stationary = np.zeros(len(label))
            for c in range(len(classes)):
                states = np.flatnonzero(rec & (label == classes[c]))
                stationary[states] = _stationary(_sub(sub, states) if len(states) > 1 else None)
            t = ~rec
            absorb = np.zeros((int(t.sum()), len(classes)))
            if t.any():
                into = sub[np.flatnonzero(t)][:, np.flatnonzero(rec)]
                into = into.toarray() if not isinstance(into, np.ndarray) else into
                r = np.zeros((len(into), len(classes)))
                np.add.at(r.T, cls, into.T)
                absorb = _solve_many(self.block(), r)
            self._limits = (absorb, stationary)
        return self._limits

    def worst(self, q: float, cap: int | None = None) -> Settling:
        """The slowest single start state: N_q and the expected wobbles of the state that
        needs the most (each the maximum over the states).  With ``cap``, N_q is counted up
        to it only (``cap`` means at least that many: cheap for a slow chain)."""
        return Settling(self.worst_repetitions(q, cap), self.worst_expected())

    def worst_expected(self) -> float:
        """``worst``'s expected wobbles alone (a solve)."""
        return 0.0 if self.rec.all() else float(self.solved().max())

    def worst_repetitions(self, q: float, cap: int | None = None) -> int | None:
        """``worst``'s N_q alone (without the solve its expected wobbles take)."""
        t = ~self.rec
        if not t.any():
            return 0
        if (q, cap) not in self._worst:
            self._worst[q, cap] = _first(self.block(), np.ones(int(t.sum())), 1 - q, rows=False, cap=cap)[0]
        return self._worst[q, cap]


def _support(sub) -> tuple:
    """(rows, cols, values) of the entries of ``sub`` its graph has as edges: the non-zero
    ones of a dense array, the stored ones of a sparse matrix (as scipy's graph routines
    read them), row by row."""
    if isinstance(sub, np.ndarray):
        rows, cols = np.nonzero(sub)
        return rows, cols, sub[rows, cols]
    coo = sub.tocoo()
    return coo.row, coo.col, coo.data


def _recurrent(n: int, rows, cols, data) -> tuple:
    """(SCC label per state, recurrent per state) of the graph rows -> cols: a component
    is a closed class unless an edge of positive weight leaves it."""
    if not n:
        return np.zeros(0, dtype=np.int32), np.zeros(0, dtype=bool)
    n_comp, label = strong_components(n, rows, cols)
    leak = np.zeros(n_comp, dtype=bool)
    out = (data > 0) & (label[rows] != label[cols])
    leak[label[rows[out]]] = True
    return label, ~leak[label]


def recurrent(p) -> np.ndarray:
    """(n,) which states lie in a closed communicating class of p's support (faces the
    chain never enters, such as unstable ones, are classes of their own; pass only the
    states that matter to the functions below)."""
    return _recurrent(p.shape[0], *_support(p))[1]


def recurrent_states(p, states: np.ndarray) -> np.ndarray:
    """(n,) the faces of ``states`` in a closed communicating class of p restricted to them."""
    return Chain(p, states).recurrent_states()


def settling(p: csr_matrix, states: np.ndarray, start: np.ndarray, q: float, at_least: int = 0) -> Settling:
    """How ``start`` (n,) settles under p, the chain restricted to ``states`` (a face set
    closed under p holding start's support, e.g. the stable faces), and the distribution
    after N_q wobbles, or ``at_least`` if more."""
    return Chain(p, states).settling(start, q, at_least)


def worst(p: csr_matrix, states: np.ndarray, q: float, cap: int | None = None) -> Settling:
    """The slowest single start face among ``states``: N_q and the expected wobbles of
    the start face that needs the most (``Chain.worst``)."""
    return Chain(p, states).worst(q, cap)


def after(p: csr_matrix, start: np.ndarray, n: int) -> np.ndarray:
    """(n_faces,) the distribution start P^n."""
    return _power_apply(_dense(p), np.asarray(start, dtype=np.float64), n)


def _dense(m):
    """m as a dense array when small (faster), else as CSR."""
    if isinstance(m, np.ndarray):
        return m
    return m.toarray() if m.shape[0] <= DENSE else m.tocsr()


def _block(sub, t: np.ndarray):
    """The chain among the transient states t of ``sub``."""
    if isinstance(sub, np.ndarray):
        return sub[np.ix_(t, t)]
    return _dense(sub[t][:, t])


def _power_apply(m, v: np.ndarray, n: int) -> np.ndarray:
    """v m^n: a few products directly, squaring m beyond."""
    if n <= (SQUARE_FROM if isinstance(m, np.ndarray) else SPARSE_ITERATE):
        step = _stepper(m, rows=True)
        for _ in range(n):
            v = step(v)
        return v
    power = m.toarray() if not isinstance(m, np.ndarray) else m
    while n:
        if n & 1:
            v = v @ power
        n >>= 1
        if n:
            power = power @ power
    return v


def _stepper(m, rows: bool):
    """One product: v -> v m (rows) or m v (columns); a sparse m transposed once.  The
    sparse product is scipy's own kernel (``csr_matvec``, what ``csr_matrix @ vector``
    runs, so the same sums in the same order) called directly: a slow chain takes
    thousands of products, and scipy's dispatch around each costs more than the product."""
    if isinstance(m, np.ndarray):
        return (lambda x: x @ m) if rows else (lambda x: m @ x)
    mt = m.T.tocsr() if rows else m.tocsr()
    if _csr_matvec is None:
        return lambda x: mt @ x
    size, indptr, indices, data = mt.shape[0], mt.indptr, mt.indices, mt.data

    def step(x):
        out = np.zeros(size)
        _csr_matvec(size, size, indptr, indices, data, x, out)
        return out
    return step


#: The most products ``_sparse_first`` makes between two looks at the metric (it starts
#: with 4 and doubles: a chain that settles at once makes few).
_BLOCK = 64


def _sparse_first(m, v: np.ndarray, eps: float, rows: bool, idx, stop: int) -> tuple:
    """``_first``'s one-product-at-a-time part for a sparse m: (the first n <= stop with
    metric(v m^n) <= eps, v m^n), or (None, v m^stop).  The same products as ``_stepper``'s
    (scipy's kernel into a zeroed row) and the same metric of each (``x[idx].sum()``'s
    pairwise sum of the same contiguous values, or the maximum), but up to ``_BLOCK``
    products go into the rows of one array and their metrics are taken together: a slow
    chain makes thousands, and the per-product calls cost as much as the products."""
    mt = m.T.tocsr() if rows else m.tocsr()
    size, indptr, indices, data = mt.shape[0], mt.indptr, mt.indices, mt.data
    done, count = 0, 4
    while done < stop:
        count = min(2 * count, _BLOCK, stop - done) if done else min(count, stop)
        block = np.zeros((count, size))
        for j in range(count):
            _csr_matvec(size, size, indptr, indices, data, v, block[j])
            v = block[j]
        if not rows:
            metric = np.maximum.reduce(block, axis=1)
        elif idx is None:
            metric = np.add.reduce(block, axis=1)
        else:
            metric = np.add.reduce(block.take(idx, axis=1), axis=1)
        hit = np.flatnonzero(metric <= eps)
        if len(hit):
            return done + int(hit[0]) + 1, block[hit[0]].copy()
        done += count
    return None, v.copy()


def _stationary(m) -> np.ndarray:
    """The stationary distribution of an irreducible chain m (None: a single state):
    pi (I - m) = 0 with one equation replaced by sum(pi) = 1."""
    if m is None:
        return np.ones(1)
    a = (np.eye(m.shape[0]) - (m if isinstance(m, np.ndarray) else m.toarray())).T
    a[-1] = 1.0
    b = np.zeros(m.shape[0])
    b[-1] = 1.0
    return np.linalg.solve(a, b)


def _solve_many(qm, r: np.ndarray) -> np.ndarray:
    """(I - Q)^-1 r for the columns of r."""
    k = qm.shape[0]
    if isinstance(qm, np.ndarray):
        return np.linalg.solve(np.eye(k) - qm, r)
    return np.asarray(spsolve((identity(k, format="csc") - qm).tocsc(), r)).reshape(k, -1)


def _solve(qm) -> np.ndarray:
    """(I - Q)^-1 1: the expected wobbles to settle from each transient state."""
    k = qm.shape[0]
    if isinstance(qm, np.ndarray):
        return np.linalg.solve(np.eye(k) - qm, np.ones(k))
    return np.asarray(spsolve((identity(k, format="csc") - qm).tocsc(), np.ones(k)))


def _first(m, v: np.ndarray, eps: float, rows: bool, mask=None, cap: int | None = None) -> tuple:
    """(the first n with metric(v m^n) <= eps, v m^n then), for rows (v a distribution,
    metric its sum over ``mask``, the unsettled states) or columns (m^n v, v = 1, metric
    the maximum): n is None past LIMIT, ``cap`` (with v not returned) past ``cap``."""
    # The metrics as the bare reductions ``x[mask].sum()``, ``np.sum`` and ``np.max`` run
    # (the same sums of the same contiguous values): a slow chain checks one per product.
    if rows:
        metric = np.add.reduce
        if mask is not None:
            idx = np.flatnonzero(mask)
            metric = lambda x: np.add.reduce(x.take(idx))
        mul = lambda x, a: x @ a
    else:
        metric, mul = np.maximum.reduce, lambda x, a: a @ x
    if metric(v) <= eps:
        return 0, v
    stop = SQUARE_FROM if isinstance(m, np.ndarray) else SPARSE_ITERATE
    if cap is not None:
        stop = min(stop, cap)
    if isinstance(m, np.ndarray) or _csr_matvec is None:
        step = _stepper(m, rows)
        for n in range(1, stop + 1):
            v = step(v)
            if metric(v) <= eps:
                return n, v
    else:
        n, v = _sparse_first(m, v, eps, rows, None if mask is None else np.flatnonzero(mask), stop)
        if n is not None:
            return n, v
    if cap is not None and stop == cap:
        return cap, None
    m = m if isinstance(m, np.ndarray) else m.toarray()
    powers = [m]
    while metric(mul(v, powers[-1])) > eps:
        if 2 ** len(powers) > LIMIT:
            return None, None
        powers.append(powers[-1] @ powers[-1])
    n = stop
    for j in reversed(range(len(powers))):
        nv = mul(v, powers[j])
        if metric(nv) > eps:
            v, n = nv, n + 2 ** j
    return n + 1, mul(v, m)
