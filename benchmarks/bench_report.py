"""Rendering cost of the reports, in seconds per part, next to the analysis it follows.

    python benchmarks/bench_report.py [CATALOG] [--jobs N] [--repeat R] [--copies K]

Runs ``analyzer run CATALOG --no-report`` once into a temporary folder (timed), then
renders the reports of that folder with pdf="none" (HTML pages and their PNGs) and
pdf="all" (plus the booklet), printing wall-clock seconds per part of each: cold (every
report file removed first, the best of --repeat renders) and warm (rendered again with
nothing changed, which redraws nothing).  With --copies K every part document is listed
K times under new ids, to see the steady per-part cost of a big catalog once worker
start-up is amortised.  Prints figures only; nothing is asserted.
"""
from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from analyzer.report import render_reports

ROOT = Path(__file__).resolve().parent.parent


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
    for p in [out / "index.html", out / "report.pdf", *(out / "parts").glob("*.html"), *(out / "parts").glob("*.png")]:
        p.unlink(missing_ok=True)


def timed(out: Path, jobs: int, pdf: str) -> float:
    t = time.perf_counter()
    render_reports(out, jobs=jobs, pdf=pdf)
    return time.perf_counter() - t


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
        subprocess.run([sys.executable, "-m", "analyzer.cli", "run", args.catalog, "--out", str(out), "--no-report",
                        "--jobs", str(args.jobs)], check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        run_s = time.perf_counter() - t
        with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        n_run = len(rows)
        analysis = sum(float(r["seconds"] or 0) for r in rows)
        if args.copies > 1:
            rows = replicate(out, rows, args.copies)
        n = len(rows)
        print(f"catalog {args.catalog}: {n} parts ({sum(r['status'] == 'ok' for r in rows)} ok), jobs {args.jobs}")
        print(f"  analyzer run --no-report     {run_s / n_run:7.3f} s/part wall   "
              f"(analysis alone {analysis / n_run:.3f} s/part, summed over workers)")
        cold, warm = {}, {}
        for pdf in ("none", "all"):
            times = []
            for _ in range(args.repeat):
                clear_reports(out)
                times.append(timed(out, args.jobs, pdf))
            cold[pdf] = min(times)
            warm[pdf] = timed(out, args.jobs, pdf)
        print(f"  report, HTML + PNG           {cold['none'] / n:7.3f} s/part wall")
        print(f"  report, HTML + PNG + PDF     {cold['all'] / n:7.3f} s/part wall "
              f"(PDF alone {(cold['all'] - cold['none']) / n:.3f} s/part)")
        print(f"  warm re-render, nothing changed: {warm['none']:.2f} s (HTML + PNG), {warm['all']:.2f} s (with PDF) "
              f"for {n} parts")


if __name__ == "__main__":
    main()
