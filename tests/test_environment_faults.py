"""Issue 11 when the environment fails, not the catalog: ``--out`` naming a file or a
folder of other files, an immutable or read-only results folder, a disk that fills up
during the run, SIGTERM to the main process, a Dask cluster without workers, a part whose
report pages cannot be drawn within the limits.  Each ends with one line and exit 2 (or
the part's own notice), nothing torn, and the next run recovers."""
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pikepdf
import pytest

from analyzer.catalog import load_catalog
from analyzer.cli import main
from analyzer.errors import AnalyzerError
from analyzer.outdir import MARKER, output_lock
from analyzer.pipeline import analyze_task, run_catalog
from analyzer.report.booklet import PAGES_PER_PART
from test_faults import assert_nothing_torn, wait_for
from test_pipeline import big_catalog, make_catalog, part_files, process_running

TESTS = Path(__file__).resolve().parent


def run(root, out, **kw):
    return run_catalog(load_catalog(root), out, log=io.StringIO(), progress=False, **kw)


def snapshot(folder: Path) -> dict:
    return {p: (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


def one_error_line(err: str, after_progress: bool = False) -> str:
    """The message of the one error line ``err`` holds (after the progress lines if
    ``after_progress``)."""
    assert "Traceback" not in err, err
    lines = err.splitlines(keepends=True)
    if after_progress:
        assert all(line.startswith("[") for line in lines[:-1]), err
        err = lines[-1]
    assert err.count("\n") == 1 and err.startswith("analyzer: error: "), err
    return err[len("analyzer: error: "):-1]


# -- --out: a file, a folder of other files ------------------------------------------------

def test_out_naming_a_file_is_refused(tmp_path, capsys):
    root = make_catalog(tmp_path / "cat")
    target = tmp_path / "results.txt"
    target.write_text("keep me")
    assert main(["run", str(root), "--out", str(target), "--no-report"]) == 2
    assert one_error_line(capsys.readouterr().err) == f"{target}: not a folder (--out must name a results folder)"
    assert target.read_text() == "keep me"


def test_a_folder_of_other_files_is_refused_unless_forced(tmp_path, capsys):
    """--out at a folder holding other files silently deleted its parts/*.json,
    parts/*.html and .cache/* that were not the run's."""
    root = make_catalog(tmp_path / "cat")
    mine = tmp_path / "mine"
    for rel, text in {"parts/notes.json": "{}", "parts/page.html": "<p>", ".cache/k.json": "{}", "photo.jpg": "x"}.items():
        (mine / rel).parent.mkdir(parents=True, exist_ok=True)
        (mine / rel).write_text(text)
    before = snapshot(mine)
    assert main(["run", str(root), "--out", str(mine), "--no-report", "--jobs", "1"]) == 2
    assert one_error_line(capsys.readouterr().err) == (
        f"{mine}: the folder holds other files and is not an analyzer results folder (no {MARKER}); choose another "
        "--out, or pass --force to use it (a run removes files under parts/ and .cache/ that it did not write)")
    assert snapshot(mine) == before
    (mine / "summary.csv").write_text("part\n")
    assert main(["report", str(mine)]) == 2
    assert "not a results folder" in one_error_line(capsys.readouterr().err)
    (mine / "summary.csv").unlink()
    assert main(["run", str(root), "--out", str(mine), "--no-report", "--jobs", "1", "--force"]) == 0
    assert (mine / MARKER).is_file() and (mine / "photo.jpg").read_text() == "x"
    assert not (mine / "parts" / "notes.json").exists()  # --force: the folder is a results folder now
    assert main(["run", str(root), "--out", str(mine), "--no-report", "--jobs", "1"]) == 0

    legacy = tmp_path / "legacy"  # a results folder written before the marker existed
    shutil.copytree(mine, legacy)
    (legacy / MARKER).unlink()
    assert main(["run", str(root), "--out", str(legacy), "--no-report", "--jobs", "1"]) == 0
    assert (legacy / MARKER).is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", str(root), "--out", str(empty), "--no-report", "--jobs", "1"]) == 0


# -- an immutable, a read-only results folder; a disk that fills up --------------------------

def test_an_immutable_results_folder_is_one_line_and_nothing_changes(tmp_path, capsys):
    """An immutable (chattr +i) folder gave a PermissionError traceback, exit 1."""
    root = make_catalog(tmp_path / "cat")
    out = tmp_path / "out"
    assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--pdf", "none"]) == 0
    (root / "wedges" / "wedge.stl").unlink()  # something to write
    before = snapshot(out)
    subprocess.run(["chattr", "-R", "+i", str(out)], check=True)
    try:
        capsys.readouterr()
        assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--pdf", "none"]) == 2
        line = one_error_line(capsys.readouterr().err)
        assert line == f"cannot write to the results folder {out}: Operation not permitted", line
        assert snapshot(out) == before
    finally:
        subprocess.run(["chattr", "-R", "-i", str(out)], check=True)
    assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--pdf", "none"]) == 0
    fresh = tmp_path / "fresh"
    assert main(["run", str(root), "--out", str(fresh), "--jobs", "1", "--pdf", "none"]) == 0
    assert part_files(out) == part_files(fresh)


#: Runs inside a private mount namespace (unshare): a small tmpfs at $1 holds the results
#: folder, so that the runs meet a real read-only file system and a real full disk.
NAMESPACE = """
set -u
mnt=$1; cat=$2; big=$3; log=$4
run() { "$PY" -m analyzer.cli run "$@" --no-report --jobs 1 >/dev/null 2>"$log/$name.err"; echo $? > "$log/$name.rc"; }
mount -t tmpfs -o size=64m tmpfs "$mnt"
name=first run "$cat" --out "$mnt/ro"
mount -o remount,ro "$mnt"
name=readonly run "$cat" --out "$mnt/ro"
mount -o remount,rw "$mnt"
name=writable run "$cat" --out "$mnt/ro"
rm -rf "$mnt/ro"
mount -o remount,size=200k "$mnt"
name=full run "$big" --out "$mnt/full"
"$PY" -c "import sys; sys.path.insert(0, sys.argv[1]); from test_faults import assert_nothing_torn; \
from pathlib import Path; p = Path(sys.argv[2]); assert_nothing_torn(p); \
print(len(list((p / '.cache').glob('?' * 64 + '.json'))), sorted(str(x) for x in p.rglob('*.tmp')))" \
  "$TESTS" "$mnt/full" > "$log/full.check" 2>&1
mount -o remount,size=64m "$mnt"
name=recovered run "$big" --out "$mnt/full"
cp -a "$mnt/full" "$log/recovered"
"""


def test_a_read_only_folder_and_a_full_disk_are_one_line_and_the_next_run_recovers(tmp_path):
    """A read-only file system and a disk filling up during the analysis gave a traceback
    and exit 1 (the code --fail-on uses for failed parts): one line, exit 2, every file
    whole, and once there is room again the next run finishes with a fresh run's bytes."""
    root = make_catalog(tmp_path / "cat")
    big = big_catalog(tmp_path / "big", 40)
    mnt, log = tmp_path / "mnt", tmp_path / "log"
    mnt.mkdir()
    log.mkdir()
    env = {**os.environ, "PY": sys.executable, "TESTS": str(TESTS)}
    proc = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "bash", "-c", NAMESPACE, "ns",
                           str(mnt), str(root), str(big), str(log)], env=env, cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    rc = {p.stem: int(p.read_text()) for p in log.glob("*.rc")}
    err = {p.stem: p.read_text() for p in log.glob("*.err")}
    assert rc == {"first": 0, "readonly": 2, "writable": 0, "full": 2, "recovered": 0}, (rc, err)
    assert one_error_line(err["readonly"]) == f"cannot write to the results folder {mnt / 'ro'}: Read-only file system"
    line = one_error_line(err["full"], after_progress=True)
    assert line.startswith(f"cannot write {mnt / 'full'}/") and line.endswith(": No space left on device"), line
    finished, temporary = (log / "full.check").read_text().split(" ", 1)
    assert 0 < int(finished) < 40 and temporary.strip() == "[]", (finished, temporary)

    recovered = log / "recovered"
    fresh = tmp_path / "fresh"
    run(big, fresh, jobs=1)
    assert part_files(recovered) == part_files(fresh)
    assert json.loads((recovered / "run.json").read_text())["computed"] == 40 - int(finished)
    assert_nothing_torn(recovered)


# -- SIGTERM ---------------------------------------------------------------------------------

#: The CLI with the wedges' analyses sleeping (one per worker), each child noting its pid.
SLOW_RUN = """
import os, sys, time
from pathlib import Path
import analyzer.pipeline as pipeline
from analyzer.cli import main
started = Path(sys.argv[1])
real = pipeline.run_catalog
def slow(task):
    if task["file"].startswith("wedges/"):
        (started / str(os.getpid())).write_text(str(os.getppid()))
        time.sleep(300)
    return pipeline.analyze_task(task)
pipeline.run_catalog = lambda *a, **k: real(*a, **{**k, "analyze": slow})
sys.exit(main(sys.argv[2:]))
"""


def descendants(pid: int) -> set:
    """Every process below ``pid`` (Linux /proc)."""
    children = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, set()).add(int(d.name))
    found, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), ()):
            if c not in found:
                found.add(c)
                todo.append(c)
    return found


