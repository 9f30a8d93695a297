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
        volume = float(mesh.volume)
        if abs(volume) > 1e-12 * faces.size**3:
            c = np.asarray(mesh.center_mass, dtype=np.float64)
            if np.all(np.isfinite(c)):
                return c, MESH, warnings
    reason = "the mesh is not watertight" if mesh is not None and not mesh.is_watertight else (
        "the mesh does not enclose a volume" if mesh is not None else "no mesh, only points"
    )
    warnings.append(f"centre of mass estimated from the convex hull: {reason}")
    return faces.volume_centroid(), HULL, warnings
