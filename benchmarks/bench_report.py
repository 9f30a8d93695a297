"""Rendering cost of the reports, in seconds per part, next to the analysis it follows.

    python benchmarks/bench_report.py [CATALOG] [--jobs N] [--repeat R] [--copies K]

Runs ``analyzer run CATALOG --no-report`` once into a temporary folder (timed), then
renders the reports of that folder with pdf="none" (HTML pages and their PNGs) and
pdf="all" (plus the booklet), printing wall-clock seconds per part of each: cold (every
report file removed first, the best of --repeat renders) and warm (rendered again with
nothing changed, which redraws nothing).  With --copies K every part document is listed
K times under new ids, to see the steady per-part cost of a big catalog once worker
start-up is amortised.  With --jobs 1 everything renders in this process and the forked
children it draws the parts in, so their CPU time (robust to other load on the machine) is
printed too.  Then the booklet's size, and
the cost of joining it alone: ``assemble`` of the part PDFs in a fresh process, its time
and its peak RSS.  Prints figures only; nothing is asserted.

Runs the ``analyzer`` on the path, so ``PYTHONPATH=SNAPSHOT`` measures another version
(``git archive REV | tar -x -C SNAPSHOT``).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import analyzer
from analyzer.report import render_reports

ROOT = Path(__file__).resolve().parent.parent
#: The child processes (the run, the assembly) use the analyzer this process imported: a
#: child's sys.path starts with its working folder, which would otherwise win over
#: PYTHONPATH when that is the checkout.
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(analyzer.__file__).parent.parent),
                                                      os.environ.get("PYTHONPATH", "")])}


def replicate(out: Path, rows: list, copies: int) -> list:
    """List every part ``copies`` times (new ids and documents) in summary.csv."""
    new = []
    for row in rows:
        src = out / row["json"]
        for i in range(copies):
            rel = row["json"] if i == 0 else row["json"].replace(".json", f"-copy{i}.json")
            if i:
                shutil.copyfile(src, out / rel)
            new.append({**row, "part": row["part"] if i == 0 else f"{row['part']}#{i}", "json": rel})
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(new)
    return new


def clear_reports(out: Path) -> None:
    """Remove every file the reports wrote, so the next render starts from scratch."""
    shutil.rmtree(out / "assets", ignore_errors=True)
    for p in [out / "index.html", out / "report.pdf", *(out / "parts").glob("*.html"), *(out / "parts").glob("*.png"),
              *(out / "parts").glob("*_thumb.svg"), *(out / "parts").glob("*_sheet.pdf")]:
        p.unlink(missing_ok=True)


def cpu_s() -> float:
    """CPU seconds of this process and of its children that have ended: the parts are
    drawn in forked children (``analyzer.isolation``), which this process reaps."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed(out: Path, jobs: int, pdf: str) -> tuple:
    """Wall-clock and CPU seconds (this process and its drawing children) of one render."""
    t, c = time.perf_counter(), cpu_s()
    render_reports(out, jobs=jobs, pdf=pdf)
    return time.perf_counter() - t, cpu_s() - c


ASSEMBLE = """
import json, re, sys, time
from pathlib import Path
from analyzer.report.booklet import assemble

def peak_mib():
    # VmHWM, not getrusage's ru_maxrss: a child's ru_maxrss starts from the parent's
    # peak at fork, which would hide the assembly's own.
    return int(re.search(r"VmHWM:\\s+(\\d+)", Path("/proc/self/status").read_text()).group(1)) / 1024

parts = [Path(p) for p in json.loads(sys.argv[1])]
before = peak_mib()
t = time.perf_counter()
assemble(parts, Path(sys.argv[2]), "benchmark")
print(json.dumps([time.perf_counter() - t, before, peak_mib()]))
"""


def assemble_cost(out: Path) -> tuple:
    """(part PDFs, seconds, peak RSS MiB before and after) of joining every part PDF of
    ``out`` in a fresh process (Linux: reads /proc/self/status)."""
    parts = sorted(str(p) for p in (out / "assets").rglob("*.pdf"))
    proc = subprocess.run([sys.executable, "-c", ASSEMBLE, json.dumps(parts), str(out / "assembled.pdf")],
                          check=True, capture_output=True, text=True, cwd=out, env=ENV)
    seconds, before, after = json.loads(proc.stdout)
    return len(parts), seconds, before, after


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("catalog", nargs="?", default=str(ROOT / "catalogs" / "demo"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2, help="cold renders per setting (best is reported)")
    ap.add_argument("--copies", type=int, default=1, help="list every part this many times")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "results"
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "analyzer.cli", "run", str(Path(args.catalog).resolve()), "--out", str(out), "--no-report",
                        "--jobs", str(args.jobs)], check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp,
                       env=ENV)
        run_s = time.perf_counter() - t
        with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        n_run = len(rows)
        analysis = sum(float(r["seconds"] or 0) for r in rows)
        if args.copies > 1:
            rows = replicate(out, rows, args.copies)
        n = len(rows)
        print(f"analyzer from {Path(analyzer.__file__).parent}")
        print(f"catalog {args.catalog}: {n} parts ({sum(r['status'] == 'ok' for r in rows)} ok), jobs {args.jobs}")
        print(f"  analyzer run --no-report     {run_s / n_run:7.3f} s/part wall   "
              f"(analysis alone {analysis / n_run:.3f} s/part, summed over workers)")
        clear_reports(out)
        timed(out, args.jobs, "all")  # not counted: first imports, font caches
        cold, cpu, warm = {}, {}, {}
        for pdf in ("none", "all"):
            times = []
            for _ in range(args.repeat):
                clear_reports(out)
                times.append(timed(out, args.jobs, pdf))
            cold[pdf], cpu[pdf] = min(t[0] for t in times), min(t[1] for t in times)
            warm[pdf] = timed(out, args.jobs, pdf)[0]
        in_process = " (CPU {:.3f} s/part)" if args.jobs == 1 else ""
        print(f"  report, HTML + PNG           {cold['none'] / n:7.3f} s/part wall" + in_process.format(cpu["none"] / n))
        print(f"  report, HTML + PNG + PDF     {cold['all'] / n:7.3f} s/part wall" + in_process.format(cpu["all"] / n)
              + f"; PDF alone {(cold['all'] - cold['none']) / n:.3f} s/part wall"
              + (f", {(cpu['all'] - cpu['none']) / n:.3f} CPU" if args.jobs == 1 else ""))
        print(f"  warm re-render, nothing changed: {warm['none']:.2f} s (HTML + PNG), {warm['all']:.2f} s (with PDF) "
              f"for {n} parts")
        size = (out / "report.pdf").stat().st_size
        print(f"  booklet: {size / 1e6:.1f} MB, {size / n / 1e3:.0f} kB per part")
        k, seconds, before, after = assemble_cost(out)
        print(f"  assemble {k} part PDFs alone: {seconds:.2f} s, peak RSS {before:.0f} -> {after:.0f} MiB")
        print(f"  this process's peak RSS (all the renders; getrusage): "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