def test_sigterm_to_the_main_process_ends_the_whole_tree(tmp_path):
    """SIGTERM exited 143 without a message, and sent to the main process only left its
    workers and the analyses (406 MiB) alive after 60 s."""
    root = make_catalog(tmp_path / "cat")
    out, started = tmp_path / "out", tmp_path / "started"
    started.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", SLOW_RUN, str(started), "run", str(root), "--out", str(out),
                             "--no-report", "--jobs", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    try:
        wait_for(lambda: len(list(started.iterdir())) == 2, "both wedges' analyses to start")
        tree = descendants(proc.pid)
        analyses = {int(p.name) for p in started.iterdir()}
        workers = {int(p.read_text()) for p in started.iterdir()}
        assert analyses | workers <= tree and len(workers) == 2, (tree, analyses, workers)
        proc.send_signal(signal.SIGTERM)  # the main process only
        assert proc.wait(timeout=120) == 143
        err = proc.stderr.read()
        # (joblib's resource tracker, a process of its own, may warn on the same stderr after
        # the message that a semaphore the ended workers held is already gone: not ours)
        ours = "".join(line for line in err.splitlines(keepends=True)
                       if "resource_tracker" not in line and "warnings.warn(" not in line)
        assert ours.endswith("analyzer: terminated (SIGTERM); finished parts are kept, run again to resume\n"), err
        assert "Traceback" not in err
        wait_for(lambda: not any(process_running(p) for p in tree), f"the run's processes {sorted(tree)} to end")
    finally:
        proc.kill()
        proc.wait()
        for p in descendants(proc.pid):
            os.kill(p, signal.SIGKILL)
    with output_lock(out):  # released
        pass
    resumed = run(root, out, jobs=2)
    assert resumed.computed >= 2 and resumed.computed + resumed.cached == 6
    fresh = tmp_path / "fresh"
    run(root, fresh, jobs=1)
    assert part_files(out) == part_files(fresh)


