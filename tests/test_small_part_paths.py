"""Thin fast paths for a small part's fixed costs, each against the general code it
stands in for, bit for bit (docs/performance.md: a few-face part spends its time in
per-call numpy overhead, not in arithmetic)."""
from __future__ import annotations

import numpy as np
import pytest

from analyzer.spectrum import TILT_CANDIDATES, _linspace, tilt_candidates, tilt_range
from analyzer.vectors import cross


@pytest.mark.parametrize("seed", range(3))
def test_linspace_is_numpys_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for _ in range(2000):
        first = float(rng.uniform(0, 1.6))
        last = first + float(rng.choice([0.0, 5e-324, 1e-310, 1e-17, rng.uniform(0, 1)]))
        count = int(rng.integers(0, 9))
        ours = np.array(_linspace(first, last, count), dtype=np.float64)
        assert ours.tobytes() == np.linspace(first, last, count).tobytes()


def test_tilt_candidates_are_the_unique_linspace():
    rng = np.random.default_rng(3)
    for _ in range(500):
        lo = float(rng.uniform(0, 1.5))
        hi = lo + float(rng.choice([0.0, 1e-12, rng.uniform(0, 0.5)]))
        max_tilt, accuracy = float(rng.uniform(0.1, 1.6)), float(rng.choice([0.0, 1e-3, 0.05]))
        got = tilt_candidates(np.float64(lo), np.float64(hi), max_tilt, accuracy)
        first, last = tilt_range(lo, hi, max_tilt, accuracy)
        want = np.unique(np.linspace(first, last, TILT_CANDIDATES)).tolist()
        assert np.array(got).tobytes() == np.array(want).tobytes()
        assert all(type(t) is float for t in got)


def test_cross_broadcasts_as_numpy():
    rng = np.random.default_rng(4)
    for sa, sb in (((7, 3), (7, 3)), ((7, 3), (3,)), ((3,), (7, 3)), ((3,), (3,)), ((4, 1, 3), (5, 3)),
                   ((2, 5, 3), (2, 5, 3))):
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        assert np.array_equal(cross(a, b), np.cross(a, b))
    assert cross(np.array([1, 0, 0]), np.array([0, 1, 0])).dtype == np.cross([1, 0, 0], [0, 1, 0]).dtype


def _obj_texts() -> dict:
    """name: (OBJ text, whether it is plain enough for ``_plain_obj_arrays``)."""
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(9, 3))
    v = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in pts.tolist())
    v_exp = "".join(f"v {x:.6e} {y:+.3E} {z:.17g}\n" for x, y, z in pts.tolist())
    tris = [(1, 2, 3), (1, 3, 4), (2, 5, 6), (7, 8, 9), (1, 4, 2), (5, 6, 2)]
    f = "".join(f"f {a} {b} {c}\n" for a, b, c in tris)
    rows = v.splitlines(keepends=True)
    f_unused = "".join(f"f {a} {b} {c}\n" for a, b, c in tris if 7 not in (a, b, c))  # vertices 7-9 unused
    return {
        "plain": (v + f, True),
        "comments": ("# made by hand\n#\n" + v + "\n# faces\n\n" + f + "# end\n", True),
        "crlf": ((v + f).replace("\n", "\r\n"), True),
        "unused": (v + f_unused, True),
        "exponents": (v_exp + f, True),
        "interleaved": ("".join(rows[:4]) + "f 1 2 3\n" + "".join(rows[4:]) + f, True),
        "spaces": (v.replace("v ", "v  ") + f.replace("f ", "f  ").replace("\n", "  \n"), True),
        "no trailing newline": ((v + f).rstrip("\n"), True),
        "indented": (v + f.replace("f ", " f "), False),
        "tabs": (v.replace(" ", "\t") + f, False),
        "slashes": (v + f.replace(" 3", " 3/1"), False),
        "quad": (v + f + "f 1 2 3 4\n", False),
        "normals": (v + "vn 0 0 1\n" + f, False),
        "group": ("g a\n" + v + f, False),
        "object": ("o a\n" + v + f, False),
        "material": (v + "usemtl red\n" + f, False),
        "colours": (v.replace("\n", " 0.5 0.5 0.5\n") + f, False),
        "trailing comment": (v + f.replace("\n", " # x\n"), False),
        "negative index": (v + f + "f -1 -2 -3\n", False),
        "zero index": (v + f + "f 0 1 2\n", False),
        "index too large": (v + f + "f 1 2 10\n", False),
        "no faces": (v, False),
        "bad number": (v.replace("v ", "v x", 1) + f, False),
    }


