"""`taut explore` in a real browser: Debian's Chromium driven by Playwright
(the Python package only; the browser is the system's, nothing is
downloaded). Run by `.ci/run` as `pytest tests/browser`; skips with a notice
when Chromium or Playwright is missing, unless TAUT_REQUIRE_BROWSER=1.

The test opens the page, waits for the map, checks the canvas is not blank,
moves a slider with the keyboard and checks the map changed, hovers a point
and checks the displayed S∞ against `taut eval` at that point (1e-6), and
saves screenshots (TAUT_SCREENSHOTS, default a temporary folder).
"""

import json
import os
import pathlib
import shutil
import subprocess
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
STUDY = """
title = "browser test: the single-link benchmark"
networks = ["single-link-pulley", "single-link-tensegrity"]
metrics = ["s_inf", "s_ls", "margin"]
yield = 100.0
[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 121
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-40.0, 40.0]
steps = 81
unit = "Nm"
[[axes]]
name = "fy"
bind = "yield"
values = [60.0, 100.0, 140.0]
unit = "N"
"""


def taut_binary():
    exe = os.environ.get("TAUT_BIN") or str(ROOT / "target" / "release" / "taut")
    if not os.path.exists(exe):
        subprocess.run(["cargo", "build", "--release", "--bin", "taut"], cwd=ROOT, check=True)
    return exe


def skip_or_fail(why):
    if os.environ.get("TAUT_REQUIRE_BROWSER") == "1":
        pytest.fail(f"TAUT_REQUIRE_BROWSER=1 but {why}")
    pytest.skip(why)