# -- Dask without workers ------------------------------------------------------------------------

def dask_worker_killer(task):
    """Kills the Dask worker process running this analysis (its parent) for the shallow wedge."""
    if "shallow" in task["file"]:
        os.kill(os.getppid(), signal.SIGKILL)
    return analyze_task(task)


def test_dask_without_workers_at_start_or_after_they_died_is_one_line(tmp_path, capsys):
    """With no workers at start the run ended in a TimeoutError traceback; with every
    worker dead it waited silently until a worker came back (230 s later)."""
    distributed = pytest.importorskip("distributed")
    root = make_catalog(tmp_path / "cat")
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert main(["run", str(root), "--out", str(out), "--no-report", "--backend", "dask",
                     "--scheduler", address, "--dask-wait", "1"]) == 2
        assert one_error_line(capsys.readouterr().err) == \
            f"the Dask scheduler at {address} has no workers (none joined within 1 s); start workers or raise --dask-wait"
        assert not out.exists()

        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
        worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--no-nanny",
                                   "--nthreads", "1", "--no-dashboard"], env=env, cwd=TESTS,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            with pytest.raises(AnalyzerError) as exc:
                run(root, out, backend="dask", scheduler=address, analyze=dask_worker_killer, dask_wait_s=2)
            assert worker.wait(timeout=60) == -signal.SIGKILL
        finally:
            worker.kill()
            worker.wait()
    message = str(exc.value)
    assert message.startswith(f"the Dask scheduler at {address} has had no workers for 2 s, ") and \
        message.endswith(" parts not analysed (finished parts are kept); start workers and run again, "
                         "or raise --dask-wait"), message
    finished = len(list((out / ".cache").glob("?" * 64 + ".json")))
    resumed = run(root, out, jobs=1)
    assert resumed.computed == 6 - finished and resumed.counts["error"] == 0


