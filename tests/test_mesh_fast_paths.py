"""The loader's, hull's and centre of mass's shortcuts against what they stand for:
numpy's ``np.unique`` and column extremes (digraph.unique_keys, vectors.unique_rows,
hull.bounds), trimesh's own watertight and winding checks (the answers meshio.load_mesh
leaves in the mesh's cache) and trimesh's volume and centre of mass
(mass.volume_and_centre).  Equal bit for bit: every part document must stay
byte-identical."""
from pathlib import Path

import numpy as np
import pytest
import trimesh

from analyzer.digraph import unique_keys
from analyzer.hull import bounds, hull_faces
from analyzer.mass import volume_and_centre
from analyzer.meshio import load_mesh
from analyzer.vectors import unique_rows
from badfiles import box_triangles, l_bracket_triangles, write_binary_stl, write_obj

MESHES = Path(__file__).parent / "meshes"
REAL = sorted(p for p in MESHES.iterdir() if p.suffix.lower() in (".stl", ".obj") and p.stat().st_size > 100)


@pytest.mark.parametrize("seed", range(20))
def test_unique_keys_match_numpy(seed):
    rng = np.random.default_rng(seed)
    keys = rng.integers(-50, 50 if seed % 2 else 5000, size=rng.integers(0, 3000))
    out = unique_keys(keys)
    assert out.dtype == np.unique(keys).dtype and np.array_equal(out, np.unique(keys))


@pytest.mark.parametrize("seed", range(20))
def test_unique_rows_match_numpy(seed):
    rng = np.random.default_rng(seed)
    rows = rng.integers(-3, 3, size=(rng.integers(1, 400), 1 + seed % 4)) * [1.0, 0.5, 1e-17, 3.0][seed % 4]
    out, inverse = unique_rows(rows)
    ref, ref_inverse = np.unique(rows, axis=0, return_inverse=True)
    assert np.array_equal(out, ref) and np.array_equal(inverse, ref_inverse.ravel())


def _files(folder: Path) -> list:
    """Closed, open, re-wound, inside-out and several-body meshes (as files to load)."""
    box = box_triangles()
    flipped = box.copy()
    flipped[[0, 5]] = flipped[[0, 5]][:, ::-1]  # two triangles wound against their neighbours
    far = box_triangles((3.0, 1.0, 2.0)) + [10.0, 0.0, 0.0]
    inner = box_triangles((0.5, 0.5, 0.5))[:, ::-1]  # a cavity, wound inwards
    solid = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    out = [write_binary_stl(folder / "box.stl", box),
           write_binary_stl(folder / "open.stl", box[1:]),
           write_binary_stl(folder / "open_flipped.stl", flipped[1:]),
           write_binary_stl(folder / "fin.stl", np.concatenate([box, [[box[0, 0], box[0, 1], box[0, 0] * 3]]])),
           write_binary_stl(folder / "flipped.stl", flipped),
           write_binary_stl(folder / "inside_out.stl", box[:, ::-1]),
           write_binary_stl(folder / "two.stl", np.concatenate([box, box + 0.25])),
           write_binary_stl(folder / "apart.stl", np.concatenate([box, far])),
           write_binary_stl(folder / "cavity.stl", np.concatenate([box, inner])),
           write_binary_stl(folder / "bracket.stl", l_bracket_triangles()),
           write_obj(folder / "box.obj", solid.vertices, solid.faces)]
    return out


def _loaded(folder: Path) -> list:
    meshes = []
    for path in _files(folder) + REAL:
        try:
            meshes.append(load_mesh(path, rigid_assembly=True))
        except Exception:  # a refused file has no mesh to compare
            continue
    return meshes


def test_the_loaders_watertight_answers_are_trimeshs(tmp_path):
    meshes = _loaded(tmp_path)
    assert len(meshes) >= len(REAL) + 5
    for mesh in meshes:
        fresh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        assert mesh.is_watertight == fresh.is_watertight
        assert mesh.is_winding_consistent == fresh.is_winding_consistent


