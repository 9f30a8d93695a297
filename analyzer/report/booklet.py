"""The PDF design-review booklet: a summary page, then four pages per analysed part (its
figures and operator's table; how robust and how often: its centre-of-mass margin, its
probabilities, its poses and what would fix it; its class diagram; its operator's sheet;
one page per failed part), written with the small page writer of ``analyzer.report.pdf``.

A 3-D part's pages draw the same vector figures as its HTML page's SVG files (canvas.py);
a planar part's show its PNG figures, embedded as they are on disk.  Text is set in the
PDF standard fonts (nothing embedded).  Each part's pages are a small PDF of their own (cached beside the report,
see ``analyzer.report``); ``assemble`` joins the summary page and the parts' PDFs in
order with pikepdf.

Layout in inches from the page's top-left corner (the pdf module works in points).
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import pikepdf
from PIL import Image

from ..advice import advice_lines
from ..table_speed import ramp_words
from ..text import best_yield_lines, cycle_yield_lines, disagreement_lines, margin_lines
from .canvas import Canvas
from .draw import plain
from .model import PartView, RunView
from .numbers import deg, seconds, share, wobbles
from .numbers import faces as faces_label
from .pdf import A4, Document, Page, fit, save, text_width
from .sheets import DPI, clip
from .views import REST_VIEW, draw_view

PT = 72.0  # points per inch
PAGE_W, PAGE_H = A4[0] / PT, A4[1] / PT
CREATOR = "analyzer"
#: Booklet pages of an analysed part.
PAGES_PER_PART = 4
#: Parts listed on the summary page; the rest are in index.html.
SUMMARY_ROWS = 60
#: Left margin, width of a text line and the lowest a line may reach (inches).
MARGIN, BOTTOM = 0.05 * PAGE_W, PAGE_H - 0.4
LINE = PAGE_W - 2 * MARGIN
#: Part pages flow from the top: figures at their own size or smaller, centred, at most
#: WIDTH wide and as tall as their slot allows; the text follows them.
TOP, GAP, WIDTH = 1.0, 0.15, PAGE_W - 0.7
VIEWS_MAX_H, SPECTRUM_MAX_H, CLASSES_MAX_H, GRAPHS_MAX_H = 3.2, 3.4, 5.9, 2.2
MARGIN_MAX_H, ODDS_MAX_H, POSES_MAX_H = 3.0, 2.6, 2.4
#: Font sizes (points): page title, subtitle, summary table, part text, failure text.
TITLE, SUBTITLE, SUMMARY, MONO, BODY = 13, 8, 7, 7.5, 9


def pages_for(rows) -> int:
    """Pages the booklet will have for these rows (summary, 4 per ok part: figures, margins
    and odds, class diagram, operator's sheet; 1 per failed part)."""
    return 1 + sum(PAGES_PER_PART if r.status == "ok" else 1 for r in rows)


def _n(x) -> str:
    return "" if x is None else str(x)


def summary_text(run: RunView, rows) -> str:
    """The summary page's text (also what the booklet's key stamps)."""
    return "\n".join(sum(_summary_parts(run, rows), []))


def _summary_parts(run: RunView, rows) -> tuple:
    """(the lines above the table, the table's lines) of the summary page."""
    r = run.run
    t = run.totals
    # No run times: the booklet depends on the results alone, so re-running an unchanged
    # catalog leaves it as it is (index.html and run.json say when the run was).
    prose = [f"analyzer {r.get('analyzer_version', '')}",
             f"{t['parts']} parts: {t['ok']} analysed ({t['flagged']} flagged), {t['error']} failed; "
             f"{t['orientable']} can be oriented onto a single face",
             "planner: " + ", ".join(f"{k}={v}" for k, v in r.get("params", {}).items()),
             "feeder: " + ", ".join(f"{k}={v}" for k, v in r.get("feeder", {}).items()),
             "flags: " + (", ".join(f"{c} ×{n}" for c, n in run.flag_counts) or "none"), "",
             f"This booklet: {len(rows)} part(s), flagged and failed first, four pages each (figures, margins and "
             "odds, class diagram, operator's sheet; one if failed).", ""]
    head = (f"{'part':<36} {'status':<6} {'faces':>5} {'orient.':>7} {'wobbles':>7} {'window°':>8} {'reps':>5} "
            f"{'margin%':>7}  flags")
    lines = [head, "-" * len(head)]
    for row in rows[:SUMMARY_ROWS]:
        v = row.values
        win = "" if v.get("min_window_deg") is None or not v.get("shortest_len") else deg(v["min_window_deg"])
        margin = "" if v.get("com_margin_feeder_pct") is None else f"{v['com_margin_feeder_pct']:.3g}"
        lines.append(f"{clip(row.part, 36):<36} {row.status:<6} {_n(v.get('n_faces')):>5} "
                     f"{_n(v.get('n_orientable')):>7} {_n(v.get('shortest_len')):>7} {win:>8} "
                     f"{_n(v.get('repetitions')):>5} {margin:>7}  " + clip(", ".join(row.flags), 36))
    if len(rows) > SUMMARY_ROWS:
        lines.append(f"… and {len(rows) - SUMMARY_ROWS} more parts (see index.html)")
    return prose, lines


def write_summary(run: RunView, rows, path: Path) -> Path:
    """The booklet's first page: run, totals, flag counts and the parts it contains."""
    doc = Document()
    page = _header(doc.page(), "Parts-feeder design review", f"catalog {run.run.get('catalog', '')}")
    # The lines above the table wrap (the settings and flags of a run run long; clipped,
    # a feeder's min_yield was lost); the table's rows keep their columns and are clipped.
    prose, table = _summary_parts(run, rows)
    wrapped = [piece for line in prose for piece in _hard_wrap(line, "Courier", SUMMARY, LINE * PT)]
    _lines(page, 1.17, "\n".join(wrapped + table), "Courier", SUMMARY)
    return doc.save(path, Creator=CREATOR)


def assemble(parts: list, path: Path, title: str) -> Path:
    """Concatenate the PDFs ``parts`` (in order) into ``path`` atomically.  Each source is
    closed once its pages are copied, so at most one is open at a time."""
    with pikepdf.new() as out:
        for p in parts:
            with pikepdf.open(p) as src:
                out.pages.extend(src.pages)
        return save(out, path, Title=title, Creator=CREATOR)


def _header(page: Page, title: str, subtitle: str) -> Page:
    """The page's title and subtitle, never cut: the title shrinks to fit its line (down
    to 8 points), then breaks into lines; the subtitle breaks into lines."""
    size = TITLE
    while size > 8 and text_width(title, "Helvetica-Bold", size) > LINE * PT:
        size -= 0.5
    y = 0.41 * PT - (TITLE - size) * 0.5
    for line in _hard_wrap(title, "Helvetica-Bold", size, LINE * PT)[:3]:
        page.text(MARGIN * PT, y, line, "Helvetica-Bold", size)
        y += 1.15 * size
    y = max(y + 2, 0.70 * PT)
    for line in _hard_wrap(subtitle, "Helvetica", SUBTITLE, LINE * PT)[:2]:
        page.text(MARGIN * PT, y, line, "Helvetica", SUBTITLE, grey=0.25)
        y += 1.15 * SUBTITLE
    return page


def _hard_wrap(text: str, font: str, size: float, width: float) -> list:
    """Lines of ``text`` no wider than ``width`` points: broken at spaces, and a word wider
    than a line broken between characters (nothing is dropped)."""
    lines = []
    for word in text.split(" "):
        trial = f"{lines[-1]} {word}" if lines else word
        if lines and text_width(trial, font, size) <= width:
            lines[-1] = trial
            continue
        while text_width(word, font, size) > width:
            cut = max(1, max(i for i in range(1, len(word) + 1) if text_width(word[:i], font, size) <= width))
            lines.append(word[:cut])
            word = word[cut:]
        lines.append(word)
    return lines


def _lines(page: Page, top: float, text: str, font: str, size: float) -> None:
    """``text`` from ``top`` (inches), each line clipped to the page's width, the lines
    that would reach below BOTTOM cut."""
    page.text(MARGIN * PT, top * PT, "\n".join(fit(line, font, size, LINE * PT) for line in text.split("\n")),
              font, size, bottom=BOTTOM * PT)


def _figure(page: Page, png: Path | None, top: float, max_h: float) -> float:
    """Place ``png`` (or nothing) centred with its top ``top`` inches below the page's, at
    its own size (DPI pixels per inch) or smaller to fit WIDTH x ``max_h``; returns where
    the next thing goes."""
    if png is None:
        return top
    with Image.open(png) as im:
        w, h = im.size
    scale = min(1.0, WIDTH * DPI / w, max_h * DPI / h)
    w_in, h_in = w * scale / DPI, h * scale / DPI
    page.image(png, (PAGE_W - w_in) / 2 * PT, top * PT, w_in * PT, h_in * PT)
    return top + h_in + GAP


def write_notice_pages(part: str, subtitle: str, text: str, path: Path) -> None:
    """A part's one booklet page saying why it has no other (e.g. its pages could not be
    drawn within the report's limits)."""
    doc = Document()
    _lines(_header(doc.page(), part, subtitle), 1.17, textwrap.fill(text, 95), "Helvetica", BODY)
    doc.save(path, Creator=CREATOR)


def _drawing(page: Page, canvas, top: float, max_h: float) -> float:
    """Place a vector figure centred, ``top`` inches below the page's top, at most WIDTH
    wide and ``max_h`` inches tall (never enlarged); returns where the next thing goes."""
    if canvas is None:
        return top
    scale = min(1.0, WIDTH * PT / canvas.width, max_h * PT / canvas.height)
    page.drawing(canvas, (PAGE_W * PT - canvas.width * scale) / 2, top * PT, scale)
    return top + canvas.height * scale / PT + GAP


def write_part_pages(view: PartView, images: dict, path: Path, figs: dict | None = None) -> int:
    """Write the part's booklet pages to the PDF ``path`` (atomically): a 3-D part's from
    its vector figures ``figs`` (sheets.part_figures; drawn here if None), a planar part's
    from its PNG files ``images`` ({kind: Path}), then the operator's sheet; returns the
    number of pages."""
    doc = Document()
    if not view.ok:
        page = _header(doc.page(), view.row.part, "analysis failed")
        src = (view.doc.get("source") or {}).get("file", "")
        _lines(page, 1.17, "Error:\n" + textwrap.fill(str(view.doc.get("error", "")), 95)
               + f"\n\nSource file: {src}", "Helvetica", BODY)
        doc.save(path, Creator=CREATOR)
        return len(doc.pages)
    planar = bool(view.doc.get("planar"))
    if not planar and figs is None:
        from .sheets import part_figures
        figs = part_figures(view)

    def place(page, kind, top, max_h):
        if planar:
            return _figure(page, images.get(kind), top, max_h)
        return _drawing(page, figs.get(kind), top, max_h)
    page = _header(doc.page(), view.row.part, _subtitle(view))
    top = place(page, "spectrum", place(page, "views", TOP, VIEWS_MAX_H), SPECTRUM_MAX_H)
    _lines(page, top, _operator_text(view), "Courier", MONO)
    page = _header(doc.page(), view.row.part, "how robust and how often: centre-of-mass margin, probabilities, poses, "
                   "what would fix it")
    top = TOP
    for kind, max_h in (("margin", MARGIN_MAX_H), ("odds", ODDS_MAX_H), ("poses", POSES_MAX_H)):
        top = _drawing(page, None if planar else figs.get(kind), top, max_h)
    _lines(page, top, _robust_text(view), "Courier", MONO)
    graphs = "graphs" in (images if planar else figs)
    page = _header(doc.page(), view.row.part, "class diagram, transition graphs, orientable faces"
                   if graphs else "class diagram, orientable faces")
    top = place(page, "graphs", place(page, "classes", TOP, CLASSES_MAX_H), GRAPHS_MAX_H)
    _lines(page, top, _orientable_text(view), "Courier", MONO)
    operator_sheet(doc.page(), view, figs)
    doc.save(path, Creator=CREATOR)
    return len(doc.pages)


def write_sheet(view: PartView, figs: dict | None, path: Path) -> Path:
    """The part's operator's sheet as a PDF of its own (one page)."""
    doc = Document()
    operator_sheet(doc.page(), view, figs)
    return doc.save(path, Creator=CREATOR)


def operator_sheet(page: Page, view: PartView, figs: dict | None) -> Page:
    """One printable page for the shop floor: what to set, how many times, what to expect,
    what to do if it does not work.  Large type; the part resting as it should end."""
    _header(page, f"Operator's sheet: {view.row.part}", "set the feeder as below; the steps are in order")
    y = 1.05
    for line in sheet_lines(view):
        size, font = (12, "Helvetica-Bold") if line.startswith("#") else (10.5, "Helvetica")
        text = line.lstrip("# ")
        for part in textwrap.wrap(text, 86 if size > 11 else 100) or [""]:
            page.text(MARGIN * PT, y * PT, fit(part, font, size, LINE * PT), font, size)
            y += 1.3 * size / PT
        if line.startswith("#"):
            y += 0.04
    if figs and figs.get("views") is not None:
        if view.final:
            c = Canvas(300, 200)
            draw_view(c, view, (0, 0, 300, 200), *REST_VIEW, rest_on=view.final[0], labels=(),
                      heading=f"the part at the end: resting on face {view.final[0]}")
            _drawing(page, c, y + 0.15, 3.2)
    return page


def _g(x) -> str:
    return "?" if x is None else f"{x:g}"


def _times(n) -> str:
    return "until the part stops changing faces" if n is None else "once" if n == 1 else f"{n} times"


def sheet_lines(view: PartView) -> list:
    """The operator's sheet as lines ('# ' starts a heading)."""
    doc = view.doc
    fd = doc.get("feeder", {})
    planar = bool(doc.get("planar"))
    move = "tilt" if planar else "wobble"
    out = ["# What to set",
           f"Feeder: tilt accuracy {_g(fd.get('tilt_accuracy_deg'))} deg, maximum tilt "
           f"{_g(fd.get('max_tilt_deg'))} deg, at most {_g(fd.get('max_wobbles'))} {move}s."]
    if view.best is None:
        out += ["No sequence of tilts orients this part: do not run it on this feeder; ask the design engineer "
                "(the part page says why)."]
        return out
    if not view.best.get("feasible", True):
        out.append("WARNING: this feeder cannot hold the plan below (see 'If it does not work'); run it only on a "
                   "feeder within the limits the design engineer gives.")
    if not view.steps:
        out += [f"No {move} needed: the part already ends on {faces_label(view.final)} from any resting face."]
    for st in view.steps:
        side = ""
        if planar:
            side = " to the left" if st.tilt < 0 else " to the right"
            how = "then set the table flat"
        elif st.odds:
            how = (f"wobble {_times(st.repetitions)} at {deg(abs(st.tilt))} deg (rock the table about every "
                   "horizontal direction), then set the table flat")
        else:
            how = ("rock the table about every horizontal direction until the part stops changing faces, "
                   "then set the table flat")
        keep = ""
        if st.has_robust and st.robust is not None:
            keep = f"; best {deg(st.robust[0])}-{deg(st.robust[1])} deg, which also works for a part whose weight is a little off"
        out.append(f"Step {st.number}: set the table to {deg(abs(st.tilt))} deg{side} (any tilt "
                   f"{deg(min(abs(st.lo), abs(st.hi)))}-{deg(max(abs(st.lo), abs(st.hi)))} deg works{keep}); {how}.")
    if view.steps and "table_speed" in doc:
        words = ramp_words(doc["table_speed"])
        out.append(plain(f"At every step, {words}."))
    out += ["# How many times"]
    if view.odds and view.steps:
        best = view.best
        per = ", ".join(f"step {st.number} {_times(st.repetitions)}" for st in view.steps)
        out.append(f"Wobble {per}: {wobbles(best['repetitions'])} per part, {seconds(best['cycle_s'])} per part at "
                   f"{_g(fd.get('wobble_s'))} s a wobble. Most parts settle sooner ({best['expected_wobbles']:.3g} wobbles "
                   f"on average); the count makes {share(fd.get('settle_probability'))} of them settle.")
    else:
        out.append(f"Each step once, in order: {len(view.steps)} {move}(s) per part.")
    out += ["# What to expect",
            f"After the last step the part rests on {faces_label(view.final)} (the picture below)."]
    if view.odds:
        out.append(plain(_ends_text(view)[0].upper() + _ends_text(view)[1:]) + "; the rest are still on other faces "
                   "and go round again.")
    sim = doc.get("simulation")
    if sim:
        out.append(f"In a simulated replay (MuJoCo) it ended as planned from {sim['success']} of {sim['starts']} starts.")
    out += ["# If it does not work"]
    acc = fd.get("tilt_accuracy_deg")
    out.append("Check the table's tilt against the window of the step: it must stay inside it "
               + ("." if acc is None else f"(the feeder holds a tilt to +/-{acc / 2:g} deg)."))
    out.append("If the part ends on another face, start again from step 1: the steps work from any resting face.")
    flags = doc.get("flags", [])
    for f in flags[:4]:
        out.append(plain(f"Known problem ({f['code']}): {f['reason']}."))
    if flags and advice_lines(doc):
        out.append("The design engineer has advice on what would fix it (the part page, 'What would fix it').")
    out.append(f"Still wrong: stop and report part '{view.row.part}' to the design engineer.")
    return out


def _wrapped(text: str, first: str = "  ", rest: str = "    ", width: int = 110) -> list:
    return textwrap.wrap(plain(text), width, initial_indent=first, subsequent_indent=rest)


def _robust_text(view: PartView) -> str:
    """The margins, the probabilities, the feeder's own outcomes and the advice, as text."""
    doc, best = view.doc, view.best or {}
    lines = []
    margin = margin_lines(doc, best) if view.margin is not None and not doc.get("planar") else []
    if margin:
        lines += ["How far the centre of mass may be off:"] + [x for m in margin for x in _wrapped(m.strip())]
    elif view.margin is not None:
        m = view.margin
        lines += ["How far the centre of mass may be off:",
                  *_wrapped(f"COM margin {m['radius']:.4g} ({100 * m['relative']:.3g} % of the part's size); "
                            f"limited by: {m['limit']}")]
    if view.odds:
        lines += ["", "How often and how long:", *_wrapped(_ends_text(view)),
                  *_wrapped(f"{wobbles(best['repetitions'])} per part ({best['expected_wobbles']:.3g} expected), "
                            f"{seconds(best['cycle_s'])} per part at {_g(doc['feeder'].get('wobble_s'))} s a wobble")]
        lines += [x for d in disagreement_lines(doc, best) for x in _wrapped(d, "  ! ", "    ")]
    outcomes = doc.get("feasible_outcomes") or []
    if [o["faces"] for o in outcomes] != [o["faces"] for o in doc.get("outcomes", [])]:
        lines += ["", "Within this feeder's limits, the smallest sets of faces it can drive the part to:"]
        for o in outcomes[:6]:
            tilts = ", ".join(f"{deg(t)}°" for t in o["tilts_deg"]) or "none"
            lines += _wrapped(f"{faces_label(o['faces'], 12)}: {o['length']} wobble(s), tilts {tilts}")
    advice = advice_lines(doc) if "advice" in doc else []
    if advice:
        lines += ["", "What would fix it (each checked by planning the part again):"]
        for a in advice[:6]:
            lines += _wrapped(a, "  - ", "    ")
    sim = doc.get("simulation")
    if sim:
        lines += ["", "Simulated replay (MuJoCo):", *_wrapped(
            f"ended as planned from {sim['success']} of {sim['starts']} starts, {sim['wobbles_per_step']} wobbles a "
            f"step; {sim['wobbles_outside_model']} of {sim['wobbles']} wobbles outside the plan's model")]
    # (Last: the lines a full page cuts are those of the poses the strategy does not aim at.)
    for block in (best_yield_lines(doc), cycle_yield_lines(doc)):
        if block:
            lines += ["", *_wrapped(block[0], "", "  ")] + [x for b in block[1:] for x in _wrapped(b.strip(), "  - ", "    ")]
    return "\n".join(lines) or "No centre-of-mass margin, probabilities or advice in this part's document."


def _ends_text(view: PartView) -> str:
    """'ends on face 0 in 99.93 % of parts' (several faces: each with its share)."""
    best = view.best
    final = dict(best["steps"][-1]["distribution"]) if best.get("steps") else dict(view.doc["start_distribution"])
    faces = sorted(best["faces"], key=lambda f: -final.get(f, 0.0))
    if len(faces) == 1:
        return f"ends on face {faces[0]} in {share(best['yield'])} of parts"
    split = ", ".join(f"face {f} {share(final.get(f, 0.0))}" for f in faces[:6])
    return f"ends on one of faces {faces_label(faces, 12)} in {share(best['yield'])} of parts ({split})"


def _subtitle(view: PartView) -> str:
    flags = ", ".join(f["code"] for f in view.doc.get("flags", [])) or "no flags"
    best = (f"best: {len(view.steps)} wobble(s) to {faces_label(view.final)}" if view.best is not None
            else "no strategy")
    return f"{view.n} hull faces, {int(view.stable.sum())} resting; {best}; {flags}"


def _operator_text(view: PartView) -> str:
    lines = [*_wrapped(f"Strategy for the operator ({view.best_reason})", "", "  "), "",
             f"{'step':>4}  {'set tilt to':>11}  {'window (deg)':>17}  {'wobble':<12}  part then rests on one of",
             f"{'0':>4}  {'0° (flat)':>11}  {'':>17}  {'':<12}  {faces_label(view.doc['initial'], 12)}"]
    for st in view.steps:
        window = f"{deg(st.lo)} – {deg(st.hi)}"
        times = "" if not st.odds else "many times" if st.repetitions is None else _times(st.repetitions)
        lines.append(f"{st.number:>4}  {deg(st.tilt):>10}°  {window:>17}  {times:<12}  {faces_label(st.after, 12)}")
    if view.best is None:
        lines.append("no strategy found")
    elif not view.best.get("feasible", True):
        lines.append("NOT within this feeder's limits (see the flags)")
    if view.odds:
        best = view.best
        lines += [""] + _wrapped(f"{_ends_text(view)}; {wobbles(best['repetitions'])} per part "
                                 f"({best['expected_wobbles']:.3g} expected), {seconds(best['cycle_s'])} per part", "", "  ")
    flags = view.doc.get("flags", [])
    lines += ["", "Flags:" if flags else "Flags: none"]
    for f in flags[:8]:
        lines += _wrapped(f"{f['code']}: {f['reason']}")[:3]
    notes = view.doc.get("notes")
    if notes:
        lines += [""] + textwrap.wrap("Notes: " + str(notes), 110)[:4]
    return "\n".join(lines)


def _orientable_text(view: PartView) -> str:
    rows = view.doc.get("orientable_faces", [])
    lines = [f"Orientable faces ({len(rows)}): shortest strategy to each", ""]
    for o in rows[:14]:
        steps = ", ".join(f"{deg(t)}°" for t in o["tilts_deg"]) or "none"
        lines.append(f"  face {o['face']:>4}: {o['length']} wobble(s), tilts {steps}; "
                     f"narrowest window {deg(o['min_window_deg'])}°")
    if len(rows) > 14:
        lines.append(f"  … and {len(rows) - 14} more (see the part page)")
    if not rows:
        lines.append("  none: no strategy leaves the part on a single face")
    return "\n".join(lines)
