"""analyzer.simulate: the pure parts (face identification, wobble profile, what the plan
allows, results), a replay that works, determinism, and the CLI (with and without MuJoCo).

The simulator-trust checks are in test_simulate_trust.py."""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analyzer import analyze_part, wobble_kernel
from analyzer.cli import main
from analyzer.probability import replay_odds
from analyzer.shapes import convex_mesh, random_polytope
from analyzer.simulate.orientation import face_down, face_tolerances, resting_face, resting_rotation
from analyzer.simulate.results import ReplayResult, StartResult, WobbleRecord
from analyzer.simulate.schedule import Schedule, recommended_schedule
from analyzer.simulate.wobble import G, Wobble

DEMO = Path(__file__).resolve().parent.parent / "catalogs" / "demo"


def polytope_plan(seed: int):
    return analyze_part(convex_mesh(random_polytope(np.random.default_rng(seed), 14)))


# -- face identification ---------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), yaw=st.floats(0, 2 * math.pi), pick=st.integers(0, 10_000),
       wiggle=st.floats(0, 0.99))
def test_face_identification_round_trip(seed, yaw, pick, wiggle):
    """Resting a part on face f (any yaw), then tipping it by less than f's tolerance
    about a random horizontal axis, identifies f; beyond every tolerance it is none."""
    plan = polytope_plan(seed)
    f = pick % plan.faces.n
    normals = plan.faces.normals
    tol = face_tolerances(normals, plan.faces.edges, math.radians(1.0))
    r = resting_rotation(normals[f], yaw)
    np.testing.assert_allclose(r @ normals[f], [0, 0, -1], atol=1e-12)
    assert face_down(normals, r) == (f, pytest.approx(0.0, abs=1e-6))
    axis = np.array([math.cos(pick), math.sin(pick), 0.0])
    tipped = Rotation.from_rotvec(axis * wiggle * tol[f]).as_matrix() @ r
    assert resting_face(normals, tol, tipped) == f
    # Halfway to the nearest neighbour's normal no face is flat on the table.
    nbrs = [j for i, j in plan.faces.edges if i == f] + [i for i, j in plan.faces.edges if j == f]
    j = max(nbrs, key=lambda j: normals[j] @ normals[f])
    half = Rotation.from_rotvec(np.cross(r @ normals[f], r @ normals[j]) / np.linalg.norm(
        np.cross(r @ normals[f], r @ normals[j])) * 0.5 * math.acos(np.clip(normals[j] @ normals[f], -1, 1)))
    assert resting_face(normals, tol, half.as_matrix() @ r) is None


def test_face_tolerance_is_a_third_of_the_nearest_dihedral():
    normals = np.array([[0, 0, -1.0], [math.sin(0.3), 0, -math.cos(0.3)], [0, 1.0, 0]])
    edges = np.array([[0, 1], [0, 2]])
    np.testing.assert_allclose(face_tolerances(normals, edges, 1.0), [0.1, 0.1, math.pi / 6])
    np.testing.assert_allclose(face_tolerances(normals, edges, 0.05), [0.05, 0.05, 0.05])


# -- the wobble ---------------------------------------------------------------------------
def test_wobble_profile():
    w = Wobble(tilt=0.6, azimuth=2.0, ramp_s=2.0, hold_s=0.5)
    assert w.duration == 4.5
    assert w.angle(0) == w.angle(4.5) == 0.0
    assert w.angle(1.0) == pytest.approx(0.3)            # half-way up the cosine ramp
    assert w.angle(2.0) == w.angle(2.5) == pytest.approx(0.6)
    assert w.angle(3.5) == pytest.approx(0.3)
    eps = 1e-5  # the ramp starts and ends at zero rate
    assert w.angle(eps) < 1e-8 and w.angle(2 - eps) > 0.6 - 1e-8
    g = w.gravity(2.2)
    assert np.linalg.norm(g) == pytest.approx(G)
    assert math.degrees(math.acos(-g[2] / G)) == pytest.approx(math.degrees(0.6))
    assert math.atan2(g[1], g[0]) == pytest.approx(2.0)  # downhill towards the azimuth


