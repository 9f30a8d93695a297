"""Centre of mass of a part (uniform density).

The paper needs the part's own centre of mass, not its hull's: a bracket's material is
not where its hull is.  Trimesh integrates it over the closed mesh; a mesh that does not
enclose a volume (open, or not consistently wound) has no defined inside, so we fall back
to the solid hull's centroid and say so.
"""
from __future__ import annotations

import numpy as np
import trimesh

from .hull import Faces
from .vectors import cross

MESH, HULL, GIVEN = "mesh", "hull", "given"


def center_of_mass(mesh: trimesh.Trimesh | None, faces: Faces, com=None) -> tuple[np.ndarray, str, list[str]]:
    """Return (com, source, warnings): source is "given", "mesh" or "hull".

    com: an explicit centre of mass (mesh coordinates) that overrides the mesh's own.
    """
    warnings: list[str] = []
    if com is not None:
        c = np.asarray(com, dtype=np.float64).reshape(3)
        return c, GIVEN, warnings
    if mesh is not None and mesh.is_watertight and mesh.is_winding_consistent:
        volume, c = volume_and_centre(mesh)
        if abs(volume) > 1e-12 * faces.size**3 and np.all(np.isfinite(c)):
            return c, MESH, warnings
    reason = "the mesh is not watertight" if mesh is not None and not mesh.is_watertight else (
        "the mesh does not enclose a volume" if mesh is not None else "no mesh, only points"
    )
    warnings.append(f"centre of mass estimated from the convex hull: {reason}")
    return faces.volume_centroid(), HULL, warnings


def volume_and_centre(mesh: trimesh.Trimesh) -> tuple[float, np.ndarray]:
    """``(mesh.volume, mesh.center_mass)``, bit for bit as trimesh computes them
    (``trimesh.triangles.mass_properties``: the same operations in the same order), but
    only the volume integral and its first moments, none of the second moments of the
    inertia tensor, and without trimesh's caches (the triangles and their cross products
    are not kept).  A mesh whose centre of mass was set by hand gives that one."""
    data = getattr(getattr(mesh, "_data", None), "data", None)  # trimesh's own arrays (private)
    if not hasattr(data, "get") or data.get("center_mass") is not None:  # set by hand, or another trimesh
        return float(mesh.volume), np.asarray(mesh.center_mass, dtype=np.float64)
    # The triangles' corners, first, second and third each in contiguous rows (np.take
    # gathers rows several times faster than indexing), and their cross products
    # (trimesh.triangles.cross's edges, np.cross's arithmetic).
    corners = np.take(mesh.vertices.view(np.ndarray), mesh.faces.view(np.ndarray).T, axis=0)
    crosses = cross(corners[1] - corners[0], corners[2] - corners[1])
    # trimesh's offset against cancellation: the box centre of a sample of triangles
    sample = corners[:, :: corners.shape[1] // 10 + 1].reshape((-1, 3))
    offset = (sample.min(axis=0) + sample.max(axis=0)) / 2.0
    t0, t1, t2 = corners - offset
    f1 = t0 + t1 + t2
    f2 = t0 ** 2 + t1 ** 2 + t0 * t1 + t2 * f1
    integral = np.zeros((4, len(f1)))  # rows 0-3 of trimesh's ten, each summed alike
    integral[0] = crosses[:, 0] * f1[:, 0]
    integral[1:4] = (crosses * f2).T
    integrated = integral.sum(axis=1) / np.array([6, 24, 24, 24], dtype=np.float64)
    volume = integrated[0]
    with np.errstate(divide="ignore", invalid="ignore"):  # no volume: the caller falls back
        return float(volume), integrated[1:4] / volume + offset


def gyration(mesh: trimesh.Trimesh | None, faces: Faces, inertia=None) -> tuple[np.ndarray, str]:
    """The central inertia tensor per unit mass J = I_c / m (mesh units squared, mesh axes),
    and its source: "given", "mesh" or "hull".

    Only J matters to the dynamic model (energies and momenta per unit mass).  The default
    is the uniform solid's, about its own centre of mass, also when the centre of mass is
    overridden (the given COM moves the mass, the shape of its distribution is kept).
    inertia: an explicit 3 x 3 tensor per unit mass (symmetric, positive definite).
    """
    if inertia is not None:
        j = np.array(inertia, dtype=np.float64).reshape(3, 3)
        if not (np.all(np.isfinite(j)) and np.allclose(j, j.T, rtol=1e-9, atol=1e-12 * abs(j).max())):
            raise ValueError("the inertia tensor must be a finite symmetric 3 x 3 matrix")
        eig = np.linalg.eigvalsh(j)
        # A rigid body's principal moments are positive and obey the triangle inequality.
        if eig[0] <= 0 or eig[0] + eig[1] < eig[2] * (1 - 1e-9):
            raise ValueError(f"the inertia tensor is not that of a rigid body (principal moments {eig.tolist()})")
        return j, GIVEN
    if mesh is not None and mesh.is_watertight and mesh.is_winding_consistent:
        volume = float(mesh.volume)
        if abs(volume) > 1e-12 * faces.size**3:
            j = np.asarray(mesh.moment_inertia, dtype=np.float64) / volume
            if np.all(np.isfinite(j)) and np.linalg.eigvalsh(j)[0] > 0:
                return j, MESH
    solid = trimesh.convex.convex_hull(np.vstack(faces.polygons))
    return np.asarray(solid.moment_inertia, dtype=np.float64) / float(solid.volume), HULL
