"""Reading part meshes from disk, with errors that say what is wrong with the file."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import trimesh

from .errors import MeshError

#: Refuse meshes larger than this many triangles unless the caller raises the limit.
MAX_TRIANGLES = 5_000_000


def load_mesh(path, max_triangles: int = MAX_TRIANGLES) -> trimesh.Trimesh:
    """Load one part as a single triangle mesh (scenes are concatenated).

    Raises MeshError naming the file and the reason for missing, empty, unreadable or
    non-mesh files and for meshes with no triangles or non-finite coordinates.
    """
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise MeshError(f"{path}: the file is empty")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for corrupt input
        raise MeshError(f"{path}: cannot be read as a mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"{path}: contains no triangle mesh")
    if len(loaded.faces) == 0 or len(loaded.vertices) == 0:
        raise MeshError(f"{path}: the mesh has no triangles")
    if len(loaded.faces) > max_triangles:
        raise MeshError(f"{path}: {len(loaded.faces)} triangles exceed the limit of {max_triangles}")
    if not np.all(np.isfinite(loaded.vertices)):
        raise MeshError(f"{path}: vertices contain NaN or infinite coordinates")
    loaded.merge_vertices()
    return loaded
