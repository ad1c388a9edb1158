"""The benchmarks' command lines (not their figures: performance is never asserted in tests).

Every benchmark prints its usage for --help, and refuses a bad value with one line and a
non-zero exit before any work, never with a traceback."""

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
SCRIPTS = sorted(p.name for p in BENCHMARKS.glob("bench_*.py"))

sys.path.insert(0, str(BENCHMARKS))
import args as argtypes  # noqa: E402


def run(script: str, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *argv], capture_output=True, text=True,
                          timeout=120)


def test_the_set_of_scripts_is_found():
    assert "bench_peers.py" in SCRIPTS and len(SCRIPTS) >= 15


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_benchmark_prints_its_usage(script):
    out = run(script, "--help")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: ")


# One bad value per script, of the kinds that crashed them (zero counts, negative or NaN times,
# seeds below zero, JSON that is not an object, a variant's bad value).
HOSTILE = [
    ("bench_dask.py", "--short-jobs", "0"),
    ("bench_evaluate.py", "--instances", "3"),
    ("bench_flight.py", "--first-seed", "-5"),
    ("bench_gap.py", "--lns-seconds", "nan"),
    ("bench_interaction.py", "--trials", "0"),
    ("bench_known.py", "--params", "[1]"),
    ("bench_lp_bound.py", "--size", "8,500"),
    ("bench_known.py", "--params", '{"nope": 1}'),
    ("bench_peers.py", "--sizes", "0,0"),
    ("bench_quadrotor.py", "--instances", "0"),
    ("bench_quality.py", "--long-seconds", "-1"),
    ("bench_saga.py", "--instances", "-1"),
    ("bench_scale.py", "--stop-after", "9"),
    ("bench_sim.py", "--size", "5"),
    ("bench_sim_variants.py", 'x={"drop_rate": 5}'),
    ("bench_sim_variants.py", 'x={"interaction": "no"}'),
    ("bench_slack.py", "--seconds", "inf"),
    ("bench_tracking.py", "--hovers", "nan"),
]


def test_every_benchmark_has_a_hostile_case():
    assert {case[0] for case in HOSTILE} == set(SCRIPTS)


@pytest.mark.parametrize("case", HOSTILE, ids=" ".join)
def test_a_bad_value_is_one_line_before_any_work(case):
    out = run(*case)
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert out.stderr.strip().splitlines()[-1].startswith(case[0] + ": error: ")


def test_uvrps_own_errors_are_one_line(tmp_path):
    # A value only the solver refuses (the script cannot know its range): the job fails, and the
    # benchmark says so in one line with exit code 1.
    out = run("bench_known.py", "--only", "paper-4x60-s0", "--seconds", "0.2", "--workers", "1",
              "--params", '{"chains": 0}')
    assert out.returncode == 1, out.stdout + out.stderr
    assert out.stderr.strip() == out.stderr.strip().splitlines()[0]
    assert "chains" in out.stderr and "Traceback" not in out.stderr


def test_argument_types():
    assert argtypes.json_object('{"a": 1}') == {"a": 1}
    assert argtypes.seed("0") == 0 and argtypes.seed(str(2**32 - 1)) == 2**32 - 1
    assert argtypes.pause("0") == 0.0 and argtypes.count_or_none("0") == 0
    for convert, text in [(argtypes.json_object, "[1]"), (argtypes.json_object, "{"), (argtypes.seed, "-1"),
                          (argtypes.seed, str(2**32)), (argtypes.pause, "-0.5"), (argtypes.pause, "nan"),
                          (argtypes.seconds, "0"), (argtypes.count, "0"), (argtypes.count_or_none, "-1")]:
        with pytest.raises(argparse.ArgumentTypeError):
            convert(text)


def test_the_printed_command_can_be_pasted_back(monkeypatch):
    argv = ["benchmarks/bench_known.py", "--params", '{"strings": false}', "--only", "paper-4x60-s0"]
    monkeypatch.setattr(sys, "argv", argv)
    line = argtypes.command()
    assert line.startswith("command: ")
    assert shlex.split(line.removeprefix("command: ")) == [sys.executable, *argv]
