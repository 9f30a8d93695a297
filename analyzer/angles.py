"""Transition angles theta_ij (paper, section 6), in radians; -inf where the part leaves
face i with the table flat.

With face i on the table, let h be the centre of mass's height above the face plane and
p its foot on that plane.  The tilt that carries the gravity line across the edge e_ij is
atan2(s, h), where s is a distance from p to the edge:

* ``paper``: s is the distance to the edge's *line*, as in section 6; every transition
  out of an unstable face (p outside the face) is -inf.
* ``physical`` (default): s is the distance to the edge's *segment*.  Wobbling at tilt
  theta moves the gravity point from p by h*tan(theta) in a random direction; the part
  tips across e_ij once that point can leave the face through e_ij, which first happens
  at the point of the segment nearest p.  Where the perpendicular foot misses the
  segment (obtuse faces) the line value is too low.  From an unstable face only the
  edges whose line p lies beyond are -inf; the others use the same segment rule.

Both models agree whenever every perpendicular foot lands inside its edge (e.g. the
paper's coin).  A face whose foot point lies on its boundary within ``stable_tol``
(relative to the part size) counts as stable, with transition angle 0 across that edge.
"""
from __future__ import annotations

from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np

from .errors import GeometryError
from .frozen import ReadOnlyArrays
from .hull import Faces
from .vectors import cross, norms

MODELS = ("physical", "paper")

#: The last ``edge_geometry`` of each hull: (centre of mass's shape and bytes, geometry).
#: The angles and the margins (margins.py) of one plan ask for the same one; hulls and
#: geometries are read-only, so it cannot go stale, and it goes with its hull.
_LAST_GEOMETRY: WeakKeyDictionary = WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class Transitions(ReadOnlyArrays):
    """Directed transitions between adjacent faces.

    src, dst: (k,) face ids; every ordered pair of adjacent faces appears once, sorted by
              (src, dst).
    angle:    (k,) transition angle in radians in [0, pi/2], or -inf.
    stable:   (n,) whether the part rests on each face with the table flat.
    height:   (n,) height of the centre of mass above each face plane.
    """

    src: np.ndarray
    dst: np.ndarray
    angle: np.ndarray
    stable: np.ndarray
    height: np.ndarray


@dataclass(frozen=True, eq=False)
class EdgeGeometry(ReadOnlyArrays):
    """Where the centre of mass's foot on each face lies relative to that face's edges,
    per directed transition (sorted like ``Transitions``); mesh units.

    src, dst: (k,) face ids (the foot is on face src; the edge is shared with dst).
    height:   (n,) height of the centre of mass above each face plane (clipped at 0).
    s_line:   (k,) signed distance from the foot to the edge's line, positive inside the face.
    inward:   (k, 3) unit vector in the plane of src, normal to the edge, into the face.
    nearest:  (k, 3) the point of the edge segment nearest the foot.
    s_seg:    (k,) distance from the foot to the edge segment.
    """

    src: np.ndarray
    dst: np.ndarray
    height: np.ndarray
    s_line: np.ndarray
    inward: np.ndarray
    nearest: np.ndarray
    s_seg: np.ndarray


def edge_geometry(faces: Faces, com: np.ndarray) -> EdgeGeometry:
    """The foot of ``com`` on every face against every edge of that face (no checks: a
    centre of mass outside the hull gets heights clipped at 0)."""
    com = np.asarray(com, dtype=np.float64)
    key = (com.shape, com.tobytes())
    last = _LAST_GEOMETRY.get(faces)
    if last is not None and last[0] == key:
        return last[1]
    height = np.maximum(-(faces.normals @ com + faces.offsets), 0.0)
    # Both directions of every undirected edge.
    e = faces.edges
    src = np.concatenate([e[:, 0], e[:, 1]])
    dst = np.concatenate([e[:, 1], e[:, 0]])
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    ends = np.concatenate([faces.edge_ends, faces.edge_ends])[order]
    a, b = ends[:, 0], ends[:, 1]
    n_i = faces.normals[src]

    foot = com + height[src, None] * n_i
    # In-plane direction from the edge into face i, perpendicular to the edge: n_i x edge,
    # turned towards face i's centroid.  (Not from n_j: a face merged from facets a few
    # hundredths of a degree apart is not perpendicular to the edge it shares, and the
    # skew, amplified by a small dihedral angle, moved feet across the edge.)
    inward = cross(n_i, b - a)
    inward /= norms(inward)[:, None]
    inward *= np.sign(np.einsum("ij,ij->i", faces.centroids[src] - a, inward))[:, None]
    s_line = np.einsum("ij,ij->i", foot - a, inward)
    seg = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", foot - a, seg) / length2, 0.0, 1.0)
    nearest = a + t[:, None] * seg
    s_seg = norms(foot - nearest)
    geometry = EdgeGeometry(src=src, dst=dst, height=height, s_line=s_line, inward=inward, nearest=nearest,
                            s_seg=s_seg)
    _LAST_GEOMETRY[faces] = (key, geometry)
    return geometry


def transition_angles(faces: Faces, com: np.ndarray, model: str = "physical", stable_tol: float = 1e-9) -> Transitions:
    """Transition angles of every ordered pair of adjacent faces (radians, -inf allowed)."""
    if model not in MODELS:
        raise ValueError(f"unknown transition model {model!r}; choose one of {', '.join(MODELS)}")
    com = np.asarray(com, dtype=np.float64)
    tol = stable_tol * faces.size
    if (-(faces.normals @ com + faces.offsets)).min() < -tol:
        raise GeometryError(
            f"the centre of mass [{', '.join(f'{x:.6g}' for x in com.tolist())}] lies outside the part's convex hull"
        )
    g = edge_geometry(faces, com)
    src, height, s_line = g.src, g.height, g.s_line

    stable = np.ones(faces.n, dtype=bool)
    np.logical_and.at(stable, src, s_line >= -tol)

    s = s_line if model == "paper" else g.s_seg
    # A foot within the tolerance of the edge is on it: critical, angle exactly 0.
    angle = np.arctan2(np.where(s <= tol, 0.0, s), height[src])
    if model == "paper":
        angle[~stable[src]] = -np.inf
    else:
        angle[s_line < -tol] = -np.inf
    return Transitions(src=src, dst=g.dst, angle=angle, stable=stable, height=height)
