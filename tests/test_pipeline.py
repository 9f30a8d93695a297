"""Catalog runs end to end: outputs, determinism across jobs and backends, caching,
isolation of timeouts and crashes, the lock, compare, the CLI.  SIGKILL at random
moments, the memory limit and every bad file in a catalog: tests/test_faults.py."""
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from joblib.parallel import get_active_backend

from analyzer.catalog import load_catalog, part_stem
from analyzer.cli import main
from analyzer.outdir import output_lock
from analyzer.pipeline import DYNAMIC_TIME_HINT, analyze_task, run_catalog
from analyzer.shapes import Coin, SplitCoin, box, convex_mesh, extrude, prism, random_polytope, wedge

MANIFEST = """
[defaults]
time_limit_s = 60
[feeder]
tilt_accuracy_deg = 0.5
max_tilt_deg = 75
max_wobbles = 3
[[part]]
id = "coin"
file = "coin.stl"
com = [0.0, 0.0, -0.05]
notes = "the paper's coin"
[[part]]
id = "split_coin"
file = "split_coin.stl"
com = [0.0, 0.0, -0.05]
"""


def make_catalog(root: Path) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    meshes = {
        "coin.stl": Coin().mesh(), "split_coin.stl": SplitCoin().mesh(), "boxes/brick.stl": box(2, 1, 0.5),
        "wedges/wedge.stl": wedge(2, 1, 0.7), "wedges/shallow.stl": wedge(3, 1, 0.4),
        "brackets/l_bracket.stl": extrude([(0, 0), (2, 0), (2, 0.4), (0.4, 0.4), (0.4, 1.5), (0, 1.5)], 1.0,
                                          kernel=(0.2, 0.2)),
    }
    for rel, m in meshes.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        m.export(root / rel, file_type="stl")
    (root / "catalog.toml").write_text(MANIFEST, encoding="utf-8")
    return root


@pytest.fixture
def catalog_dir(tmp_path):
    return make_catalog(tmp_path / "cat")


def part_files(out: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((out / "parts").glob("*.json"))}


def run(root, out, **kw):
    return run_catalog(load_catalog(root), out, log=io.StringIO(), progress=False, **kw)


def test_outputs_follow_the_contract(catalog_dir, tmp_path):
    out = tmp_path / "out"
    res = run(catalog_dir, out, jobs=1)
    ids = ["boxes/brick", "brackets/l_bracket", "coin", "split_coin", "wedges/shallow", "wedges/wedge"]
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert summary["part"].tolist() == ids
    for col in ("part", "status", "file", "n_faces", "n_stable", "n_orientable", "min_outcome_size", "shortest_len",
                "min_window_deg", "max_tilt_deg", "flags", "error", "sha256", "seconds", "json", "poses",
                "orientable_poses", "symmetry_order"):
        assert col in summary.columns
    parquet = pd.read_parquet(out / "summary.parquet")
    assert parquet["part"].tolist() == ids and list(parquet.columns) == list(summary.columns)
    coin = summary.set_index("part").loc["coin"]
    assert coin["status"] == "ok" and coin["n_faces"] == 26 and coin["n_orientable"] == 1
    assert coin["json"] == "parts/coin.json"
    brick = summary.set_index("part").loc["boxes/brick"]  # oriented up to its symmetry: not flagged
    assert brick["flags"] == "" and brick["n_orientable"] == 0 and brick["best_faces"] == "0;1"
    assert (brick["poses"], brick["orientable_poses"], brick["symmetry_order"]) == (3, 1, 4)
    shallow = summary.set_index("part").loc["wedges/shallow"]
    assert "window_too_narrow" in shallow["flags"].split(";")

    doc = json.loads((out / "parts" / "coin.json").read_text())
    assert doc["part"] == "coin" and doc["status"] == "ok" and doc["notes"] == "the paper's coin"
    assert doc["source"]["file"] == "coin.stl" and len(doc["source"]["sha256"]) == 64
    assert doc["com"] == [0.0, 0.0, -0.05] and doc["com_source"] == "given"
    assert sorted(p.name for p in (out / "parts").iterdir()) == sorted(f"{part_stem(i)}.json" for i in ids)

    manifest = json.loads((out / "run.json").read_text())
    assert manifest["counts"] == res.counts and sum(res.counts.values()) == 6
    assert manifest["params"]["model"] == "physical" and manifest["feeder"]["max_tilt_deg"] == 75
    assert [p["part"] for p in manifest["parts"]] == ids
    assert manifest["started"].endswith("Z") and manifest["finished"] >= manifest["started"]
    assert not list(out.rglob("*.tmp"))


