"""Design-review reports of a results folder: index.html, parts/<stem>.html with their
figures inline (SVG; a planar part's as PNGs beside the page), and report.pdf.

Works from the folder's files alone (run.json, summary.csv, parts/*.json; see
docs/reports.md), so ``analyzer report OUT`` re-renders without re-analysing.  Part
pages are rendered in parallel with joblib; each worker draws each part in a forked
child of its own (``analyzer.isolation``), within the per-part time and memory limits of the run: a part
whose pages cannot be drawn within them gets a page (and booklet page) saying so, and
every other part renders as usual.

Re-rendering is incremental.  A part's page, figures and booklet pages depend only on
its document's bytes and its summary row's id and path, so each part gets a stamp,
``assets/<json path>.key``, holding a hash of those inputs and the files made from
them.  A part whose stamp matches (and whose files exist) is skipped; otherwise its
stamp is removed first and written back last, so a render killed half-way leaves no
stamp vouching for half-written files.  Skipped or not, every file ends up with the
bytes a from-scratch render writes.  A part stopped at a limit gets no stamp (the next
render tries again).  Outputs a render does not write (``report.pdf`` with pdf="none")
are removed before the index is written.
"""
from __future__ import annotations

import json
import shutil
import tempfile
from contextlib import closing
from functools import lru_cache
from pathlib import Path, PurePosixPath

from joblib import Parallel, delayed
from joblib.externals.loky import get_reusable_executor

from .. import __version__
from ..catalog import DEFAULT_MEMORY_LIMIT_MB, DEFAULT_TIME_LIMIT_S
from ..digest import code_digest, digest
from ..fileio import WriteError, remove_stale, write_atomic, write_if_changed
from ..isolation import isolated_map
from ..progress import Progress
from .booklet import (assemble, pages_for, summary_text, write_notice_pages, write_part_pages, write_sheet,
                      write_summary)
from .html import ENV, index_entry, render_index, render_part
from .model import Row, load_part, load_run
from .sheets import part_images

PDF_CHOICES = ("all", "flagged", "none")
#: Parts per worker task: enough to amortise building a worker's figures, small enough
#: to balance.
CHUNK = 10
ASSETS = "assets"

__all__ = ["PDF_CHOICES", "pages_for", "render_reports"]


@lru_cache(maxsize=1)
def renderer_digest() -> str:
    """What else the files depend on: this package's code and templates and the versions
    of the libraries that draw and write them.  Part of every stamp, so that a changed
    report (or matplotlib, or qpdf) redraws pages cached by the old one."""
    import jinja2
    import matplotlib
    import PIL
    import pikepdf

    here = Path(__file__).parent
    sources = [p for p in here.rglob("*") if p.is_file() and p.suffix in (".py", ".html", ".css", ".js")]
    return code_digest(here, sources, __version__, matplotlib.__version__, PIL.__version__, pikepdf.__version__,
                       pikepdf.__libqpdf_version__, jinja2.__version__)


def release_workers() -> None:
    """Stop joblib's idle reusable worker processes (the report's and any earlier
    Parallel call's), which otherwise keep their memory until their idle timeout, on top
    of the serial booklet assembly's.  The next Parallel call starts fresh ones."""
    get_reusable_executor().shutdown(wait=True)


def _stamp_path(out: Path, row: Row) -> Path:
    return out / ASSETS / PurePosixPath(row.json).with_suffix(".key")


def _read_stamp(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, ValueError):
        return None


def _current(out: Path, stamp: dict | None, key: str) -> bool:
    """Does the stamp vouch for this key, with every file it lists present?"""
    return (stamp is not None and stamp.get("key") == key
            and all((out / f).is_file() for f in [stamp["page"], *stamp["images"].values()]))


def _has_pdf(out: Path, stamp: dict) -> bool:
    return stamp["pdf"] is not None and (out / stamp["pdf"]).is_file()