# -- what the plan allows ------------------------------------------------------------------
def naive_allowed(plan, face, action):
    """Resting faces reachable from ``face`` through transitions of angle at most action's
    level, straight from the transition angles (not the class hierarchy)."""
    t, sp = plan.transitions, plan.spectrum
    limit = -math.inf if action == 0 else sp.levels[action - 1]
    resting = {f for f in range(plan.faces.n) if not np.any((t.src == f) & np.isneginf(t.angle))}
    seen, todo = {face}, [face]
    while todo:
        u = todo.pop()
        for v in t.dst[(t.src == u) & (t.angle <= limit)].tolist():
            if v not in seen:
                seen.add(v)
                todo.append(v)
    return frozenset(seen & resting)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_allowed_transitions_match_the_angles(seed):
    plan = polytope_plan(seed)
    schedule = Schedule(plan, (), ())
    for action in range(plan.spectrum.m + 1):
        for face in schedule.resting:
            assert schedule.allowed(face, action) == naive_allowed(plan, face, action)


def test_recommended_schedule_is_the_plans_strategy():
    plan = analyze_part(DEMO / "misc" / "tetrahedron.stl")
    s = recommended_schedule(plan)
    (strategy,) = [st for face, st in plan.orientable if face == 0]
    assert [x.action for x in s.steps] == list(strategy.actions) and s.outcome == (0,)
    # The tilt probability.py chose inside the robust window (58.45 deg, its middle, before).
    assert math.degrees(s.steps[0].tilt) == pytest.approx(math.degrees(plan.spectrum.tilt[strategy.actions[0]]))
    assert math.degrees(s.steps[0].tilt) == pytest.approx(58.63, abs=0.01)
    assert s.expected(1)[-1] == {0} and s.resting == (0, 1, 2, 3)


# -- results -------------------------------------------------------------------------------
def record(step, before, after, allowed):
    return WobbleRecord(step, 0.0, before, after, allowed, True, 0.0, 0, True)


def test_results_counts():
    a = StartResult(1, 1, (0,), (True,), (2,), True, (record(0, 1, 2, True), record(0, 2, 0, True)))
    b = StartResult(2, 2, (3,), (False,), (1,), False, (record(0, 2, 3, False), record(0, 3, 3, True)))
    r = ReplayResult("p", "physical", "mujoco", (5,), (0.5,), (0,), 2, 0, (a, b))
    d = r.to_dict()
    assert (d["success"], d["starts"], d["success_rate"], d["step_success_rate"]) == (1, 2, 0.5, [0.5])
    assert d["wobbles"] == 4 and d["wobbles_outside_model"] == 1
    assert d["outside_model"] == [{"step": 0, "from": 2, "to": 3, "count": 1}]
    assert d["tilts_deg"] == [round(math.degrees(0.5), 9)]
    assert d["model_success_rate"] is None and d["outside_kernel"] is None  # (made without a plan's odds)


# -- MuJoCo (the test extra installs it) ---------------------------------------------------
def r_plan():
    from analyzer.meshio import load_mesh

    return analyze_part(load_mesh(DEMO / "misc" / "tetrahedron.stl"))


def tetrahedron_replay(seed, wobbles, gif=None):
    from analyzer.meshio import load_mesh
    from analyzer.simulate.run import simulate_plan

    mesh = load_mesh(DEMO / "misc" / "tetrahedron.stl")
    return simulate_plan(analyze_part(mesh), mesh, "tetrahedron", wobbles=wobbles, seed=seed, gif=gif)