def test_same_bytes_for_any_jobs_rerun_recomputes_nothing_and_change_recomputes_one(catalog_dir, tmp_path):
    r1 = run(catalog_dir, tmp_path / "j1", jobs=1)
    r2 = run(catalog_dir, tmp_path / "j2", jobs=2)
    assert r1.computed == r2.computed == 6
    assert part_files(tmp_path / "j1") == part_files(tmp_path / "j2")
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "j2" / "parts").iterdir()}

    again = run(catalog_dir, tmp_path / "j2", jobs=2)
    assert again.computed == 0 and again.cached == 6
    assert part_files(tmp_path / "j2") == part_files(tmp_path / "j1")
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "j2" / "parts").iterdir()} == before

    box(2, 1, 0.6).export(catalog_dir / "boxes" / "brick.stl", file_type="stl")
    changed = run(catalog_dir, tmp_path / "j2", jobs=2)
    assert changed.computed == 1
    new = part_files(tmp_path / "j2")
    old = part_files(tmp_path / "j1")
    assert new["boxes__brick.json"] != old["boxes__brick.json"]
    assert {k: v for k, v in new.items() if k != "boxes__brick.json"} == \
           {k: v for k, v in old.items() if k != "boxes__brick.json"}


def summary_without_timing(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "summary.csv", keep_default_na=False).drop(columns=["cached", "seconds"])


def test_an_unchanged_part_takes_its_row_from_the_index_and_anything_changed_is_rebuilt(catalog_dir, tmp_path):
    out = tmp_path / "out"
    cold = run(catalog_dir, out, jobs=1)
    clean, summary = part_files(out), summary_without_timing(out)
    # Unreadable cache entries do not matter while the index vouches for the part files...
    entries = sorted((out / ".cache").glob("?" * 64 + ".json"))
    assert len(entries) == 6
    saved = {p: p.read_bytes() for p in entries}
    for p in entries:
        p.write_text("not json")
    warm = run(catalog_dir, out, jobs=1)
    assert warm.computed == 0 and warm.cached == 6
    assert part_files(out) == clean
    pd.testing.assert_frame_equal(summary_without_timing(out), summary)
    assert [r["seconds"] for r in warm.rows] == [r["seconds"] for r in cold.rows]  # the analysis' own times
    for p, data in saved.items():
        p.write_bytes(data)

    # ...a part file edited by hand is rebuilt from its cached plan, not trusted,
    coin = out / "parts" / "coin.json"
    edited = coin.read_text().replace('"status": "ok"', '"status": "edited"')
    assert edited != clean["coin.json"].decode()
    coin.write_text(edited)
    again = run(catalog_dir, out, jobs=1)
    assert again.computed == 0 and part_files(out) == clean

    # ...and a new feeder setting re-plans every part (the planner prefers what the feeder can do).
    toml = catalog_dir / "catalog.toml"
    toml.write_text(toml.read_text().replace("tilt_accuracy_deg = 0.5", "tilt_accuracy_deg = 20"))
    strict = run(catalog_dir, out, jobs=1)
    assert strict.computed == 6 and strict.cached == 0
    fresh = tmp_path / "fresh"
    run(catalog_dir, fresh, jobs=1)
    assert part_files(out) == part_files(fresh) != clean
    pd.testing.assert_frame_equal(summary_without_timing(out), summary_without_timing(fresh))
    assert "window_too_narrow" in ";".join(r["flags"] for r in strict.rows)


