"""A catalog: a folder of part meshes (searched recursively) plus an optional
``catalog.toml`` manifest of catalog-wide defaults and per-part entries (docs/catalog.md).

Reading a catalog touches only the file system's names (no mesh is loaded).  Problems are
sorted in two kinds:

* ``CatalogError``: the manifest cannot be trusted as a whole (bad TOML, an unknown key
  or a wrong type in the defaults): the run would be meaningless, so it stops before any
  work with a one-line message naming the key.
* a per-part problem (unknown key or bad value in one entry, a path leaving the catalog
  folder, a duplicate id): recorded in ``PartSpec.error``; the part becomes an error row
  and every other part is analysed as usual.
"""
from __future__ import annotations

import difflib
import hashlib
import math
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from .analyze import PlanParams
from .errors import AnalyzerError
from .feeder import Feeder
from .planar.io import PLANAR_SUFFIXES  # 2-D drawings: parts only when listed with planar = true
from .poses import PoseDeclaration

MANIFEST = "catalog.toml"

#: Suffixes (lower case) discovered as meshes.  A fixed list rather than whatever the
#: installed trimesh can read, so that the same folder gives the same parts everywhere: a
#: format this installation cannot read becomes a visible error row, not a silent skip.
MESH_SUFFIXES = frozenset({".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".3mf", ".dae"})

#: Per-part time limit (seconds) when the manifest does not set one.
DEFAULT_TIME_LIMIT_S = 300.0

#: Per-part memory limit (MiB) when the manifest does not set one: room for the largest
#: mesh the loader accepts (meshio.MAX_TRIANGLES, 5 million triangles, about 600 bytes
#: each at the analysis' peak).
DEFAULT_MEMORY_LIMIT_MB = 4096.0

_DEFAULT_KEYS = {"model", "restitution", "coplanar_tol_deg", "merge_tol", "angle_tol_deg", "stable_tol", "budget",
                 "units", "time_limit_s", "memory_limit_mb", "symmetry_tol", "com_tolerance", "advice_budget"}
_FEEDER_KEYS = {"tilt_accuracy_deg", "max_tilt_deg", "max_wobbles", "wobble_s", "settle_probability",
                "max_repetitions", "min_yield", "wobbles_per_step"}
_POSE_KEYS = {"same_poses", "marked_faces", "distinct_faces"}
_PART_KEYS = {"id", "file", "com", "mass", "inertia", "target", "initial", "notes", "planar", "section",
              "rigid_assembly"} | _POSE_KEYS
_SECTION_KEYS = {"normal", "point"}
_TARGET_KEYS = {"faces", "normal", "tol_deg"}


class CatalogError(AnalyzerError):
    """The catalog as a whole cannot be used (the message names the file and the key)."""


@dataclass(frozen=True)
class PartSpec:
    """One part to analyse.

    id:      unique name (a manifest ``id``, else the mesh's path relative to the catalog
             folder without its suffix, e.g. "brackets/l_bracket").
    file:    the mesh's path relative to the catalog folder, '/'-separated.
    com:     centre of mass override (mesh coordinates) or None.
    inertia: the dynamic model's central inertia per unit mass (3 x 3 rows, mesh units
             squared: the manifest's ``inertia`` divided by its ``mass``) or None.
    target:  {"faces": [ids]} or {"normal": [x, y, z], "tol_deg": deg}, or None.
    initial: face ids the part may start on, or None (every resting face).
    notes:   free text from the manifest, or None.
    rigid_assembly: the file's bodies are held together: plan them as one part even when
             a gap separates them (otherwise that is an error; ``bodies.py``).
    error:   why the part cannot be analysed (then it is an error row), or None.
    planar:  the part is planned as a polygon on a table tilted left or right (paper,
             section 12): a 2-D drawing, or a mesh's ``section``.
    section: for a planar mesh part, {"normal": [x, y, z], "point": [x, y, z] or None}.
    declared_poses: what the entry declares about the part's poses (``same_poses``,
             ``marked_faces``, ``distinct_faces``: a ``PoseDeclaration``), or None.
    """

    id: str
    file: str
    com: tuple | None = None
    inertia: tuple | None = None
    target: dict | None = None
    initial: tuple | None = None
    notes: str | None = None
    rigid_assembly: bool = False
    error: str | None = None
    planar: bool = False
    section: dict | None = None
    declared_poses: PoseDeclaration | None = None

    @property
    def target_text(self) -> str | None:
        """The target in ``Target.parse`` syntax."""
        if self.target is None:
            return None
        if "faces" in self.target:
            return ",".join(str(f) for f in self.target["faces"])
        return "normal=" + ",".join(repr(float(x)) for x in self.target["normal"])


@dataclass(frozen=True)
class Catalog:
    """A catalog folder read and validated; ``parts`` are sorted by id."""

    root: Path
    manifest: Path | None
    params: PlanParams
    feeder: Feeder
    units: str | None
    time_limit_s: float
    memory_limit_mb: float
    parts: tuple


def part_stem(part_id: str) -> str:
    """A file-system-safe file name stem for a part id, distinct for distinct ids by
    construction.

    "brackets/l_bracket" -> "brackets__l_bracket": kept readable when every '/'-separated
    segment is lower-case a-z 0-9 . _ - starting and ending with a letter or digit, the id
    has no '__' and the stem is at most 100 characters, since such a stem maps back to
    exactly one id.  Any other id (capitals, which clash on case-insensitive file systems;
    spaces, unicode, '../', '<b>', '$(rm)') gets a readable prefix, '~' and 16 hex digits
    of its SHA-256: no readable stem has a '~', so no id, however crafted (a file named
    like another part's hashed stem), can take another part's file, and it stays inside
    parts/.
    """
    segment = r"[a-z0-9](?:[a-z0-9._-]*[a-z0-9])?"
    slug = part_id.replace("/", "__")
    if re.fullmatch(rf"{segment}(?:/{segment})*", part_id) and "__" not in part_id and len(slug) <= 100:
        return slug
    readable = re.sub(r"[^a-z0-9._-]+", "_", slug.lower()).strip("._-")[:60] or "part"
    return f"{readable}~{hashlib.sha256(part_id.encode('utf-8')).hexdigest()[:16]}"


def load_catalog(root, time_limit_s: float | None = None, memory_limit_mb: float | None = None) -> Catalog:
    """Read the catalog folder ``root`` (and its ``catalog.toml`` if present).

    time_limit_s:    overrides the manifest's per-part time limit (seconds).
    memory_limit_mb: overrides the manifest's per-part memory limit (MiB, 2**20 bytes).
    Raises CatalogError for a missing folder or a manifest that cannot be trusted.
    """
    root = Path(root)
    if not root.is_dir():
        raise CatalogError(f"{root}: no such catalog folder")
    manifest = root / MANIFEST
    doc = _read_toml(manifest) if manifest.is_file() else {}
    where = str(manifest)
    _check_keys(doc, {"defaults", "feeder", "part"}, where)
    defaults = _table(doc, "defaults", where)
    feeder_t = _table(doc, "feeder", where)
    _check_keys(defaults, _DEFAULT_KEYS, f"{where} [defaults]")
    _check_keys(feeder_t, _FEEDER_KEYS, f"{where} [feeder]")

    params = _params(defaults, f"{where} [defaults]")
    feeder = _feeder(feeder_t, f"{where} [feeder]")
    limit = _limit(defaults, "time_limit_s", time_limit_s, DEFAULT_TIME_LIMIT_S, "seconds", where)
    memory = _limit(defaults, "memory_limit_mb", memory_limit_mb, DEFAULT_MEMORY_LIMIT_MB, "MiB", where)

    entries = doc.get("part", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise CatalogError(f"{where}: 'part' must be an array of tables ([[part]])")
    specs = [_entry(e, i + 1, root, where) for i, e in enumerate(entries)]
    listed = {s.file for s in specs}
    specs += [s for s in _discover(root) if s.file not in listed]
    return Catalog(root=root, manifest=manifest if manifest.is_file() else None, params=params,
                   feeder=feeder, units=params.units, time_limit_s=limit, memory_limit_mb=memory, parts=_unique(specs))


# -- manifest -------------------------------------------------------------------------

def _read_toml(path: Path) -> dict:
    """The manifest's tables; a UTF-8 byte-order mark (as some Windows editors write) is
    accepted and ignored."""
    try:
        text = path.read_bytes().decode("utf-8")
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise CatalogError(f"{path}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CatalogError(f"{path}: cannot be read ({exc})") from None


def _check_keys(table: dict, allowed: set, where: str) -> None:
    problem = _unknown_key(table, allowed)
    if problem:
        raise CatalogError(f"{where}: {problem}")


def _unknown_key(table: dict, allowed) -> str | None:
    """What is wrong with a table holding keys not in ``allowed`` (the first, and for a
    misspelt one, such as comm or max_tilt, the key it most likely meant), or None."""
    unknown = sorted(set(table) - set(allowed))
    if not unknown:
        return None
    close = difflib.get_close_matches(unknown[0], sorted(allowed), n=1, cutoff=0.6)
    meant = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key {unknown[0]!r}{meant} (allowed: {', '.join(sorted(allowed))})"


def _table(doc: dict, key: str, where: str) -> dict:
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise CatalogError(f"{where}: '{key}' must be a table ([{key}])")
    return value


def _opt(table: dict, key: str, kind: type, where: str):
    """table[key] checked against ``kind`` (float accepts integers; bool is never a number)."""
    if key not in table:
        return None
    value = table[key]
    ok = isinstance(value, kind) and not isinstance(value, bool)
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    if not ok:
        raise CatalogError(f"{where}: '{key}' must be {_KIND_NAMES[kind]}, got {type(value).__name__} {value!r}")
    return value


_KIND_NAMES = {float: "a number", int: "an integer", str: "a string"}


def _limit(defaults: dict, key: str, override: float | None, default: float, unit: str, where: str) -> float:
    """A per-part limit: the command line's ``override``, else the manifest's, else ``default``."""
    value = _opt(defaults, key, float, f"{where} [defaults]")
    value = override if override is not None else default if value is None else value
    if not (math.isfinite(value) and value > 0):
        raise CatalogError(f"{where}: {key} must be a positive number of {unit}, got {value!r}")
    return float(value)


def _params(table: dict, where: str) -> PlanParams:
    kinds = {"model": str, "restitution": float, "coplanar_tol_deg": float, "merge_tol": float, "angle_tol_deg": float,
             "stable_tol": float, "budget": int, "symmetry_tol": float, "advice_budget": int, "units": str}
    values = {k: _opt(table, k, kind, where) for k, kind in kinds.items()}
    # A length in mesh units (a number) or a percentage of the part's size ("1%").
    tol = table.get("com_tolerance")
    if tol is not None and (isinstance(tol, bool) or not isinstance(tol, (int, float, str))):
        raise CatalogError(f"{where}: 'com_tolerance' must be a number (mesh units) or a string like '1%', "
                           f"got {type(tol).__name__} {tol!r}")
    values["com_tolerance"] = tol
    try:
        return PlanParams(**{k: v for k, v in values.items() if v is not None})
    except ValueError as exc:
        raise CatalogError(f"{where}: {exc}") from None


def _feeder(table: dict, where: str) -> Feeder:
    kinds = {"tilt_accuracy_deg": float, "max_tilt_deg": float, "max_wobbles": int, "wobble_s": float,
             "settle_probability": float, "max_repetitions": int, "min_yield": float, "wobbles_per_step": int}
    values = {k: _opt(table, k, kind, where) for k, kind in kinds.items()}
    try:
        return Feeder(**{k: v for k, v in values.items() if v is not None})
    except ValueError as exc:
        raise CatalogError(f"{where}: {exc}") from None


def _entry(entry: dict, number: int, root: Path, where: str) -> PartSpec:
    """One [[part]] table.  Only an entry that cannot even be named stops the run."""
    label = f"{where} [[part]] #{number}"
    pid, file = entry.get("id"), entry.get("file")
    if pid is not None and not (isinstance(pid, str) and pid.strip()):
        raise CatalogError(f"{label}: 'id' must be a non-empty string, got {pid!r}")
    if pid is None and not (isinstance(file, str) and file.strip()):
        raise CatalogError(f"{label}: needs a 'file' (the mesh's path inside the catalog folder)")
    if not isinstance(file, str) or not file.strip():
        return PartSpec(id=pid, file="", error=f"{label}: 'file' must be the mesh's path inside the catalog folder, got {file!r}")
    rel = PurePosixPath(file.replace("\\", "/"))
    norm = os.path.normpath(str(rel)).replace(os.sep, "/")
    pid = pid if pid is not None else _auto_id(norm)
    try:
        spec = _entry_values(entry, pid, norm)
    except ValueError as exc:
        return PartSpec(id=pid, file=norm, error=f"{label} ({pid}): {exc}")
    problem = _escape(root, rel, norm)
    return spec if problem is None else PartSpec(id=pid, file=norm, notes=spec.notes, error=f"{label} ({pid}): {problem}")


def _entry_values(entry: dict, pid: str, file: str) -> PartSpec:
    problem = _unknown_key(entry, _PART_KEYS)
    if problem:
        raise ValueError(problem)
    inertia = _inertia(entry)
    notes = entry.get("notes")
    if notes is not None and not isinstance(notes, str):
        raise ValueError(f"'notes' must be a string, got {notes!r}")
    initial = entry.get("initial")
    if initial is not None:
        initial = tuple(_face_ids(initial, "initial"))
    planar = entry.get("planar", False)
    if not isinstance(planar, bool):
        raise ValueError(f"'planar' must be true or false, got {planar!r}")
    drawing = PurePosixPath(file).suffix.lower() in PLANAR_SUFFIXES
    if drawing and not planar:
        raise ValueError(f"{file!r} is a 2-D drawing: set planar = true to plan it as a polygon tilted left or right")
    section = entry.get("section")
    if section is not None:
        if not planar:
            raise ValueError("'section' needs planar = true")
        if drawing:
            raise ValueError("'section' applies to a mesh file, not to a 2-D drawing")
        section = _section(section)
    elif planar and not drawing:
        raise ValueError("a planar mesh part needs a 'section' = {normal = [x, y, z], point = [x, y, z]}")
    com = entry.get("com")
    if com is not None:
        sizes = (2,) if drawing else (2, 3) if planar else (3,)
        com = tuple(_vector(com, "com", sizes))
    target = entry.get("target")
    if target is not None:
        target = _target(target, 2 if planar else 3)
    declared = None
    if _POSE_KEYS & set(entry):
        if planar:
            raise ValueError(f"'{sorted(_POSE_KEYS & set(entry))[0]}' applies to a 3-D part, not to a planar one")
        declared = PoseDeclaration(same=entry.get("same_poses", ()), marked=entry.get("marked_faces", ()),
                                   distinct=entry.get("distinct_faces", False))
    rigid = entry.get("rigid_assembly", False)
    if not isinstance(rigid, bool):
        raise ValueError(f"'rigid_assembly' must be true or false, got {rigid!r}")
    return PartSpec(id=pid, file=file, com=com, inertia=inertia, target=target, initial=initial, notes=notes, rigid_assembly=rigid,
                    planar=planar, section=section, declared_poses=declared)


def _inertia(entry: dict) -> tuple | None:
    """``inertia`` (3 x 3 about the centre of mass, mesh axes, mass x length^2) and
    ``mass`` go together; the model needs their ratio."""
    if ("mass" in entry) != ("inertia" in entry):
        raise ValueError("'mass' and 'inertia' go together (the inertia tensor about the centre of mass, and the mass)")
    if "mass" not in entry:
        return None
    mass = entry["mass"]
    if not (isinstance(mass, (int, float)) and not isinstance(mass, bool) and math.isfinite(mass) and mass > 0):
        raise ValueError(f"'mass' must be a positive number, got {mass!r}")
    rows = entry["inertia"]
    if not (isinstance(rows, list) and len(rows) == 3):
        raise ValueError(f"'inertia' must be 3 rows of 3 numbers, got {rows!r}")
    tensor = tuple(tuple(x / mass for x in _vector(row, "inertia")) for row in rows)
    from .mass import gyration  # the check of a rigid body's tensor lives there
    gyration(None, None, tensor)
    return tensor


def _section(value) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"'section' must be a table {{normal = [x, y, z], point = [x, y, z]}}, got {value!r}")
    problem = _unknown_key(value, _SECTION_KEYS)
    if problem:
        raise ValueError(f"section: {problem}")
    if "normal" not in value:
        raise ValueError("section needs a 'normal' = [x, y, z]")
    normal = _vector(value["normal"], "section.normal")
    if not any(normal):
        raise ValueError("'section.normal' must not be the zero vector")
    point = _vector(value["point"], "section.point") if "point" in value else None
    return {"normal": normal, "point": point}


def _vector(value, key: str, n=3) -> list:
    sizes = (n,) if isinstance(n, int) else n
    if not (isinstance(value, list) and len(value) in sizes and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)):
        raise ValueError(f"'{key}' must be a list of {' or '.join(map(str, sizes))} finite numbers, got {value!r}")
    return [float(x) for x in value]


def _face_ids(value, key: str) -> list:
    if not (isinstance(value, list) and value and all(
            isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in value)):
        raise ValueError(f"'{key}' must be a non-empty list of face ids (integers >= 0), got {value!r}")
    return sorted(set(value))


def _target(value, dims: int = 3) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"'target' must be a table {{faces = [..]}} or {{normal = [x, y, z], tol_deg = ..}}, got {value!r}")
    problem = _unknown_key(value, _TARGET_KEYS)
    if problem:
        raise ValueError(f"target: {problem}")
    if ("faces" in value) == ("normal" in value):
        raise ValueError("target needs exactly one of 'faces' (face ids) or 'normal' (a direction)")
    if "faces" in value:
        if "tol_deg" in value:
            raise ValueError("target: 'tol_deg' applies to a 'normal' target only")
        return {"faces": _face_ids(value["faces"], "target.faces")}
    normal = _vector(value["normal"], "target.normal", dims)
    if not any(normal):
        raise ValueError("'target.normal' must not be the zero vector")
    tol = value.get("tol_deg", 5.0)
    if not (isinstance(tol, (int, float)) and not isinstance(tol, bool) and 0 < tol <= 180):
        raise ValueError(f"'target.tol_deg' must be a number of degrees in (0, 180], got {tol!r}")
    return {"normal": normal, "tol_deg": float(tol)}


def _escape(root: Path, rel: PurePosixPath, norm: str) -> str | None:
    """Why the path leaves the catalog folder, or None if it stays inside."""
    if rel.is_absolute():
        return f"file {str(rel)!r} is an absolute path; give it relative to the catalog folder"
    if norm == ".." or norm.startswith("../"):
        return f"file {str(rel)!r} is outside the catalog folder"
    return _symlink_escape(root, norm)


def _symlink_escape(root: Path, rel: str) -> str | None:
    """Why ``rel`` is not a path inside the catalog folder once links are followed, or None."""
    real_root = root.resolve()
    try:
        target = (root / rel).resolve()
    except (RuntimeError, OSError):  # Python < 3.13 raises RuntimeError for a loop
        return f"file {rel!r} is a symbolic link loop (a link that leads back to itself)"
    if target != real_root and real_root not in target.parents:
        return f"file {rel!r} follows a symbolic link out of the catalog folder (to {target})"
    return None


# -- discovery ------------------------------------------------------------------------

def _discover(root: Path) -> list:
    """Every mesh file under ``root`` (hidden names skipped; symbolic links to folders are
    not followed, a symbolic link to a file outside the folder is an error row)."""
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for name in sorted(filenames):
            if name.startswith(".") or Path(name).suffix.lower() not in MESH_SUFFIXES:
                continue
            rel = Path(dirpath, name).relative_to(root).as_posix()
            found.append(rel)
    stems = {}
    for rel in found:
        stems.setdefault(_auto_id(rel), []).append(rel)
    specs = []
    for rel in found:
        # Two files differing only in suffix (part.stl, part.obj) keep their suffix in the id.
        pid = _auto_id(rel) if len(stems[_auto_id(rel)]) == 1 else rel
        if not _utf8(rel):
            specs.append(_undecodable(pid, rel))
            continue
        problem = _symlink_escape(root, rel)
        specs.append(PartSpec(id=pid, file=rel, error=problem))
    return specs


def _utf8(name: str) -> bool:
    """Is the file name valid UTF-8?  (Python holds the bytes of one that is not as lone
    surrogates, which no result file, CSV or JSON can carry.)"""
    try:
        name.encode("utf-8")
        return True
    except UnicodeEncodeError:
        return False


def _escaped(name: str) -> str:
    """A file name with its non-UTF-8 bytes written as \\xNN."""
    return os.fsencode(name).decode("utf-8", "backslashreplace")


def _undecodable(pid: str, rel: str) -> PartSpec:
    """The error row of a file whose name is not valid UTF-8, named with its bytes escaped."""
    shown = _escaped(rel)
    return PartSpec(id=_escaped(pid), file=shown,
                    error=f"{shown}: the file name is not valid UTF-8 (its bytes are shown as \\xNN); "
                          "rename the file to analyse it")


def _auto_id(rel: str) -> str:
    p = PurePosixPath(rel)
    return str(p.with_suffix("")) if p.suffix else str(p)


def _unique(specs: list) -> tuple:
    """Sort by id; all claimants of one id collapse into a single error row naming them."""
    by_id = {}
    for s in specs:
        by_id.setdefault(s.id, []).append(s)
    out = []
    for pid in sorted(by_id):
        group = by_id[pid]
        if len(group) == 1:
            out.append(group[0])
        else:
            files = ", ".join(repr(s.file) for s in group)
            out.append(PartSpec(id=pid, file=group[0].file,
                                error=f"duplicate part id {pid!r}: {len(group)} parts claim it ({files}); give each a distinct 'id' in {MANIFEST}"))
    return tuple(out)
