"""The replay page: damaged logs are refused with one line naming the field (fuzzed from a real
simulation log), predicted replays are exact and bounded in size, and, in a real headless
browser (Debian's chromium with chromium-driver) when one is installed, the page plays."""

import copy
import json
import math
import os
import shutil
import subprocess

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uvrp import UvrpError, generate, solve
from uvrp.cli import main
from uvrp.io import write_problem, write_solution
from uvrp.model import Drone, Mission, Problem, Solution
from uvrp.schedule import predict
from uvrp.viewer import log as log_module
from uvrp.viewer import predicted_log, replay as replay_module, write_replay

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
NODE = shutil.which("node")
needed = os.environ.get("UVRP_REQUIRE_BROWSER") == "1"
browser_only = pytest.mark.skipif(not (CHROMIUM and DRIVER) and not needed,
                                  reason="chromium and chromedriver are not installed (make test installs them)")


@pytest.fixture(scope="module")
def plan():
    p = generate("paper", drones=3, missions=6, seed=2, min_depot_separation=0.6)
    return p, solve(p, "lns", seed=0).solution


@pytest.fixture(scope="module")
def sim_log(plan):
    from uvrp.sim import simulate

    return simulate(*plan, seed=0).log


def page_data(html: str) -> dict:
    """The JSON the page holds, parsed strictly (NaN or Infinity would fail)."""
    start = html.index("const DATA = ") + len("const DATA = ")
    end = html.index(";\n", start)

    def refuse(name):
        raise AssertionError(f"{name} in the page's data")

    return json.loads(html[start:end], parse_constant=refuse)


# -- damaged logs ---------------------------------------------------------------------------------

def _bad(log, path):
    """Writes the page of `log`; returns the error message, or None if it was written."""
    try:
        write_replay(log, path)
    except UvrpError as e:
        assert not path.exists(), "a refused log left a page"
        return str(e)
    page_data(path.read_text())
    return None


def _set(path, value):
    def change(log):
        node = log
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return change


def _delete(path):
    def change(log):
        node = log
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return change


DAMAGE = [
    (_set(["frames", 3, "positions"], "x"), "frames[3].positions: must be a list of [x, y, z]"),
    (_set(["frames", 3, "positions", 1], [1.0, 2.0]), "frames[3].positions[1]: must be a list [x, y, z]"),
    (_set(["frames", 3, "positions", 1, 2], "high"), "frames[3].positions[1][2]: must be a finite number"),
    (_set(["frames", 3, "positions", 0, 0], math.nan), "frames[3].positions[0][0]: must be a finite number"),
    (_set(["frames", 3, "positions", 0, 0], 1e300), "frames[3].positions[0][0]: must be at most"),
    (lambda log: log["frames"][1]["positions"].pop(), "frames[1].positions: must give all 3 drones, got 2"),
    (lambda log: log["frames"][1]["groups"].pop(), "frames[1].groups: must give all 3 drones"),
    (_set(["frames", 1, "groups", 0], 99), "frames[1].groups[0]: must be null or a mission number"),
    (_set(["frames", 1, "groups", 0], True), "frames[1].groups[0]: must be null or a mission number"),
    (_delete(["frames", 2, "t"]), "frames[2].t: missing"),
    (_set(["frames", 2, "t"], math.nan), "frames[2].t: must be a finite number"),
    (_set(["frames", 2, "t"], math.inf), "frames[2].t: must be a finite number"),
    (_set(["frames", 2, "t"], -1.0), "frames[2].t: must be a time of at least 0 s"),
    (_set(["frames", 2, "t"], 10**400), "frames[2].t: must be a finite number"),
    (lambda log: log["frames"].reverse(), "frames[1].t: times must not decrease"),
    (_set(["frames", 4], None), "frames[4]: must be an object"),
    (_delete(["frames"]), "frames: missing"),
    (_set(["frames"], []), "frames: the log has no frames"),
    (_set(["frames"], {"0": {}}), "frames: must be a list"),
    (_delete(["problem"]), "problem: missing"),
    (_set(["problem", "drones", 0, "depot"], [math.nan, 0.0]), "problem: drones[0].depot[0]"),
    (_set(["problem", "missions", 0, "weight"], 10**400), "problem:"),
    (_set(["problem", "drones"], []), "problem:"),
    (_set(["format"], "uvrp-problem/1"), "not a uvrp simulation log"),
    (_set(["events", 0, "t"], math.inf), "events[0].t: must be a finite number"),
    (_set(["events", 0, "kind"], 3), "events[0].kind: must be a string"),
    (_set(["events", 0, "drone"], math.nan), "events[0].drone: must be a finite number"),
    (_set(["events", 0, "deep"], [[[[[1]]]]]), "events[0].deep[0][0][0]: nests deeper"),
    (_set(["events"], "none"), "events: must be a list"),
    (_set(["paths", 0, "points", 0], "x"), "paths[0].points[0]: must be a list [x, y]"),
    (_set(["paths", 0, "points", 1, 1], -math.inf), "paths[0].points[1][1]: must be a finite number"),
    (_delete(["paths", 0, "agent"]), "paths[0].agent: missing"),
    (_set(["summary", "actual_time_s"], math.nan), "summary.actual_time_s: must be a finite number"),
    (_set(["summary"], [1, 2]), "summary: must be an object"),
    (_set(["source"], ["sim"]), "source: must be a string"),
]


