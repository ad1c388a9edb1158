"""The `uvrp` command. Every error is one line on stderr with exit code 2; output files are
written atomically, so a failed run leaves none half-written. Every option is checked where it
is parsed (`Option types` below), so nothing out of range reaches the library."""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

from . import __version__, interrupts
from .errors import UvrpError
from .evaluation import DEFAULT_MU, evaluate
from .generate import MAX_DRONES, MAX_MISSIONS, PRESETS, generate
from .limits import MAX_COUNT, MAX_SEED, MAX_TIME_LIMIT_S
from .io import check_writable, existing_folder, json_text, names_folder, problem_to_dict, read_problem, read_solution, write_json, write_problem, write_solution
from .progress import JobBar, SimBar, SolverBar, bar
from .solve import DEFAULT_SOLVER, SOLVERS, solve


# ---- Option types: each turns the text into a value in range, or one line saying why not.

MAX_LATENCY_MS = 10_000.0


def _integer(lo: int, hi: int) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r:.40}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer in [{lo}, {_big(hi)}], got {text:.40}")
        return value
    return parse


def _path(text: str) -> Path:
    """A file name; an empty one is refused (as a Path it would be ".", this folder), and so is
    one ending in a separator (a folder's name, which Path would make a file's)."""
    if not text:
        raise argparse.ArgumentTypeError("an empty file name")
    if names_folder(text):
        raise argparse.ArgumentTypeError(f"{text!r:.60} names a folder (it ends in {os.sep}), not a file")
    return Path(text)


def _folder(text: str) -> Path:
    """A folder name; an empty one is refused rather than read as this folder."""
    if not text:
        raise argparse.ArgumentTypeError("an empty folder name (give . for this folder)")
    return Path(text)


def _real(lo: float, hi: float, unit: str = "") -> Any:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r:.40}") from None
        if not (math.isfinite(value) and lo <= value <= hi):
            raise argparse.ArgumentTypeError(f"must be a number in [{lo:g}, {hi:g}]{unit}, got {text:.40}")
        return value
    return parse


def _big(x: int) -> str:
    return "2**64 - 1" if x == 2**64 - 1 else str(x)


def _size(text: str) -> tuple[int, int]:
    try:
        n, m = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N,M such as 4,60, got {text!r:.40}") from None
    if not (1 <= n <= MAX_DRONES and 1 <= m <= MAX_MISSIONS):
        raise argparse.ArgumentTypeError(f"N,M: need 1 <= N <= {MAX_DRONES} drones and 1 <= M <= {MAX_MISSIONS} missions, "
                                         f"got {text:.40}")
    return n, m


def _param(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r:.40}")
    try:
        parsed = json.loads(value)
    except (json.JSONDecodeError, RecursionError, ValueError):
        return key, value
    # Values are numbers, booleans or words: no NaN, Infinity, lists or objects.
    if isinstance(parsed, float) and not math.isfinite(parsed) or isinstance(parsed, (list, dict)):
        raise argparse.ArgumentTypeError(f"{key}: expected a number, got {value!r:.40}")
    return key, parsed


SEED = _integer(0, MAX_SEED)
POSITIVE = _integer(1, MAX_COUNT)
MU = _real(0.0, 1.0)
TIME_LIMIT = _real(0.0, MAX_TIME_LIMIT_S, " s")


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (no usage block), exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"uvrp: error: {_one_line(message)} (see: {self.prog} --help)\n")

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        # Each subcommand refuses what it does not know itself, so the error points to its help.
        parsed, extras = super().parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed, extras


# ---- Ctrl-C: the first one stops the search and keeps its best plan, a second one aborts.

@contextmanager
def _first_interrupt_stops() -> Iterator[list[bool]]:
    """While active, the first SIGINT only sets the flag it yields (`flag[0]`); solvers see it
    through their progress callback and stop with the best plan so far. The second SIGINT
    aborts (`interrupts.abort_when_safe`)."""
    flag = [False]

    def handler(signum: int, frame: Any) -> None:
        if flag[0]:
            interrupts.abort_when_safe()
            return
        flag[0] = True
        # One write: a second Ctrl-C cannot cut it in half.
        interrupts.say(b"uvrp: interrupted: stopping, keeping the best plan so far (Ctrl-C again to abort)")

    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread: leave Ctrl-C alone
        yield flag
        return
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def _json(data: Any) -> str:
    """Strict JSON: a non-finite number (never expected) becomes null rather than `Infinity`."""
    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v
    return json.dumps(clean(data), allow_nan=False)


#: The solvers an experiment sweeps (not `exact`, whose every run takes its whole time limit).
SWEEP_SOLVERS = tuple(s for s in SOLVERS if s != "exact")


