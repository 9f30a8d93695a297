"""Files with several bodies (issues 10.3 and 11.5): every body is read; bodies that touch
or overlap are one part (the hull of all, the centre of mass of all by volume) with a
warning naming the count; bodies separated by a gap are an error naming it, unless the
part is declared a rigid assembly; an inside-out body is re-wound."""
import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import badfiles as bf
from analyzer import analyze_part
from analyzer.bodies import hull_gap
from analyzer.catalog import load_catalog
from analyzer.errors import GeometryError
from analyzer.meshio import load_mesh
from analyzer.pipeline import run_catalog

OVERLAP = (0.5, 0.5, 0.5)  # two unit cubes sharing a 0.5-cube: COM of both by volume at 0.25
TOUCH_WARNING = ("the file holds 2 bodies that touch or overlap; planned as one part "
                 "(the hull of all, the centre of mass of all by volume)")


def files(folder, offset):
    return [bf.multibody_stl(folder, offset), bf.multibody_scene(folder, "glb", offset),
            bf.multibody_scene(folder, "3mf", offset)]


def test_two_solid_blocks_are_both_read(tmp_path):
    """trimesh's multibody.stl layout: two ASCII ``solid`` blocks (it read none of them)."""
    path = bf.multibody_stl(tmp_path, OVERLAP)
    assert path.read_text().count("endsolid") == 2
    assert len(load_mesh(path).faces) == 24


@pytest.mark.parametrize("kind", ["stl", "glb", "3mf"])
def test_overlapping_bodies_are_one_part(tmp_path, kind):
    path = dict(zip(["stl", "glb", "3mf"], files(tmp_path, OVERLAP)))[kind]
    plan = analyze_part(path)
    assert plan.warnings == (TOUCH_WARNING,)
    assert plan.com_source == "mesh" and plan.watertight
    np.testing.assert_allclose(plan.com, [0.25, 0.25, 0.25], atol=1e-9)  # (0 + 0.5) / 2 per axis
    corners = np.vstack([m.vertices for m in bf.two_boxes(OVERLAP)])
    assert plan.faces.n == analyze_part(corners).faces.n == 12  # the hull of both boxes


@pytest.mark.parametrize("kind", ["stl", "glb", "3mf"])
def test_separate_bodies_are_refused_unless_a_rigid_assembly(tmp_path, kind):
    path = dict(zip(["stl", "glb", "3mf"], files(tmp_path, (9.0, 0.0, 0.0))))[kind]
    with pytest.raises(GeometryError, match=r"2 bodies separated by a gap of 8 \(mesh units\)"):
        analyze_part(path)
    plan = analyze_part(path, rigid_assembly=True)
    assert plan.warnings == ("the file holds 2 bodies, 8 apart at the closest (mesh units); planned as one part "
                             "because it is declared a rigid assembly",)
    np.testing.assert_allclose(plan.com, [4.5, 0, 0], atol=1e-9)
    assert np.ptp(np.vstack(plan.faces.polygons), axis=0).tolist() == pytest.approx([10, 1, 1])


def test_an_inside_out_body_is_re_wound(tmp_path):
    good = analyze_part(bf.multibody_stl(tmp_path, OVERLAP, name="good.stl"))
    plan = analyze_part(bf.multibody_stl(tmp_path, OVERLAP, flip_second=True, name="flipped.stl"))
    assert plan.warnings == ("1 of 2 bodies was wound inwards (inside out); read reversed", TOUCH_WARNING)
    np.testing.assert_allclose(plan.com, good.com, atol=1e-12)
    bf.assert_same_plan(plan, good)


def test_a_cavity_is_not_a_body(tmp_path):
    """A shell wound inwards inside the part's hull stays its hollow: no warning."""
    plan = analyze_part(bf.write_binary_stl(tmp_path / "hollow.stl", bf.hollow_box_triangles()))
    assert plan.warnings == () and plan.com_source == "mesh"


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3), st.lists(st.floats(0.1, 2), min_size=6, max_size=6))
def test_hull_gap_of_boxes_is_the_distance_of_their_boxes(offset, sizes):
    """Closed form: for axis-aligned boxes the hulls' distance is the boxes' distance."""
    lo_a, lo_b = np.zeros(3), np.asarray(offset)
    hi_a, hi_b = lo_a + sizes[:3], lo_b + sizes[3:]
    corners = lambda lo, hi: np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])  # noqa: E731
                                       for z in (lo[2], hi[2])])
    expected = np.linalg.norm(np.maximum(0, np.maximum(lo_b - hi_a, lo_a - hi_b)))
    assert hull_gap(corners(lo_a, hi_a), corners(lo_b, hi_b)) == pytest.approx(expected, abs=1e-7)


def test_hull_gap_of_tetrahedra():
    t = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    assert hull_gap(t, t + [3, 0, 0]) == pytest.approx(2.0, abs=1e-9)
    assert hull_gap(t, t + [1.5, 0.5, 0.5]) == pytest.approx(1.5 / np.sqrt(3), abs=1e-9)  # vertex to face
    assert hull_gap(t, t + [0.2, 0.2, 0.2]) == pytest.approx(0.0, abs=1e-9)


def test_a_catalog_declares_a_rigid_assembly(tmp_path):
    root = tmp_path / "cat"
    root.mkdir()
    bf.multibody_stl(root, name="pair.stl")
    bf.multibody_stl(root, name="held.stl")
    bf.multibody_stl(root, name="loose.stl")
    (root / "catalog.toml").write_text('[[part]]\nfile = "held.stl"\nrigid_assembly = true\n'
                                       '[[part]]\nid = "bad"\nfile = "pair.stl"\nrigid_assembly = "yes"\n')
    catalog = load_catalog(root)
    specs = {s.id: s for s in catalog.parts}
    assert specs["held"].rigid_assembly and "'rigid_assembly' must be true or false" in specs["bad"].error
    result = run_catalog(catalog, tmp_path / "out", jobs=1, log=io.StringIO(), progress=False)
    rows = {r["part"]: r for r in result.rows}
    assert rows["held"]["status"] == "ok"
    assert rows["loose"]["status"] == "error" and "separated by a gap of 8" in rows["loose"]["error"]
    assert rows["bad"]["status"] == "error"


def test_hull_gap_of_thin_boxes_end_to_end():
    """Found by hypothesis: the least-squares estimate gave 0.5099 (sqrt(0.5² + 0.1²)) for
    two 1 x 0.1 x 0.1 bars 0.5 apart along their length."""
    bar = np.array([[x, y, z] for x in (0, 1) for y in (0, 0.1) for z in (0, 0.1)])
    assert hull_gap(bar, bar + [1.5, 0, 0]) == pytest.approx(0.5, abs=1e-12)
    assert hull_gap(bar, bar + [1.5, 0.3, 0.4]) == pytest.approx(np.linalg.norm([0.5, 0.2, 0.3]), abs=1e-12)
