import json
import subprocess
import sys

import pytest

from uvrp.cli import main

PROBLEM = {"format": "uvrp-problem/1", "capacity": 1.0, "speed": 0.5,
           "drones": [{"depot": [0.5, 1.0]}, {"depot": [3.0, 2.5]}],
           "missions": [{"pickup": [1.0, 1.0], "delivery": [2.0, 3.5], "weight": 2.0},
                        {"pickup": [3.0, 1.0], "delivery": [0.0, 0.0], "weight": 1.0}]}


def _write(path, data):
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_generate_solve_evaluate(tmp_path, capsys):
    p, s = tmp_path / "p.json", tmp_path / "s.json"
    assert main(["generate", "--preset", "paper", "--drones", "4", "--missions", "20", "--seed", "7",
                 "-o", str(p), "-q"]) == 0
    assert main(["solve", str(p), "--solver", "saga", "--seed", "1", "-o", str(s), "-q"]) == 0
    saved = json.loads(s.read_text())
    assert saved["format"] == "uvrp-solution/1"
    capsys.readouterr()
    assert main(["evaluate", str(p), str(s), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    for key in ("distance", "time", "cost"):
        assert printed[key] == pytest.approx(saved["objective"][key])
    assert main(["evaluate", str(p), str(s), "--mu", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cost"] == pytest.approx(saved["objective"]["distance"])


def test_same_seed_same_file(tmp_path):
    for name in ("a.json", "b.json"):
        assert main(["generate", "-n", "5", "-m", "30", "--seed", "3", "-o", str(tmp_path / name), "-q"]) == 0
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def _bad_problem(mutate):
    data = json.loads(json.dumps(PROBLEM))
    mutate(data)
    return data


@pytest.mark.parametrize("content, message", [
    ("{not json", "not valid JSON"),
    (_bad_problem(lambda d: d["missions"][1].pop("delivery")), "missions[1].delivery: missing"),
    (json.dumps(PROBLEM).replace("3.5", "NaN"), "missions[0].delivery[1]: must be finite"),
    (json.dumps(PROBLEM).replace("Infinity", "x").replace("0.5, 1.0", "Infinity, 1.0"),
     "drones[0].depot[0]: must be finite"),
    (_bad_problem(lambda d: d["missions"][1].update(weight=-2)), "missions[1].weight"),
    (_bad_problem(lambda d: d["missions"][1].update(weight=3)), "infeasible"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, content, message):
    p = _write(tmp_path / "p.json", content)
    out = tmp_path / "s.json"
    assert main(["solve", str(p), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("uvrp: error:")
    assert not out.exists()


def test_missing_file_and_bad_solution(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "none.json")]) == 2
    assert "no such file" in capsys.readouterr().err
    p = _write(tmp_path / "p.json", PROBLEM)
    s = _write(tmp_path / "s.json", {"order": [0, 0], "drones": [[0, 1], [1]]})
    assert main(["evaluate", str(p), str(s)]) == 2
    assert "mission 0 appears twice" in capsys.readouterr().err


def test_refuses_to_overwrite_the_input(tmp_path, capsys):
    p = _write(tmp_path / "p.json", PROBLEM)
    assert main(["solve", str(p), "-o", str(p), "-q"]) == 2
    assert json.loads(p.read_text()) == PROBLEM


@pytest.mark.parametrize("args", [
    ["plot", "{p}", "{s}", "-o", ""],
    ["experiment", "table2", "-k", "1", "--sizes", "2,3", "-o", ""],
    ["experiment", "pareto", "-r", "1", "-o", ""],
    ["solve", "{p}", "-o", ""],
    ["solve", ""],
    ["view", "{p}", "{s}", "-o", ""],
    ["simulate", "{p}", "{s}", "--log", ""],
])
def test_an_empty_file_or_folder_name_is_refused(tmp_path, capsys, monkeypatch, args):
    p = _write(tmp_path / "p.json", PROBLEM)
    s = _write(tmp_path / "s.json", {"format": "uvrp-solution/1", "order": [0, 1], "drones": [[0, 1], [1]]})
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:  # argparse's own exit, at parsing
        main([a.format(p=p, s=s) for a in args])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert ("an empty folder name" if args[0] in ("plot", "experiment") else "an empty file name") in err, err
    assert sorted(f.name for f in tmp_path.iterdir()) == ["p.json", "s.json"]


def test_solver_params_from_the_command_line(tmp_path, capsys):
    p = _write(tmp_path / "p.json", PROBLEM)
    assert main(["solve", str(p), "--solver", "saga", "--param", "ga_iterations=3", "--param", "sa_iterations=2", "--json", "-q"]) == 0
    assert json.loads(capsys.readouterr().out)["iterations"] == 3 * 5
    assert main(["solve", str(p), "--param", "nope=1", "-q"]) == 2
    assert "unknown parameter 'nope'" in capsys.readouterr().err


def test_console_script_prints_no_traceback(tmp_path):
    bad = _write(tmp_path / "p.json", "[1, 2")
    proc = subprocess.run([sys.executable, "-m", "uvrp.cli", "solve", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


def test_demo(tmp_path, capsys):
    from uvrp import demo

    result = demo.run(tmp_path / "out", quiet=True)
    assert result.results["saga"].cost < result.results["random"].cost
    assert all(f.exists() for f in result.files)
    assert main(["demo", "-o", str(tmp_path / "cli"), "-q"]) == 0
    assert (tmp_path / "cli" / "solution-saga.json").exists()
    names = {f.name for f in result.files}
    assert {"routes.png", "timeline.png", "replay.html", "simulation-lns.json"} <= names


def test_a_reader_that_leaves_ends_the_command_quietly(tmp_path):
    # `uvrp evaluate ... | head -0`: the write to stdout fails with EPIPE. Other tools stop
    # without a word; uvrp said "uvrp: error: Broken pipe" with exit code 2.
    assert main(["generate", "-n", "2", "-m", "3", "--seed", "5", "-o", str(tmp_path / "p.json")]) == 0
    assert main(["solve", str(tmp_path / "p.json"), "--max-iterations", "100", "--quiet",
                 "-o", str(tmp_path / "s.json")]) == 0
    cmd = [sys.executable, "-m", "_uvrp_entry", "evaluate", str(tmp_path / "p.json"), str(tmp_path / "s.json")]
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    child.stdout.close()
    _, err = child.communicate(timeout=60)
    assert (child.returncode, err) == (141, b"")


def test_an_output_name_ending_in_a_separator_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["generate", "-o", str(tmp_path / "new") + "/"])
    assert e.value.code == 2 and "names a folder" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_outputs_are_checked_before_the_work_and_a_refused_command_leaves_nothing(tmp_path, capsys, monkeypatch):
    p = _write(tmp_path / "p.json", PROBLEM)
    monkeypatch.setattr("uvrp.cli.solve", lambda *a, **k: pytest.fail("searched before checking -o"))
    assert main(["solve", str(p), "-o", str(p / "s.json"), "-q"]) == 2  # a place under a file
    assert "-o" in capsys.readouterr().err
    # Refused after parsing (a scheduler's address), or by argparse (exact is not swept): the
    # output folder, which did not exist, still does not.
    assert main(["experiment", "sim-vs-predicted", "--scheduler", "nowhere", "-o", str(tmp_path / "a" / "b")]) == 2
    with pytest.raises(SystemExit):
        main(["experiment", "pareto", "--solvers", "exact", "-o", str(tmp_path / "c")])
    assert main(["plot", str(p), str(tmp_path / "missing.json"), "-o", str(tmp_path / "d")]) == 2
    assert sorted(f.name for f in tmp_path.iterdir()) == ["p.json"]


def test_an_unknown_option_points_to_its_subcommands_help(capsys):
    with pytest.raises(SystemExit):
        main(["experiment", "pareto", "--bogus"])
    assert "unrecognized arguments: --bogus (see: uvrp experiment pareto --help)" in capsys.readouterr().err