@pytest.mark.parametrize("damage, message", DAMAGE, ids=[m.split(":")[0] for _, m in DAMAGE])
def test_a_damaged_log_is_refused_naming_the_field(sim_log, damage, message, tmp_path):
    log = copy.deepcopy(sim_log)
    damage(log)
    error = _bad(log, tmp_path / "r.html")
    assert error is not None and message in error and "\n" not in error


@pytest.mark.parametrize("key, limit", [("frames", log_module.MAX_POSITIONS // 3 + 1),
                                        ("events", log_module.MAX_EVENTS + 1)])
def test_a_log_too_large_to_replay_is_refused_before_it_is_read(sim_log, key, limit, tmp_path):
    log = dict(sim_log, **{key: [sim_log[key][0]] * limit})  # one item many times: cheap to build
    error = _bad(log, tmp_path / "r.html")
    assert error.startswith(f"{key}: ") and "more than a replay can show" in error


def test_a_log_that_is_not_an_object_is_refused(tmp_path):
    assert _bad([1, 2], tmp_path / "r.html") == "log: must be an object, got [1, 2]"


def test_extra_keys_and_values_the_page_does_not_use_are_left_out(sim_log, tmp_path):
    log = copy.deepcopy(sim_log)
    log["frames"][0]["junk"] = math.nan
    log["config"] = {"x": math.inf}
    log["summary"]["min_separation_m"] = math.nan
    assert _bad(log, tmp_path / "r.html") is None


def _paths(node, prefix=()):
    """Every (container, key) in a JSON document, lazily (a log has thousands)."""
    if isinstance(node, dict):
        items = list(node.items())
    elif isinstance(node, list):
        items = list(enumerate(node))
    else:
        return
    for key, child in items:
        yield prefix + (key,)
        yield from _paths(child, prefix + (key,))


JUNK = [None, "x", "", True, 0, -1, 2**64, 10**400, 1e308, -1e-320, math.nan, math.inf, -math.inf, [], {},
        [math.nan], {"t": math.nan}, [[1, 2]], [None, None, None]]


@st.composite
def damaged_logs(draw, log):
    """A log with one to three damages: a key or item dropped, a value of another type (NaN,
    Infinity, huge numbers, containers), a list truncated or reversed, a key of any text added."""
    doc = copy.deepcopy(log)
    for _ in range(draw(st.integers(1, 3))):
        parent, key = _pick(draw, doc)
        if parent is None:
            break
        how = draw(st.sampled_from(["drop", "junk", "truncate", "reverse", "add"]))
        value = parent[key]
        if how == "add" and isinstance(value, dict):
            value[draw(st.text(max_size=4))] = copy.deepcopy(draw(st.sampled_from(JUNK)))
        elif how == "drop":
            del parent[key]
        elif how == "truncate" and isinstance(value, (list, str)) and value:
            parent[key] = value[:draw(st.integers(0, len(value) - 1))]
        elif how == "reverse" and isinstance(value, list):
            parent[key] = value[::-1]
        else:
            parent[key] = copy.deepcopy(draw(st.sampled_from(JUNK)))
    return doc


def _pick(draw, doc):
    """A random place in the document, found by walking down from the top."""
    parent, key, node = None, None, doc
    while isinstance(node, (dict, list)) and node:
        keys = list(node) if isinstance(node, dict) else range(len(node))
        parent, key = node, draw(st.sampled_from(keys))
        node = node[key]
        if draw(st.integers(0, 4)) == 0:  # stop here sometimes: damage whole containers too
            break
    return parent, key


FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                          HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=st.data())
def test_fuzz_a_damaged_simulation_log_is_replayed_or_refused_in_one_line(sim_log, tmp_path, data):
    log = data.draw(damaged_logs(sim_log))
    path = tmp_path / "fuzz.html"
    path.unlink(missing_ok=True)
    error = _bad(log, path)  # anything but UvrpError propagates and fails the test
    assert error is None or ("\n" not in error and len(error) < 300)