BAD_FILES = {
    "bad/empty.stl": b"",
    "bad/truncated.stl": None,  # filled in below from a real binary STL
    "bad/garbage.stl": b"solid x\n facet normal what is this\n endfacet\nendsolid\n",
    "bad/not_a_mesh.obj": b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4,
    "bad/nan.stl": None,
    "bad/flat.stl": None,
}


def write_bad_files(root: Path) -> None:
    import trimesh
    good = box().export(file_type="stl")
    files = dict(BAD_FILES)
    files["bad/truncated.stl"] = good[: len(good) // 2]
    v = np.array(box().vertices)
    v[0, 0] = np.nan
    files["bad/nan.stl"] = trimesh.Trimesh(v, box().faces, process=False).export(file_type="stl")
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 3, 2]], process=False)
    files["bad/flat.stl"] = flat.export(file_type="stl")
    for rel, data in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(data)
    with open(root / "catalog.toml", "a", encoding="utf-8") as f:
        f.write('[[part]]\nid = "ghost"\nfile = "missing/ghost.stl"\n'
                '[[part]]\nid = "escape"\nfile = "../outside.stl"\n'
                '[[part]]\nid = "badcom"\nfile = "coin.stl"\ncom = [0, 0]\n')


def test_bad_inputs_are_error_rows_and_leave_the_others_byte_identical(catalog_dir, tmp_path):
    run(catalog_dir, tmp_path / "clean", jobs=2)
    clean = part_files(tmp_path / "clean")
    write_bad_files(catalog_dir)
    res = run(catalog_dir, tmp_path / "dirty", jobs=2)
    dirty = part_files(tmp_path / "dirty")
    assert {k: dirty[k] for k in clean} == clean
    rows = {r["part"]: r for r in res.rows}
    expect = {"bad/empty": "empty", "bad/truncated": "", "bad/garbage": "", "bad/not_a_mesh": "",
              "bad/nan": "NaN", "bad/flat": "", "ghost": "no such file", "escape": "outside the catalog folder",
              "badcom": "'com'"}
    for part, words in expect.items():
        r = rows[part]
        assert r["status"] == "error" and r["flags"] == "analysis_failed", part
        assert words in r["error"] and r["error"], part
        assert "internal error" not in r["error"], (part, r["error"])
        doc = json.loads((tmp_path / "dirty" / r["json"]).read_text())
        assert doc["status"] == "error" and doc["error"] == r["error"]
        assert doc["flags"][0]["code"] == "analysis_failed" and r["error"] in doc["flags"][0]["reason"]
    assert res.counts["error"] == len(expect)
    for rel in ("bad/truncated.stl", "bad/garbage.stl", "bad/empty.stl"):
        assert rows[rel[:-4]]["error"].startswith(rel)  # names the file as the catalog does


# -- isolation: timeouts and dying workers ------------------------------------------

def sleepy_analyze(task):
    if "shallow" in task["file"]:
        time.sleep(120)
    return analyze_task(task)


def crashing_analyze(task):
    if "shallow" in task["file"]:
        os._exit(3)
    if "brick" in task["file"]:
        os.kill(os.getpid(), signal.SIGSEGV)
    return analyze_task(task)


