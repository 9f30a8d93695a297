"""Transition graphs G_0..G_m and their recurrent classes (paper, sections 7-8).

G_k has an edge i -> j iff theta_ij <= theta_k (A_0: only the -inf transitions).  A
recurrent class is a bottom strongly connected component: once the part is in it, a
wobble at that tilt keeps it there and eventually visits all of it.  Faces in no
recurrent class are transient.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from .angles import Transitions
from .spectrum import Spectrum


def transition_graph(n: int, src: np.ndarray, dst: np.ndarray) -> csr_matrix:
    """The digraph on faces 0..n-1 with the given edges, as a sparse adjacency matrix."""
    return csr_matrix((np.ones(len(src), dtype=np.int8), (src, dst)), shape=(n, n))


def recurrent_classes(n: int, src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Strongly connected components of the digraph and which of them are bottom ones.

    Returns (labels, bottom): labels[f] is f's component, bottom[c] whether component c
    has no edge leaving it (a recurrent class).
    """
    n_comp, labels = connected_components(transition_graph(n, src, dst), directed=True, connection="strong")
    bottom = np.ones(n_comp, dtype=bool)
    leaving = labels[src] != labels[dst]
    bottom[labels[src[leaving]]] = False
    return labels, bottom


@dataclass(frozen=True, eq=False)
class ClassHierarchy:
    """Recurrent classes of every action's graph.

    classes:   per action k = 0..m, its recurrent classes, each a sorted tuple of face ids;
               classes sorted by their smallest face id.
    recurrent: (m+1, n) bool, whether face f lies in a recurrent class of G_k.
    edge_cut:  (m+2,) G_k's edges are order[:edge_cut[k+1]] of the transitions sorted by
               level (``order``).
    """

    n: int
    classes: tuple
    recurrent: np.ndarray
    order: np.ndarray
    edge_cut: np.ndarray
    src: np.ndarray
    dst: np.ndarray

    @property
    def m(self) -> int:
        return len(self.classes) - 1

    def edges(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The edges (src, dst) of G_k."""
        sel = self.order[: self.edge_cut[k + 1]]
        return self.src[sel], self.dst[sel]


def class_hierarchy(n: int, trans: Transitions, spectrum: Spectrum) -> ClassHierarchy:
    """Recurrent classes of G_0..G_m (one strongly-connected-components pass per action)."""
    order = np.argsort(spectrum.level_of, kind="stable")
    counts = np.searchsorted(spectrum.level_of[order], np.arange(spectrum.m + 1), side="right")
    edge_cut = np.concatenate([[0], counts])
    classes = []
    recurrent = np.zeros((spectrum.m + 1, n), dtype=bool)
    for k in range(spectrum.m + 1):
        sel = order[: edge_cut[k + 1]]
        labels, bottom = recurrent_classes(n, trans.src[sel], trans.dst[sel])
        rec = bottom[labels]
        recurrent[k] = rec
        faces = np.flatnonzero(rec)
        lab = labels[faces]
        groups = {}
        for f, c in zip(faces.tolist(), lab.tolist()):
            groups.setdefault(c, []).append(f)
        classes.append(tuple(sorted(tuple(g) for g in groups.values())))
    return ClassHierarchy(
        n=n, classes=tuple(classes), recurrent=recurrent, order=order, edge_cut=edge_cut,
        src=trans.src, dst=trans.dst,
    )


def forward_projection(hier: ClassHierarchy, k: int, start) -> np.ndarray:
    """F_{A_k}(start): the faces of the recurrent classes of G_k reachable from ``start``
    (paper, section 9).  Returns a sorted array of face ids."""
    start = np.asarray(sorted(set(int(f) for f in start)), dtype=np.int64)
    src, dst = hier.edges(k)
    n = hier.n
    # A virtual source joined to every start face gives one breadth-first search.
    src = np.concatenate([src, np.full(len(start), n)])
    dst = np.concatenate([dst, start])
    reached = breadth_first_order(transition_graph(n + 1, src, dst), n, directed=True, return_predecessors=False)
    reached = reached[reached < n]
    return np.sort(reached[hier.recurrent[k, reached]])