def _not_an_input(output: Path | None, *inputs: Path, option: str = "-o") -> None:
    if output is None:
        return
    for path in inputs:
        if path.exists() and output.exists() and output.resolve() == path.resolve():
            raise UvrpError(f"{option} {output}: refusing to overwrite the input file")


def _output_file(output: Path | None, *inputs: Path, option: str = "-o") -> None:
    """Checks before any work that `output` (if given) is none of the `inputs` and can be written."""
    if output is not None:
        _not_an_input(output, *inputs, option=option)
        check_writable(output, option)


def _output_folder(folder: Path, names: tuple[str, ...] = (), option: str = "-o") -> None:
    """Checks before any work that `folder` can take the results, and that none of the files
    `names` it will hold is in the way (a folder, a read-only file). A missing folder is not
    made here but by the first write, so a command refused later leaves nothing behind."""
    try:
        nearest = existing_folder(folder, folder)
    except UvrpError as e:
        raise UvrpError(f"{option} {e}") from None
    if not os.access(nearest, os.W_OK):
        raise UvrpError(f"{option} {folder}: " + ("the folder is not writable" if nearest == folder
                                                   else f"the folder cannot be made in {nearest}"))
    for name in names:
        check_writable(folder / name, option)


def _process_age() -> float:
    """Seconds since this process started (imports and loading count against --time-limit);
    0 where /proc is not there."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(fields[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return 0.0


def cmd_generate(a: argparse.Namespace) -> int:
    _output_file(a.output)
    problem = generate(a.preset, a.drones, a.missions, a.seed, a.min_depot_separation)
    if a.output:
        write_problem(a.output, problem)
        if not a.quiet:
            print(f"wrote {a.output}: {a.drones} drones, {a.missions} missions", file=sys.stderr)
    else:
        sys.stdout.write(json_text(problem_to_dict(problem)))
    return 0


def cmd_solve(a: argparse.Namespace) -> int:
    _output_file(a.output, a.problem)  # known before searching, not after
    problem = read_problem(a.problem)
    with _first_interrupt_stops() as interrupted, bar(f"{a.solver}", None, a.quiet) as b:
        draw = SolverBar(b)

        def progress(p: Any) -> bool:
            draw(p)
            return not interrupted[0]

        # The limit is the command's: what starting up and loading took is already spent.
        limit = None if a.time_limit is None else max(0.0, a.time_limit - _process_age())
        result = solve(problem, a.solver, mu=a.mu, seed=a.seed, time_limit=limit,
                       max_iterations=a.max_iterations, params=dict(a.param), progress=progress)
    marks = {"interrupted": True} if interrupted[0] else {}
    if a.output:
        write_solution(a.output, result.solution, result.objective, solver=a.solver, seed=a.seed, **marks)
    if interrupted[0]:
        where = f"; wrote it to {a.output}" if a.output else ""
        print(f"uvrp: interrupted: best plan so far J {result.cost:.2f}{where}", file=sys.stderr)
    if a.json:
        print(_json({"solver": a.solver, **result.objective.to_dict(), "runtime_s": result.runtime_s,
                     "iterations": result.iterations, "bound": result.bound.cost, "gap": result.gap, **marks}))
    elif not a.quiet or not a.output:
        print(result.summary())
    return 130 if interrupted[0] else 0


def cmd_evaluate(a: argparse.Namespace) -> int:
    problem = read_problem(a.problem)
    solution = read_solution(a.solution, problem)
    ev = evaluate(problem, solution, a.mu)
    if a.json:
        o = ev.objective
        print(_json({"distance": o.distance, "time": o.time, "cost": o.cost, "mu": o.mu}))
    else:
        print(ev.summary())
    return 0


def cmd_table2(a: argparse.Namespace) -> int:
    from .experiments import table2

    _output_folder(a.output, table2.OUTPUT_FILES)

    sizes = table2.SIZES if not a.sizes else tuple(a.sizes)
    todo = a.instances * len(sizes)
    with bar("table2 instances", todo, a.quiet, unit="inst") as b:
        result = table2.run(a.instances, sizes, seed=a.seed, mu=a.mu, runner=_runner(a), **_jobs(a, b))
    return _report(result, a)


def cmd_pareto(a: argparse.Namespace) -> int:
    from .experiments import pareto

    _output_folder(a.output, pareto.OUTPUT_FILES)

    solvers = tuple(a.solvers)
    todo = a.runs * len(a.mus) * len(solvers)
    with bar("pareto runs", todo, a.quiet, unit="run") as b:
        result = pareto.run(a.runs, mus=a.mus, solvers=solvers, drones=a.drones, missions=a.missions,
                            instance_seed=a.instance_seed, seed=a.seed, runner=_runner(a), **_jobs(a, b))
    return _report(result, a)


def cmd_simulate(a: argparse.Namespace) -> int:
    from .sim import SimConfig, simulate

    log = a.log if a.log is not None else a.solution.with_suffix(".simlog.json")
    _output_file(log, a.problem, a.solution, option="--log")  # known before simulating, not after
    problem = read_problem(a.problem)
    solution = read_solution(a.solution, problem)
    latency = a.latency_ms / 1000.0  # the protocol's delivery bound follows the bus's latency
    commit = max(SimConfig.commit_s, SimConfig.least_commit_s(latency, SimConfig.dt))
    cfg = SimConfig(latency_s=latency, commit_s=commit, drop_rate=a.drop_rate, gui=a.gui, dynamics=a.dynamics)
    with bar("simulating", None, a.quiet, unit="s") as b:
        result = simulate(problem, solution, cfg, seed=a.seed, progress=SimBar(b))
    path = result.write_log(log)
    print(result.report.summary())
    if not a.quiet:
        print(f"wrote {path}", file=sys.stderr)
    return 0 if not result.report.deadlock else 1


def cmd_fly(a: argparse.Namespace) -> int:
    from .flight import fly, read_fleet

    log = a.log if a.log is not None else a.solution.with_suffix(".flightlog.json")
    _not_an_input(log, a.problem, a.solution, a.fleet, option="--log")
    _output_folder(log.parent, (log.name,), "--log")  # known before flying, not after
    problem = read_problem(a.problem)
    solution = read_solution(a.solution, problem)
    fleet = read_fleet(a.fleet, problem)
    with bar("dry run" if a.dry_run else "flying", None, a.quiet, unit="s") as b:
        result = fly(problem, solution, fleet, dry_run=a.dry_run, seed=a.seed, progress=SimBar(b))
    if a.dry_run:
        print(result.describe(fleet))
    path = write_json(log, result.log)
    print(result.report.summary())
    if not a.quiet:
        print(f"wrote {path}", file=sys.stderr)
    return 0 if not result.report.deadlock else 1


def cmd_sim_vs_predicted(a: argparse.Namespace) -> int:
    from .experiments import sim_vs_predicted as svp

    _output_folder(a.output, svp.OUTPUT_FILES)

    sizes = svp.SIZES if not a.sizes else tuple(a.sizes)
    with bar("trials", a.trials * a.instances * len(sizes), a.quiet, unit="trial") as b:
        result = svp.run(a.trials, sizes, instances=a.instances, solver=a.solver, seed=a.seed,
                         runner=_runner(a), **_jobs(a, b))
    return _report(result, a)


def cmd_plot(a: argparse.Namespace) -> int:
    from .plotting import plot_plan
    from .plotting.plan import PLAN_FILES

    for name in PLAN_FILES:  # a file there may be a link to an input
        _not_an_input(a.output / name, a.problem, a.solution)
    _output_folder(a.output, PLAN_FILES)
    problem = read_problem(a.problem)
    solution = read_solution(a.solution, problem)
    for path in plot_plan(problem, solution, a.output):
        print(path)
    return 0


def cmd_view(a: argparse.Namespace) -> int:
    from .io import load_json
    from .viewer import predicted_log, write_replay

    _output_file(a.output, *a.inputs)
    if len(a.inputs) == 1:
        log = load_json(a.inputs[0])
        if not isinstance(log, dict):
            raise UvrpError(f"{a.inputs[0]}: not a simulation log")
        title = f"uvrp replay: {a.inputs[0].name}"
    elif len(a.inputs) == 2:
        problem = read_problem(a.inputs[0])
        log = predicted_log(problem, read_solution(a.inputs[1], problem))
        title = f"uvrp replay (predicted): {a.inputs[1].name}"
    else:
        raise UvrpError("view: give a simulation log, or a problem and a solution")
    try:
        print(write_replay(log, a.output, title))
    except UvrpError as e:
        if len(a.inputs) != 1 or str(e).startswith(str(a.output)):
            raise
        raise UvrpError(f"{a.inputs[0]}: {e}") from None
    return 0


def _report(result: Any, a: argparse.Namespace) -> int:
    """Writes an experiment's files and prints its table."""
    paths = result.write(a.output)
    print(result.markdown())
    if not a.quiet:
        print("wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
    return 0


def _runner(a: argparse.Namespace):
    from .experiments.dask_runner import runner_for

    return runner_for(a.workers, a.scheduler, a.cluster)


def _jobs(a: argparse.Namespace, b) -> dict:
    """An experiment's journal in its output folder, and its progress on the bar."""
    return {"journal": a.output, "resume": a.resume, "on_progress": JobBar(b)}


def cmd_demo(a: argparse.Namespace) -> int:
    from . import demo

    _output_folder(a.output, demo.OUTPUT_FILES)

    demo.run(a.output, seed=a.seed, quiet=a.quiet)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="uvrp", description="Collaborative payload transport with drone swarms.")
    p.add_argument("--version", action="version", version=f"uvrp {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument("--quiet", "-q", action="store_true", help="no progress output")

    def experiment_common(q: argparse.ArgumentParser, output: str) -> None:
        q.add_argument("--seed", type=SEED, default=0)
        q.add_argument("--workers", type=_integer(1, 1024), default=None, help="worker processes (default: all cores)")
        q.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the jobs on this Dask cluster")
        q.add_argument("--cluster", choices=("local",), help="start a Dask LocalCluster (--workers processes)")
        q.add_argument("--resume", action="store_true",
                       help="skip the jobs already in OUTPUT/jobs.jsonl (refused if written with other settings)")
        q.add_argument("-o", "--output", type=_folder, default=Path(output))
        common(q)

    g = sub.add_parser("generate", help="generate a random instance")
    g.add_argument("--preset", choices=PRESETS, default="paper")
    g.add_argument("--drones", "-n", type=_integer(1, MAX_DRONES), default=4)
    g.add_argument("--missions", "-m", type=_integer(0, MAX_MISSIONS), default=60)
    g.add_argument("--seed", type=SEED, default=0)
    g.add_argument("--min-depot-separation", type=_real(0.0, 8.0, " m"), default=0.0, metavar="M",
                   help="keep depots at least M metres apart (for simulation and flight)")
    g.add_argument("-o", "--output", type=_path, help="problem file to write (default: print JSON)")
    common(g)
    g.set_defaults(func=cmd_generate)

    s = sub.add_parser("solve", help="solve a problem file")
    s.add_argument("problem", type=_path)
    s.add_argument("--solver", choices=SOLVERS, default=DEFAULT_SOLVER)
    s.add_argument("--mu", type=MU, default=DEFAULT_MU, help="weight of J_dist in J (default 0.2)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--time-limit", type=TIME_LIMIT, metavar="SEC",
                   help="wall-clock limit for the whole call, bound included")
    s.add_argument("--max-iterations", type=POSITIVE, metavar="N")
    s.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                   help="solver parameter, e.g. --param chains=4 for lns or --param ga_iterations=100 for saga (repeatable; see default_params)")
    s.add_argument("-o", "--output", type=_path, help="solution file to write")
    s.add_argument("--json", action="store_true", help="print the objective as JSON")
    common(s)
    s.set_defaults(func=cmd_solve)

    e = sub.add_parser("evaluate", help="evaluate a solution exactly")
    e.add_argument("problem", type=_path)
    e.add_argument("solution", type=_path)
    e.add_argument("--mu", type=MU, default=DEFAULT_MU)
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=cmd_evaluate)

    x = sub.add_parser("experiment", help="the paper's experiments")
    xs = x.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT", parser_class=_Parser)
    t = xs.add_parser("table2", help="SAGA against random assignment (the paper's table)")
    t.add_argument("--instances", "-k", type=_integer(1, 1_000_000), default=100)
    t.add_argument("--sizes", nargs="+", type=_size, metavar="N,M", help="sizes to run (default: the paper's seven)")
    t.add_argument("--mu", type=MU, default=DEFAULT_MU)
    experiment_common(t, "results/table2")
    t.set_defaults(func=cmd_table2)

    pa = xs.add_parser("pareto", help="the paper's Pareto-frontier sweep over mu")
    pa.add_argument("--runs", "-r", type=_integer(1, 1_000_000), default=20, help="runs per mu and solver (the paper: 800)")
    pa.add_argument("--mus", type=MU, nargs="+", default=[0.15, 0.30, 0.45, 0.60, 0.75, 0.90])
    pa.add_argument("--solvers", nargs="+", choices=SWEEP_SOLVERS, default=["saga", DEFAULT_SOLVER])
    pa.add_argument("--drones", "-n", type=_integer(1, MAX_DRONES), default=4)
    pa.add_argument("--missions", "-m", type=_integer(1, MAX_MISSIONS), default=100)
    pa.add_argument("--instance-seed", type=SEED, default=0)
    experiment_common(pa, "results/pareto")
    pa.set_defaults(func=cmd_pareto)

    sv = xs.add_parser("sim-vs-predicted", help="the paper's predicted-against-simulated table")
    sv.add_argument("--trials", "-t", type=_integer(1, 1_000_000), default=5,
                    help="trials per instance (the paper: 50 of one instance)")
    sv.add_argument("--instances", "-k", type=_integer(1, 1_000_000), default=1,
                    help="instances per size (default 1, as the paper)")
    sv.add_argument("--sizes", nargs="+", type=_size, metavar="N,M", help="sizes (default: 3,15 4,20 5,25 5,30)")
    sv.add_argument("--solver", choices=SWEEP_SOLVERS, default="saga", help="planner of each trial (the paper: saga)")
    experiment_common(sv, "results/sim-vs-predicted")
    sv.set_defaults(func=cmd_sim_vs_predicted)

    sm = sub.add_parser("simulate", help="fly a plan in the PyBullet simulator (prioritised planning in space-time)")
    sm.add_argument("problem", type=_path)
    sm.add_argument("solution", type=_path)
    sm.add_argument("--log", type=_path, help="JSON log to write (default: SOLUTION.simlog.json)")
    sm.add_argument("--latency-ms", type=_real(0.0, MAX_LATENCY_MS, " ms"), default=3.94,
                    help="message bus latency (default 3.94 ms)")
    sm.add_argument("--drop-rate", type=_real(0.0, 0.9), default=0.0,
                    help="share of bus messages lost, 0 ... 0.9 (default 0; agents re-send)")
    sm.add_argument("--dynamics", choices=("integrator", "quadrotor"), default="integrator",
                    help="drone model: single integrator (default, as in the paper) or Crazyflie quadrotor "
                         "dynamics from PyFlyt")
    sm.add_argument("--seed", type=SEED, default=0)
    sm.add_argument("--gui", action="store_true", help="open PyBullet's window")
    common(sm)
    sm.set_defaults(func=cmd_simulate)

    fl = sub.add_parser("fly", help="fly a plan on Crazyflies through cflib (or --dry-run: print every command)")
    fl.add_argument("problem", type=_path)
    fl.add_argument("solution", type=_path)
    fl.add_argument("--fleet", type=_path, required=True,
                    help="Crazyswarm2-style crazyflies.yaml: robots with uri and initial_position on their depots")
    fl.add_argument("--dry-run", action="store_true", help="no radio: print the command sequence of every drone")
    fl.add_argument("--log", type=_path, help="JSON log to write (default: SOLUTION.flightlog.json)")
    fl.add_argument("--seed", type=SEED, default=0)
    common(fl)
    fl.set_defaults(func=cmd_fly)

    pl = sub.add_parser("plot", help="draw a plan's routes and timeline")
    pl.add_argument("problem", type=_path)
    pl.add_argument("solution", type=_path)
    pl.add_argument("-o", "--output", type=_folder, default=Path("plots"), help="folder for routes.png, timeline.png")
    pl.set_defaults(func=cmd_plot)

    vw = sub.add_parser("view", help="write a self-contained HTML replay of a log, or of a plan's prediction")
    vw.add_argument("inputs", type=_path, nargs="+", metavar="LOG.json | PROBLEM SOLUTION")
    vw.add_argument("-o", "--output", type=_path, default=Path("replay.html"))
    vw.set_defaults(func=cmd_view)

    d = sub.add_parser("demo", help="generate, solve and compare on the embedded default")
    d.add_argument("-o", "--output", type=_folder, default=Path("uvrp-demo"))
    d.add_argument("--seed", type=SEED, default=0)
    common(d)
    d.set_defaults(func=cmd_demo)
    return p


def _one_line(message: str) -> str:
    """A message that stays on one line whatever a user put in a file name or a key."""
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in message)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = args.func(args)
        sys.stdout.flush()  # here, where a reader that left is answered, not at exit
        return code
    except UvrpError as e:
        print(f"uvrp: error: {_one_line(str(e))}", file=sys.stderr)
        return 2
    except BrokenPipeError as e:
        if e.filename is None:  # stdout's reader left (`| head`): done, as other tools are
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nor at exit's flush
            return 141
        print(f"uvrp: error: {_one_line(f'{e.filename}: {e.strerror or e}')}", file=sys.stderr)
        return 2
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        print(f"uvrp: error: {_one_line(f'{where}{e.strerror or e}')}", file=sys.stderr)
        return 2
    except MemoryError:
        print("uvrp: error: out of memory (the instance or an option is too large for this machine)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Raised by a library's own handler (or main() called without `_entry`): leave the
        # same way (finalising the interpreter while CP-SAT's thread runs would abort).
        interrupts.abort()


if __name__ == "__main__":
    sys.exit(main())