def test_a_part_past_the_time_limit_is_stopped_and_reported(catalog_dir, tmp_path):
    clean = tmp_path / "clean"
    run(catalog_dir, clean, jobs=1)
    cat = load_catalog(catalog_dir, time_limit_s=2)
    res = run_catalog(cat, tmp_path / "out", jobs=2, analyze=sleepy_analyze, log=io.StringIO(), progress=False)
    rows = {r["part"]: r for r in res.rows}
    assert rows["wedges/shallow"]["status"] == "error"
    assert "time limit of 2 s" in rows["wedges/shallow"]["error"]
    assert DYNAMIC_TIME_HINT not in rows["wedges/shallow"]["error"]  # (the physical model: nothing to suggest)
    others = {k: v for k, v in part_files(tmp_path / "out").items() if k != "wedges__shallow.json"}
    assert others == {k: v for k, v in part_files(clean).items() if k != "wedges__shallow.json"}
    # not cached: the next run tries again
    again = run_catalog(load_catalog(catalog_dir), tmp_path / "out", jobs=1, log=io.StringIO(), progress=False)
    assert again.computed == 1 and {r["part"]: r["status"] for r in again.rows}["wedges/shallow"] == "ok"


def test_a_dynamic_part_past_the_time_limit_is_told_what_takes_long(tmp_path):
    """The dynamic model's sweep takes minutes on hulls of many thin facets: its error row
    says so, and what to do."""
    root = tmp_path / "cat"
    (root / "wedges").mkdir(parents=True)
    wedge(3, 1, 0.4).export(root / "wedges" / "shallow.stl", file_type="stl")
    (root / "catalog.toml").write_text('[defaults]\nmodel = "dynamic"\n', encoding="utf-8")
    res = run_catalog(load_catalog(root, time_limit_s=1), tmp_path / "out", jobs=1, analyze=sleepy_analyze,
                      log=io.StringIO(), progress=False)
    error = res.rows[0]["error"]
    assert error == "stopped: still running after the per-part time limit of 1 s" + DYNAMIC_TIME_HINT
    assert "--timeout" in error and "physical model" in error


def test_a_dying_worker_fails_only_its_part(catalog_dir, tmp_path):
    clean = tmp_path / "clean"
    run(catalog_dir, clean, jobs=1)
    res = run(catalog_dir, tmp_path / "out", jobs=2, analyze=crashing_analyze)
    rows = {r["part"]: r for r in res.rows}
    assert "died (exit code 3)" in rows["wedges/shallow"]["error"]
    assert "died (killed by signal SIGSEGV)" in rows["boxes/brick"]["error"]
    assert res.counts["error"] == 2 and res.computed == 6
    crashed = {"wedges__shallow.json", "boxes__brick.json"}
    assert {k: v for k, v in part_files(tmp_path / "out").items() if k not in crashed} == \
           {k: v for k, v in part_files(clean).items() if k not in crashed}


def test_a_part_whose_results_cannot_be_made_fails_alone_and_is_not_cached(catalog_dir, tmp_path, monkeypatch):
    """The analysis' process also makes the part's texts and row (pipeline._finish); a bug
    there for one part is that part's error row, and the next run tries it again."""
    import analyzer.pipeline as pipeline

    clean = tmp_path / "clean"
    run(catalog_dir, clean, jobs=1)
    real = pipeline.finished_part

    def broken_for_the_coin(spec, sha256, outcome, cached):
        if spec.id == "coin" and outcome["status"] == "ok":
            raise KeyError("flags")
        return real(spec, sha256, outcome, cached)

    monkeypatch.setattr(pipeline, "finished_part", broken_for_the_coin)
    out = tmp_path / "out"
    res = run(catalog_dir, out, jobs=1)  # one job: the forked children see the patch
    rows = {r["part"]: r for r in res.rows}
    assert rows["coin"]["status"] == "error" and rows["coin"]["error"] == "internal error: KeyError: 'flags'"
    assert res.counts["error"] == 1
    assert {k: v for k, v in part_files(out).items() if k != "coin.json"} == \
           {k: v for k, v in part_files(clean).items() if k != "coin.json"}
    monkeypatch.setattr(pipeline, "finished_part", real)
    again = run(catalog_dir, out, jobs=1)
    assert again.computed == 1 and again.counts["error"] == 0 and part_files(out) == part_files(clean)


# -- the lock -------------------------------------------------------------------------

