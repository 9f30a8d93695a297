"""Reading part meshes from disk, with errors that say which file is wrong and why.

A nightly run reads whatever designers drop into a share, so loading is defensive:

* the file must be a non-empty regular file; its size is bounded before parsing
  (``BYTES_PER_TRIANGLE`` per allowed triangle), so no file can exhaust memory;
* STL is read here (binary with numpy, after checking the header's triangle count against
  the file size; ASCII through trimesh), everything else through trimesh, with zip-based
  and GLB containers checked first (a zip bomb or a file that only claims to be one is
  refused before trimesh sees it);
* more triangles than ``max_triangles`` (default ``MAX_TRIANGLES``, or the environment
  variable ``ANALYZER_MAX_TRIANGLES``) is a clean refusal, checked from the binary STL
  header before anything is read;
* NaN/inf coordinates, coordinates beyond ``hull.MAX_COORD``, no triangles, OBJ faces
  naming vertex 0, fewer than 4 distinct vertices or all vertices on a plane or a line
  are refused with the file's name; so is a STEP or IGES file named ``.stl``, and a format
  whose reader needs a Python package that is not installed says which;
* a file with several bodies (``bodies.py``) is one part if they touch or overlap, and
  refused if a gap separates them, unless the caller declares a rigid assembly.

What remains is repaired without changing the solid, and every repair is recorded in
``mesh.metadata["warnings"]``: vertices closer than ``MERGE_TOL`` of the part's size in
every coordinate are merged (relative, so a part of 1e-9 size is treated like one of
size 1; trimesh's own merge is absolute and would collapse it), triangles with a repeated vertex and exact
copies of a triangle are dropped, and a closed mesh with some (or all) triangles wound
the wrong way is re-oriented so that it encloses a positive volume.  Only geometry is
kept: colours, normals, texture coordinates and materials are ignored.
"""
from __future__ import annotations

import importlib
import io
import os
import re
import stat
import struct
import zipfile
from pathlib import Path

import numpy as np
import trimesh

from .bodies import body_labels, check_bodies
from .digraph import components
from .errors import GeometryError, MeshError
from .hull import MAX_COORD, bounds
from .vectors import cross, norm

#: Refuse meshes with more triangles than this unless the caller raises the limit.
MAX_TRIANGLES = 5_000_000
#: Environment variable that overrides MAX_TRIANGLES for every load (e.g. a nightly run).
LIMIT_ENV = "ANALYZER_MAX_TRIANGLES"
#: File-size bound per allowed triangle: a generous ASCII STL facet takes ~400 bytes.
BYTES_PER_TRIANGLE = 1024
#: Coordinates closer than this fraction of the bounding-box diagonal are one value.
MERGE_TOL = 1e-9
#: Vertices within this fraction of the bounding-box diagonal of a plane (line) are flat.
FLAT_TOL = 1e-9
#: STL files up to this many bytes are read in one go (``_read_stl``).
SMALL_FILE = 1 << 22

_ZIP_FORMATS = {"zip", "3mf"}
#: Python packages trimesh needs to read a format (it drops the format without them).
FORMAT_PACKAGES = {"3mf": ("networkx", "lxml"), "dae": ("pycollada",)}
_IMPORT_NAMES = {"pycollada": "collada"}
_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])


def size_problem(size: int, limit: int) -> str | None:
    """Why a file of ``size`` bytes is refused unread under the triangle limit ``limit``
    (BYTES_PER_TRIANGLE per allowed triangle), or None."""
    if size > limit * BYTES_PER_TRIANGLE:
        return f"{size} bytes is too large for the limit of {limit} triangles"
    return None


def default_max_triangles() -> int:
    """The triangle limit: ``$ANALYZER_MAX_TRIANGLES`` if set, else MAX_TRIANGLES."""
    text = os.environ.get(LIMIT_ENV)
    if text is None:
        return MAX_TRIANGLES
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise ValueError(f"{LIMIT_ENV} must be a positive integer, got {text!r}")
    return value