# -- a part whose report pages cannot be drawn within the limits ------------------------------------

def greedy_images(mode: str):
    """report.part_images that, for the coin, takes memory 16 MiB at a time up to 1 GiB
    ("memory") or sleeps ("time") before drawing."""
    import analyzer.report as report

    real = report.part_images

    def part_images(view, folder, write):
        if view.row.part == "coin":
            hoard = [np.ones(2 * 2**20) for _ in range(64 if mode == "memory" else 0)]  # touched, so resident
            time.sleep(120)
            hoard.clear()
        return real(view, folder, write)
    return part_images


@pytest.mark.parametrize("mode, option, reason", [
    ("memory", ["--memory-limit", "200"], "stopped: used more than the per-part memory limit of 200 MiB"),
    ("time", ["--timeout", "2"], "stopped: still running after the per-part time limit of 2 s"),
])
def test_a_part_whose_pages_cannot_be_drawn_within_the_limits_gets_a_notice(tmp_path, monkeypatch, capsys, mode,
                                                                            option, reason):
    """The report ran without limits (a 37,000-face hull took 68 s and 6.1 GB): each part
    is drawn within the run's per-part limits; one that is stopped gets a page (and a
    booklet page) saying so, the others render as usual, and the next render tries it again."""
    import analyzer.report as report
    from analyzer.report import render_reports

    root = make_catalog(tmp_path / "cat")
    clean, out = tmp_path / "clean", tmp_path / "out"
    run(root, clean, jobs=1)
    shutil.copytree(clean, out)
    render_reports(clean, jobs=1, pdf="all")
    monkeypatch.setattr(report, "part_images", greedy_images(mode))  # the children are forked from here (jobs 1)
    assert main(["report", str(out), "--jobs", "1", "--pdf", "all", *option]) == 0
    err = capsys.readouterr().err
    assert f"report coin: FAILED: drawing the part's pages failed: {reason}" in err, err

    page = (out / "parts" / "coin.html").read_text(encoding="utf-8")
    assert "The report could not draw this part's page" in page and reason in page
    assert not list((out / "parts").glob("coin_*.svg")) and not list((out / "parts").glob("coin_*.pdf"))
    pages = lambda d: {p.name: p.read_bytes() for p in (d / "parts").glob("*.html")}  # noqa: E731
    assert {k: v for k, v in pages(out).items() if k != "coin.html"} == \
           {k: v for k, v in pages(clean).items() if k != "coin.html"}
    with pikepdf.open(out / "report.pdf") as a, pikepdf.open(clean / "report.pdf") as b:
        assert len(a.pages) == len(b.pages) - (PAGES_PER_PART - 1)  # the coin's notice is one page

    monkeypatch.undo()
    written = render_reports(out, jobs=1, pdf="all")
    assert written["not_drawn"] == [] and out / "parts" / "coin.html" in written["rendered"]
    assert pages(out) == pages(clean)
