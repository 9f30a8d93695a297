"""Issue 10 at the level of a catalog run, as a nightly job sees it: a cache that follows
the code, an empty catalog, outputs left from an earlier run, why ``--fail-on`` failed,
the reports' progress, and one atomic writer for every file."""
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import analyzer
from analyzer.catalog import load_catalog
from analyzer.cli import main
from analyzer.pipeline import run_catalog
from test_pipeline import make_catalog

PACKAGE = Path(analyzer.__file__).resolve().parent


def run(root, out, **kw):
    return run_catalog(load_catalog(root), out, log=io.StringIO(), progress=False, **kw)


# -- 10.1: the cache follows the code --------------------------------------------------

def test_an_edited_analysis_module_re_analyses_every_part(tmp_path):
    """The cache was keyed by __version__ (always the same), so after a change to the
    planner a nightly run served every part's old plan.  A scratch copy of the package is
    edited between runs: an analysis module re-analyses every part; the reports and the
    command line re-analyse none."""
    scratch = tmp_path / "scratch"
    shutil.copytree(PACKAGE, scratch / "analyzer", ignore=shutil.ignore_patterns("__pycache__"))
    root = make_catalog(tmp_path / "cat")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(scratch)}

    def computed() -> int:
        proc = subprocess.run([sys.executable, "-c", "import sys, analyzer.cli; "
                               f"assert analyzer.cli.__file__.startswith({str(scratch)!r}); "
                               "sys.exit(analyzer.cli.main(sys.argv[1:]))",
                               "run", str(root), "--out", str(out), "--no-report", "--jobs", "1"],
                              env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        return json.loads((out / "run.json").read_text())["computed"]

    assert computed() == 6
    assert computed() == 0
    for name in ("report/html.py", "cli.py"):  # nothing the plans depend on
        with open(scratch / "analyzer" / name, "a", encoding="utf-8") as f:
            f.write("\n# edited\n")
        assert computed() == 0, name
    with open(scratch / "analyzer" / "angles.py", "a", encoding="utf-8") as f:
        f.write("\n# a core module edited\n")
    assert computed() == 6
    assert computed() == 0


# -- 10.8: an empty catalog --------------------------------------------------------------

def test_an_empty_catalog_is_an_error_unless_allowed(tmp_path, capsys):
    """An unmounted share gave "0 parts" and exit 0, even with --fail-on error."""
    empty = tmp_path / "share"
    empty.mkdir()
    (empty / "readme.txt").write_text("not a mesh")
    out = tmp_path / "out"
    assert main(["run", str(empty), "--out", str(out), "--no-report", "--fail-on", "error"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"analyzer: error: {empty}: the catalog has no parts")
    assert "--allow-empty" in err and not out.exists()
    assert main(["run", str(empty), "--out", str(out), "--allow-empty", "--jobs", "1", "--pdf", "none"]) == 0
    assert "0 parts" in capsys.readouterr().out
    assert pd.read_csv(out / "summary.csv").empty and (out / "index.html").is_file()
    assert "is the share mounted?" in err and "drawings" not in err


def test_an_empty_catalog_of_drawings_says_how_they_become_parts(tmp_path, capsys):
    """The folder search never picks up 2-D drawings: a folder of profiles is told they are
    parts only as planar [[part]] entries (not asked whether its share is mounted)."""
    root = tmp_path / "profiles"
    (root / "sub").mkdir(parents=True)
    (root / "sub" / "clip.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"><polygon points="0,0 4,0 2,3"/>'
                                           "</svg>", encoding="utf-8")
    (root / "catalog.toml").write_text("", encoding="utf-8")
    assert main(["run", str(root), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "its drawings (sub/clip.svg) are parts only as [[part]] entries with planar = true" in err
    assert "share mounted" not in err
    (root / "catalog.toml").write_text('[[part]]\nfile = "sub/clip.svg"\nplanar = true\n', encoding="utf-8")
    assert main(["run", str(root), "--out", str(tmp_path / "out"), "--no-report", "--jobs", "1"]) == 0
    assert "1 parts: 1 ok" in capsys.readouterr().out


# -- 10.9: what a run does not write is removed ------------------------------------------

def test_outputs_a_run_does_not_write_are_removed(tmp_path):
    """``--pdf none`` left an old report.pdf in the folder (the index no longer linked
    it), a run without --compare an old compare.json, --no-report the old pages."""
    root = make_catalog(tmp_path / "cat")
    first, out = tmp_path / "first", tmp_path / "out"
    base = ["run", str(root), "--jobs", "1"]
    assert main(base + ["--out", str(first), "--no-report"]) == 0
    assert main(base + ["--out", str(out), "--compare", str(first), "--pdf", "all"]) == 0
    for name in ("compare.json", "report.pdf", "index.html"):
        assert (out / name).is_file(), name
    pngs = sorted((out / "parts").glob("*_thumb.svg"))
    assert pngs and (out / "assets").is_dir()

    assert main(base + ["--out", str(out), "--pdf", "none"]) == 0
    assert not (out / "compare.json").exists() and not (out / "report.pdf").exists()
    assert "report.pdf" not in (out / "index.html").read_text(encoding="utf-8")
    assert sorted((out / "parts").glob("*_thumb.svg")) == pngs

    assert main(base + ["--out", str(out), "--no-report"]) == 0
    left = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert not [p for p in left if p.endswith((".html", ".png", ".svg", ".pdf")) or p.startswith("assets/")], left
    assert main(["report", str(out), "--jobs", "1", "--pdf", "none"]) == 0
    assert sorted((out / "parts").glob("*_thumb.svg")) == pngs


# -- 10.10: why --fail-on failed -------------------------------------------------------

def test_exit_1_from_fail_on_names_the_parts_that_tripped_it(tmp_path, capsys):
    root = make_catalog(tmp_path / "cat")
    (root / "broken.stl").write_bytes(b"")
    args = ["run", str(root), "--out", str(tmp_path / "out"), "--no-report", "--jobs", "1"]
    assert main(args) == 0
    assert "--fail-on" not in capsys.readouterr().err
    assert main(args + ["--fail-on", "error"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == "analyzer: --fail-on error: 1 part: broken (failed)"
    assert main(args + ["--fail-on", "flagged"]) == 1
    last = capsys.readouterr().err.splitlines()[-1]
    summary = pd.read_csv(tmp_path / "out" / "summary.csv", keep_default_na=False)
    tripped = summary[(summary["status"] == "error") | (summary["flags"] != "")]
    assert len(tripped) >= 2 and "broken" in set(tripped["part"])  # the broken file and a flagged part
    why = ["failed" if f == "analysis_failed" else f.replace(";", ", ") for f in tripped["flags"]]
    assert last == f"analyzer: --fail-on flagged: {len(tripped)} parts: " + "; ".join(
        f"{p} ({w})" for p, w in zip(tripped["part"], why))


# -- 10.14: the reports' progress --------------------------------------------------------

def test_the_reports_show_progress_like_the_analysis(tmp_path, capsys):
    """Reports took longer than the analysis with nothing shown: now a line per part in a
    log (a bar on a terminal), as for the analysis."""
    root = make_catalog(tmp_path / "cat")
    out = tmp_path / "out"
    assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--pdf", "all"]) == 0
    err = capsys.readouterr().err.splitlines()
    lines = [line for line in err if " report " in line]
    assert len(lines) == 6 and lines[0].startswith("[1/6] report ") and lines[-1].startswith("[6/6] report ")
    assert all(line.endswith(" s)") and ": ok (" in line for line in lines)
    assert any(line.startswith("report: joining the booklet of 6 parts") for line in err)

    from analyzer.report import render_reports
    shutil.rmtree(out / "assets")
    bar = io.StringIO()
    render_reports(out, jobs=1, pdf="none", log=bar, bar=True)
    assert "report: 100%" in bar.getvalue() and "6/6" in bar.getvalue()


# -- 10.16: one atomic writer ------------------------------------------------------------

def test_the_atomic_writer_keeps_the_old_file_and_no_temporary_one_on_failure(tmp_path):
    from analyzer.fileio import WriteError, atomic_file, write_atomic, write_if_changed

    path = tmp_path / "file.txt"
    write_atomic(path, "old")
    with pytest.raises(RuntimeError):
        with atomic_file(path) as f:
            f.write(b"half of the ne")
            raise RuntimeError("the producer failed")
    assert path.read_text() == "old" and sorted(tmp_path.iterdir()) == [path]
    assert write_if_changed(path, "old") is False and write_if_changed(path, "new") is True
    assert path.read_text() == "new"
    with pytest.raises(WriteError, match=f"^cannot write {tmp_path / 'missing' / 'x.txt'}: No such file or directory$"):
        write_atomic(tmp_path / "missing" / "x.txt", "x")


def test_every_file_is_written_through_the_one_atomic_writer():
    """There were four writers (only one fsynced and cleaned up): no module but
    analyzer/fileio.py renames a temporary file into place or makes one."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        for needle in ("os.replace(", "os.rename(", "mkstemp(", ".tmp\"", ".tmp'"):
            if needle in text and path.name != "fileio.py":
                offenders.append(f"{path.relative_to(PACKAGE)}: {needle}")
    assert not offenders, offenders


def test_a_report_whose_disk_fills_fails_whole_and_leaves_no_torn_file(tmp_path, monkeypatch):
    """The report's writers went through their own temporary names without fsync: now a
    write that fails (here: the disk fills at one part's thumbnail) fails the render with
    the file named, leaves every file whole and no temporary one, and the next render
    writes exactly the files of a fresh one."""
    from analyzer.report import render_reports
    import analyzer.fileio as fileio

    root = make_catalog(tmp_path / "cat")
    out = tmp_path / "out"
    run(root, out, jobs=1)
    fresh = tmp_path / "fresh"
    shutil.copytree(out, fresh)
    render_reports(fresh, jobs=1, pdf="all")

    real = os.fsync

    def full_at_the_coin(fd):  # also in the forked children that draw the pages
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(".coin_thumb.svg."):
            raise OSError(28, "No space left on device")
        real(fd)

    monkeypatch.setattr(fileio.os, "fsync", full_at_the_coin)
    with pytest.raises(fileio.WriteError, match=f"^cannot write {out / 'parts' / 'coin_thumb.svg'}: "
                                               "No space left on device$"):
        render_reports(out, jobs=1, pdf="all")
    monkeypatch.setattr(fileio.os, "fsync", real)
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert not (out / "parts" / "coin_thumb.svg").exists()
    assert_whole_images(out)
    render_reports(out, jobs=1, pdf="all")
    assert_whole_images(out)

    def report_files(d):
        return {p.relative_to(d): p.read_bytes() for p in d.rglob("*")
                if p.is_file() and p.suffix in (".html", ".key", ".svg", ".png", ".pdf")}
    assert report_files(out) == report_files(fresh)


def assert_whole_images(out: Path) -> None:
    """Every PNG ends with its IEND chunk, every SVG with its closing tag, and every PDF opens."""
    import pikepdf

    for p in out.rglob("*.png"):
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-12:-4] == b"\0\0\0\0IEND", p
    for p in out.rglob("*.svg"):
        assert p.read_bytes().rstrip().endswith(b"</svg>"), p
    for p in out.rglob("*.pdf"):
        with pikepdf.open(p) as pdf:
            assert len(pdf.pages) >= 1, p