def test_volume_and_centre_are_trimeshs_bit_for_bit(tmp_path):
    meshes = _loaded(tmp_path)
    moved = [trimesh.Trimesh(m.vertices * 1e3 + [1e6, -2e5, 7.0], m.faces, process=False) for m in meshes[:4]]
    for mesh in meshes + moved:
        fresh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        volume, centre = volume_and_centre(mesh)
        assert volume == fresh.volume and np.array_equal(centre, fresh.center_mass)
    given = trimesh.Trimesh(meshes[0].vertices, meshes[0].faces, process=False)
    given.center_mass = [1.0, 2.0, 3.0]
    assert np.array_equal(volume_and_centre(given)[1], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("seed", range(10))
def test_bounds_match_numpy(seed):
    points = np.random.default_rng(seed).normal(size=(int(10 ** (seed / 3)) + 1, 3 if seed % 3 else 2))
    lo, hi = bounds(points)
    assert np.array_equal(lo, points.min(axis=0)) and np.array_equal(hi, points.max(axis=0))


def _obj_files(folder: Path) -> list:
    """OBJ files: triangles, quads and a pentagon, normals and texture coordinates,
    groups and objects, two materials (two meshes: trimesh.load's route), a transform-free
    single mesh, and the real ones."""
    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    v = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in box.vertices.tolist())
    tri = "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in box.faces.tolist())
    tri_vt_vn = "".join(f"f {a + 1}/1/1 {b + 1}/1/1 {c + 1}/1/1\n" for a, b, c in box.faces.tolist())
    quads = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
             "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n")
    texts = {
        "tri.obj": v + tri,
        "quads.obj": quads,
        "normals.obj": v + "vn 0 0 1\nvt 0.5 0.5\n" + tri_vt_vn,
        "groups.obj": "o part\ng one\n" + v + tri[:len(tri) // 2] + "g two\n" + tri[len(tri) // 2:],
        "materials.obj": v + "usemtl red\n" + tri[:len(tri) // 2] + "usemtl blue\n" + tri[len(tri) // 2:],
        "pentagon.obj": "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nv 1 1 2\n"
                        "f 1 5 4 3 2\nf 1 2 6\nf 2 3 6\nf 3 4 6\nf 4 5 6\nf 5 1 6\n",
        "crlf.obj": (v + tri).replace("\n", "\r\n"),
    }
    for name, text in texts.items():
        (folder / name).write_text(text)
    return [folder / name for name in texts] + [p for p in REAL if p.suffix == ".obj"]


def test_obj_parse_is_trimesh_loads(tmp_path, monkeypatch):
    """load_mesh's direct OBJ parse gives the meshes trimesh.load gives (its fallback)."""
    import analyzer.meshio as meshio
    paths = _obj_files(tmp_path)
    fast = [meshio._obj_arrays(p.read_bytes()) is not None for p in paths]
    assert sum(fast) >= len(paths) - 2  # materials.obj (two meshes) takes trimesh.load's route
    direct = [load_mesh(p) for p in paths]
    monkeypatch.setattr(meshio, "_obj_arrays", lambda data: None)
    for path, mesh in zip(paths, direct):
        full = load_mesh(path)
        assert np.array_equal(mesh.vertices.view(np.uint64), full.vertices.view(np.uint64)), path
        assert np.array_equal(mesh.faces, full.faces) and mesh.metadata == full.metadata, path


def test_volume_centroid_is_the_tetrahedron_loop():
    """Faces.volume_centroid (the fans' cross products at once) against the loop over
    tetrahedra it replaced, bit for bit."""
    def loop(faces):
        total, volume = np.zeros(3), 0.0
        apex = faces.centroids.mean(axis=0)
        for poly in faces.polygons:
            for k in range(1, len(poly) - 1):
                a, b, c = poly[0] - apex, poly[k] - apex, poly[k + 1] - apex
                v = np.dot(a, np.cross(b, c)) / 6.0
                volume += v
                total += v * (a + b + c) / 4.0
        return apex + total / volume

    rng = np.random.default_rng(5)
    clouds = [np.asarray(load_mesh(p).vertices) for p in REAL[:6]]
    clouds += [rng.normal(size=(int(rng.integers(5, 300)), 3)) * rng.uniform(0.01, 100) + rng.normal(size=3) * 50
               for _ in range(20)]
    for points in clouds:
        faces = hull_faces(points)
        assert np.array_equal(faces.volume_centroid(), loop(faces))


def test_snap_keeps_columns_with_nothing_to_chain():
    """meshio._snap leaves a coordinate with no two values within the tolerance as it is:
    the chaining it skips gives back the same bits."""
    from analyzer.meshio import MERGE_TOL, _snap

    def chained(vertices, tol):
        lo, hi = bounds(vertices)
        size = float(np.linalg.norm(hi - lo))
        out = np.empty_like(vertices)
        for k in range(3):
            values, inverse = np.unique(vertices[:, k], return_inverse=True)
            chain = np.concatenate([[0], np.cumsum(np.diff(values) > tol * size)])
            nearest_zero = np.lexsort((np.abs(values), chain))
            starts = np.flatnonzero(np.concatenate([[True], np.diff(chain[nearest_zero]) > 0]))
            out[:, k] = values[nearest_zero[starts]][chain][inverse.ravel()]
        return out

    rng = np.random.default_rng(3)
    clouds = [np.asarray(load_mesh(p).vertices) for p in REAL[:6]]
    for _ in range(20):
        v = rng.integers(-5, 5, size=(int(rng.integers(4, 200)), 3)) * 0.25
        v[rng.random(v.shape) < 0.2] += rng.choice([1e-17, -1e-12, 3e-10])  # CAD noise on some
        clouds.append(v)
    for v in clouds:
        assert np.array_equal(_snap(v, MERGE_TOL).view(np.uint64), chained(v, MERGE_TOL).view(np.uint64))


def test_volume_and_centre_falls_back_to_trimesh_without_its_private_arrays():
    """A trimesh whose meshes keep their arrays elsewhere: its own volume and centre of mass."""
    from types import SimpleNamespace

    mesh = trimesh.creation.box((1.0, 2.0, 3.0))
    mesh.apply_translation((1.0, 0.0, 0.0))
    stand_in = SimpleNamespace(volume=mesh.volume, center_mass=mesh.center_mass)  # no _data
    volume, centre = volume_and_centre(stand_in)
    assert volume == mesh.volume and np.array_equal(centre, mesh.center_mass)
