"""Issue 6 at the level of a catalog run: bad files among good ones, the memory limit,
SIGKILL at random moments, two runs on one folder.  Each test compares against a clean
run of the same parts, so "the others are unaffected" means byte-identical files."""
import io
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import badfiles as bf
from analyzer.catalog import MESH_SUFFIXES, load_catalog, part_stem
from analyzer.cli import main
from analyzer.meshio import LIMIT_ENV
from analyzer import pipeline
from analyzer.pipeline import analyze_task, run_catalog
from test_bad_inputs import HOSTILE_NAMES, REFUSED
from test_pipeline import big_catalog, make_catalog, part_files

ANALYZER = [sys.executable, "-m", "analyzer.cli"]


def run(root, out, **kw):
    limits = {k: kw.pop(k) for k in ("time_limit_s", "memory_limit_mb") if k in kw}
    return run_catalog(load_catalog(root, **limits), out, log=io.StringIO(), progress=False, **kw)


def wait_for(condition, what: str, timeout: float = 120.0) -> None:
    """Poll ``condition`` until it holds (an event, not a timing assumption)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.005)


def assert_nothing_torn(out: Path) -> None:
    """Every finished file of a results folder reads back whole (temporary files aside)."""
    for p in out.rglob("*.json"):
        json.loads(p.read_text(encoding="utf-8"))
    if (out / "summary.csv").exists():
        assert not pd.read_csv(out / "summary.csv", keep_default_na=False).empty
    if (out / "summary.parquet").exists():
        assert not pd.read_parquet(out / "summary.parquet").empty
    if (out / "run.json").exists():
        manifest = json.loads((out / "run.json").read_text())
        assert len(manifest["parts"]) == sum(manifest["counts"].values())


# -- bad files inside a catalog --------------------------------------------------------

#: Files planned with a stated repair or estimate: (name, generator, words of the row's
#: warning or None for none).
WARNED = [
    ("thin_needle", lambda d: bf.needle(d, 1e-4), None),
    ("duplicated", bf.duplicated_and_degenerate, "dropped 3 duplicated triangles"),
    ("inverted", lambda d: bf.inverted(d, bf.l_bracket_triangles()), "wound inwards"),
    ("partly_inverted", lambda d: bf.inverted(d, bf.l_bracket_triangles(), [0, 7, 13]),
     "re-oriented 3 of 20 triangles"),
    ("open", bf.open_mesh, "not watertight"),
]
#: Files refused, beyond those of test_bad_inputs.REFUSED: (name, generator, reason).
MORE_REFUSED = [
    ("degenerate_needle", lambda d: bf.needle(d, 1e-8), "flat part"),
    ("huge_header", lambda d: bf.huge_header_stl(d, 20_000), "20000 triangles exceed the limit of 10000"),
    ("zip_bomb", lambda d: bf.zip_bomb(d, 20_000_000), "unpacks to 20000000 bytes"),
]


def add_bad_parts(root: Path, outside: Path) -> dict:
    """Every bad file of tests/badfiles.py (each in its own folder bad/<name>/), hostile
    names and escaping paths, added to the catalog at ``root``; returns {part id: (status,
    file the error must start with or None, words its error or warning must contain)}."""
    expect, entries = {}, []
    for name, gen, reason in [(g.__name__, g, r) for g, _, r in REFUSED] + MORE_REFUSED + WARNED:
        folder = root / "bad" / name
        folder.mkdir(parents=True)
        path = gen(folder)
        for other in set(folder.iterdir()) - {path}:  # a generator's intermediate file
            other.unlink()
        rel = path.relative_to(root).as_posix()
        if path.suffix.lower() not in MESH_SUFFIXES:  # not discovered: named by the manifest
            entries.append(f'[[part]]\nfile = "{rel}"\n')
        refused = (name, gen, reason) not in WARNED
        expect[rel.rsplit(".", 1)[0]] = ("error", rel, reason) if refused else ("ok", None, reason)

    hostile = root / "hostile"
    hostile.mkdir()
    for name in HOSTILE_NAMES:
        bf.write_binary_stl(hostile / name, bf.box_triangles())
        expect["hostile/" + name[:-4]] = ("ok", None, None)
    bf.write_binary_stl(hostile / "named.stl", bf.box_triangles())
    entries.append('[[part]]\nid = "../../escaped <b>$(touch PWNED)</b>"\nfile = "hostile/named.stl"\n')
    expect["../../escaped <b>$(touch PWNED)</b>"] = ("ok", None, None)

    bf.write_binary_stl(outside, bf.box_triangles())
    os.symlink(outside, root / "link_out.stl")
    (root / "dir_link").symlink_to(outside.parent, target_is_directory=True)
    entries += [f'[[part]]\nid = "up"\nfile = "../{outside.name}"\n',
                f'[[part]]\nid = "sneaky"\nfile = "bad/../../{outside.name}"\n',
                f'[[part]]\nid = "absolute"\nfile = "{outside}"\n',
                f'[[part]]\nid = "via_dir_link"\nfile = "dir_link/{outside.name}"\n']
    expect.update(up=("error", None, "outside the catalog folder"), sneaky=("error", None, "outside the catalog folder"),
                  absolute=("error", None, "absolute path"),
                  via_dir_link=("error", None, "symbolic link out of the catalog folder"),
                  link_out=("error", None, "symbolic link out of the catalog folder"))
    with open(root / "catalog.toml", "a", encoding="utf-8") as f:
        f.write("\n" + "".join(entries))
    return expect


def test_bad_files_leave_every_other_part_byte_identical(tmp_path, monkeypatch):
    # A lower triangle limit lets the zip bomb and the huge header be refused by their size.
    monkeypatch.setenv(LIMIT_ENV, "10000")
    root = make_catalog(tmp_path / "cat")
    clean = run(root, tmp_path / "clean", jobs=1)  # jobs=1: the analyses fork from here, with the limit
    assert clean.counts["error"] == 0
    expect = add_bad_parts(root, tmp_path / "outside.stl")
    before = set(tmp_path.iterdir())
    res = run(root, tmp_path / "dirty", jobs=1)

    dirty = part_files(tmp_path / "dirty")
    assert {name: dirty[name] for name in part_files(tmp_path / "clean")} == part_files(tmp_path / "clean")
    rows = {r["part"]: r for r in res.rows}
    assert set(rows) == {r["part"] for r in clean.rows} | set(expect)
    csv = pd.read_csv(tmp_path / "dirty" / "summary.csv", keep_default_na=False).set_index("part")
    for part, (status, file, words) in expect.items():
        r, doc = csv.loc[part], json.loads((tmp_path / "dirty" / rows[part]["json"]).read_text())
        assert r["status"] == doc["status"] == status, (part, r["error"])
        assert doc["part"] == part and Path(rows[part]["json"]).parent == Path("parts")
        if status == "error":
            assert r["flags"] == "analysis_failed" and words in r["error"], (part, r["error"])
            assert "internal error" not in r["error"] and doc["error"] == r["error"]
            if file is not None:
                assert r["error"].startswith(f"{file}: "), r["error"]  # names the file as the catalog does
        elif words is not None:
            assert words in r["warnings"] and r["warnings"] == "; ".join(doc["warnings"]), (part, r["warnings"])
        else:
            assert r["warnings"] == "" and r["error"] == ""
    assert "com_estimated" in csv.loc["bad/open/open", "flags"]
    assert res.counts["error"] == sum(s == "error" for s, _, _ in expect.values())
    assert set(tmp_path.iterdir()) - before == {tmp_path / "dirty"}  # nothing written elsewhere
    assert not Path("PWNED").exists()


# -- the memory limit ------------------------------------------------------------------

def hungry_analyze(task):
    """The shallow wedge takes memory 16 MiB at a time up to 1 GiB, then waits: a working
    limit stops it on the way; a broken one lets the time limit report it instead."""
    if "shallow" in task["file"]:
        hoard = []
        for _ in range(64):
            hoard.append(np.ones(2 * 2**20))  # touched, so resident
        time.sleep(60)
    return analyze_task(task)


def test_a_part_over_the_memory_limit_is_stopped_and_reported(tmp_path):
    root = make_catalog(tmp_path / "cat")
    run(root, tmp_path / "clean", jobs=1)
    res = run(root, tmp_path / "out", jobs=2, analyze=hungry_analyze, memory_limit_mb=200, time_limit_s=60)
    rows = {r["part"]: r for r in res.rows}
    err = rows["wedges/shallow"]["error"]
    assert err.startswith("stopped: used more than the per-part memory limit of 200 MiB"), err
    assert res.manifest["memory_limit_mb"] == 200 and res.counts["error"] == 1
    stem = "wedges__shallow.json"
    assert {k: v for k, v in part_files(tmp_path / "out").items() if k != stem} == \
           {k: v for k, v in part_files(tmp_path / "clean").items() if k != stem}
    again = run(root, tmp_path / "out", jobs=1)  # not cached: the next run tries again
    assert again.computed == 1 and part_files(tmp_path / "out") == part_files(tmp_path / "clean")


def test_a_huge_mesh_over_the_memory_limit_through_the_cli(tmp_path, capsys):
    """The real analysis of 691k triangles needs several hundred MiB for long enough that
    the watchdog's 10 ms samples cannot miss it (173k triangles sometimes slipped through
    between two samples on a loaded machine): refused under 40 MiB, the small parts beside
    it are analysed as usual."""
    root = tmp_path / "cat"
    root.mkdir()
    bf.big_stl(root, k=240)
    bf.write_binary_stl(root / "box.stl", bf.box_triangles())
    out = tmp_path / "out"
    assert main(["run", str(root), "--out", str(out), "--no-report", "--jobs", "1", "--memory-limit", "40",
                 "--fail-on", "error"]) == 1
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False).set_index("part")
    assert summary.loc["box", "status"] == "ok"
    assert summary.loc["big", "error"].startswith("stopped: used more than the per-part memory limit of 40 MiB")
    assert json.loads((out / "run.json").read_text())["memory_limit_mb"] == 40
    assert "big" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["run", str(root), "--out", str(out), "--no-report", "--memory-limit", "0"])
    assert exc.value.code == 2
    assert "--memory-limit must be a positive number of MiB" in capsys.readouterr().err


# -- a worker process killed -----------------------------------------------------------

def worker_killer(task):
    """Kills the loky worker supervising this analysis (its parent) when it analyses the
    shallow wedge: always, or once if the file "mode" beside the catalog says "once"."""
    here = Path(task["root"]).parent
    if "shallow" in task["file"] and not ((here / "mode").read_text() == "once" and (here / "killed").exists()):
        (here / "killed").write_text("x")
        os.kill(os.getppid(), signal.SIGKILL)
    return analyze_task(task)


def test_a_killed_worker_process_is_replaced_and_its_parts_run_again(tmp_path, monkeypatch):
    root = make_catalog(tmp_path / "cat")
    run(root, tmp_path / "clean", jobs=1)
    (tmp_path / "mode").write_text("once")  # a file, since loky workers outlive a run
    once = run(root, tmp_path / "once", jobs=2, analyze=worker_killer)
    assert (tmp_path / "killed").exists() and once.counts["error"] == 0
    assert part_files(tmp_path / "once") == part_files(tmp_path / "clean")

    (tmp_path / "mode").write_text("always")
    monkeypatch.setattr(pipeline, "_WORKER_RETRIES", 0)  # one death, then give up
    always = run(root, tmp_path / "always", jobs=2, analyze=worker_killer)
    rows = {r["part"]: r for r in always.rows}
    assert rows["wedges/shallow"]["error"] == "not analysed: worker processes died 1 time during the run; run again to retry"
    clean = part_files(tmp_path / "clean")
    for name, data in part_files(tmp_path / "always").items():
        doc = json.loads(data)
        assert data == clean[name] or doc["error"] == rows["wedges/shallow"]["error"], name
    again = run(root, tmp_path / "always", jobs=1)  # not cached
    assert again.computed == always.counts["error"] and part_files(tmp_path / "always") == clean


# -- SIGKILL at random moments ---------------------------------------------------------

def test_sigkill_at_random_moments_then_resume(tmp_path):
    """Three real runs killed at seeded random moments (two while parts are analysed, one
    while it writes its summary and manifest), then a resume: nothing is torn at any kill, each run takes every finished part from
    the cache, and the result is byte-identical to a fresh run."""
    n = 40
    rng = random.Random(6)
    root = big_catalog(tmp_path / "big", n)
    out = tmp_path / "out"
    # finished parts: the cache entries (named by their 64-hex-digit key; not the index beside them)
    cache = lambda: len(list((out / ".cache").glob("?" * 64 + ".json")))  # noqa: E731
    finished = 0
    for kill in range(3):
        log = tmp_path / f"run{kill}.log"
        cmd = ANALYZER + ["run", str(root), "--out", str(out), "--no-report", "--jobs", str(rng.choice([1, 2]))]
        with open(log, "wb") as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        if kill < 2:  # while parts are analysed
            goal = finished + rng.randint(1, 8)
            wait_for(lambda: cache() >= goal or proc.poll() is not None, f"{goal} finished parts")
            time.sleep(rng.uniform(0, 0.05))
        else:  # while the summary, its parquet twin and the manifest are written
            wait_for(lambda: (out / "summary.csv").exists() or proc.poll() is not None, "the summary")
            time.sleep(rng.uniform(0, 0.01))
        running = proc.poll() is None
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if kill < 2:
            assert running and cache() < n, "the run must be killed part way"
        text = log.read_text()
        assert "Traceback" not in text, text
        if finished and "parts unchanged" in text:
            assert f"{finished} of {n} parts unchanged" in text, text  # what the killed run finished, not more
        finished = cache()
        assert_nothing_torn(out)

    resumed = run(root, out, jobs=2)
    assert resumed.computed == n - finished and resumed.cached == finished
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    fresh = tmp_path / "fresh"
    run(root, fresh, jobs=2)
    assert part_files(out) == part_files(fresh)
    volatile = ["cached", "seconds"]
    pd.testing.assert_frame_equal(pd.read_parquet(out / "summary.parquet").drop(columns=volatile),
                                  pd.read_parquet(fresh / "summary.parquet").drop(columns=volatile))
    assert_nothing_torn(out)


# -- two runs on one folder ------------------------------------------------------------

HOLDING_RUN = """
import os, sys, time
from pathlib import Path
from analyzer.catalog import load_catalog
from analyzer import pipeline
from analyzer.pipeline import analyze_task, run_catalog
started, go = Path(sys.argv[3]), Path(sys.argv[4])
def waiting(task):
    started.write_text("analysing")
    deadline = time.monotonic() + 120
    while not go.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    return analyze_task(task)
