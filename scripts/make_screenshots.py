"""Regenerate the README's report screenshots (docs/img/report_index.png, report_part.png).

    python scripts/make_screenshots.py [--part coin]

Runs the demo catalog (``analyzer run catalogs/demo --no-report``) into a temporary
folder, renders its reports, and photographs index.html and one part page with headless
Chromium (Debian package ``chromium``) started with a fresh profile and no network.
"""
from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

from analyzer.report import render_reports

ROOT = Path(__file__).resolve().parent.parent
IMG = ROOT / "docs" / "img"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"]


def shoot(chromium: str, page: Path, png: Path, height: int, profile: Path) -> None:
    """Screenshot ``page`` at 1280 px wide, cropped to ``height``, as a palette PNG."""
    tmp = png.with_name(f".{png.name}.tmp.png")
    subprocess.run([chromium, *FLAGS, f"--user-data-dir={profile}", f"--window-size=1280,{height}",
                    f"--screenshot={tmp}", page.as_uri()], check=True, capture_output=True, timeout=120)
    # Greyscale pages: a 64-colour palette keeps the file small without visible loss.
    Image.open(tmp).convert("L").quantize(64).save(png, optimize=True)
    tmp.unlink()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="coin", help="part id whose page is photographed (default coin)")
    args = ap.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None:
        sys.exit("chromium is not installed (apt-get install chromium)")
    IMG.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        subprocess.run([sys.executable, "-m", "analyzer.cli", "run", "catalogs/demo", "--out", str(out), "--no-report"],
                       cwd=ROOT, check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        render_reports(out, jobs=2, pdf="none")
        with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
            row = next(r for r in csv.DictReader(fh) if r["part"] == args.part)
        profile = Path(tmp) / "profile"
        shoot(chromium, out / "index.html", IMG / "report_index.png", 1100, profile)
        shoot(chromium, (out / row["json"]).with_suffix(".html"), IMG / "report_part.png", 2000, profile)
    print(f"wrote {IMG / 'report_index.png'} and {IMG / 'report_part.png'}")


if __name__ == "__main__":
    main()
