"""``analyzer plan`` and the options shared with ``run``: the answer first, one-line
errors with exit 2, exit 1 for a target that cannot be reached, the feeder's limits."""
import json
import signal
import subprocess
import sys

import pytest

from analyzer import __version__
from analyzer.cli import main
from analyzer.shapes import Coin


@pytest.fixture(scope="module")
def coin_stl(tmp_path_factory):
    path = tmp_path_factory.mktemp("coin") / "coin.stl"
    Coin().mesh().export(path)
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("com", ["1,2", "a,b,c", "1,2,3,4", "nan,0,0"])
@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_bad_com_is_one_line_and_exit_2(capsys, coin_stl, com, json_flag):
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(coin_stl), "--com", com, *json_flag])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--com must be 3 comma-separated finite numbers" in err and "Traceback" not in err


def test_answer_leads_and_tables_only_with_verbose(capsys, coin_stl):
    # No COM tolerance: the tilt is the middle of the window (70.71-75.96°).
    code, out, _ = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--com-tolerance", "0")
    assert code == 0
    lines = out.splitlines()
    # The coin's rim facets are one pose (its 24 rotations), its faces 0 and 1 a pose each.
    assert lines[1].startswith("Symmetry: 24 rotations") and lines[2].startswith("3 poses")
    rec = next(i for i, line in enumerate(lines) if line.startswith("Recommended:"))
    assert rec == 8 and lines[rec].startswith("Recommended: 1 wobble leaving the part in pose 0, on face 0")
    assert "tilt the table to 73.34°" in lines[rec + 1] and "and wobble 19 times" in lines[rec + 1]
    assert lines[rec + 2].startswith("  ends on face 0 in 99.9")  # the yield and cycle time (probability.py)
    # (The best yields add a line: the physical model's answer is to plan with the dynamic one.)
    assert "Transition angles" not in out and len(lines) < 28
    code, verbose, _ = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--com-tolerance", "0", "--verbose")
    assert verbose.startswith(out.split("\n(--verbose")[0]) and "Transition angles" in verbose
    assert "face    2 -> face 3    7.500" in verbose  # ids written as faces, never bare numbers


def test_unmatched_target_direction_names_the_nearest_face_and_exits_1(capsys, coin_stl):
    code, out, err = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--target", "normal=1,1,1")
    assert code == 1
    assert "target_unreachable" in err and "the nearest is face" in err
    assert "Target: no resting face matches it (the nearest is face" in out


def test_unreachable_target_exits_1_and_reachable_0(capsys, coin_stl):
    assert run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--target", "normal=1,0,0")[0] == 1
    assert run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--target", "normal=0,0,-1")[0] == 0


def test_feeder_options_reach_the_plan(capsys, coin_stl):
    code, out, _ = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--json", "--max-tilt", "70",
                       "--tilt-accuracy", "0.25", "--max-wobbles", "2", "--wobble-s", "1.5", "--settle-probability",
                       "0.99", "--max-repetitions", "80", "--min-yield", "0.5", "--wobbles-per-step", "9")
    doc = json.loads(out)
    assert doc["feeder"] == {"tilt_accuracy_deg": 0.25, "max_tilt_deg": 70.0, "max_wobbles": 2, "wobble_s": 1.5,
                             "settle_probability": 0.99, "max_repetitions": 80, "min_yield": 0.5,
                             "wobbles_per_step": 9}
    best = doc["recommended"]
    assert best["cycle_s"] == best["repetitions"] * 1.5
    # The coin's one wobble needs more than 70.71°: out of this table's reach.
    assert [f["code"] for f in doc["flags"]] == ["tilt_too_steep"] and doc["recommended"]["feasible"] is False
    # The text's recommendation says so where the operator reads it, as the page does.
    code, out, _ = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05", "--max-tilt", "70")
    block = out.split("Recommended:")[1].split("\nFlags:")[0]
    assert "  not within this feeder's limits: the flags below say which step it cannot perform" in block
    code, out, _ = run(capsys, "plan", coin_stl, "--com", "0,0,-0.05")
    assert "not within this feeder's limits" not in out.split("Recommended:")[1].split("\nFlags:")[0]
    with pytest.raises(SystemExit):
        main(["plan", str(coin_stl), "--max-wobbles", "x"])
    code, _, err = run(capsys, "plan", coin_stl, "--max-tilt", "100")
    assert code == 2 and "max_tilt_deg must be in (0, 90]" in err
    code, _, err = run(capsys, "plan", coin_stl, "--settle-probability", "1")
    assert code == 2 and "settle_probability must be a probability in (0, 1)" in err


def test_version():
    out = subprocess.run([sys.executable, "-m", "analyzer.cli", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"analyzer {__version__}"


@pytest.mark.parametrize("stop, code, line", [(KeyboardInterrupt, 130, "analyzer: interrupted\n"),
                                              ("sigterm", 143, "analyzer: terminated (SIGTERM)\n")])
def test_a_stopped_plan_does_not_promise_a_resume(capsys, coin_stl, monkeypatch, stop, code, line):
    """One part planned leaves nothing to resume (a catalog run's message says its finished
    parts are kept): the line says only what stopped it."""
    from analyzer import cli

    def stopped(*args, **kwargs):
        if stop == "sigterm":
            cli._terminate(signal.SIGTERM, None)  # (what the handler main installs raises)
        raise stop
    monkeypatch.setattr(cli, "analyze_part", stopped)
    assert main(["plan", str(coin_stl)]) == code
    assert capsys.readouterr().err == line


def test_run_model_overrides_the_catalog_s_for_every_part(tmp_path, capsys):
    """``run --model`` sets the transition model of every part, over catalog.toml's (as the
    feeder options override its [feeder]); without it the manifest's model stands."""
    from analyzer.shapes import box
    root = tmp_path / "cat"
    root.mkdir()
    box(2, 1, 0.5).export(root / "brick.stl")
    (root / "catalog.toml").write_text('[defaults]\nmodel = "paper"\n', encoding="utf-8")
    out = tmp_path / "out"  # (one folder: the cache is keyed by the model too)
    for flags, model in ([], "paper"), (["--model", "dynamic"], "dynamic"):
        assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--no-report", *flags]) == 0
        doc = json.loads((out / "parts" / "brick.json").read_text(encoding="utf-8"))
        run = json.loads((out / "run.json").read_text(encoding="utf-8"))
        assert doc["model"] == model and run["params"]["model"] == model
    capsys.readouterr()