run_catalog(load_catalog(sys.argv[1]), sys.argv[2], jobs=1, analyze=waiting, progress=False)
"""


def test_two_real_runs_on_one_folder_the_second_is_refused(tmp_path):
    root = make_catalog(tmp_path / "cat")
    out, started, go = tmp_path / "out", tmp_path / "started", tmp_path / "go"
    first = subprocess.Popen([sys.executable, "-c", HOLDING_RUN, str(root), str(out), str(started), str(go)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        wait_for(lambda: started.exists() and started.read_text(), "the first run to start analysing")
        snapshot = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
        for args in (["run", str(root), "--out", str(out), "--no-report", "--jobs", "1"], ["report", str(out)]):
            if args[0] == "report":
                (out / "summary.csv").write_text("part\n")  # so that report gets as far as the lock
                snapshot = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
            second = subprocess.run(ANALYZER + args, capture_output=True, text=True, timeout=120)
            assert second.returncode == 2, second.stderr
            assert second.stderr.startswith(f"analyzer: error: {out} is in use by another analyzer run "
                                            f"(pid {first.pid}, started "), second.stderr
            assert second.stderr.endswith("; wait for it to finish or choose another --out\n")
            assert second.stderr.count("\n") == 1
            assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == snapshot  # touched nothing
        go.write_text("go")
        assert first.wait(timeout=120) == 0, first.stderr.read()
    finally:
        first.kill()
        first.wait()
    assert_nothing_torn(out)
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert len(summary) == 6 and set(summary["status"]) == {"ok"}
    assert sorted(part_files(out)) == sorted(f"{part_stem(p)}.json" for p in summary["part"])
