"""Catalog runs' ``--simulate flagged|all|none``: a part's plan replayed inside its own
analysis, within the per-part time limit, into the document's ``simulation`` field.

The task (pipeline._task) carries ``simulate`` = {"mode", "wobbles", "seed",
"time_limit_s"} only when the mode is not "none" (so the cache keys of a plain run do not
change), and ``gif``, where the part's animation goes (outside the cache key).
"""
from __future__ import annotations

from pathlib import Path

from ..analyze import PartPlan
from ..flags import simulation_flag
from ..meshio import load_mesh

MODES = ("none", "flagged", "all")

#: Of the part's time limit, the share the replay may start new starts in (the rest is
#: for the start under way, the animation and writing the result).
TIME_SHARE = 0.6


def add_simulation(doc: dict, plan: PartPlan, task: dict, elapsed_s: float) -> None:
    """Replay ``plan`` and store the result as ``doc["simulation"]`` (None when the plan
    has no strategy), if the task asks for it and, in "flagged" mode, the part is flagged."""
    sim = task.get("simulate")
    if not sim or sim["mode"] == "none" or (sim["mode"] == "flagged" and not doc["flags"]):
        return
    from .run import simulate_plan

    budget = max(0.0, TIME_SHARE * sim["time_limit_s"] - elapsed_s)
    gif = task.get("gif")
    result = simulate_plan(plan, load_mesh(task["file"]), task["file"], wobbles=sim["wobbles"], seed=sim["seed"],
                           time_limit_s=budget, gif=gif)
    if result is None:
        doc["simulation"] = None
        return
    out = result.to_dict()
    if gif is not None and result.starts and Path(gif).is_file():
        out["animation"] = Path(gif).name  # beside the part's page and document
    doc["simulation"] = out
    flag = simulation_flag(doc)
    if flag is not None:  # the last of flags.CODES: the flags stay in that order
        doc["flags"] = doc["flags"] + [flag]