@FUZZ
@given(data=st.data())
def test_fuzz_a_damaged_predicted_log_is_replayed_or_refused(plan, tmp_path, data):
    log = data.draw(damaged_logs(predicted_log(*plan)))
    path = tmp_path / "fuzz.html"
    path.unlink(missing_ok=True)
    error = _bad(log, path)
    assert error is None or "\n" not in error


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_uvrp_view_of_a_damaged_log_file_exits_0_or_2_with_one_line(sim_log, tmp_path, data, capsys):
    log = data.draw(damaged_logs(sim_log))
    src, out = tmp_path / "log.json", tmp_path / "view.html"
    out.unlink(missing_ok=True)
    src.write_text(json.dumps(log))  # NaN and Infinity as Python's json writes and reads them
    capsys.readouterr()
    code = main(["view", str(src), "-o", str(out)])
    err = capsys.readouterr().err
    if code == 0:
        page_data(out.read_text())
    else:
        assert code == 2 and err.startswith("uvrp: error: ") and err.count("\n") == 1 and not out.exists()


# -- the page's script, run under node against a stand-in DOM (no browser needed) ------------------

PAGE_RUNNER = r"""
const fs = require("fs");
const html = fs.readFileSync(process.argv[2], "utf8");
const script = html.slice(html.lastIndexOf("<script>") + 8, html.lastIndexOf("</script>"));
const ctx = new Proxy({}, { get: (t, k) => (k in t ? t[k] : () => {}), set: (t, k, v) => { t[k] = v; return true; } });
const els = {}, listeners = {};
const el = id => els[id] || (els[id] = { width: 900, height: 700, value: "0", max: "0", style: {},
  getContext: () => ctx, appendChild: () => {}, addEventListener: (ev, f) => { listeners[id + ":" + ev] = f; } });
global.document = { getElementById: el, createElement: () => ({ style: {} }) };
global.window = global;
global.requestAnimationFrame = () => {};
new Function(script)();
if (window.uvrpReady !== true) throw new Error("the page did not get ready");
const end = Number(el("slider").max);
for (const f of [0, 0.3, 0.7, 1]) { el("slider").value = String(end * f); listeners["slider:input"](); }
console.log(JSON.stringify(window.uvrpState()));
"""