def test_a_second_run_on_the_same_folder_is_refused(catalog_dir, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with output_lock(out):
        rc = main(["run", str(catalog_dir), "--out", str(out), "--no-report", "--jobs", "1"])
    err = capsys.readouterr().err
    assert rc == 2 and "in use by another analyzer run" in err and f"pid {os.getpid()}" in err
    assert err.count("\n") == 1
    assert not (out / "summary.csv").exists()
    assert main(["run", str(catalog_dir), "--out", str(out), "--no-report", "--jobs", "1"]) == 0


# -- a bigger catalog (tests/test_faults.py kills runs over it) -------------------------

def big_catalog(root: Path, n: int = 40) -> Path:
    rng = np.random.default_rng(11)
    root.mkdir(parents=True)
    for i in range(n):
        convex_mesh(random_polytope(rng, 10 + i % 7)).export(root / f"p{i:02d}.stl", file_type="stl")
    return root


# -- dask -----------------------------------------------------------------------------

def test_dask_local_cluster_gives_the_same_bytes(catalog_dir, tmp_path):
    distributed = pytest.importorskip("distributed")
    run(catalog_dir, tmp_path / "local", jobs=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        # The reports render on this machine (the cluster's workers may not see the folder).
        backend_of_report = lambda out: type(get_active_backend()[0]).__name__  # noqa: E731
        res = run(catalog_dir, tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address,
                  report=backend_of_report)
    assert res.computed == 6 and res.manifest["backend"] == "dask"
    assert res.report_error is None and res.report != "DaskDistributedBackend"
    assert part_files(tmp_path / "dask") == part_files(tmp_path / "local")
    local = pd.read_csv(tmp_path / "local" / "summary.csv").drop(columns="seconds")
    dask = pd.read_csv(tmp_path / "dask" / "summary.csv").drop(columns="seconds")
    pd.testing.assert_frame_equal(local, dask)


# -- compare and the command line -----------------------------------------------------

def test_compare_lists_what_changed(catalog_dir, tmp_path):
    first = tmp_path / "first"
    run(catalog_dir, first, jobs=2)
    (catalog_dir / "wedges" / "wedge.stl").unlink()
    box(1, 1.3, 1.7).export(catalog_dir / "boxes" / "odd.stl", file_type="stl")
    # The coin loses its COM override (symmetric now: its two caps one pose) and its face 1 is
    # marked (the caps differ after all, and a tilting table cannot tell them apart).
    toml = (catalog_dir / "catalog.toml").read_text().replace('com = [0.0, 0.0, -0.05]\nnotes',
                                                               'marked_faces = [[1]]\nnotes', 1)
    (catalog_dir / "catalog.toml").write_text(toml)
    res = run(catalog_dir, tmp_path / "second", jobs=2, compare_with=first)
    assert res.computed == 2 and res.cached == 4  # the coin and the new box; the rest from first's cache
    c = res.comparison
    assert c["added"] == ["boxes/odd"] and c["removed"] == ["wedges/wedge"]
    assert {"part": "coin", "codes": ["no_single_face", "no_single_pose"]} in c["newly_flagged"]
    changed = {i["part"]: i["changes"] for i in c["strategies_changed"]}
    assert list(changed) == ["coin"]
    assert [line.split(":")[0] for line in changed["coin"]] == ["face 0", "pose 0"]
    assert all("no longer orientable" in line for line in changed["coin"])
    assert json.loads((tmp_path / "second" / "compare.json").read_text()) == c


def test_cli_run_summary_fail_on_and_log_lines(catalog_dir, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["run", str(catalog_dir), "--out", str(out), "--no-report", "--jobs", "2"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "6 parts: " in captured.out and "flagged" in captured.out and "wedges/shallow" in captured.out
    assert "boxes/brick" not in captured.out  # oriented up to its symmetry
    assert len(captured.out.splitlines()) <= 24
    assert "[1/6]" in captured.err and "[6/6]" in captured.err  # plain lines: not a terminal
    assert main(args + ["--fail-on", "flagged"]) == 1
    assert main(args + ["--fail-on", "error"]) == 0
    (catalog_dir / "broken.stl").write_bytes(b"")
    assert main(args + ["--fail-on", "error"]) == 1
    assert "broken" in capsys.readouterr().out


def test_cli_run_without_arguments_runs_the_demo_folder(tmp_path, monkeypatch, capsys):
    make_catalog(tmp_path / "catalogs" / "demo")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--no-report", "--jobs", "1"]) == 0
    assert (tmp_path / "reports" / "demo" / "summary.csv").is_file()
    monkeypatch.chdir(tmp_path / "catalogs")
    assert main(["run", "--no-report"]) == 2
    assert "catalogs/demo does not exist" in capsys.readouterr().err


def test_cli_manifest_error_stops_before_any_work(catalog_dir, tmp_path, capsys):
    (catalog_dir / "catalog.toml").write_text("[defaults]\nmodle = 'paper'\n")
    out = tmp_path / "out"
    assert main(["run", str(catalog_dir), "--out", str(out), "--no-report"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "modle" in err
    assert not out.exists()


def test_a_part_outliving_a_killed_run_ends_and_does_not_keep_the_folder_locked(catalog_dir, tmp_path):
    """The forked child of a SIGKILLed run does not hold the lock, and ends with its parent
    (Linux: PR_SET_PDEATHSIG; elsewhere ORPHAN_GRACE_S after its time limit)."""
    out = tmp_path / "out"
    code = ("import sys, time\n"
            "from analyzer.catalog import load_catalog\n"
            "from analyzer.pipeline import analyze_task, run_catalog\n"
            "def slow(task):\n"
            "    open(sys.argv[3], 'w').write(str(os.getpid()))\n"
            "    time.sleep(60)\n"
            "run_catalog(load_catalog(sys.argv[1]), sys.argv[2], jobs=1, analyze=slow)\n")
    pidfile = tmp_path / "child.pid"
    proc = subprocess.Popen([sys.executable, "-c", "import os\n" + code, str(catalog_dir), str(out), str(pidfile)],
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (pidfile.exists() and pidfile.read_text()):
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    orphan = int(pidfile.read_text())
    try:
        with output_lock(out):  # refused (RunLocked) if the orphan held the lock
            pass
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and process_running(orphan):
            time.sleep(0.01)
        assert not process_running(orphan)
    finally:
        if process_running(orphan):
            os.kill(orphan, signal.SIGKILL)


def process_running(pid: int) -> bool:
    """Alive and not a zombie (an ended process its new parent has not reaped yet)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def test_hostile_file_names_stay_inside_the_results_folder(tmp_path):
    root = tmp_path / "cat"
    names = ["<b>bold<\\b>.stl", "$(touch pwned); ls.stl", "Déjà vu.stl", "名前.stl"]
    for n in names:
        (root / "sub").mkdir(parents=True, exist_ok=True)
        (root / "sub" / n).write_bytes(box(1, 2, 3).export(file_type="stl"))
    out = tmp_path / "out"
    res = run(root, out, jobs=1)
    assert res.counts["error"] == 0 and len(res.rows) == len(names)
    files = sorted(p.name for p in (out / "parts").iterdir())
    assert len(files) == len(names) and all(p.parent == out / "parts" for p in (out / "parts").iterdir())
    docs = [json.loads((out / r["json"]).read_text()) for r in res.rows]
    assert sorted(d["part"] for d in docs) == sorted(f"sub/{n[:-4]}" for n in names)
    assert not (tmp_path / "pwned").exists() and not Path("pwned").exists()


def test_cli_run_writes_the_reports(tmp_path, capsys):
    pytest.importorskip("analyzer.report")
    root = tmp_path / "cat"
    root.mkdir()
    box(2, 1, 0.5).export(root / "brick.stl", file_type="stl")
    wedge(2, 1, 0.7).export(root / "wedge.stl", file_type="stl")
    out = tmp_path / "out"
    assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--pdf", "none"]) == 0
    assert f"report: {out / 'index.html'}" in capsys.readouterr().out
    assert (out / "index.html").is_file() and (out / "parts" / "brick.html").is_file()
    assert main(["report", str(out), "--jobs", "1", "--pdf", "none"]) == 0


def test_compare_does_not_count_a_simulation_flag_of_a_part_replayed_in_one_run_only(tmp_path):
    """A run without --simulate cannot raise or clear fails_in_simulation: the part is listed
    as simulated in one run only, not as unflagged (or newly flagged); its other flags and
    parts replayed in both runs compare as ever."""
    import csv
    from analyzer.compare import compare_runs, comparison_lines

    def folder(name, rows):
        out = tmp_path / name
        out.mkdir()
        with open(out / "summary.csv", "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=["part", "status", "flags", "json", "sim_success"])
            w.writeheader()
            w.writerows({"status": "ok", "json": "parts/none.json", **r} for r in rows)
        return out
    before = folder("before", [{"part": "a", "flags": "fails_in_simulation;fragile_com", "sim_success": "0.2"},
                               {"part": "b", "flags": "fails_in_simulation", "sim_success": "0.0"},
                               {"part": "c", "flags": "fragile_com", "sim_success": ""}])
    after = folder("after", [{"part": "a", "flags": "", "sim_success": ""},
                             {"part": "b", "flags": "", "sim_success": "1.0"},
                             {"part": "c", "flags": "fails_in_simulation", "sim_success": "0.5"}])
    c = compare_runs(before, after)
    assert c["not_compared"] == [{"part": "a", "codes": ["fails_in_simulation"]},
                                 {"part": "c", "codes": ["fails_in_simulation"]}]
    assert c["unflagged"] == [{"part": "a", "codes": ["fragile_com"]}, {"part": "b", "codes": ["fails_in_simulation"]},
                              {"part": "c", "codes": ["fragile_com"]}]
    assert c["newly_flagged"] == []
    assert "  simulated in one run only (2): a [fails_in_simulation], c [fails_in_simulation]" in comparison_lines(c)
    assert c["settings_changed"] == []  # (no run.json on either side: nothing to tell)


def test_compare_names_the_settings_that_changed(catalog_dir, tmp_path):
    """A catalog planned again with another model or feeder changes many parts at once: the
    comparison says which settings changed (run.json), in compare.json and the run's lines."""
    from analyzer.compare import comparison_lines
    first = tmp_path / "first"
    run(catalog_dir, first, jobs=1)
    toml = (catalog_dir / "catalog.toml").read_text()
    assert "max_tilt_deg = 75\n" in toml
    (catalog_dir / "catalog.toml").write_text(toml.replace("max_tilt_deg = 75\n", "max_tilt_deg = 70\n", 1))
    c = run(catalog_dir, tmp_path / "second", jobs=1, compare_with=first).comparison
    assert c["settings_changed"] == [{"setting": "feeder.max_tilt_deg", "before": 75.0, "after": 70.0}]
    assert comparison_lines(c)[0] == "  settings changed (1): feeder.max_tilt_deg 75.0->70.0"
    same = run(catalog_dir, tmp_path / "third", jobs=1, compare_with=tmp_path / "second").comparison
    assert same["settings_changed"] == []
    older = json.loads((first / "run.json").read_text(encoding="utf-8"))
    (first / "run.json").write_text(json.dumps({**older, "analyzer_version": "0.1.0"}), encoding="utf-8")
    from analyzer import __version__
    from analyzer.compare import compare_runs
    assert compare_runs(first, tmp_path / "second")["settings_changed"][0] == \
        {"setting": "analyzer_version", "before": "0.1.0", "after": __version__}
