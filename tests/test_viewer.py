"""The replay page in a real headless browser (Debian's chromium with chromium-driver)."""

import os
import shutil

import pytest

from uvrp import generate, solve
from uvrp.viewer import predicted_log, write_replay

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
needed = os.environ.get("UVRP_REQUIRE_BROWSER") == "1"
pytestmark = pytest.mark.skipif(not (CHROMIUM and DRIVER) and not needed,
                                reason="chromium and chromedriver are not installed (make test installs them)")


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


@pytest.fixture(scope="module")
def plan():
    p = generate("paper", drones=3, missions=6, seed=2, min_depot_separation=0.6)
    return p, solve(p, "lns", seed=0).solution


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


def test_simulation_log_replays(browser, plan, tmp_path_factory):
    from uvrp.sim import simulate

    p, s = plan
    log = simulate(p, s, seed=0).log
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