def run_page(page, tmp_path):
    runner = tmp_path / "run_page.js"
    runner.write_text(PAGE_RUNNER)
    done = subprocess.run([NODE, str(runner), str(page)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


node_only = pytest.mark.skipif(NODE is None, reason="node is not installed")


@node_only
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_an_accepted_damaged_log_gives_a_page_that_runs(sim_log, tmp_path, data):
    log = data.draw(damaged_logs(sim_log))
    page = tmp_path / "fuzz.html"
    page.unlink(missing_ok=True)
    if _bad(log, page) is None:
        state = run_page(page, tmp_path)
        assert len(state["positions"]) == 3


def _one_point_plan():
    p = (2.0, 2.0)
    problem = Problem([Drone(p)] * 2, [Mission(p, p, 2.0)], capacity=1.0, speed=0.5)
    return problem, Solution([0], [[0, 1]])


def _huge_plan():
    problem = Problem([Drone((1e6, 1e6)), Drone((0.0, 0.0))], [Mission((0.0, 1e6), (1e6, 0.0), 1.0)])
    return problem, Solution([0], [[1]])


@node_only
@pytest.mark.parametrize("make", [_one_point_plan, _huge_plan, lambda: (Problem([Drone((0.0, 0.0))], []), Solution([], []))],
                         ids=["one point", "a million metres", "no missions"])
def test_degenerate_predicted_replays_run(make, tmp_path):
    problem, solution = make()
    page = write_replay(predicted_log(problem, solution), tmp_path / "r.html")
    state = run_page(page, tmp_path)
    assert len(state["positions"]) == problem.num_drones and all(math.isfinite(c) for p in state["positions"] for c in p)


@node_only
def test_simulation_log_page_runs(sim_log, tmp_path):
    state = run_page(write_replay(sim_log, tmp_path / "r.html"), tmp_path)
    assert len(state["positions"]) == 3


# -- predicted replays ----------------------------------------------------------------------------

def test_predicted_replay_has_a_frame_at_every_leg_start(plan):
    p, s = plan
    log = predicted_log(p, s)
    frames = {f["t"]: f for f in log["frames"]}
    for leg in predict(p, s).legs:
        if leg.t1 <= leg.t0:
            continue
        f = frames[round(leg.t0, 3)]
        assert f["positions"][leg.drone][:2] == pytest.approx(list(leg.start), abs=1e-3)
        assert f["groups"][leg.drone] == (leg.mission if leg.kind in ("lift", "carry", "drop") else None)
    ts = [f["t"] for f in log["frames"]]
    assert ts == sorted(ts) and ts[0] == 0.0


def test_a_predicted_replay_of_many_leg_ends_is_sampled_within_its_size(plan, monkeypatch, tmp_path):
    p, s = plan
    monkeypatch.setattr(replay_module, "MAX_PREDICTED_POSITIONS", 60)
    log = predicted_log(p, s)
    assert len(log["frames"]) * p.num_drones <= 60
    assert log["frames"][-1]["t"] >= predict(p, s).makespan
    assert {e["mission"] for e in log["events"] if e["kind"] == "drop"} == set(range(p.num_missions))
    page_data(write_replay(log, tmp_path / "r.html").read_text())


def test_a_predicted_replay_stays_small_at_scale():
    p = generate("paper", drones=20, missions=600, seed=1)
    log = predicted_log(p, solve(p, "random", seed=0).solution)
    assert len(log["frames"]) * p.num_drones <= replay_module.MAX_PREDICTED_POSITIONS


def test_cli_view_of_a_plan_whose_points_coincide(tmp_path):
    problem, solution = _one_point_plan()
    write_problem(tmp_path / "p.json", problem)
    write_solution(tmp_path / "s.json", solution)
    assert main(["view", str(tmp_path / "p.json"), str(tmp_path / "s.json"), "-o", str(tmp_path / "r.html")]) == 0
    assert page_data((tmp_path / "r.html").read_text())["source"] == "predicted"


def test_the_title_and_strings_cannot_break_out_of_the_page(sim_log, tmp_path):
    log = copy.deepcopy(sim_log)
    log["events"][0]["note"] = "</script><script>alert(1)</script> __TITLE__ __DATA__"
    html = write_replay(log, tmp_path / "r.html", title="<b>__DATA__</b>").read_text()
    assert "</script><script>" not in html and "<b>" not in html
    assert page_data(html)["events"][0]["note"].startswith("</script>")


# -- in a real browser ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1100,900"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    yield driver
    driver.quit()


def _open(browser, path):
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(path.resolve().as_uri())
    WebDriverWait(browser, 10).until(lambda d: d.execute_script("return window.uvrpReady === true"))


def _seek(browser, t):
    browser.execute_script(
        "const s = document.getElementById('slider'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input'));", str(t))
    return browser.execute_script("return window.uvrpState()")


@browser_only
def test_predicted_replay_loads_cleanly_and_the_slider_moves_the_drones(browser, plan, tmp_path_factory):
    p, s = plan
    page = write_replay(predicted_log(p, s), tmp_path_factory.mktemp("r") / "pred.html")
    _open(browser, page)
    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == []
    early = _seek(browser, 0.0)
    shot_early = browser.get_screenshot_as_png()
    end = browser.execute_script("return Number(document.getElementById('slider').max)")
    later = _seek(browser, end / 2)
    shot_later = browser.get_screenshot_as_png()
    assert early["positions"] != later["positions"]
    assert shot_early != shot_later
    assert browser.find_element("id", "clock").text.startswith(f"t = {end / 2:.1f} s")
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []


@browser_only
def test_simulation_log_replays(browser, sim_log, tmp_path_factory):
    log = sim_log
    page = write_replay(log, tmp_path_factory.mktemp("r") / "sim.html")
    assert "http://" not in page.read_text() and "https://" not in page.read_text()  # nothing to fetch
    _open(browser, page)
    a = _seek(browser, 1.0)
    b = _seek(browser, log["frames"][-1]["t"] / 2)
    assert a["positions"] != b["positions"]
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
    # Play runs the clock forward.
    from selenium.webdriver.support.ui import WebDriverWait

    browser.find_element("id", "play").click()
    WebDriverWait(browser, 20).until(lambda d: d.execute_script("return window.uvrpState().t") > b["t"])
