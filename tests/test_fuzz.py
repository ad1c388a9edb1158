"""Hostile input, as a careless or malicious user would type it (issue 10).

For every input the contract is the same: exit 0 with a correct answer, or exit 2 with one line
`uvrp: error: ...`; never a traceback, a Rust panic, a hang (each call runs under an alarm), a
lost or half-written file. Commands run in-process through `uvrp.cli.main`, so any exception
that would print a traceback fails the test with that exception.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uvrp import evaluate, read_problem, read_solution
from uvrp.cli import main

#: Seconds one command may take before it counts as a hang.
HANG_S = 60

#: Examples per property (UVRP_FUZZ_EXAMPLES=5000 for a long hunt).
EXAMPLES = int(os.environ.get("UVRP_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                        HealthCheck.too_slow])

GOOD_PROBLEM = {"format": "uvrp-problem/1", "capacity": 1.0, "speed": 0.5, "pickup_time": 0.0, "dropoff_time": 0.0,
                "drones": [{"depot": [0.5, 1.0]}, {"depot": [3.0, 2.5]}, {"depot": [2.0, 2.0]}],
                "missions": [{"pickup": [1.0, 1.0], "delivery": [2.0, 3.5], "weight": 2.0},
                             {"pickup": [3.0, 1.0], "delivery": [0.0, 0.0], "weight": 1.0},
                             {"pickup": [0.5, 3.0], "delivery": [1.0, 0.2], "weight": 3.0}]}
GOOD_SOLUTION = {"format": "uvrp-solution/1", "order": [1, 0, 2], "drones": [[0, 1], [2], [0, 1, 2]]}


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang(f"no answer within {HANG_S} s")


def run(argv: list[str]) -> tuple[int, str, str]:
    """`uvrp ARGV` in-process: (exit code, stdout, stderr). An exception is a crash."""
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse
                code = e.code if isinstance(e.code, int) else 2
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue()


def assert_refused_or_fine(code: int, err: str) -> None:
    assert code in (0, 2), f"exit {code}: {err!r}"
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("uvrp: error: "), f"not one error line: {err!r}"
        assert "Traceback" not in err and "panicked" not in err


# ---- values a hostile file may hold where a number is expected

WEIRD_NUMBERS = [0, -0.0, 1, -1, 2, 0.5, 1e-320, 5e-324, 1e-9, 1e308, -1e308, 2e154, 1e200, 1e7, 1e7 + 1,
                 10**400, -(10**400), 2**63, 2**64, float("nan"), float("inf"), float("-inf")]
WEIRD_VALUES = [None, True, False, "1", "", "NaN", [], [1], [1, 2, 3], {}, {"x": 1}, [[1, 2]]]
number = st.one_of(st.sampled_from(WEIRD_NUMBERS), st.floats(allow_nan=True, allow_infinity=True),
                   st.integers(min_value=-(10**30), max_value=10**30))
# Copies: the strategies below change what they drew in place, and a shared list changed in
# place (a WEIRD_VALUES list set as "drones", then one of its items replaced) corrupts every
# later example, up to a list that contains itself.
weird = st.sampled_from(WEIRD_VALUES).map(copy.deepcopy)
value = st.one_of(number, weird)


def _dump(data) -> str:
    # allow_nan writes NaN/Infinity as Python would (not JSON: the loader must refuse them).
    return json.dumps(data, allow_nan=True)


@st.composite
def damaged_problem(draw):
    data = json.loads(json.dumps(GOOD_PROBLEM))

    def objects(key: str) -> bool:
        items = data.get(key)
        return isinstance(items, list) and bool(items) and all(isinstance(x, dict) for x in items)

    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(["top", "drone", "mission", "remove", "extra", "list"]))
        if where == "drone" and not objects("drones") or where in ("mission", "remove") and not objects("missions"):
            where = "top"
        if where == "top":
            data[draw(st.sampled_from(["capacity", "speed", "pickup_time", "dropoff_time", "format"]))] = draw(value)
        elif where == "drone":
            k = draw(st.integers(0, len(data["drones"]) - 1))
            data["drones"][k]["depot"] = draw(st.one_of(value, st.lists(value, max_size=3)))
        elif where == "mission":
            i = draw(st.integers(0, len(data["missions"]) - 1))
            key = draw(st.sampled_from(["pickup", "delivery", "weight"]))
            data["missions"][i][key] = draw(st.one_of(value, st.lists(value, max_size=3)))
        elif where == "remove":
            target = draw(st.sampled_from(["top", "mission"]))
            if target == "top":
                data.pop(draw(st.sampled_from(sorted(data))), None)
            else:
                data["missions"][0].pop(draw(st.sampled_from(["pickup", "delivery", "weight"])), None)
        elif where == "extra":
            data[draw(st.text(max_size=5))] = draw(value)
        else:
            data[draw(st.sampled_from(["drones", "missions"]))] = draw(st.one_of(value, st.lists(value, max_size=3)))
    return data


@st.composite
def damaged_solution(draw):
    data = json.loads(json.dumps(GOOD_SOLUTION))
    index = st.one_of(st.integers(-3, 5), st.sampled_from([2**63, 2**64, 10**30, -(2**70)]), weird)
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(["order", "group", "drones", "remove", "format"]))
        if where == "order":
            data["order"] = draw(st.one_of(value, st.lists(index, max_size=5)))
        elif where == "group" and isinstance(data.get("drones"), list) and len(data["drones"]) == 3:
            data["drones"][draw(st.integers(0, 2))] = draw(st.one_of(value, st.lists(index, max_size=4)))
        elif where in ("drones", "group"):
            data["drones"] = draw(st.one_of(value, st.lists(st.lists(index, max_size=3), max_size=4)))
        elif where == "remove":
            data.pop(draw(st.sampled_from(["order", "drones"])), None)
        else:
            data["format"] = draw(value)
    return data


@FUZZ
@given(doc=damaged_problem(), solver=st.sampled_from(["random", "saga", "lns"]))
def test_damaged_problem_files(tmp_path_factory, doc, solver):
    d = tmp_path_factory.mktemp("p")
    p, s = d / "p.json", d / "s.json"
    p.write_text(_dump(doc))
    code, _, err = run(["solve", str(p), "--solver", solver, "--max-iterations", "30", "-q", "-o", str(s)])
    assert_refused_or_fine(code, err)
    assert s.exists() == (code == 0)
    if code == 0:  # a problem that loaded must give a plan whose objective the evaluation confirms
        problem = read_problem(p)
        saved = json.loads(s.read_text())
        objective = evaluate(problem, read_solution(s, problem)).objective
        assert all(math.isfinite(objective.to_dict()[k]) for k in ("distance", "time", "cost"))
        assert saved["objective"]["cost"] == pytest.approx(objective.cost)


@FUZZ
@given(doc=damaged_solution())
def test_damaged_solution_files(tmp_path_factory, doc):
    d = tmp_path_factory.mktemp("s")
    p, s = d / "p.json", d / "s.json"
    p.write_text(json.dumps(GOOD_PROBLEM))
    s.write_text(_dump(doc))
    code, out, err = run(["evaluate", str(p), str(s), "--json"])
    assert_refused_or_fine(code, err)
    if code == 0:
        printed = json.loads(out)  # strict JSON (no Infinity)
        assert all(math.isfinite(printed[k]) for k in ("distance", "time", "cost"))


# ---- options

OPTION_VALUES = ["0", "-1", "1", "2", "0.5", "1e20", "-1e20", "inf", "-inf", "nan", "1e-320", str(2**64), str(2**70),
                 "abc", "", "1,1", "2,-3", "0,0", "1e12", "=", "x=1"]
COMMANDS = {
    "solve": (["P"], ["--solver", "--mu", "--seed", "--time-limit", "--max-iterations", "--param"]),
    "evaluate": (["P", "S"], ["--mu"]),
    "generate": ([], ["--drones", "--missions", "--seed", "--min-depot-separation", "--preset"]),
    "plot": (["P", "S"], []),
    "view": (["P", "S"], []),
}
PARAMS = ["iterations", "chains", "threads", "population", "sa_elite", "ga_iterations", "cooling", "ruin_size",
          "ruin_rate", "start_temperature", "time_limit", "workers", "hint_time", "nope"]


@FUZZ
@given(data=st.data())
def test_hostile_options(tmp_path_factory, data):
    d = tmp_path_factory.mktemp("o")
    (d / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    (d / "s.json").write_text(json.dumps(GOOD_SOLUTION))
    command = data.draw(st.sampled_from(sorted(COMMANDS)))
    positional, flags = COMMANDS[command]
    argv = [command] + [str(d / ("p.json" if x == "P" else "s.json")) for x in positional]
    for flag in data.draw(st.lists(st.sampled_from(flags), max_size=3)) if flags else []:
        if flag == "--param":
            key = data.draw(st.sampled_from(PARAMS))
            argv += [flag, f"{key}={data.draw(st.sampled_from(OPTION_VALUES))}"]
        elif flag == "--solver":
            argv += [flag, data.draw(st.sampled_from(["random", "saga", "lns", "exact", "nope"]))]
        else:
            argv += [flag, data.draw(st.sampled_from(OPTION_VALUES))]
    if command == "solve":
        # Keep every accepted run short: an explicit small budget unless the draw set one.
        if "--time-limit" not in argv:
            argv += ["--time-limit", "1"]
        argv += ["-q", "-o", str(d / "out.json")]
    if command in ("plot", "view"):
        argv += ["-o", str(d / "out")]
    if command == "generate":
        argv += ["-q", "-o", str(d / "g.json")]
    code, _, err = run(argv)
    assert_refused_or_fine(code, err)


# ---- the named classes of issue 10, each once


def _problem_with(tmp_path: Path, **changes) -> Path:
    data = json.loads(json.dumps(GOOD_PROBLEM))
    for key, v in changes.items():
        if key == "depot":
            data["drones"][0]["depot"] = v
        elif key == "pickup":
            data["missions"][0]["pickup"] = v
        elif key == "weight":
            data["missions"][1]["weight"] = v
        else:
            data[key] = v
    path = tmp_path / "p.json"
    path.write_text(_dump(data))
    return path


@pytest.mark.parametrize("changes, field", [
    ({"pickup": [10**400, 0]}, "missions[0].pickup[0]"),
    ({"weight": 10**400}, "missions[1].weight"),
    ({"pickup": [2e154, 0.0]}, "missions[0].pickup"),
    ({"pickup": [1e308, 1e308]}, "missions[0].pickup"),
    ({"depot": [1e200, 0.0]}, "drones[0].depot"),
    ({"speed": 1e-320}, "speed"),
    ({"capacity": 1e-320}, "capacity"),
    ({"unknown_extra": float("nan")}, "unknown_extra"),
    ({"pickup_time": 1e300}, "pickup_time"),
])
def test_values_that_cannot_be_computed_are_refused_by_name(tmp_path, changes, field):
    p = _problem_with(tmp_path, **changes)
    for argv in (["solve", str(p), "-q", "--max-iterations", "10"], ["evaluate", str(p), str(p)]):
        code, _, err = run(argv)
        assert code == 2 and field in err, err
        assert_refused_or_fine(code, err)


def test_nesting_a_hundred_thousand_deep(tmp_path):
    p = tmp_path / "p.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    code, _, err = run(["solve", str(p), "-q"])
    assert code == 2 and "nested more than" in err


@pytest.mark.parametrize("argv, flag", [
    (["solve", "P", "--time-limit", "1e20"], "--time-limit"),
    (["solve", "P", "--seed", str(2**70)], "--seed"),
    (["solve", "P", "--max-iterations", str(2**70)], "--max-iterations"),
    (["solve", "P", "--solver", "exact", "--param", "time_limit=abc"], "time_limit"),
    (["solve", "P", "--solver", "saga", "--param", "sa_elite=99"], "sa_elite"),
    (["solve", "P", "--solver", "saga", "--param", "population=0"], "population"),
    (["solve", "P", "--solver", "lns", "--param", "chains=1000000000"], "chains"),
    (["simulate", "P", "S", "--latency-ms", "inf"], "--latency-ms"),
    (["simulate", "P", "S", "--latency-ms", "1e12"], "--latency-ms"),
    (["experiment", "table2", "--instances", "0"], "--instances"),
    (["experiment", "table2", "--sizes", "2,-3"], "--sizes"),
    (["experiment", "table2", "--seed", "-1"], "--seed"),
    (["experiment", "table2", "--workers", "0"], "--workers"),
    (["experiment", "sim-vs-predicted", "--trials", "0"], "--trials"),
])
def test_options_out_of_range_are_refused_by_name(tmp_path, argv, flag):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    (tmp_path / "s.json").write_text(json.dumps(GOOD_SOLUTION))
    argv = [str(tmp_path / "p.json") if a == "P" else str(tmp_path / "s.json") if a == "S" else a for a in argv]
    code, _, err = run(argv + ["-o", str(tmp_path / "out")] if argv[0] == "experiment" else argv)
    assert code == 2 and flag in err, err
    assert_refused_or_fine(code, err)


def test_evaluate_json_is_strict(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    (tmp_path / "s.json").write_text(json.dumps(GOOD_SOLUTION))
    code, out, _ = run(["evaluate", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "--json"])
    assert code == 0
    json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} in JSON output"))


# ---- files: never lost, never half-written, special files written into, not replaced


def test_output_into_a_device_symlink_and_a_kept_mode(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    p = str(tmp_path / "p.json")
    # A device node stays a device node.
    code, _, err = run(["solve", p, "--max-iterations", "10", "-q", "-o", "/dev/null"])
    assert code == 0, err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    # A symlink stays a link; its target gets the plan.
    target = tmp_path / "target.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert run(["solve", p, "--max-iterations", "10", "-q", "-o", str(link)])[0] == 0
    assert link.is_symlink() and json.loads(target.read_text())["format"] == "uvrp-solution/1"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640


def test_a_failed_run_leaves_an_existing_output_as_it_was(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "uvrp-problem/1", "capacity": 1, "speed": 0}')
    out = tmp_path / "out.json"
    out.write_text("precious")
    code, _, err = run(["solve", str(bad), "-q", "-o", str(out)])
    assert code == 2 and out.read_text() == "precious"
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_a_directory_as_output_is_refused(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    code, _, err = run(["solve", str(tmp_path / "p.json"), "-q", "--max-iterations", "5", "-o", str(tmp_path)])
    assert code == 2 and "directory" in err


# ---- Ctrl-C: the first stops the search and writes the best plan, the second aborts


def _cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a process (Linux /proc), 0 once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def _interrupt(argv: list[str], tmp_path: Path, signals: int) -> tuple[subprocess.CompletedProcess, Path]:
    import time

    p = tmp_path / "p.json"
    assert run(["generate", "-n", "8", "-m", "400", "--seed", "2", "-q", "-o", str(p)])[0] == 0
    out = tmp_path / "out.json"
    proc = subprocess.Popen([sys.executable, "-m", "_uvrp_entry", "solve", str(p), *argv, "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Interrupt once the search surely runs: after 1.5 s of the process's own CPU time (its
    # imports take about 0.5 s), however loaded the machine is; the time limit is far away.
    deadline = time.monotonic() + 30
    while _cpu_seconds(proc.pid) < 1.5 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    for _ in range(signals):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=HANG_S)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr), out


@pytest.mark.parametrize("solver", ["lns", "saga"])
def test_first_ctrl_c_writes_the_best_plan_so_far(tmp_path, solver):
    # Budgets far beyond the moment of the interrupt.
    budget = ["--param", "ga_iterations=1000000"] if solver == "saga" else []
    done, out = _interrupt(["--solver", solver, "--time-limit", "60", *budget], tmp_path, signals=1)
    assert done.returncode == 130, done.stderr
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    saved = json.loads(out.read_text())
    assert saved["interrupted"] is True
    problem = read_problem(tmp_path / "p.json")
    assert evaluate(problem, read_solution(out, problem)).objective.cost == pytest.approx(saved["objective"]["cost"])


def test_second_ctrl_c_aborts_without_writing(tmp_path):
    done, out = _interrupt(["--time-limit", "60"], tmp_path, signals=2)
    # The abort leaves from the signal handler, and a Ctrl-C after the command has returned is
    # ignored (see uvrp.interrupts): 130 whenever the second signal lands.
    assert done.returncode == 130 and "Traceback" not in done.stderr
    # Either the second signal came before the plan was written (nothing written) or after.
    if out.exists():
        json.loads(out.read_text())
    assert not list(tmp_path.glob(".*.tmp"))


def test_an_abort_during_a_write_waits_for_the_whole_file(tmp_path):
    # The interrupt arrives inside the write: the file is completed, no temporary is left,
    # and nothing after the write runs.
    out = tmp_path / "out.json"
    out.write_text("old")
    code = ("import os, signal, sys\n"
            "from uvrp import interrupts, io\n"
            "interrupts.install()\n"
            "with interrupts.writing():\n"
            "    os.kill(os.getpid(), signal.SIGINT)\n"
            "    sum(range(10000))\n"
            "    io.write_bytes(sys.argv[1], b'whole')\n"
            "print('went on')\n")
    done = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=HANG_S)
    assert done.returncode == 130 and "went on" not in done.stdout, done.stderr
    assert done.stderr.strip() == "uvrp: interrupted"
    assert out.read_text() == "whole" and not list(tmp_path.glob(".*.tmp"))


def test_ctrl_c_after_the_command_returned_is_ignored(tmp_path):
    # The interpreter's shutdown would otherwise meet it with the default handler (exit -2).
    code = ("import signal, sys\n"
            "import _uvrp_entry\n"
            "sys.argv = ['uvrp', 'generate', '-n', '2', '-m', '2', '-q', '-o', sys.argv[1]]\n"
            "rc = _uvrp_entry.main()\n"
            "print(rc, signal.getsignal(signal.SIGINT) is signal.SIG_IGN)\n")
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "p.json")], capture_output=True, text=True, timeout=HANG_S)
    assert done.stdout.split() == ["0", "True"], done.stderr


# ---- found by a hostile review (each a class, checked once)


def test_an_endless_file_is_refused_after_a_size_cap():
    code, _, err = run(["solve", "/dev/zero", "-q"])
    assert code == 2 and "larger than" in err


def test_a_saga_population_too_large_for_memory_is_refused_by_name(tmp_path):
    p = tmp_path / "p.json"
    assert run(["generate", "-n", "20", "-m", "2000", "-q", "-o", str(p)])[0] == 0
    code, _, err = run(["solve", str(p), "--solver", "saga", "--param", "population=10000",
                        "--param", "children_per_pair=100", "-q"])
    assert code == 2 and "population" in err and "MB" in err


def test_experiments_check_their_output_folder_before_any_work(tmp_path):
    taken = tmp_path / "a-file"
    taken.write_text("mine")
    code, _, err = run(["experiment", "table2", "--instances", "1", "--sizes", "2,3", "-q", "-o", str(taken)])
    assert code == 2 and "not a folder" in err and taken.read_text() == "mine"


def test_api_values_a_file_cannot_hold_are_refused():
    import uvrp

    with pytest.raises(uvrp.ProblemError, match="extra"):
        uvrp.Problem(drones=(uvrp.Drone((0.0, 0.0)),), missions=(), extra={"x": float("nan")})
    p = uvrp.generate("paper", drones=2, missions=2, seed=1)
    s = uvrp.solve(p, "random", seed=1).solution
    with pytest.raises(uvrp.SolutionError, match="format"):
        uvrp.io.solution_to_dict(s, None, format="evil")
    with pytest.raises(uvrp.SolutionError, match="objective"):
        uvrp.io.solution_to_dict(s, float("nan"))


def test_a_read_only_output_is_not_replaced(tmp_path):
    # Also as root, who may write any file: the missing write bits say it is meant to stay.
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    out = tmp_path / "ro.json"
    out.write_text("mine")
    os.chmod(out, 0o444)
    code, _, err = run(["solve", str(tmp_path / "p.json"), "-q", "--max-iterations", "5", "-o", str(out)])
    assert code == 2 and "read-only" in err and out.read_text() == "mine"


def test_plot_does_not_write_through_a_link_to_its_input(tmp_path):
    p, sol = tmp_path / "p.json", tmp_path / "s.json"
    assert run(["generate", "-n", "2", "-m", "3", "--seed", "1", "-q", "-o", str(p)])[0] == 0
    assert run(["solve", str(p), "-q", "--max-iterations", "5", "-o", str(sol)])[0] == 0
    trap = tmp_path / "trap"
    trap.mkdir()
    (trap / "timeline.png").symlink_to(p)
    before = p.read_bytes()
    code, _, err = run(["plot", str(p), str(sol), "-o", str(trap)])
    assert code == 2 and "refusing to overwrite the input" in err and p.read_bytes() == before
    assert not (trap / "routes.png").exists()


def test_a_link_into_a_missing_folder_is_not_followed_by_making_it(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    link = tmp_path / "out.json"
    link.symlink_to(tmp_path / "nowhere" / "x.json")
    code, _, err = run(["solve", str(tmp_path / "p.json"), "-q", "--max-iterations", "5", "-o", str(link)])
    assert code == 2 and "does not exist" in err and not (tmp_path / "nowhere").exists()


@pytest.mark.parametrize("command", [["solve", "{p}", "-q", "--max-iterations", "5", "-o", "{o}/s.json"],
                                     ["plot", "{p}", "{s}", "-o", "{o}"],
                                     ["experiment", "table2", "-k", "1", "--sizes", "2,3", "-q", "-o", "{o}"]])
def test_a_link_to_nothing_on_an_outputs_way_is_refused_before_any_work(tmp_path, command, monkeypatch):
    # Making the folders under it fails ("File exists"): once found only after the search,
    # the plots or a flight.
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    (tmp_path / "dangling").symlink_to(tmp_path / "missing" / "deeper")
    monkeypatch.setattr("uvrp.cli.solve", lambda *a, **k: pytest.fail("worked before checking the output"))
    argv = [a.format(p=tmp_path / "p.json", s=tmp_path / "p.json", o=tmp_path / "dangling" / "x") for a in command]
    code, _, err = run(argv)
    assert code == 2 and "dangling is a link to a folder that does not exist" in err, err
    assert not (tmp_path / "missing").exists()


def test_standard_output_into_a_pipe_takes_the_plan(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    cmd = [sys.executable, "-m", "uvrp.cli", "solve", str(tmp_path / "p.json"), "--max-iterations", "5", "-q",
           "-o", "/dev/stdout"]
    child = subprocess.run(cmd, capture_output=True, timeout=120)  # stdout is a pipe here
    assert child.returncode == 0, child.stderr
    assert json.loads(child.stdout)["format"] == "uvrp-solution/1"


# ---- the API's edges (a second hostile review): wrong types and values give UvrpError by name

def _tiny():
    import uvrp

    return uvrp.generate("paper", 3, 4, 1)


@pytest.mark.parametrize("make, field", [
    (lambda u: u.Problem([u.Drone((0, 0))], [u.Mission((0, 0), (1, 0), 1.0)], extra={"capacity": 0.001}), "'capacity'"),
    (lambda u: u.Drone((0, 0), {"depot": [500, 500]}), "'depot'"),
    (lambda u: u.Mission((0, 0), (1, 0), 1.0, {"weight": 5}), "'weight'"),
    (lambda u: u.Problem([u.Drone((0, 0))], [], extra={"format": "garbage"}), "'format'"),
    (lambda u: u.Problem([u.Drone((0, 0))], [], extra=5), "extra"),
    (lambda u: u.Drone((0, 0), {1: 2}), "extra"),
    (lambda u: u.Problem(None, []), "drones"),
    (lambda u: u.Problem([u.Drone((0, 0))], "ab"), "missions"),
    (lambda u: _tiny().replace(foo=1), "'foo'"),
    (lambda u: u.Solution([-1, 0], [[0], [0]]), "order[0]"),
    (lambda u: u.Solution([2**70, 0], [[0], [0]]), "order[0]"),
])
def test_bad_data_is_refused_by_name(make, field):
    import uvrp

    with pytest.raises(uvrp.UvrpError, match=field.replace("[", r"\[").replace("]", r"\]")):
        make(uvrp)


def test_extra_keys_cannot_replace_a_problems_fields_when_written(tmp_path):
    import uvrp

    p = uvrp.Problem([uvrp.Drone((0, 0), {"name": "a"})], [uvrp.Mission((0, 0), (1, 0), 1.0, {"tag": 1})], extra={"note": "x"})
    uvrp.write_problem(tmp_path / "p.json", p)
    q = uvrp.read_problem(tmp_path / "p.json")
    assert q == p and dict(q.extra) == {"note": "x"} and dict(q.drones[0].extra) == {"name": "a"}


@pytest.mark.parametrize("call, field", [
    (lambda u, b, r, p, s: u.solve(None), "problem"),
    (lambda u, b, r, p, s: u.solve({}, "exact"), "problem"),
    (lambda u, b, r, p, s: u.evaluate(p, None), "solution"),
    (lambda u, b, r, p, s: u.evaluate(None, s), "problem"),
    (lambda u, b, r, p, s: b.lower_bound(None), "problem"),
    (lambda u, b, r, p, s: u.solve(p, progress=5), "progress"),
    (lambda u, b, r, p, s: b.lower_bound(p, 0.2, 1, 5), "proceed"),
    (lambda u, b, r, p, s: u.solve(p, mu="0.5"), "mu"),
    (lambda u, b, r, p, s: u.read_problem(None), "path"),
    (lambda u, b, r, p, s: u.read_solution(os.devnull, problem=5), "problem"),
    (lambda u, b, r, p, s: u.write_problem(os.devnull, {}), "problem"),
    (lambda u, b, r, p, s: r.routes_bound(p, -1.0, 0.0, 0.0), "mu"),
    (lambda u, b, r, p, s: r.routes_bound(p, 0.2, math.nan, 0.0), "distance"),
    (lambda u, b, r, p, s: r.routes_bound(p, 0.2, 0.0, "1"), "time_bound"),
    (lambda u, b, r, p, s: r.routes_bound(p, 0.2, 0.0, 0.0, "2"), "time_limit"),
    (lambda u, b, r, p, s: r.routes_bound(p, 0.2, 0.0, 0.0, None, 5), "proceed"),
])
def test_api_arguments_are_checked_by_name(call, field):
    import uvrp
    from uvrp import bounds, relaxation

    p = _tiny()
    s = uvrp.solve(p, max_iterations=10).solution
    with pytest.raises(uvrp.UvrpError, match=field):
        call(uvrp, bounds, relaxation, p, s)


def test_numpy_numbers_are_numbers():
    import numpy as np
    import uvrp
    from uvrp import bounds

    p = _tiny()
    assert uvrp.solve(p, mu=np.float32(0.5), max_iterations=10).objective.mu == 0.5
    assert bounds.lower_bound(p, 0.2, time_limit=np.int64(1)).cost > 0


def test_every_callback_stops_on_false_only():
    import numpy as np
    import uvrp
    from uvrp import bounds

    p = _tiny()
    # None (a callback that only reports) goes on: the bound is the one without a callback.
    assert bounds.lower_bound(p, 0.2, proceed=lambda: None) == bounds.lower_bound(p, 0.2)
    # numpy's False stops like False.
    r = uvrp.solve(p, "lns", max_iterations=10**9, progress=lambda _: np.False_)
    assert r.stopped_early


def test_a_relaxation_cut_beyond_every_plan_gives_no_bound_not_an_error():
    from uvrp import relaxation

    assert relaxation.routes_bound(_tiny(), 0.2, 1e30, 0.0) is None
    assert relaxation.routes_bound(_tiny(), 0.2, 0.0, 1e30) is None


def test_a_key_twice_in_one_object_is_refused(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps(GOOD_PROBLEM).replace('"capacity": 1.0', '"capacity": 1.0, "capacity": 100.0'))
    code, _, err = run(["evaluate", str(f), str(f)])
    assert code == 2 and '"capacity" appears twice' in err


def test_a_value_json_cannot_hold_writes_nothing(tmp_path):
    import uvrp

    out = tmp_path / "s.json"
    s = uvrp.solve(_tiny(), max_iterations=10).solution
    with pytest.raises(uvrp.UvrpError, match="cannot be written as JSON"):
        uvrp.write_solution(out, s, note=float("nan"))
    assert not out.exists() and not list(tmp_path.iterdir())


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_an_interrupted_experiment_leaves_no_worker_behind(tmp_path):
    # SIGINT to the command alone (as a job scheduler sends it), not to its process group.
    import time

    proc = subprocess.Popen([sys.executable, "-m", "_uvrp_entry", "experiment", "table2", "-k", "500", "--sizes", "20,300",
                             "--workers", "2", "-o", str(tmp_path / "out"), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + HANG_S
    while len(_children(proc.pid)) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    workers = _children(proc.pid)
    try:
        assert len(workers) >= 2, "the experiment never started its workers"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=HANG_S)
        assert proc.returncode == 130 and err.strip() == "uvrp: interrupted", err
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers)
    finally:  # a failure must not leave them running either
        for w in workers:
            with contextlib.suppress(OSError):
                os.kill(w, signal.SIGKILL)
        with contextlib.suppress(OSError):
            proc.kill()


def test_outputs_in_the_way_are_found_before_the_work(tmp_path):
    # Each command knows the files it writes: one in the way stops it before anything runs.
    from uvrp.experiments import table2

    out = tmp_path / "t2"
    code, _, _ = run(["experiment", "table2", "-k", "1", "--sizes", "2,3", "--workers", "1", "-q", "-o", str(out)])
    assert code == 0 and {p.name for p in out.iterdir()} <= set(table2.OUTPUT_FILES)
    (out / "table2.png").unlink()
    (out / "table2.png").mkdir()
    before = (out / "jobs.jsonl").read_bytes()
    code, _, err = run(["experiment", "table2", "-k", "1", "--sizes", "2,4", "--workers", "1", "-q", "-o", str(out)])
    assert code == 2 and "table2.png: is a directory" in err and (out / "jobs.jsonl").read_bytes() == before


def test_the_demo_writes_only_what_it_checks(tmp_path):
    from uvrp import demo

    result = demo.run(tmp_path, quiet=True, echo=lambda s: None)
    assert {p.name for p in tmp_path.iterdir()} == set(demo.OUTPUT_FILES) == {Path(f).name for f in result.files}


def test_a_simulation_log_that_cannot_be_written_is_refused_first(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD_PROBLEM))
    assert run(["solve", str(tmp_path / "p.json"), "-q", "--max-iterations", "5", "-o", str(tmp_path / "s.json")])[0] == 0
    (tmp_path / "log.json").mkdir()
    code, out, err = run(["simulate", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "--log", str(tmp_path / "log.json"), "-q"])
    assert code == 2 and err.startswith("uvrp: error: --log") and out == ""


def _serve(mode: str):
    """A local port that accepts and then stays silent, or answers like a web server."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []

    def loop() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if mode == "http":
                with contextlib.suppress(OSError):
                    conn.recv(100)
                    conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello" * 100)

    threading.Thread(target=loop, daemon=True).start()
    return server, f"tcp://127.0.0.1:{server.getsockname()[1]}"


