"""Prisms: the 3-D planner on an extruded polygon agrees with the planar angles between
side faces, and a mesh's cross-section reads back the polygon it was extruded from."""
import json
import math

import numpy as np
import pytest
import trimesh

from analyzer import analyze_part
from analyzer.cli import main
from analyzer.errors import GeometryError
from analyzer.planar import analyze_polygon
from analyzer.planar.part import plan_part
from analyzer.shapes import profile_prism

QUAD = [(0, 0), (4, 0), (3.2, 1.5), (0.5, 2.2)]
HEXAGON = [(0, 0), (2, -0.3), (3.5, 0.8), (3, 2.5), (1, 3), (-0.6, 1.4)]


def prism(pts, height=1.0, holes=()):
    return profile_prism(pts, holes, height)


@pytest.mark.parametrize("pts, com", [(QUAD, None), (HEXAGON, (1.4, 1.1)), ([(0, 0), (4, 0), (2, 2), (-1, 2)], (1.5, 1.0))])
def test_3d_transition_angles_between_side_faces_equal_the_planar_angles(pts, com):
    planar = analyze_polygon(pts, com=com)
    c = planar.com
    solid = analyze_part(prism(pts, height=6.0), com=(c[0], c[1], 3.0))
    f = solid.faces
    side = {}  # planar edge -> 3-D face, matched by outward normal
    for i in range(planar.edges.n):
        n3 = np.r_[planar.edges.normals[i], 0.0]
        side[i] = int(np.argmax(f.normals @ n3))
        assert f.normals[side[i]] == pytest.approx(n3, abs=1e-9)
    t = solid.transitions
    angle = {(int(a), int(b)): float(x) for a, b, x in zip(t.src, t.dst, t.angle)}
    n = planar.edges.n
    for i in range(n):
        right = angle[side[i], side[(i + 1) % n]]
        left = angle[side[i], side[(i - 1) % n]]
        for got, want in ((right, planar.angles.right[i]), (left, planar.angles.left[i])):
            if math.isinf(want):
                assert math.isinf(got) and got < 0
            else:
                assert got == pytest.approx(want, abs=1e-9)
        assert bool(solid.transitions.stable[side[i]]) == bool(planar.angles.stable[i])


def _same_polygon(a, b, tol=1e-9):
    a, b = np.asarray(a), np.asarray(b)
    assert len(a) == len(b)
    shift = int(np.argmin(np.linalg.norm(b - a[0], axis=1)))
    assert np.roll(b, -shift, axis=0) == pytest.approx(a, abs=tol)


@pytest.mark.parametrize("pts", [QUAD, HEXAGON])
def test_section_round_trip(tmp_path, pts):
    path = tmp_path / "prism.stl"
    prism(pts, height=2.0, holes=[[(1.0, 0.5), (1.5, 0.5), (1.2, 1.0)]]).export(path)
    cut = plan_part(file=path, section="normal=0,0,1")
    flat = analyze_polygon([pts, [(1.0, 0.5), (1.5, 0.5), (1.2, 1.0)]])
    _same_polygon(flat.edges.vertices, cut.edges.vertices, 1e-5)  # STL stores float32
    assert cut.com == pytest.approx(flat.com, abs=1e-5)  # the mesh's own centre of mass, projected
    assert cut.com_source == "mesh"
    assert cut.angles.right == pytest.approx(flat.angles.right, abs=1e-5)
    assert [s.outcome for s in cut.outcomes] == [s.outcome for s in flat.outcomes]
    assert cut.source.section["x_axis"] == pytest.approx([1, 0, 0]) and cut.source.warnings == ()


