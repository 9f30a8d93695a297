"""Catalog folders and catalog.toml: discovery, ids, stems, validation; and the flags."""
import hashlib
import math
import os
import re

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from analyzer import PlanParams, analyze_part
from analyzer.catalog import DEFAULT_MEMORY_LIMIT_MB, DEFAULT_TIME_LIMIT_S, CatalogError, load_catalog, part_stem
from analyzer.feeder import Feeder
from analyzer.flags import CODES
from analyzer.poses import PoseDeclaration
from analyzer.serialize import plan_to_dict
from analyzer.shapes import Coin, box


def write(path, mesh=None, text=None):
    path.parent.mkdir(parents=True, exist_ok=True)
    if text is not None:
        path.write_text(text, encoding="utf-8")
    else:
        (mesh if mesh is not None else box()).export(path, file_type="stl")
    return path


def manifest(root, text):
    write(root / "catalog.toml", text=text)


def parts(cat):
    return {p.id: p for p in cat.parts}


# -- discovery and ids --------------------------------------------------------------

def test_discovery_is_recursive_and_ids_are_relative_paths(tmp_path):
    write(tmp_path / "a.stl")
    write(tmp_path / "sub" / "b.STL")
    write(tmp_path / "sub" / "deeper" / "c.stl")
    write(tmp_path / ".hidden" / "x.stl")
    write(tmp_path / ".y.stl")
    write(tmp_path / "readme.txt", text="not a mesh")
    cat = load_catalog(tmp_path)
    assert [p.id for p in cat.parts] == ["a", "sub/b", "sub/deeper/c"]
    assert [p.file for p in cat.parts] == ["a.stl", "sub/b.STL", "sub/deeper/c.stl"]
    assert all(p.error is None for p in cat.parts)
    assert cat.manifest is None


def test_files_differing_only_in_suffix_keep_it_in_their_ids(tmp_path):
    write(tmp_path / "part.stl")
    write(tmp_path / "part.obj", text=trimesh.exchange.obj.export_obj(box()))
    assert [p.id for p in load_catalog(tmp_path).parts] == ["part.obj", "part.stl"]


def test_part_stem_is_readable_for_plain_ids():
    assert part_stem("brackets/l_bracket") == "brackets__l_bracket"
    assert part_stem("coin") == "coin"


HOSTILE = ["../../etc/passwd", "a/../b", "<script>alert(1)</script>", "$(rm -rf ~)", "x; ls", "Bracket", "bracket",
           "a__b", "a/b", "a_/b", "a/_b", ".hidden", "déjà vu", "名前", "con", "a" * 300, "a" * 301, "a/", "a b",
           "a\nb", "..", "."]


def test_part_stems_are_safe_and_distinct():
    stems = [part_stem(i) for i in HOSTILE]
    assert len(set(stems)) == len(HOSTILE)
    for s in stems:
        assert re.fullmatch(r"[a-z0-9][a-z0-9._~-]*", s), s
        assert len(s) <= 100  # one file name: no separator, never "." or ".."


def old_hashed_stem(part_id: str) -> str:
    """The stem the analyzer gave a non-readable id before issue 11.9 (prefix, '-', 10 hex
    digits): a file named like it took that id's result file."""
    readable = re.sub(r"[^a-z0-9._-]+", "_", part_id.replace("/", "__").lower()).strip("._-")[:60]
    return f"{readable}-{hashlib.sha256(part_id.encode('utf-8')).hexdigest()[:10]}"


@settings(max_examples=200, derandomize=True)
@given(st.text(alphabet=st.sampled_from("aAbB/._-~ é"), min_size=1, max_size=12))
def test_no_crafted_id_takes_another_parts_stem(part_id):
    """Ids named after another id's stem, in either scheme, still get stems of their own."""
    for crafted in {old_hashed_stem(part_id), part_stem(part_id), part_stem(part_id).replace("__", "/")}:
        if crafted != part_id:
            assert part_stem(crafted) != part_stem(part_id), (part_id, crafted)


# -- manifest -------------------------------------------------------------------------