def _render_part(out: Path, row: Row, key: str, stamp: dict | None, booklet: bool) -> dict:
    """(Re)write what is missing or stale of one part; returns its new stamp (which also
    carries what the index shows of the part, ``html.index_entry``)."""
    view = load_part(out, row)
    path = _stamp_path(out, row)
    figs = None
    if not _current(out, stamp, key):
        path.unlink(missing_ok=True)
        page = out / row.page
        images = {}
        if view.ok:
            images, figs = part_images(view, page.parent, write_atomic)
            images["sheet"] = f"{row.stem}_sheet.pdf"
            write_sheet(view, figs, page.parent / images["sheet"])
        inline = {k: f.svg() for k, f in (figs or {}).items() if k != "thumb"}
        write_atomic(page, render_part(view, images, inline))
        folder = PurePosixPath(row.page).parent
        stamp = {"key": key, "page": row.page, "images": {k: str(folder / n) for k, n in images.items()}, "pdf": None,
                 "index": index_entry(view, {k: str(folder / n) for k, n in images.items()})}
    if booklet and not _has_pdf(out, stamp):
        pdf = PurePosixPath(ASSETS) / PurePosixPath(row.json).with_suffix(".pdf")
        write_part_pages(view, {k: out / f for k, f in stamp["images"].items()}, out / pdf, figs)
        stamp = {**stamp, "pdf": str(pdf)}
    write_atomic(path, json.dumps(stamp, sort_keys=True) + "\n")
    return stamp


#: The page of a part whose pages could not be drawn within the limits (base.html's frame).
_NOTICE = ENV.from_string("""{% extends "base.html" %}
{% block title %}{{ part }}: page not drawn{% endblock %}
{% block body %}
<nav><a href="{{ index|urlencode }}">← all parts</a> · <a href="{{ json_name|urlencode }}">part document (JSON)</a></nav>
<h1>{{ part }}</h1>
<p class="sub">The report could not draw this part's page</p>
<div class="error-box">{{ reason }}</div>
<p>The part document (JSON) holds the part's full results; the other parts' pages are drawn as usual.</p>
{% endblock %}
""")


def _notice(out: Path, row: Row, booklet: bool, reason: str) -> dict:
    """Write the page (and booklet page) of a part that could not be drawn; returns its
    stamp, which vouches for no key (the next render tries the part again) but lists the
    files, so that they are replaced or removed like any part's."""
    json_path = PurePosixPath(row.json)
    write_atomic(out / row.page, _NOTICE.render(version=__version__, part=row.part, reason=reason,
                                                 json_name=json_path.name,
                                                 index="../" * (len(json_path.parts) - 1) + "index.html"))
    pdf = None
    if booklet:
        pdf = PurePosixPath(ASSETS) / json_path.with_suffix(".pdf")
        write_notice_pages(row.part, "page not drawn", reason, out / pdf)
    stamp = {"key": None, "notice": reason, "page": row.page, "images": {}, "pdf": None if pdf is None else str(pdf),
             "index": None}
    write_atomic(_stamp_path(out, row), json.dumps(stamp, sort_keys=True) + "\n")
    return stamp


def _render_chunk(out: Path, tasks: list, limit_s: float, memory_limit_mb: float) -> list:
    """Render the parts of ``tasks`` [(row, key, old stamp, in booklet)] in a forked child,
    each within the limits (``isolation.isolated_map``; a part stopped at a limit or
    killing the child gets a notice, and a new child goes on with the next; a failed write
    fails the render); per part (new stamp, error or None, seconds)."""
    for row, _, _, _ in tasks:
        (out / row.page).parent.mkdir(parents=True, exist_ok=True)
        _stamp_path(out, row).parent.mkdir(parents=True, exist_ok=True)
    done = []
    with closing(isolated_map(lambda task: _render_part(out, *task), tasks, limit_s,
                              memory_limit_mb, what="report", reraise=(WriteError,))) as results:
        for (row, _, _, booklet), res in zip(tasks, results):
            if res["status"] == "ok":
                done.append((res["value"], None, res["seconds"]))
            else:
                reason = f"drawing the part's pages failed: {res['error']}"
                done.append((_notice(out, row, booklet, reason), reason, res["seconds"]))
    return done


def _remove_stale(out: Path, keep: set) -> None:
    """Files of parts no longer in the summary, found through their stamps."""
    for path in [p for p in (out / ASSETS).rglob("*.key") if p not in keep]:
        stamp = _read_stamp(path) or {}
        files = [stamp.get("page"), *(stamp.get("images") or {}).values(), stamp.get("pdf")]
        remove_stale([out / f for f in files if f] + [path], set())