@pytest.mark.parametrize("mode, message", [("silent", "no Dask scheduler answered within"),
                                           ("http", "something answered, but not a Dask scheduler")])
def test_a_scheduler_address_that_is_not_one_fails_in_bounded_time(monkeypatch, mode, message):
    pytest.importorskip("distributed")
    import uvrp
    from uvrp.experiments import dask_runner

    monkeypatch.setattr(dask_runner, "CONNECT_TIMEOUT_S", 1)
    server, address = _serve(mode)
    try:
        with pytest.raises(uvrp.UvrpError, match=message):
            dask_runner.DaskRunner(address).map(abs, [1])
    finally:
        server.close()


def test_a_tls_scheduler_without_certificates_is_one_line():
    pytest.importorskip("distributed")
    import uvrp
    from uvrp.experiments import dask_runner

    with pytest.raises(uvrp.UvrpError, match="needs TLS certificates"):
        dask_runner.DaskRunner("tls://127.0.0.1:1").map(abs, [1])


def test_a_journal_line_changed_by_hand_is_refused_on_resuming(tmp_path):
    out = tmp_path / "t2"
    argv = ["experiment", "table2", "-k", "2", "--sizes", "2,3", "--workers", "1", "-q", "-o", str(out)]
    assert run(argv)[0] == 0
    journal = out / "jobs.jsonl"
    lines = journal.read_text().splitlines()
    record = json.loads(lines[1])
    record["row"] = {"x": 1}  # it used to crash the table with a KeyError
    journal.write_text("\n".join([lines[0], json.dumps(record), *lines[2:]]) + "\n")
    code, _, err = run([*argv, "--resume"])
    assert code == 2 and "line 2 was changed after it was written" in err


def test_a_journal_of_one_garbage_line_is_refused_not_dropped(tmp_path):
    out = tmp_path / "t2"
    out.mkdir()
    (out / "jobs.jsonl").write_text("this is not json\n")
    code, _, err = run(["experiment", "table2", "-k", "1", "--sizes", "2,3", "--workers", "1", "-q", "-o", str(out), "--resume"])
    assert code == 2 and "line 1 is not a journal's header" in err
    assert (out / "jobs.jsonl").read_text() == "this is not json\n"