def test_manifest_defaults_and_entries(tmp_path):
    write(tmp_path / "coin.stl", Coin().mesh())
    write(tmp_path / "other" / "brick.stl", box(2, 1, 0.5))
    manifest(tmp_path, """
[defaults]
model = "paper"
coplanar_tol_deg = 0.5
merge_tol = 1e-5
angle_tol_deg = 0.01
units = "mm"
time_limit_s = 12
memory_limit_mb = 512

[feeder]
tilt_accuracy_deg = 2
max_tilt_deg = 60.5
max_wobbles = 4

[[part]]
id = "coin"
file = "coin.stl"
com = [0, 0, -0.05]
target = { faces = [3, 0, 3] }
initial = [2, 1]
notes = "a note"

[[part]]
id = "coin_up"
file = "./coin.stl"
target = { normal = [0, 0, 1] }
""")
    cat = load_catalog(tmp_path)
    assert cat.params.model == "paper" and cat.params.coplanar_tol_deg == 0.5
    assert cat.params.merge_tol == 1e-5 and cat.params.angle_tol_deg == 0.01
    assert cat.feeder == Feeder(tilt_accuracy_deg=2.0, max_tilt_deg=60.5, max_wobbles=4)
    assert cat.units == "mm" and cat.time_limit_s == 12 and cat.memory_limit_mb == 512
    p = parts(cat)
    assert sorted(p) == ["coin", "coin_up", "other/brick"]  # coin.stl is not found a second time
    assert p["coin"].com == (0.0, 0.0, -0.05) and p["coin"].target == {"faces": [0, 3]}
    assert p["coin"].initial == (1, 2) and p["coin"].notes == "a note"
    assert p["coin_up"].file == "coin.stl" and p["coin_up"].target == {"normal": [0.0, 0.0, 1.0], "tol_deg": 5.0}
    assert all(s.error is None for s in cat.parts)
    assert load_catalog(tmp_path, time_limit_s=3).time_limit_s == 3
    assert load_catalog(tmp_path, memory_limit_mb=64).memory_limit_mb == 64
    (tmp_path / "catalog.toml").unlink()
    assert load_catalog(tmp_path).memory_limit_mb == DEFAULT_MEMORY_LIMIT_MB
    assert load_catalog(tmp_path).time_limit_s == DEFAULT_TIME_LIMIT_S


@pytest.mark.parametrize("text, key", [
    ("colour = 'red'", "colour"),
    ("[defaults]\nmodle = 'paper'", "modle"),
    ("[feeder]\nmax_tilt = 60", "unknown key 'max_tilt'; did you mean 'max_tilt_deg'?"),
    ("[defaults]\nmodel = 3", "model"),
    ("[defaults]\nmodel = 'sideways'", "sideways"),
    ("[defaults]\nbudget = true", "budget"),
    ("[defaults]\nbudget = 1.5", "budget"),
    ("[defaults]\ncoplanar_tol_deg = '1'", "coplanar_tol_deg"),
    ("[defaults]\nangle_tol_deg = -1", "angle_tol_deg"),
    ("[defaults]\ntime_limit_s = 0", "time_limit_s"),
    ("[defaults]\nmemory_limit_mb = -5", "memory_limit_mb"),
    ("[defaults]\nmemory_limit_mb = 'lots'", "memory_limit_mb"),
    ("[defaults]\nmemory_limit_mb = inf", "memory_limit_mb"),
    ("[defaults]\nunits = 1", "units"),
    ("[feeder]\nmax_wobbles = 1.5", "max_wobbles"),
    ("[feeder]\ntilt_accuracy_deg = 'fine'", "tilt_accuracy_deg"),
    ("[feeder]\nmax_tilt_deg = 120", "max_tilt_deg"),
    ("defaults = 3", "defaults"),
    ("part = 3", "part"),
    ("[[part]]\nnotes = 'no file'", "file"),
    ("[[part]]\nid = 7\nfile = 'a.stl'", "id"),
])
def test_manifest_errors_stop_the_run_naming_the_key(tmp_path, text, key):
    write(tmp_path / "a.stl")
    manifest(tmp_path, text)
    with pytest.raises(CatalogError) as err:
        load_catalog(tmp_path)
    msg = str(err.value)
    assert key in msg and "catalog.toml" in msg and "\n" not in msg