def test_tetrahedron_replay_ends_as_planned():
    """The tetrahedron's one wobble at 58.63 deg: every transition MuJoCo makes is one the
    plan allows, and starts end on face 0 (a start that never left its face in 15 random
    directions would be the only miss)."""
    r = tetrahedron_replay(seed=0, wobbles=15)
    d = r.to_dict()
    assert d["starts"] == 4 and d["wobbles"] == 60 and d["wobbles_unhealthy"] == 0
    assert d["wobbles_outside_model"] == 0
    assert all(s.placed == s.start for s in r.starts)
    start0, others = r.starts[0], r.starts[1:]
    assert start0.start == 0 and start0.success and start0.settled_in == (0,)  # never leaves face 0
    # Every other start that moved ended on 0, and moving is what it took.
    assert all(s.success == (s.settled_in[0] > 0) for s in others)
    assert d["success"] >= 3
    # Beside it, what the plan's own kernel expects of the same starts and wobbles.
    plan = r_plan()
    assert d["model_success_rate"] == pytest.approx(replay_odds(plan, r.tilts, (0,), 15, [0, 1, 2, 3]), abs=1e-6)
    # And the moves the kernel at the tilt gives no probability: exactly those listed.
    kern = wobble_kernel(plan, math.degrees(r.tilts[0]))
    moves = {(w.before, w.after) for w in r.all_wobbles() if w.at_rest and w.before is not None}
    zero = {(e["from"], e["to"]) for e in d["outside_kernel"]}
    assert zero == {(a, b) for a, b in moves if kern[a, b] == 0}
    assert d["wobbles_outside_kernel"] == sum(e["count"] for e in d["outside_kernel"])


def test_random_drops_start_on_resting_faces():
    from analyzer.meshio import load_mesh
    from analyzer.simulate.run import simulate_plan

    mesh = load_mesh(DEMO / "misc" / "tetrahedron.stl")
    r = simulate_plan(analyze_part(mesh), mesh, "tetrahedron", wobbles=1, drops=3, seed=5)
    assert len(r.starts) == 3 and all(s.start is None for s in r.starts)
    assert all(s.placed in (0, 1, 2, 3) for s in r.starts)  # every face of a tetrahedron rests
    assert len({s.wobbles[0].azimuth for s in r.starts}) == 3  # each drop its own random stream
    # Random drops: the model's odds from its start distribution.
    plan = analyze_part(mesh)
    assert r.model_success_rate == pytest.approx(replay_odds(plan, r.tilts, r.outcome, 1), abs=1e-12)


def test_same_seed_same_result_and_seeds_differ():
    a, b, c = (tetrahedron_replay(seed, wobbles=2) for seed in (3, 3, 4))
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert a.all_wobbles() == b.all_wobbles()  # every azimuth, face and energy figure
    assert [w.azimuth for w in a.all_wobbles()] != [w.azimuth for w in c.all_wobbles()]