def render_reports(out_dir, jobs: int = 1, pdf: str = "all", log=None, bar: bool | None = None,
                   time_limit_s: float | None = None, memory_limit_mb: float | None = None) -> dict:
    """Render the reports of the results folder ``out_dir``, redrawing only the parts
    whose documents changed (see the module docstring).

    jobs:            worker processes (joblib; -1 = all cores).
    pdf:             "all" (every part), "flagged" (flagged and failed parts only) or "none".
    log:             stream for progress (a bar on a terminal, else a line per part; None: quiet).
    bar:             force the progress bar on or off (default: on when ``log`` is a terminal).
    time_limit_s:    per-part limit of drawing a part's pages, seconds (default: the run's, run.json).
    memory_limit_mb: per-part memory limit of drawing them, MiB (default: the run's, run.json).
    Returns {"index": Path, "parts": [Path], "images": [Path], "pdf": Path | None,
    "rendered": [Path], "not_drawn": [part id]}: every part page and image of the report,
    the part pages that this call (re)wrote, and the parts drawn as a notice (a limit).
    """
    if pdf not in PDF_CHOICES:
        raise ValueError(f"pdf must be one of {', '.join(PDF_CHOICES)}, got {pdf!r}")
    out = Path(out_dir)
    run = load_run(out)
    limit_s = time_limit_s or run.run.get("time_limit_s") or DEFAULT_TIME_LIMIT_S
    memory_mb = memory_limit_mb or run.run.get("memory_limit_mb") or DEFAULT_MEMORY_LIMIT_MB
    rows = list(run.rows)
    in_pdf = [pdf == "all" or (pdf == "flagged" and r.flagged) for r in rows]
    keys = [digest(renderer_digest(), r.part, r.json, (out / r.json).read_bytes()) for r in rows]
    stamps = [_read_stamp(_stamp_path(out, r)) for r in rows]
    todo = [i for i, (k, s, b) in enumerate(zip(keys, stamps, in_pdf))
            if not _current(out, s, k) or (b and not _has_pdf(out, s))]
    redrawn = [out / rows[i].page for i in todo if not _current(out, stamps[i], keys[i])]
    chunks = [[(rows[i], keys[i], stamps[i], in_pdf[i]) for i in todo[j:j + CHUNK]] for j in range(0, len(todo), CHUNK)]
    progress = Progress(len(todo), log, bar, what="report")
    try:
        if chunks:
            n_jobs = jobs if len(chunks) > 1 else 1
            done = Parallel(n_jobs=n_jobs, return_as="generator")(
                delayed(_render_chunk)(out, c, limit_s, memory_mb) for c in chunks)
            parts = iter(todo)
            for chunk in done:
                for stamp, error, seconds in chunk:
                    i = next(parts)
                    stamps[i] = stamp
                    progress.part(rows[i].part, error, seconds)
        key_path = out / ASSETS / "report.key"
        _remove_stale(out, {_stamp_path(out, r) for r in rows} | {key_path})

        booklet = out / "report.pdf"
        if pdf == "none":  # before the index that no longer links it
            remove_stale([booklet, key_path], set())
            booklet = None
        else:
            chosen = [(r, s) for r, s, b in zip(rows, stamps, in_pdf) if b]
            title = f"Design review: {run.run.get('catalog', '')}"
            text = summary_text(run, [r for r, _ in chosen])
            key = digest(renderer_digest(), title, text, *(json.dumps(s, sort_keys=True) for _, s in chosen)) + "\n"
            if not booklet.is_file() or not key_path.is_file() or key_path.read_text(encoding="utf-8") != key:
                progress.note(f"report: joining the booklet of {len(chosen)} parts ({booklet})")
                key_path.unlink(missing_ok=True)
                release_workers()
                tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
                try:
                    summary = write_summary(run, [r for r, _ in chosen], tmp / "summary.pdf")
                    assemble([summary] + [out / s["pdf"] for _, s in chosen], booklet, title)
                finally:
                    shutil.rmtree(tmp, ignore_errors=True)
                write_atomic(key_path, key)
        index = out / "index.html"
        compare = _read_stamp(out / "compare.json")
        write_if_changed(index, render_index(run, booklet.name if booklet else None,
                                             {r.part: s.get("index") for r, s in zip(rows, stamps)}, compare))
    finally:
        progress.close()
    return {"index": index, "parts": [out / s["page"] for s in stamps],
            "images": [out / f for s in stamps for f in s["images"].values()], "pdf": booklet,
            "rendered": redrawn, "not_drawn": [r.part for r, s in zip(rows, stamps) if s.get("notice")]}