def test_invalid_toml_is_one_line(tmp_path):
    manifest(tmp_path, "[defaults\nmodel = ")
    with pytest.raises(CatalogError) as err:
        load_catalog(tmp_path)
    assert "not valid TOML" in str(err.value) and "\n" not in str(err.value)


def test_missing_catalog_folder(tmp_path):
    with pytest.raises(CatalogError, match="no such catalog folder"):
        load_catalog(tmp_path / "nope")


@pytest.mark.parametrize("entry, words", [
    ("com = [0, 0]", "'com' must be a list of 3"),
    ("com = 'middle'", "'com' must be a list of 3"),
    ("com = [0, 0, nan]", "'com' must be a list of 3"),
    ("colour = 'red'", "unknown key 'colour' (allowed: com,"),  # (nothing like it: no guess)
    ("comm = [0, 0, 0]", "unknown key 'comm'; did you mean 'com'? (allowed: com,"),
    ("notes = 3", "'notes' must be a string"),
    ("initial = []", "'initial'"),
    ("initial = [-1]", "'initial'"),
    ("target = 'top'", "'target' must be a table"),
    ("target = { faces = [1], normal = [0, 0, 1] }", "exactly one of"),
    ("target = { normal = [0, 0, 0] }", "zero vector"),
    ("target = { normal = [0, 0, 1], tol_deg = 0 }", "tol_deg"),
    ("target = { face = [1] }", "target: unknown key 'face'; did you mean 'faces'?"),
])
def test_bad_part_entry_is_that_parts_error(tmp_path, entry, words):
    write(tmp_path / "a.stl")
    write(tmp_path / "b.stl")
    manifest(tmp_path, f"[[part]]\nid = 'a'\nfile = 'a.stl'\n{entry}\n")
    p = parts(load_catalog(tmp_path))
    assert words in p["a"].error and "(a)" in p["a"].error
    assert p["b"].error is None


def test_paths_leaving_the_catalog_are_errors(tmp_path):
    root = tmp_path / "cat"
    write(root / "ok.stl")
    write(tmp_path / "outside.stl")
    os.symlink(tmp_path / "outside.stl", root / "link.stl")
    os.symlink(tmp_path, root / "linkdir")
    manifest(root, """
[[part]]
id = "up"
file = "../outside.stl"
[[part]]
id = "sneaky"
file = "sub/../../outside.stl"
[[part]]
id = "absolute"
file = "%s"
[[part]]
id = "via_dir_link"
file = "linkdir/outside.stl"
[[part]]
id = "nofile"
""" % (tmp_path / "outside.stl"))
    p = parts(load_catalog(root))
    assert "outside the catalog folder" in p["up"].error
    assert "outside the catalog folder" in p["sneaky"].error
    assert "absolute path" in p["absolute"].error
    assert "symbolic link out of the catalog folder" in p["via_dir_link"].error
    assert "symbolic link out of the catalog folder" in p["link"].error  # found by discovery
    assert "'file'" in p["nofile"].error
    assert p["ok"].error is None
    assert "linkdir/outside" not in p  # links to folders are not followed


def test_duplicate_ids_become_one_error_row(tmp_path):
    write(tmp_path / "a.stl")
    write(tmp_path / "b.stl")
    write(tmp_path / "c.stl")
    manifest(tmp_path, "[[part]]\nid = 'x'\nfile = 'a.stl'\n[[part]]\nid = 'x'\nfile = 'b.stl'\n"
                       "[[part]]\nid = 'c'\nfile = 'a.stl'\n")
    p = parts(load_catalog(tmp_path))
    assert sorted(p) == ["c", "x"]
    assert "duplicate part id 'x'" in p["x"].error and "'a.stl'" in p["x"].error and "'b.stl'" in p["x"].error
    # the entry 'c' claims the id discovery would give c.stl: both are named
    assert "duplicate part id 'c'" in p["c"].error and "'c.stl'" in p["c"].error


# -- flags ----------------------------------------------------------------------------

def coin_doc(target=None, feeder=None):
    """The coin's document, its centre of mass taken as exact (no COM tolerance: the
    feeder flags alone, tilts in the middle of their windows)."""
    c = Coin()
    return plan_to_dict(analyze_part(c.mesh(), com=c.com, target=target, feeder=feeder,
                                     params=PlanParams(com_tolerance=0)))