def test_cli_simulate_json_and_gif(tmp_path, capsys):
    gif = tmp_path / "replay.gif"
    assert main(["simulate", str(DEMO / "misc" / "tetrahedron.stl"), "--wobbles", "1", "--json",
                 "--gif", str(gif)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["starts"] == 4 and doc["wobbles_per_step"] == 1 and doc["strategy"] == [7]
    from PIL import Image

    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames > 10 and max(im.size) <= 240


def test_the_replay_runs_at_the_speed_the_plans_model_asks_for(capsys):
    """A dynamic-model plan is replayed at the ramp its plans were validated at (20 s at
    the simulator's 1 m: table_speed.MIN_RAMP_T0 natural times), a quasi-static one at the
    simulator's 2 s; --ramp sets it; the result and the text say which."""
    from analyzer import PlanParams
    from analyzer.meshio import load_mesh
    from analyzer.simulate.mujoco_model import SETTINGS
    from analyzer.simulate.run import plan_settings
    from analyzer.table_speed import MIN_RAMP_T0

    mesh = load_mesh(DEMO / "misc" / "tetrahedron.stl")
    dynamic = analyze_part(mesh, params=PlanParams(model="dynamic", advice_budget=0))
    assert plan_settings(dynamic).ramp_s == pytest.approx(MIN_RAMP_T0 * math.sqrt(SETTINGS.size / G))
    assert plan_settings(dynamic).ramp_s == pytest.approx(20.0)
    assert plan_settings(analyze_part(mesh)).ramp_s == SETTINGS.ramp_s == 2.0
    assert plan_settings(dynamic, ramp_s=3.5).ramp_s == 3.5
    with pytest.raises(ValueError, match="positive number of seconds"):
        plan_settings(dynamic, ramp_s=float("nan"))
    path = str(DEMO / "misc" / "tetrahedron.stl")
    assert main(["simulate", path, "--model", "dynamic", "--wobbles", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ramp_s"] == pytest.approx(20.0) and doc["size_m"] == SETTINGS.size
    assert doc["ramp_t0"] == pytest.approx(MIN_RAMP_T0, abs=1e-3)
    assert main(["simulate", path, "--model", "dynamic", "--wobbles", "1", "--ramp", "2"]) == 0
    out = capsys.readouterr().out
    assert "ramps of 2 s for the part scaled to 1 m across: 6.26 natural times" in out
    assert "faster than the 62.6 the dynamic model's plans are validated at" in out


class _StillTable:
    """An engine whose part never moves: it rests where it was placed."""

    def place(self, rotation, lift=0.0):
        self.r = rotation

    def rotation(self):
        return self.r

    def settle(self):
        return _HEALTHY, True

    def wobble(self, w):
        return _HEALTHY, True


class _Health:
    energy_gain, resets = 0.0, 0

    def ok(self, settings):
        return True


_HEALTHY = _Health()


def test_each_step_its_own_wobbles():
    """wobbles=(3, 5): the first step wobbles 3 times, the second 5, the model's odds are
    those of 3 then 5 wobbles (the kernels' powers in turn), and the result says so."""
    from analyzer.simulate.mujoco_model import SETTINGS
    from analyzer.simulate.replay import replay, step_counts

    plan = analyze_part(convex_mesh(random_polytope(np.random.default_rng(21), 16)))
    schedule = recommended_schedule(plan)
    assert len(schedule.steps) == 2
    r = replay(_StillTable(), schedule, "B", wobbles=(3, 5), settings=SETTINGS)
    assert r.wobbles_per_step is None and r.step_wobbles == (3, 5)
    assert all([w.step for w in s.wobbles] == [0] * 3 + [1] * 5 for s in r.starts)
    p = np.eye(plan.faces.n)[list(schedule.resting)]
    for step, count in zip(schedule.steps, (3, 5)):
        p = p @ np.linalg.matrix_power(wobble_kernel(plan, math.degrees(step.tilt)), count)
    assert r.model_success_rate == pytest.approx(p[:, list(schedule.outcome)].sum(axis=1).mean(), abs=1e-12)
    d = r.to_dict()
    assert d["wobbles_per_step"] is None and d["step_wobbles"] == [3, 5] and d["wobbles"] == 8 * len(r.starts)
    assert replay(_StillTable(), schedule, "B", wobbles=4, settings=SETTINGS).to_dict()["step_wobbles"] == [4, 4]
    for bad, steps in ((0, 2), ((3,), 2), ((3, 0), 2), (0, 0)):
        with pytest.raises(ValueError, match="at least 1"):
            step_counts(bad, steps)
    assert step_counts(7, 0) == () and step_counts((2, 9), 2) == (2, 9)


def test_cli_simulate_wobbles_as_the_plan_says(tmp_path, capsys):
    """--wobbles plan: each step repeated as often as the plan's repetitions say."""
    import trimesh

    from analyzer.serialize import plan_to_dict

    path = tmp_path / "brick.stl"
    trimesh.creation.box(extents=(1, 2, 3)).export(path)
    reps = [s["repetitions"] for s in plan_to_dict(analyze_part(str(path)))["recommended"]["steps"]]
    assert main(["simulate", str(path), "--wobbles", "plan", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["step_wobbles"] == reps and doc["wobbles"] == doc["starts"] * sum(reps)
    with pytest.raises(SystemExit):
        main(["simulate", str(path), "--wobbles", "plans"])
    assert "--wobbles must be a positive whole number" in capsys.readouterr().err


def test_cli_simulate_without_mujoco(monkeypatch, capsys):
    """With MuJoCo missing, one line naming the extra, exit 2."""
    for name in [m for m in sys.modules if m.startswith("analyzer.simulate")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert main(["simulate", str(DEMO / "misc" / "tetrahedron.stl")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'sim' extra" in err[0] and "pip install" in err[0]


def test_cli_rejects_bad_counts(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", str(DEMO / "misc" / "tetrahedron.stl"), "--wobbles", "0"])
    assert "--wobbles must be a positive whole number" in capsys.readouterr().err


def test_with_tilt_moves_one_step_only():
    """A scan replays the strategy with one step's tilt moved: that step's action and
    window stay, every other step keeps the plan's tilt, and the model's allowed
    transitions (the action's) are unchanged; the original schedule is untouched."""
    plan = polytope_plan(2)
    schedule = recommended_schedule(plan)
    assert len(schedule.steps) == 2
    lo, hi = schedule.steps[1].window
    moved = schedule.with_tilt(1, 0.25 * lo + 0.75 * hi)
    assert moved.steps[0] == schedule.steps[0]
    assert moved.steps[1].tilt == 0.25 * lo + 0.75 * hi != schedule.steps[1].tilt
    assert (moved.steps[1].action, moved.steps[1].window) == (schedule.steps[1].action, schedule.steps[1].window)
    assert schedule.steps[1].tilt == plan.spectrum.tilt[schedule.steps[1].action]
    for face in schedule.resting:
        assert moved.allowed(face, moved.steps[1].action) == schedule.allowed(face, schedule.steps[1].action)
    assert moved.expected(schedule.resting[0]) == schedule.expected(schedule.resting[0])


def test_tilt_scan_replays_the_middles_of_the_window(capsys):
    """``analyzer simulate --scan 2``: per step, replays at the middles of two equal
    halves of its window, each with the plan's kernels' expectation at that tilt."""
    from analyzer.meshio import load_mesh
    from analyzer.simulate.run import scan_tilts

    mesh = load_mesh(DEMO / "misc" / "tetrahedron.stl")
    plan = analyze_part(mesh)
    lo, hi = recommended_schedule(plan).steps[0].window
    hi = min(hi, math.radians(plan.feeder.max_tilt_deg))
    rows = scan_tilts(plan, mesh, "tetrahedron", 2, wobbles=1, seed=0)
    assert [r.step for r in rows] == [0, 0]
    assert [r.tilt for r in rows] == [lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)]
    for r in rows:
        assert r.starts == 4 and r.wobbles == 4 and 0 <= r.success <= 4
        assert r.model_success_rate == pytest.approx(replay_odds(plan, (r.tilt,), (0,), 1, [0, 1, 2, 3]), abs=1e-6)
    assert rows[0].model_success_rate != pytest.approx(rows[1].model_success_rate)
    assert main(["simulate", str(DEMO / "misc" / "tetrahedron.stl"), "--wobbles", "1", "--scan", "2",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [row["tilt_deg"] for row in doc["tilt_scan"]] == [round(math.degrees(r.tilt), 9) for r in rows]
    assert [row["success"] for row in doc["tilt_scan"]] == [r.success for r in rows]
    assert main(["simulate", str(DEMO / "misc" / "tetrahedron.stl"), "--wobbles", "1", "--scan", "2"]) == 0
    text = capsys.readouterr().out
    assert "tilt scan" in text and f"step 1 at {math.degrees(rows[1].tilt):.2f}°: ended as planned" in text


def test_scan_grid_stays_inside_the_window():
    """The middles of equal slices of the window, cut at the feeder's maximum tilt only
    where that lies inside it: plate_holes.STL's recommended wobble needs 86.16-86.45 deg
    on an 80 deg feeder (flagged tilt_too_steep), and its scan once ran 85.1, 83.1 and
    81.0 deg, outside the window, by cutting the window above the maximum."""
    from analyzer.simulate.run import scan_grid

    r = math.radians
    assert scan_grid((r(30), r(50)), 4, r(80)) == pytest.approx([r(32.5), r(37.5), r(42.5), r(47.5)])
    assert scan_grid((r(70), r(90)), 2, r(80)) == pytest.approx([r(72.5), r(77.5)])  # cut at the feeder's 80
    steep = scan_grid((r(86.16), r(86.45)), 3, r(80))
    assert all(r(86.16) < t < r(86.45) for t in steep) and steep == sorted(steep)


def test_cli_simulate_replays_a_poses_best_yield_strategy(capsys):
    """--pose P replays the pose's best-yield strategy (yields.py), at its tilts and, with
    --wobbles plan, its repetitions, promising the pose's faces; the model's odds beside."""
    from analyzer import PlanParams, best_yields

    path = DEMO / "brackets" / "l_bracket.stl"
    plan = analyze_part(str(path), params=PlanParams(model="dynamic"))
    entry = max((b for b in best_yields(plan).poses if not b.forced and b.actions), key=lambda b: b.settled)
    assert main(["simulate", str(path), "--model", "dynamic", "--pose", str(entry.pose), "--drops", "2",
                 "--wobbles", "plan", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["strategy"] == list(entry.actions) and doc["outcome"] == list(entry.faces)
    assert doc["tilts_deg"] == pytest.approx([math.degrees(s.tilt) for s in entry.odds.steps], abs=1e-9)
    assert doc["step_wobbles"] == [s.repetitions for s in entry.odds.steps]
    # --worst-start: the strategy whose worst start face does best (the L-bracket's pose 2: its
    # best leaves none that start on face 0 there).
    two = next(b for b in best_yields(plan).poses if b.pose == 2)
    assert two.worst_start_actions != two.actions  # (else this proves nothing)
    assert main(["simulate", str(path), "--model", "dynamic", "--pose", "2", "--worst-start", "--drops", "1",
                 "--wobbles", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["strategy"] == list(two.worst_start_actions) and doc["outcome"] == list(two.faces)
    assert doc["tilts_deg"] == pytest.approx([math.degrees(t) for t in two.worst_start_tilts], abs=1e-9)
    for args, said in ((["--pose", str(entry.pose)], "only with --model dynamic"),
                       (["--model", "dynamic", "--worst-start"], "it needs --pose P"),
                       (["--model", "dynamic", "--pose", "99"], "pose 99 does not exist"),
                       (["--model", "dynamic", "--pose", str(entry.pose), "--scan", "2"], "does not go with --pose")):
        assert main(["simulate", str(path), "--drops", "1", "--wobbles", "1", *args]) == 2
        assert said in capsys.readouterr().err


def test_cli_simulate_replays_a_poses_best_strategy_within_the_fixed_cycle(capsys):
    """--pose P --fixed-cycle [S] replays the pose's best strategy within the feeder's cycle
    (yields.py, ``cycle_search``; at most S steps), every step wobbled --wobbles-per-step
    times at the entry's tilts, promising the pose's faces."""
    from analyzer import PlanParams
    from analyzer.feeder import Feeder
    from analyzer.yields import cycle_yields

    path = DEMO / "brackets" / "l_bracket.stl"
    plan = analyze_part(str(path), params=PlanParams(model="dynamic"), feeder=Feeder(wobbles_per_step=2))
    entry = max((c for c in cycle_yields(plan).poses if c.front), key=lambda c: c.front[-1].yield_)
    base = ["simulate", str(path), "--model", "dynamic", "--wobbles-per-step", "2", "--drops", "2", "--json"]
    for steps, e in ((None, entry.front[-1]), (1, entry.front[0])):
        assert main([*base, "--pose", str(entry.pose), "--fixed-cycle", *([] if steps is None else [str(steps)])]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["strategy"] == list(e.actions) and doc["outcome"] == list(entry.faces)
        assert doc["tilts_deg"] == pytest.approx([math.degrees(t) for t in e.tilts], abs=1e-9)
        assert doc["step_wobbles"] == [2] * len(e.actions)
    # --worst-start: the front for the worst start face instead.
    worst = entry.worst_front[-1]
    assert main([*base, "--pose", str(entry.pose), "--fixed-cycle", "--worst-start"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["strategy"] == list(worst.actions)
    assert doc["tilts_deg"] == pytest.approx([math.degrees(t) for t in worst.tilts], abs=1e-9)
    assert (worst.actions, worst.tilts) != (entry.front[-1].actions, entry.front[-1].tilts)  # (else proves nothing)
    for args, said in ((["--worst-start"], "it needs --pose P"),
                       (["--fixed-cycle"], "it needs --pose P"),
                       (["--pose", str(entry.pose), "--fixed-cycle", "--wobbles", "3"], "not --wobbles"),
                       (["--pose", "99", "--fixed-cycle"], "pose 99 does not exist"),
                       (["--pose", str(entry.pose), "--fixed-cycle", "--model", "physical"], "is quasi-static")):
        assert main([*base, *args]) == 2
        assert said in capsys.readouterr().err
    with pytest.raises(SystemExit):  # (argparse: a count is a positive whole number)
        main([*base, "--pose", str(entry.pose), "--fixed-cycle", "0"])
    assert "--fixed-cycle must be a positive whole number" in capsys.readouterr().err