def load_mesh(path, max_triangles: int | None = None, rigid_assembly: bool = False) -> trimesh.Trimesh:
    """Load one part as a single triangle mesh (scenes and bodies are concatenated).

    max_triangles:  refuse larger meshes (default: ``default_max_triangles()``).
    rigid_assembly: bodies separated by a gap are one part (declared held together)
                    instead of an error.
    Raises MeshError (unreadable, not a mesh, too large) or GeometryError (non-finite,
    out of range, flat, too few vertices, separate bodies), each message starting with
    the file's path.  Repairs made while loading, and several bodies read as one part,
    are listed in ``mesh.metadata["warnings"]``.
    """
    path = Path(path)
    limit = default_max_triangles() if max_triangles is None else int(max_triangles)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise MeshError(f"{path}: no such file") from None
    except OSError as exc:
        raise MeshError(f"{path}: cannot be opened ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise MeshError(f"{path}: not a regular file")
    if st.st_size == 0:
        raise MeshError(f"{path}: the file is empty")
    if (problem := size_problem(st.st_size, limit)) is not None:
        raise MeshError(f"{path}: {problem}")
    ext = path.suffix.lower().lstrip(".")
    if not ext:
        raise MeshError(f"{path}: no file extension to tell the mesh format")
    if ext == "stl":
        vertices, faces = _read_stl(path, st.st_size, limit)
    else:
        vertices, faces = _read_other(path, ext, st.st_size, limit)
    if len(faces) == 0:
        raise MeshError(f"{path}: the file contains no triangles")
    if len(faces) > limit:
        raise MeshError(f"{path}: {len(faces)} triangles exceed the limit of {limit}")
    biggest = float(np.abs(vertices).max())  # NaN if any is NaN, inf if any is infinite
    if not np.isfinite(biggest):
        raise GeometryError(f"{path}: vertices contain NaN or infinite coordinates")
    if biggest > MAX_COORD:
        raise GeometryError(f"{path}: coordinates up to {biggest:.3g} are out of the supported range "
                            f"(magnitudes up to {MAX_COORD:.0e} mesh units)")
    return _clean(path, vertices, faces, rigid_assembly)


def _read_head(path: Path, n: int) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read(n)
    except OSError as exc:
        raise MeshError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _read_all(path: Path) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise MeshError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _looks_like(head: bytes) -> str | None:
    """The CAD exchange format a file's first bytes announce, if any."""
    text = head.lstrip()
    if text.startswith(b"ISO-10303-21"):
        return "a STEP file (ISO 10303-21)"
    first = head.split(b"\n", 1)[0].rstrip(b"\r")
    if len(first) == 80 and first[72:73] == b"S" and first[73:80].strip().isdigit():
        return "an IGES file"
    return None


def _read_stl(path: Path, size: int, limit: int):
    # A file small enough is read whole at once (one open instead of two for the header and
    # the triangles; a part's fixed cost); a larger one's header first, so that a count
    # over the limit is refused before its triangles are read.
    whole = _read_all(path) if size <= SMALL_FILE else None
    head = _read_head(path, 84) if whole is None else whole[:84]
    count = struct.unpack("<I", head[80:84])[0] if len(head) == 84 else -1
    if count >= 0 and size == 84 + 50 * count:  # binary, even if the header says "solid"
        if count > limit:
            raise MeshError(f"{path}: {count} triangles exceed the limit of {limit}")
        if whole is not None and len(whole) == size:
            data = np.frombuffer(whole, dtype=_STL_RECORD, count=count, offset=84)
        else:
            data = np.fromfile(path, dtype=_STL_RECORD, count=count, offset=84)
        vertices = data["v"].reshape(-1, 3).astype(np.float64)
        return vertices, np.arange(3 * count, dtype=np.int64).reshape(-1, 3)
    cad = _looks_like(head)
    if cad:
        raise MeshError(f"{path}: not an STL; it looks like {cad}: export the part as a mesh (STL, OBJ, PLY, ...)")
    binary_reason = (
        f"the header announces {count} triangles ({84 + 50 * count} bytes) but the file has {size} bytes"
        if count >= 0 else f"only {size} bytes, shorter than a binary STL header"
    )
    if not head.lstrip().lower().startswith(b"solid"):
        raise MeshError(f"{path}: truncated or corrupt binary STL: {binary_reason}")
    try:
        text = (_read_all(path) if whole is None else whole).decode("ascii")
    except UnicodeDecodeError:
        raise MeshError(
            f"{path}: neither a complete binary STL ({binary_reason}) nor ASCII STL text"
        ) from None
    try:
        kwargs = trimesh.exchange.stl.load_stl_ascii(_TextFile(text))
    except Exception as exc:  # the parser raises many types on garbage
        raise MeshError(f"{path}: ASCII STL cannot be parsed ({type(exc).__name__}: {exc})") from None
    # Several ``solid`` blocks come back as {"geometry": {name: block}}: every block is read.
    blocks = list(kwargs["geometry"].values()) if "geometry" in kwargs else [kwargs]
    vertices, faces, offset = [np.zeros((0, 3))], [np.zeros((0, 3), dtype=np.int64)], 0
    for block in blocks:
        v = np.asarray(block.get("vertices", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
        vertices.append(v)
        faces.append(np.asarray(block.get("faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3) + offset)
        offset += len(v)
    return np.concatenate(vertices), np.concatenate(faces)


class _TextFile:
    """The minimal file object trimesh's ASCII STL parser reads from."""

    def __init__(self, text: str):
        self._text = text

    def read(self) -> str:
        return self._text


def _missing_packages(ext: str) -> list:
    missing = []
    for package in FORMAT_PACKAGES.get(ext, ()):
        try:
            importlib.import_module(_IMPORT_NAMES.get(package, package))
        except ImportError:
            missing.append(package)
    return missing


def _needs(path: Path, ext: str, missing: list) -> MeshError:
    names = " and ".join(missing)
    return MeshError(f"{path}: reading .{ext} files needs the Python package{'s' if len(missing) > 1 else ''} "
                     f"{names}, which {'are' if len(missing) > 1 else 'is'} not installed (pip install {' '.join(missing)})")


def _read_other(path: Path, ext: str, size: int, limit: int):
    missing = _missing_packages(ext)
    if missing:
        raise _needs(path, ext, missing)
    if ext not in trimesh.available_formats():
        raise MeshError(f"{path}: .{ext} is not a mesh format (STL, OBJ, PLY, OFF, GLB, ... are)")
    if ext in _ZIP_FORMATS:
        _check_zip(path, limit)
    elif ext == "glb":
        _check_glb(path, size)
    elif ext == "obj":
        arrays = _obj_arrays(_check_obj(path))
        if arrays is not None:
            return _index_checked(path, *arrays)
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False, skip_materials=True)
    except ImportError as exc:
        raise _needs(path, ext, [exc.name or str(exc)]) from None
    except OSError as exc:
        raise MeshError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except Exception as exc:  # trimesh raises many types for corrupt input
        raise MeshError(f"{path}: cannot be read as a mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"{path}: contains no triangle mesh (read as {type(loaded).__name__})")
    return _index_checked(path, loaded.vertices, loaded.faces)


def _index_checked(path: Path, vertices, faces):
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise MeshError(f"{path}: triangles refer to vertices that do not exist")
    return vertices, faces


def _check_zip(path: Path, limit: int) -> None:
    if not zipfile.is_zipfile(path):
        raise MeshError(f"{path}: not a zip archive, although its extension says so")
    try:
        with zipfile.ZipFile(path) as zf:
            members = zf.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        raise MeshError(f"{path}: corrupt zip archive ({exc})") from None
    nested = [m.filename for m in members if m.filename.lower().endswith((".zip", ".gz", ".bz2", ".tar", ".3mf"))]
    if nested:  # their unpacked size is not in this directory: a bomb could hide there
        raise MeshError(f"{path}: contains nested archives ({', '.join(nested[:3])}), which are not read")
    unpacked = sum(m.file_size for m in members)
    if unpacked > limit * BYTES_PER_TRIANGLE:
        raise MeshError(f"{path}: unpacks to {unpacked} bytes, too large for the limit of {limit} triangles")


#: An OBJ face line naming vertex 0 (indices start at 1; trimesh would read it as the last).
_OBJ_ZERO = re.compile(rb"(?m)^[ \t]*f[ \t][^\n]*?(?<=[ \t])0(?=[/ \t\r\n]|$)")


def _check_obj(path: Path) -> bytes:
    """The file's bytes, unless a face names vertex 0."""
    data = _read_all(path)
    match = _OBJ_ZERO.search(data)
    if match:
        line = data[:match.start()].count(b"\n") + 1
        raise MeshError(f"{path}: line {line}: a face names vertex 0, but OBJ vertex indices start at 1")
    return data


def _obj_arrays(data: bytes):
    """(vertices, faces) of an OBJ file holding one mesh, straight from trimesh's OBJ
    parser, which ``trimesh.load`` calls before building a scene, copying its mesh with
    the materials and concatenating it into the same arrays (twice the parse's time).
    None for anything else (several meshes, a transform, no triangles, a parse error):
    ``trimesh.load`` reads those, with its own scene handling and errors."""
    try:
        kwargs = trimesh.exchange.obj.load_obj(io.BytesIO(data), skip_materials=True, process=False)
    except Exception:  # the full load says what is wrong
        return None
    geometry = kwargs.get("geometry") or {}
    graph = kwargs.get("graph") or ()
    if len(geometry) != 1 or len(graph) > 1 or any("matrix" in edge for edge in graph):
        return None
    (mesh,) = geometry.values()
    faces = np.asarray(mesh.get("faces", ()))
    if "vertices" not in mesh or faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        return None
    return mesh["vertices"], faces


def _check_glb(path: Path, size: int) -> None:
    head = _read_head(path, 12)
    if len(head) < 12 or head[:4] != b"glTF":
        raise MeshError(f"{path}: not a GLB file (no 'glTF' signature)")
    version, length = struct.unpack("<II", head[4:12])
    if version != 2:
        raise MeshError(f"{path}: GLB version {version}; only version 2 is supported")
    if length != size:
        raise MeshError(f"{path}: truncated or corrupt GLB: the header announces {length} bytes, the file has {size}")


def _clean(path: Path, vertices: np.ndarray, faces: np.ndarray, rigid_assembly: bool = False) -> trimesh.Trimesh:
    """Merge equal vertices, drop degenerate and duplicate triangles, fix winding, check
    the bodies."""
    warnings = []
    vertices, inverse = _merge_exact(vertices + 0.0)  # + 0.0 turns -0.0 into 0.0
    snapped = _snap(vertices, MERGE_TOL)
    if snapped is not vertices:  # values were chained: vertices may have become equal
        vertices, again = _merge_exact(snapped)
        inverse = again[inverse]
    faces = inverse[faces]
    _check_solid(path, vertices)

    degenerate = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    if degenerate.any():
        faces = faces[~degenerate]
        warnings.append(f"dropped {int(degenerate.sum())} degenerate triangles (a repeated vertex)")
    if len(faces) == 0:
        raise GeometryError(f"{path}: every triangle is degenerate")
    # Rotate each triangle to start at its smallest index: equal rows are exact copies
    # with the same winding (an opposite-wound copy is a different row and is kept).
    f0, f1, f2 = faces.T
    at0 = (f0 <= f1) & (f0 <= f2)  # where np.argmin would say 0, 1 or 2 (by selection:
    at1 = ~at0 & (f1 <= f2)        # take_along_axis costs twice as much)
    rot = np.where(at0[:, None], faces, np.where(at1[:, None], faces[:, [1, 2, 0]], faces[:, [2, 0, 1]]))
    nv = np.int64(len(vertices))
    order, first = _lexsort_groups([rot[:, 2], rot[:, 0] * nv + rot[:, 1]])
    keep = order[first]
    if len(keep) < len(faces):
        warnings.append(f"dropped {len(faces) - len(keep)} duplicated triangles")
        faces = faces[np.sort(keep)]

    count, label = body_labels(faces, len(vertices))
    faces, note, (watertight, consistent) = _orient(faces, vertices, whole=count == 1)
    try:
        faces, _, notes = check_bodies(vertices, faces, count, label, rigid_assembly)
    except ValueError as exc:
        raise GeometryError(f"{path}: {exc}") from None
    if note:
        warnings.append(note)
    warnings += notes
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.metadata["warnings"] = warnings
    # trimesh's own checks would find what _orient found (check_bodies turns whole bodies,
    # which keeps the winding of every edge), so its cache is given the answers instead
    # of sorting the edges again.
    try:  # (a private cache: a trimesh without it just sorts them itself)
        mesh._cache["is_watertight"] = watertight
        mesh._cache["is_winding_consistent"] = consistent
    except (AttributeError, TypeError):
        pass
    return mesh


def _merge_exact(vertices: np.ndarray):
    """Unique rows of ``vertices`` (bitwise equal) and the inverse map, in sorted order.

    Sorting the integer views of the coordinates is several times faster than
    ``np.unique(axis=0)`` on millions of rows; float32 data (STL) packs into two keys.
    """
    if len(vertices) == 0:
        return vertices, np.zeros(0, dtype=np.int64)
    with np.errstate(over="ignore"):  # beyond float32's range: not float32 data
        v32 = vertices.astype(np.float32)
    if (v32 == vertices).all():
        bits = np.ascontiguousarray(v32).view(np.uint32)
        keys = [bits[:, 2], (bits[:, 0].astype(np.uint64) << np.uint64(32)) | bits[:, 1]]
    else:
        bits = np.ascontiguousarray(vertices).view(np.uint64)
        keys = [bits[:, 2], bits[:, 1], bits[:, 0]]
    order, first = _lexsort_groups(keys)
    inverse = np.empty(len(vertices), dtype=np.int64)
    inverse[order] = first.cumsum() - 1
    return vertices.take(order[first], axis=0), inverse  # rows: take is faster than indexing


def _snap(vertices: np.ndarray, tol: float) -> np.ndarray:
    """Per axis, chain coordinate values whose gaps are below ``tol`` times the
    bounding-box diagonal and give the chain its value nearest zero.

    CAD exporters write a vertex shared by several triangles as 0 in one and 1e-17 in
    another; after snapping, vertices closer than the tolerance in every coordinate are
    bitwise equal.  Chaining per axis has no cell boundaries to straddle, and float32
    coordinates are never that close except near zero.  Returns ``vertices`` itself when
    no two values of any axis are that close (nothing to chain).
    """
    if not len(vertices):
        return vertices
    columns = np.sort(np.ascontiguousarray(vertices.T), axis=1)  # each axis's values, ascending
    size = norm(columns[:, -1] - columns[:, 0])
    gaps = np.diff(columns, axis=1)
    # An axis has values to chain when two distinct ones are no more than the tolerance apart.
    close = np.any((gaps > 0) & ~(gaps > tol * size), axis=1).tolist()
    out = None
    for k in range(3):
        if not close[k]:  # no two values to chain: kept as they are
            continue
        if out is None:
            out = vertices.copy()
        values = columns[k][np.concatenate([[True], gaps[k] > 0])]  # np.unique's, from the sort above
        inverse = np.searchsorted(values, vertices[:, k])  # each value's own: they are all there
        chain = np.concatenate([[0], np.cumsum(np.diff(values) > tol * size)])
        nearest_zero = np.lexsort((np.abs(values), chain))
        starts = np.flatnonzero(np.concatenate([[True], np.diff(chain[nearest_zero]) > 0]))
        rep = values[nearest_zero[starts]]
        out[:, k] = rep[chain][inverse]
    return vertices if out is None else out


def _lexsort_groups(keys):
    """Stable lexicographic order of rows given as integer key columns (least
    significant first, as np.lexsort) and, along it, whether each row starts a group
    of equal rows."""
    order = keys[0].argsort(kind="stable")  # (numpy's methods: their wrappers cost as much here)
    for key in keys[1:]:  # stable sorts, least significant first: lexicographic
        order = order[key[order].argsort(kind="stable")]
    first = np.zeros(len(order), dtype=bool)
    first[:1] = True
    for key in keys:
        k = key[order]
        first[1:] |= k[1:] != k[:-1]
    return order, first


def _check_solid(path: Path, vertices: np.ndarray) -> None:
    """Refuse vertex sets that span no volume: too few, coplanar or collinear."""
    if len(vertices) < 4:
        raise GeometryError(f"{path}: only {len(vertices)} distinct vertices, not a solid")
    centred = vertices - vertices.mean(axis=0)
    lo, hi = bounds(vertices)
    size = norm(hi - lo)
    _, _, axes = np.linalg.svd(centred.T @ centred)
    lo, hi = bounds(centred @ axes.T)
    extents = hi - lo  # along the principal axes, widest first
    if extents[1] <= FLAT_TOL * size:
        raise GeometryError(f"{path}: all vertices lie on one line, not a solid")
    if extents[2] <= FLAT_TOL * size:
        raise GeometryError(f"{path}: flat part: all vertices lie in one plane (zero volume)")


_INSIDE_OUT = "every triangle was wound inwards; read them reversed"


def _signed_volume(faces: np.ndarray, vertices: np.ndarray) -> float:
    p = vertices - vertices.mean(axis=0)
    a, b, c = p.take(faces.T, axis=0)  # rows: take is faster than indexing
    return float(np.einsum("ij,ij->", a, cross(b, c))) / 6.0


def _orient(faces: np.ndarray, vertices: np.ndarray, whole: bool = True):
    """Re-orient a closed mesh whose triangles are not consistently wound outward.

    Only for meshes where every edge joins exactly two triangles (otherwise "inside" is
    not defined and the centre of mass falls back to the hull, with a warning).  Two
    triangles sharing an edge agree if they traverse it in opposite directions.  On the
    double cover (triangle, flipped?) a connected component is a consistent orientation
    of one piece; each piece keeps the winding of most of its triangles, and (``whole``:
    the mesh is one body) the whole mesh is turned if it then encloses negative volume.
    Several bodies are turned one by one (``bodies.check_bodies``).
    Returns (faces, note or None, (watertight, consistent)), the last two as trimesh's
    ``is_watertight`` and ``is_winding_consistent`` define them for the returned faces:
    every edge joins exactly two triangles; the two triangles of every edge that joins
    exactly two traverse it in opposite directions.
    """
    n = len(faces)
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    owner = np.tile(np.arange(n), 3)
    nv = np.int64(len(vertices))
    undirected = directed.min(axis=1) * nv + directed.max(axis=1)
    order = undirected.argsort()
    key = undirected[order]
    closed = len(key) % 2 == 0 and (key[0::2] == key[1::2]).all() and (key[2::2] != key[1:-1:2]).all()
    if not closed:  # some edge does not join exactly two triangles
        start = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
        pair = start[np.diff(np.append(start, len(key))) == 2]  # edges of exactly two
        return faces, None, (False, bool(np.all(directed[order[pair], 0] != directed[order[pair + 1], 0])))
    a, b = order[0::2], order[1::2]  # the two half-edges of every edge
    agree = directed[a, 0] != directed[b, 0]  # opposite directions: consistent
    if agree.all():
        if whole and _signed_volume(faces, vertices) < 0:
            return faces[:, ::-1], _INSIDE_OUT, (True, True)
        return faces, None, (True, True)
    ta, tb = owner[a], owner[b]
    # Node t is (triangle t, as wound), node t + n is (triangle t, flipped).
    src = np.concatenate([ta, ta + n])
    dst = np.where(agree, tb, tb + n)
    dst = np.concatenate([dst, np.where(agree, tb + n, tb)])
    _, label = components(2 * n, src, dst)
    if np.any(label[:n] == label[n:]):
        return faces, None, (True, False)  # non-orientable (a Moebius-like surface): leave it to the hull
    _, piece = components(n, ta, tb)
    root = np.zeros(piece.max() + 1, dtype=np.int64)
    root[piece[::-1]] = np.arange(n)[::-1]  # the first triangle of every piece
    flip = label[:n] != label[root[piece]]
    # Within a piece keep the winding most of its triangles already have (so a cavity
    # wound inwards stays a cavity); then turn everything if the solid is inside out.
    mostly_flipped = np.bincount(piece, flip) * 2 > np.bincount(piece)
    flip ^= mostly_flipped[piece]
    if whole and _signed_volume(np.where(flip[:, None], faces[:, ::-1], faces), vertices) < 0:
        flip = ~flip
    if not flip.any():
        return faces, None, (True, True)
    out = np.where(flip[:, None], faces[:, ::-1], faces)
    if flip.all():
        return out, _INSIDE_OUT, (True, True)
    return out, f"re-oriented {int(flip.sum())} of {n} triangles wound against their neighbours", (True, True)