def codes(feeder, target=None):
    """The coin's flag codes when planned for ``feeder``."""
    return [f["code"] for f in coin_doc(target, feeder)["flags"]]


def test_coin_feeder_limits_follow_its_closed_form_window():
    """The coin's top face is forced by one wobble performed by tilts between
    90° - alpha and 90° - beta (paper, section 8)."""
    a = Coin().angles
    lo, hi = 90 - math.degrees(a["alpha"]), 90 - math.degrees(a["beta"])
    assert codes(Feeder(tilt_accuracy_deg=0.1, max_tilt_deg=lo + 0.5, max_wobbles=1)) == []
    assert codes(Feeder(tilt_accuracy_deg=0.1, max_tilt_deg=lo - 0.5)) == ["tilt_too_steep"]
    assert codes(Feeder(tilt_accuracy_deg=hi - lo + 0.1, max_tilt_deg=90)) == ["window_too_narrow"]
    assert codes(Feeder(tilt_accuracy_deg=hi - lo - 0.1, max_tilt_deg=90)) == []
    # The part of the window below the maximum tilt is what the table can use.
    assert codes(Feeder(tilt_accuracy_deg=0.6, max_tilt_deg=lo + 0.5)) == ["window_too_narrow"]
    assert codes(Feeder(tilt_accuracy_deg=0.1, max_tilt_deg=90, max_wobbles=0)) == ["too_many_wobbles"]
    doc = coin_doc(feeder=Feeder(max_tilt_deg=lo - 0.5))
    reason = doc["flags"][0]["reason"]
    assert f"{lo:.3f}" in reason and "{0}" in reason
    assert doc["recommended"]["feasible"] is False and doc["orientable_faces"][0]["feasible"] is False


def test_coin_side_target_is_unreachable():
    flags = coin_doc("normal=1,0,0", Feeder(max_tilt_deg=90))["flags"]
    assert [f["code"] for f in flags] == ["target_unreachable"]
    none = coin_doc("normal=1,1,1", Feeder(max_tilt_deg=90))["flags"]  # no resting face that way
    assert "no resting face matches" in none[0]["reason"]
    # The nearest resting faces to (1, 1, 1) are the side facets whose normals lie at 37.5° and
    # 52.5° about z (facet k at 7.5° + 15° k).
    t = math.radians(37.5)
    closed = math.degrees(math.acos((math.cos(t) + math.sin(t)) / math.sqrt(3)))
    assert f"° from it)" in none[0]["reason"] and f", {closed:.2f}° from it)" in none[0]["reason"]


def test_symmetric_brick_is_oriented_up_to_symmetry_and_open_mesh_estimated_com():
    # No single face can be forced, but the brick's two largest faces are one pose: a notice,
    # not a flag; with its symmetry declared away it is flagged at both levels.
    doc = plan_to_dict(analyze_part(box(2, 1, 0.5)))
    assert doc["flags"] == [] and [n["code"] for n in doc["notices"]] == ["no_single_face"]
    distinct = plan_to_dict(analyze_part(box(2, 1, 0.5), declared_poses=PoseDeclaration(distinct=True)))
    assert [f["code"] for f in distinct["flags"]] == ["no_single_face", "no_single_pose"]
    assert "2 poses {0, 1}" in distinct["flags"][1]["reason"] and distinct["notices"] == []
    m = box(2, 1, 0.5)
    open_mesh = trimesh.Trimesh(m.vertices, m.faces[m.face_normals[:, 2] < 0.5], process=False)
    got = plan_to_dict(analyze_part(open_mesh))["flags"]
    assert [f["code"] for f in got] == ["com_estimated"]
    assert "not watertight" in got[0]["reason"]


def test_flag_codes_are_known():
    for feeder in (Feeder(), Feeder(0.1, 10, 0), Feeder(50, 90, 5)):
        assert set(codes(feeder)) <= set(CODES)


def test_feeder_rejects_nonsense():
    for bad in ({"tilt_accuracy_deg": -1}, {"max_tilt_deg": 0}, {"max_tilt_deg": 91}, {"max_wobbles": -1},
                {"tilt_accuracy_deg": float("nan")}):
        with pytest.raises(ValueError):
            Feeder(**bad)
    assert np.isfinite(Feeder().max_tilt_deg)