def test_section_of_a_rotated_prism_and_its_frame(tmp_path):
    rot = trimesh.transformations.rotation_matrix(0.9, [1, 2, 0.5])
    mesh = prism(QUAD, height=3.0)
    mesh.apply_transform(rot)
    path = tmp_path / "tilted.stl"
    mesh.export(path)
    normal = rot[:3, :3] @ [0, 0, 1]
    point = rot[:3, :3] @ [1, 1, 1.5]
    text = "normal=" + ",".join(f"{x:.12f}" for x in normal) + ",point=" + ",".join(f"{x:.12f}" for x in point)
    cut = plan_part(file=path, section=text)
    base = analyze_polygon(QUAD)
    frame = cut.source.section
    assert np.cross(frame["x_axis"], frame["y_axis"]) == pytest.approx(frame["normal"])
    # The profile's vertices mapped back to the mesh and rotated back are the polygon's,
    # at the height of the cut; so the angles are the same.
    back = frame["origin"] + np.outer(cut.edges.vertices[:, 0], frame["x_axis"]) + np.outer(cut.edges.vertices[:, 1], frame["y_axis"])
    unrotated = back @ rot[:3, :3]
    assert unrotated[:, 2] == pytest.approx(1.5, abs=1e-5)
    assert sorted(map(tuple, np.round(unrotated[:, :2], 4))) == sorted(map(tuple, np.round(QUAD, 4)))
    assert sorted(cut.angles.right) == pytest.approx(sorted(base.angles.right), abs=1e-5)
    assert sorted(cut.angles.left) == pytest.approx(sorted(base.angles.left), abs=1e-5)
    # A centre of mass given in mesh coordinates is projected into the plane.
    c3 = rot[:3, :3] @ [1.2, 0.8, 0.3]
    given = plan_part(file=path, section=text, com=tuple(c3))
    assert given.com_source == "given"
    assert given.com == pytest.approx([c3 @ frame["x_axis"], c3 @ frame["y_axis"]])


def test_section_of_a_non_prism_warns_and_a_missed_plane_is_an_error(tmp_path):
    cone = trimesh.creation.cone(radius=1.0, height=2.0, sections=16)
    path = tmp_path / "cone.stl"
    cone.export(path)
    plan = plan_part(file=path, section="normal=0,0,1,point=0,0,1")
    assert any("not a prism" in w for w in plan.warnings)
    with pytest.raises(GeometryError, match="does not cut the mesh"):
        plan_part(file=path, section="normal=0,0,1,point=0,0,5")


def test_cli_plans_a_polygon_and_a_section(tmp_path, capsys):
    assert main(["plan", "--polygon", "0,0; 4,0; 3.2,1.5; 0.5,2.2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["planar"] is True and doc["orientable_faces"][0]["face"] == 0
    assert doc["orientable_faces"][0]["tilts_deg"][0] < 0  # a left tilt is negative
    assert main(["plan", "--polygon", "0,0;4,0;3.2,1.5;0.5,2.2", "--com", "1.8,0.9"]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    assert lines[3].startswith("Recommended: 1 tilt leaving the part on edge 0")
    assert lines[4].strip().startswith("step 1: tilt the table") and "to the left" in lines[4]
    assert "not within this feeder's limits" not in text
    path = tmp_path / "prism.stl"
    prism(QUAD).export(path)
    assert main(["plan", str(path), "--section", "normal=0,0,1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["section"]["normal"] == [0.0, 0.0, 1.0] and doc["source_kind"] == "section"


@pytest.mark.parametrize("argv, message", [
    (["plan", "--polygon", "0,0;1,1;1,0;0,1"], "--polygon: the polygon is not a simple polygon"),
    (["plan", "--polygon", "0,0;1,0;0,1", "--com", "2,2"], "lies outside the part's convex hull"),
    (["plan", "--polygon", "0,0;1,0"], "needs at least 3 vertices"),
    (["plan", "--polygon", "0,0;1,x;0,1"], "expected vertices 'x1,y1;x2,y2;...'"),
    (["plan", "--polygon", "0,0;1,0;0,1", "--com", "0.2,0.2,0.2"], "has 2 coordinates"),
])
def test_cli_bad_polygon_is_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_says_a_profile_s_strategy_is_beyond_the_feeder_in_its_own_words(capsys):
    """A profile's only strategy needs a left tilt of 56.31-66.80°: with a 50° table the
    answer says it cannot be performed, and its flag speaks of steps and tilts (a planar
    part never wobbles)."""
    assert main(["plan", "--polygon", "0,0;4,0;2,2;-1,2", "--com", "1.5,1", "--max-tilt", "50"]) == 0
    text = capsys.readouterr().out
    block = text.split("Recommended:")[1].split("\nFlags:")[0]
    assert "  not within this feeder's limits: the flags below say which step it cannot perform" in block
    flags = text.split("\nFlags:\n")[1].split("\n\n")[0]
    assert "tilt_too_steep: the recommended strategy (onto {1}): step 1 needs a tilt above 56.310°" in flags
    assert "wobble" not in flags
    from analyzer.feeder import Feeder
    assert Feeder(max_wobbles=1).strategy_problems([(10.0, 20.0), (30.0, 40.0)], 2, planar=True) == \
        [("too_many_wobbles", "it needs 2 tilts, more than the feeder's limit of 1")]