@pytest.fixture()
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        skip_or_fail("the playwright package is not installed (pip install playwright)")
    if not os.path.exists(CHROMIUM):
        skip_or_fail("Chromium is not installed (apt-get install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


class Explore:
    """`taut explore TARGET` on a free port; stopped on exit."""

    def __init__(self, target):
        self.proc = subprocess.Popen([taut_binary(), "explore", str(target), "--backend", "cpu"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.url = self.proc.stdout.readline().strip()
        assert self.url.startswith("http://127.0.0.1:"), self.url

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=10)


@pytest.fixture()
def server(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    s = Explore(study)
    yield s.url, tmp_path
    s.stop()


@pytest.fixture()
def explore():
    started = []

    def start(target):
        started.append(Explore(target))
        return started[-1].url
    yield start
    for s in started:
        s.stop()


def shots():
    d = pathlib.Path(os.environ.get("TAUT_SCREENSHOTS") or tempfile.mkdtemp(prefix="taut-shots-"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def maps_drawn(page):
    return int(page.evaluate("document.body.dataset.mapsDrawn"))


def points_shown(page):
    return int(page.evaluate("+(document.body.dataset.points || 0)"))


def wait_more_points(page, than):
    page.wait_for_function(f"+(document.body.dataset.points || 0) > {than}", timeout=20000)


def wait_more_maps(page, than):
    page.wait_for_function(f"+document.body.dataset.mapsDrawn > {than}", timeout=20000)


def open_page(browser, url, height=1100):
    """A page at `url`, with the list its uncaught errors go to."""
    page = browser.new_page(viewport={"width": 1500, "height": height})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    return page, errors


def drag(page, x, y, dx, dy, steps):
    """Presses the mouse at (x, y) and moves it `steps` times by (dx, dy)."""
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(x + dx * k, y + dy * k)
    page.mouse.up()


CANVAS_STATS = """(id) => {
  const c = document.getElementById(id), g = c.getContext('2d');
  const d = g.getImageData(0, 0, c.width, c.height).data;
  const colours = new Set(); let h = 0;
  for (let i = 0; i < d.length; i += 4) {
    colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
    h = (h * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
  }
  return {colours: colours.size, hash: h};
}"""


def test_explorer_in_chromium(browser, server):
    url, tmp = server
    out = shots()
    page, errors = open_page(browser, url, height=1000)
    wait_more_maps(page, 0)
    first = page.evaluate(CANVAS_STATS, "map-a")
    assert first["colours"] > 50, f"the map looks blank: {first}"
    page.screenshot(path=str(out / "explore-start.png"))

    # Move the yield slider three steps with the keyboard: the map follows.
    n = maps_drawn(page)
    slider = page.locator("#slider-fy")
    slider.focus()
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    wait_more_maps(page, n)
    page.wait_for_timeout(300)  # the last of the keystrokes' maps
    moved = page.evaluate(CANVAS_STATS, "map-a")
    assert moved["hash"] != first["hash"], "moving the fy slider did not change the map"
    page.screenshot(path=str(out / "explore-slider.png"))

    # Hover a point: S∞ there equals `taut eval` at that point.
    box = page.locator("#map-a").bounding_box()
    n = points_shown(page)
    page.mouse.move(box["x"] + 0.35 * box["width"] * 520 / 584, box["y"] + 0.4 * box["height"])
    wait_more_points(page, n)
    cell = page.locator("#p-sinf")
    shown = float(cell.get_attribute("data-value"))
    text = cell.inner_text()
    assert text.endswith("%") and abs(float(text.split()[0]) / 100 - shown) < 1e-6, text
    q = json.loads(cell.get_attribute("data-q"))
    tau = json.loads(cell.get_attribute("data-tau"))
    net = tmp / "point-network.toml"
    net.write_text(page.locator("#p-network").input_value())
    ev = subprocess.run([taut_binary(), "eval", str(net), "--q", ",".join(map(repr, q)),
                         "--tau", ",".join(map(repr, tau)), "--json"],
                        capture_output=True, text=True, check=True)
    want = json.loads(ev.stdout)["s_inf"]
    assert abs(shown - want) <= 1e-6, f"page S∞ {shown}, taut eval {want}"
    assert page.evaluate(CANVAS_STATS, "scene")["colours"] > 5, "the network drawing is shown"
    adm = page.evaluate(CANVAS_STATS, "admissible")
    assert adm["colours"] > 3, "the admissible torque set is drawn"
    page.screenshot(path=str(out / "explore-hover.png"))

    # Compare the two networks side by side, with their difference.
    n = maps_drawn(page)
    page.locator("#compare").check()
    wait_more_maps(page, n)
    for id_ in ("map-a", "map-b", "map-c"):
        assert page.evaluate(CANVAS_STATS, id_)["colours"] > 50, id_
    page.screenshot(path=str(out / "explore-compare.png"))
    # Export: an SVG with the raster, the level curves and the texts as
    # vectors; a study TOML `taut run` reads.
    with page.expect_download() as d:
        page.click("#export-svg")
    svg = pathlib.Path(d.value.path()).read_text()
    assert svg.startswith("<svg") and svg.count("<image") == 3 and "<path" in svg and "θ₁ (°)" in svg, svg[:300]
    (out / "explore-export.svg").write_text(svg)
    view = browser.new_page(viewport={"width": 1800, "height": 460})
    view.goto((out / "explore-export.svg").as_uri())
    view.screenshot(path=str(out / "explore-export-svg.png"))
    with page.expect_download() as d:
        page.click("#export-toml")
    toml = pathlib.Path(d.value.path()).read_text()
    assert "[[axes]]" in toml and 'file = "explore.png"' in toml, toml
    assert not errors, errors
    print(f"screenshots in {out}")


def eval_point(page, tmp, name):
    """S∞ shown for the point in the panel, and `taut eval` of its network there."""
    cell = page.locator("#p-sinf")
    shown = float(cell.get_attribute("data-value"))
    q = json.loads(cell.get_attribute("data-q"))
    tau = json.loads(cell.get_attribute("data-tau"))
    net = tmp / name
    net.write_text(page.locator("#p-network").input_value())
    ev = subprocess.run([taut_binary(), "eval", str(net), "--q", ",".join(map(repr, q)),
                         "--tau", ",".join(map(repr, tau)), "--json"],
                        capture_output=True, text=True, check=True)
    return shown, json.loads(ev.stdout)["s_inf"]


def scene_drawn(page):
    return int(page.evaluate("+(document.getElementById('scene').dataset.drawn || 0)"))


def test_network_parameters_and_drag_in_chromium(browser, explore, tmp_path):
    """`taut explore single-link-tensegrity`: the network's own parameters
    are sliders; moving one and dragging a node redraw the map; the hovered
    point is `taut eval` of the edited network."""
    out = shots()
    page, errors = open_page(browser, explore("single-link-tensegrity"))
    wait_more_maps(page, 0)
    assert page.locator("#params input[type=range]").count() >= 3
    first = page.evaluate(CANVAS_STATS, "map-a")

    # The bar's length, five steps up (+2.5 %).
    n = maps_drawn(page)
    slider = page.locator("[id='param-bar.link.length']")
    slider.focus()
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    wait_more_maps(page, n)
    page.wait_for_timeout(300)
    lengthened = page.evaluate(CANVAS_STATS, "map-a")
    assert lengthened["hash"] != first["hash"], "moving the length slider did not change the map"
    page.screenshot(path=str(out / "explore-network-slider.png"), full_page=True)

    # The hovered point: S∞ as `taut eval` of the exported (edited) network.
    box = page.locator("#map-a").bounding_box()
    n = points_shown(page)
    page.mouse.move(box["x"] + 0.62 * box["width"] * 520 / 584, box["y"] + 0.35 * box["height"])
    wait_more_points(page, n)
    page.wait_for_timeout(300)   # the last point of the mouse's path
    shown, want = eval_point(page, tmp_path, "edited.toml")
    assert page.locator("#p-sinf").inner_text() != "0.000000 %", "the hovered point, not the start"
    assert abs(shown - want) <= 1e-6, f"page S∞ {shown}, taut eval {want}"
    assert "length = 0.8876" in page.locator("#p-network").input_value()

    # Drag the left anchor 40 px to the left on the drawing.
    page.wait_for_function("document.getElementById('scene').dataset.handles", timeout=20000)
    handles = json.loads(page.evaluate("document.getElementById('scene').dataset.handles"))
    left = next(h for h in handles if h["name"] == "left")
    page.locator("#scene").scroll_into_view_if_needed()
    c = page.locator("#scene").bounding_box()
    scale = c["width"] / 440
    x, y = c["x"] + left["xy"][0] * scale, c["y"] + left["xy"][1] * scale
    n = maps_drawn(page)
    drag(page, x, y, -5, 0, 8)
    wait_more_maps(page, n)
    page.wait_for_timeout(400)
    dragged = page.evaluate(CANVAS_STATS, "map-a")
    assert dragged["hash"] != lengthened["hash"], "dragging a node did not change the map"
    moved = float(page.locator("[id='param-node.left.x']").evaluate("e => e.nextElementSibling.textContent").split()[0])
    assert moved < -0.5, f"node.left.x after the drag: {moved}"
    page.screenshot(path=str(out / "explore-network-drag.png"), full_page=True)

    # A tendon added between two nodes by clicking them.
    n = maps_drawn(page)
    page.click("#add-tendon")
    handles = json.loads(page.evaluate("document.getElementById('scene').dataset.handles"))
    for name in ("right", "tip"):
        h = next(h for h in handles if h["name"] == name)
        page.mouse.click(c["x"] + h["xy"][0] * scale, c["y"] + h["xy"][1] * scale)
    wait_more_maps(page, n)
    assert page.locator("#tendon-list .added").count() == 1
    page.screenshot(path=str(out / "explore-network-tendon.png"), full_page=True)
    assert not errors, errors


def test_plant2_in_chromium(browser, explore):
    """`taut explore plant2`: a map over twist × load and the tower drawn in
    3-D; a drag on the drawing orbits it."""
    out = shots()
    page, errors = open_page(browser, explore("plant2"))
    wait_more_maps(page, 0)
    assert page.evaluate(CANVAS_STATS, "map-a")["colours"] > 50, "the map looks blank"
    page.wait_for_function("+(document.getElementById('scene').dataset.drawn || 0) > 0", timeout=20000)
    before = page.evaluate(CANVAS_STATS, "scene")
    assert before["colours"] > 20, f"the 3-D drawing looks blank: {before}"
    page.screenshot(path=str(out / "explore-plant2.png"), full_page=True)
    page.locator("#scene").scroll_into_view_if_needed()
    c = page.locator("#scene").bounding_box()
    n = scene_drawn(page)
    drag(page, c["x"] + 30, c["y"] + 30, 8, 2, 10)   # on the background, away from the tower
    assert scene_drawn(page) > n
    after = page.evaluate(CANVAS_STATS, "scene")
    assert after["hash"] != before["hash"], "orbiting did not change the drawing"
    page.screenshot(path=str(out / "explore-plant2-orbit.png"), full_page=True)
    assert not errors, errors