@pytest.mark.parametrize("name", list(_obj_texts()))
def test_plain_obj_parse_is_trimeshs(name):
    """The thin OBJ path reads exactly what trimesh's parser reads (the same vertices, bit
    for bit, and faces), or leaves the file to it."""
    from analyzer.meshio import _obj_arrays, _plain_obj_arrays
    text, plain = _obj_texts()[name]
    data = text.encode("ascii")
    ours = _plain_obj_arrays(data)
    assert (ours is not None) == plain
    if plain:
        v, f = _obj_arrays(data)
        assert ours[0].dtype == np.float64 and ours[0].tobytes() == np.asarray(v, dtype=np.float64).tobytes()
        assert ours[1].dtype == np.int64 and np.array_equal(ours[1], f)


def test_plain_obj_load_is_the_trimesh_parse(tmp_path, monkeypatch):
    """load_mesh of a plain OBJ (the real one and the texts above) through the thin path
    and through trimesh's parser: the same mesh, repairs and errors."""
    import analyzer.meshio as meshio
    from pathlib import Path
    paths = [Path(__file__).parent / "meshes" / "not_convex.obj"]
    for i, (text, _) in enumerate(_obj_texts().values()):
        paths.append(tmp_path / f"m{i}.obj")
        paths[-1].write_text(text)

    def load(path):
        try:
            mesh = meshio.load_mesh(path)
        except Exception as exc:  # flat or bad files: the same error either way
            return type(exc).__name__, str(exc)
        return mesh.vertices.tobytes(), mesh.faces.tobytes(), mesh.metadata

    fast = [load(p) for p in paths]
    monkeypatch.setattr(meshio, "_plain_obj_arrays", lambda data: None)
    assert fast == [load(p) for p in paths]


def test_vector_lengths_are_numpys_bit_for_bit():
    from analyzer.vectors import norm, norms
    rng = np.random.default_rng(6)
    for scale in (1e-300, 1e-8, 1.0, 1e8, 1e150):
        x = rng.normal(size=(40, 3)) * scale
        assert norms(x).tobytes() == np.linalg.norm(x, axis=1).tobytes()
        for v in x[:10]:
            assert np.float64(norm(v)).tobytes() == np.linalg.norm(v).tobytes()
    assert norm((3, 4, 0)) == 5.0 and type(norm(np.ones(3))) is float


def test_records_of_one_or_many_fields_freeze_their_arrays():
    from dataclasses import dataclass

    from analyzer.frozen import ReadOnlyArrays

    @dataclass(frozen=True, eq=False)
    class One(ReadOnlyArrays):
        a: np.ndarray

    @dataclass(frozen=True, eq=False)
    class Many(ReadOnlyArrays):
        a: np.ndarray
        b: tuple
        c: int = 0

    one, many = One(np.zeros(2)), Many(np.zeros(2), (np.ones(2), 3, np.arange(2)))
    assert not one.a.flags.writeable and not many.a.flags.writeable
    assert not many.b[0].flags.writeable and not many.b[2].flags.writeable


def test_planner_bitsets_of_face_ids():
    """``Planner.encode`` / ``decode`` on Python ints: a face that is not resting is left
    out, and numpy ints are ids too."""
    from pathlib import Path

    from analyzer import analyze_part
    from analyzer.strategy import Planner
    plan = analyze_part(Path(__file__).parent / "meshes" / "angle_block.STL")
    planner = Planner(plan.hierarchy, plan.spectrum)
    resting = np.flatnonzero(plan.hierarchy.resting)
    other = np.flatnonzero(~plan.hierarchy.resting)
    assert planner.decode(planner.encode(resting)) == tuple(resting.tolist())
    assert planner.encode(list(other) + [resting[1]]) == 1 << 1
    assert planner.encode(()) == 0 and planner.decode(0) == ()
    assert all(type(f) is int for f in planner.decode(planner.resting))
