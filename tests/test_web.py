"""The web explorer (apps/explorer/web.py) in a real headless browser, and the example notebook.

The server runs as ``pbrviz explore --web`` in a child process on 127.0.0.1
and a free port; the page is opened in Debian's Chromium through the system
chromedriver (Selenium; ``make test`` installs both when missing). Only
loopback traffic: the browser maps every other host name to nothing.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("trame")
pytest.importorskip("trame_vtk")
pytest.importorskip("selenium")

from pbrviz_apps.explorer import browser as B  # noqa: E402
from pbrviz_apps.explorer.state import parse_value  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _need_chromium():
    missing = [p for p in (B.CHROMIUM, B.CHROMEDRIVER) if not shutil.which(p)]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (make test installs chromium and "
                    f"chromium-driver)")


def _refusal(key, value) -> str:
    with pytest.raises(ValueError) as e:
        parse_value(key, value)
    return str(e.value)


def _wait(fn, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = fn()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _processes_with(text) -> list[str]:
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if text in line and "ps -eo" not in line]


def _changed_fraction(a, b) -> float:
    if a.shape != b.shape:
        return 1.0
    return float(np.mean(np.any(a != b, axis=-1)))


def test_web_explorer_in_headless_chromium(tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    _need_chromium()
    profile = tmp_path / "chrome-profile"
    # the browser starts first: the server's idle clock runs from its own start until a page
    # connects, and a loaded 2-core machine can take longer than that to start chromium
    drv = B.chrome(profile)
    try:
        srv = B.WebServer(pane_size=192, idle_timeout=8).__enter__()
    except BaseException:
        drv.quit()     # the server did not start: leave no browser behind
        raise
    try:
        assert srv.url.startswith("http://127.0.0.1:")
        assert "bound to 127.0.0.1: this machine only" in srv.output[-1]
        try:
            drv.get(srv.url)
            B.wait_for_panes(drv)
            lobe0 = B.element_pixels(drv, "#lobe-view img")
            pbr0 = B.element_pixels(drv, "#img-pbr")
            srcs0 = drv.execute_script(
                "return [document.querySelector('#lobe-view img').src, "
                "document.querySelector('#img-pbr').src]")

            # move the roughness control as a user does: click its track at 85 %
            track = drv.find_element(By.CSS_SELECTOR, "#ctl-roughness .v-slider-track")
            w = track.size["width"]
            ActionChains(drv).move_to_element_with_offset(track, int(0.35 * w), 0).click().perform()
            _wait(lambda: drv.execute_script(
                "const a = [document.querySelector('#lobe-view img'), "
                "document.querySelector('#img-pbr')];"
                "return a.every((e, k) => e.src !== arguments[0][k] && e.complete)", srcs0),
                60, "the lobe and pbrviz panes to change")
            r = drv.execute_script("return window.trame.state.get('roughness')")
            assert 0.75 < float(r) < 0.95, r
            time.sleep(0.5)   # the streamed lobe frame: let the last one arrive
            lobe1 = B.element_pixels(drv, "#lobe-view img")
            pbr1 = B.element_pixels(drv, "#img-pbr")
            assert _changed_fraction(lobe0, lobe1) > 0.01
            assert _changed_fraction(pbr0, pbr1) > 0.05
            assert f"r={float(r):.2f}" in drv.find_element(By.ID, "pane-lobe").text

            # bad requests straight through the web socket: refused as --set refuses them,
            # shown in the page, the control snaps back, the server goes on
            for bad in ("abc", 5, "0.5; drop"):
                drv.execute_script("window.trame.state.set('roughness', arguments[0])", bad)
                expect = _refusal("roughness", bad)
                _wait(lambda: drv.execute_script(
                    "const e = document.getElementById('error'); return e && e.textContent"
                ) == expect, 30, f"the refusal of {bad!r} in the page")
                _wait(lambda: drv.execute_script("return window.trame.state.get('roughness')")
                      == r, 30, "the roughness control to snap back")
            ms = B.timed_change(drv, "roughness", 0.5)
            assert ms >= 0, "a valid change after the refusals did not redraw the panes"
            _wait(lambda: not drv.execute_script("return document.getElementById('error')"),
                  30, "the refusal to be cleared")
            print(f"web latency (page clock, 192² panes): {ms:.0f} ms")

            drv.save_screenshot(str(tmp_path / "web_explorer.png"))
            errors = B.browser_errors(drv)
            assert errors == [], errors
        finally:
            drv.quit()
        # the browser has gone: the server stops by itself after its idle timeout
        rc = srv.wait_exit(90)
        assert rc is not None, "the server did not stop by itself"
    finally:
        srv.__exit__(None, None, None)
    assert (tmp_path / "web_explorer.png").stat().st_size > 10_000
    # nothing left behind: no browser on this profile, no server on this port
    _wait(lambda: not _processes_with(str(profile)), 30, "the browser processes to end")
    assert not _processes_with(f"--port {srv.port}")


def test_web_server_refuses_bad_cli_options(capsys):
    from pbrviz_apps.cli import main

    assert main(["explore", "--web", "--port", "70000"]) == 2
    assert "--port must be in [0, 65535]" in capsys.readouterr().err
    assert main(["explore", "--web", "--set", "roughness=abc"]) == 2
    assert _refusal("roughness", "abc") in capsys.readouterr().err


def test_example_notebook_runs_headless():
    """docs/explorer.ipynb, executed by nbclient in a fresh kernel: the explorer inline."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(ROOT / "docs" / "explorer.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(ROOT / "docs")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    html = [o["data"]["text/html"] for o in outputs if "data" in o and "text/html" in o["data"]]
    assert any("<iframe" in h and "http://127.0.0.1:" in h for h in html), outputs
    text = "".join(o.get("text", "") for o in outputs)
    assert "lobe points" in text and "stopped" in text, text


def test_click_on_the_pbrviz_pane_probes_that_pixel(tmp_path):
    """Clicking the pbrviz image in the real page probes the pane pixel under the cursor: the
    page shows the numbers pbrviz.probe gives for that pixel (the same explorer scene
    computed here), the lobe redraws for that pixel, a term button switches its term, and
    a click on the background says there is nothing there."""
    import re

    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    from pbrviz_apps.explorer.state import Controller

    _need_chromium()
    n = 192
    with B.WebServer(pane_size=n, idle_timeout=0) as srv:
        drv = B.chrome(tmp_path / "chrome-profile")
        try:
            drv.get(srv.url)
            B.wait_for_panes(drv)
            text = lambda: drv.find_element(By.ID, "probe-text").text  # noqa: E731
            title = lambda: drv.find_element(By.ID, "pane-lobe").text  # noqa: E731
            assert "click the pbrviz pane" in text()
            img = drv.find_element(By.ID, "img-pbr")
            lobe0 = drv.execute_script("return document.querySelector('#lobe-view img').src")
            # offsets from the image's centre: a third of the way in from its left edge
            ActionChains(drv).move_to_element_with_offset(img, -n // 6, 0).click().perform()
            got = _wait(lambda: re.search(r"pixel \((\d+), (\d+)\): sphere", text()), 120,
                        "the probe's numbers in the page")
            col, row = int(got.group(1)), int(got.group(2))
            assert abs(col - n // 3) <= 1 and abs(row - n // 2) <= 1, (col, row)
            ctl = Controller(pane_size=n)
            ctl.update()
            want = ctl.probe(col, row)
            assert want.hit
            assert text().splitlines() == want.lines()
            assert re.search(rf"f_r at pixel \({col}, {row}\)", title())
            _wait(lambda: drv.execute_script(
                "return document.querySelector('#lobe-view img').src") != lobe0, 60,
                "the lobe to redraw for the pixel")
            # the term buttons still switch what is plotted
            drv.find_element(By.XPATH, "//div[@id='ctl-term']//button[normalize-space()='D']").click()
            _wait(lambda: re.search(rf"\bD at pixel \({col}, {row}\)", title()), 60,
                  "the D lobe of the probed pixel")
            # the background: the top-left corner of the pane
            ActionChains(drv).move_to_element_with_offset(img, -n // 2 + 3, -n // 2 + 3).click().perform()
            _wait(lambda: "background (no surface there)" in text(), 60, "the background's line")
            assert "at pixel" not in title()
            assert B.browser_errors(drv) == []
        finally:
            drv.quit()


_BOXES = """
const r = s => { const b = document.querySelector(s).getBoundingClientRect();
                 return [b.left, b.top, b.right, b.bottom]; };
const out = {view: [window.innerWidth, window.innerHeight, window.devicePixelRatio]};
for (const s of ['#lobe-view', '#img-pbr', '#img-phong', '#img-vtk', '#info-phong', '#info-vtk',
                 '#controls'])
  out[s] = r(s);
document.querySelectorAll('[id^=ctl-]').forEach(e => out['#' + e.id] = r('#' + e.id));
return out;"""


def _natural_size(drv):
    return drv.execute_script("return [...document.querySelectorAll('#img-pbr, #img-phong, #img-vtk')]"
                              ".map(e => e.complete ? e.naturalWidth : 0)")


def _fits(drv, n_max, *, every_control=True):
    """The page's boxes inside its viewport; the size the server renders at for it: the panes'
    CSS size there times the device pixel ratio (render_size, the formula of pane_css), which
    the sphere panes' pictures have once the server has followed the page's size."""
    from pbrviz_apps.explorer.web import render_size

    boxes = drv.execute_script(_BOXES)
    W, H, dpr = boxes.pop("view")
    assert len([k for k in boxes if k.startswith("#ctl-")]) >= 10, boxes
    for sel, (left, top, right, bottom) in boxes.items():
        if every_control or not sel.startswith("#ctl-"):
            assert 0 <= left and right <= W and 0 <= top and bottom <= H, (sel, boxes[sel], W, H)
        else:   # in the control column, which scrolls on its own: inside it across
            c = boxes["#controls"]
            assert c[0] <= left and right <= c[2], (sel, boxes[sel], c)
    vp = drv.execute_script("return window.trame.state.get('viewport')")
    n = render_size(vp["size"]["width"], vp["size"]["height"], dpr, n_max)
    _wait(lambda: _natural_size(drv) == [n] * 3, 180, f"the sphere panes rendered at {n}²")
    return boxes, n


def test_page_fits_the_window_and_latency_per_pane(tmp_path):
    """With 512² panes asked for, in a 1400x1000 window the four panes and every control are
    inside the viewport (the panes scale to it, and are rendered at the size shown: at most
    512²); a roughness change is timed per pane on the page's clock (printed, never asserted:
    the machine's load decides it), and at rest the sphere panes are lossless again: the
    pbrviz picture decodes to the controller's own bytes at that size. Then the window is
    made 800 px wide (a notebook cell's width): the panes shrink to fit beside the controls,
    which stay in view, and the server renders them again at the new size."""
    from PIL import Image
    import base64 as b64
    import io
    import os

    from pbrviz_apps.explorer.state import Controller

    _need_chromium()

    def shown(drv):
        src = drv.execute_script("return document.querySelector('#img-pbr').src")
        assert src.startswith("data:image/png;base64,")
        return np.asarray(Image.open(io.BytesIO(b64.b64decode(src.split(",", 1)[1]))).convert("RGB"))

    def controller_image(n, roughness):
        ctl = Controller(pane_size=n)
        ctl.set("roughness", roughness)
        ctl.update()
        return ctl.image("pbr")

    with B.WebServer(pane_size=512, idle_timeout=0) as srv:
        drv = B.chrome(tmp_path / "chrome-profile", width=1400, height=1000)
        try:
            drv.get(srv.url)
            B.wait_for_panes(drv, timeout=180)
            boxes, n = _fits(drv, 512)
            side = boxes["#img-pbr"][2] - boxes["#img-pbr"][0]
            assert 300 < side <= 512 and side <= n < side + 16, (side, n)   # scaled to the viewport
            ms = []
            for v in (0.35, 0.55, 0.45):
                vtk0 = drv.execute_script("return document.querySelector('#seq-vtk').textContent")
                r = B.timed_change_panes(drv, "roughness", v)
                assert not r.get("timed_out"), r
                assert B.wait_at_rest(drv, vtk0, 120), "the lossless pictures and VTK pane"
                ms.append({k.split()[0]: round(r[k]["paint"]) for k in r if isinstance(r[k], dict)})
            print(f"web latency per pane (page clock, {n}², load {os.getloadavg()[0]:.1f}): {ms}")
            np.testing.assert_array_equal(shown(drv), controller_image(n, 0.45))

            # a notebook cell's width: the panes shrink beside the controls, drawn anew at their size
            vtk0 = drv.execute_script("return document.querySelector('#seq-vtk').textContent")
            drv.set_window_size(800, 1000)
            boxes2, n2 = _fits(drv, 512, every_control=False)
            side2 = boxes2["#img-pbr"][2] - boxes2["#img-pbr"][0]
            assert side2 < side - 50 and side2 <= n2 < side2 + 16 and n2 < n, (side2, n2, side, n)
            assert boxes2["#controls"][2] <= 800 and boxes2["#controls"][2] - boxes2["#controls"][0] >= 260
            assert B.wait_at_rest(drv, vtk0, 120), "the lossless pictures and VTK pane at the new size"
            np.testing.assert_array_equal(shown(drv), controller_image(n2, 0.45))
            assert B.browser_errors(drv) == []
        finally:
            drv.quit()


def _rss_mb(pid) -> float:
    with open(f"/proc/{pid}/status") as f:
        kb = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    return kb / 1024.0


_DRAG = """
const [values, done] = arguments;
let i = 0;
function step() {            // one change per frame: as fast as the page can send them
  window.trame.state.set('roughness', values[i]);
  if (++i < values.length) requestAnimationFrame(step); else done(true);
}
step();
"""


def test_a_long_drag_leaves_memory_flat_and_the_last_state_drawn_in_two_tabs(tmp_path):
    """200 roughness changes sent one per frame, twice: the server's resident memory grows
    by less than 100 MB over the second drag (a leak of the panes' images, ~1 MB each at
    256², would be ~200 MB; fresh clones measured under 40 MB and once 57 MB: the
    allocator's and the kernel binaries' share), the last value is what every pane shows at
    rest, and a second tab on the same server sees the same state and pictures."""
    from PIL import Image
    import base64 as b64
    import io

    from selenium.webdriver.common.by import By

    from pbrviz_apps.explorer.state import Controller

    _need_chromium()
    n = 256
    with B.WebServer(pane_size=n, idle_timeout=0) as srv:
        drv = B.chrome(tmp_path / "chrome-profile")
        try:
            drv.get(srv.url)
            B.wait_for_panes(drv, timeout=180)
            drv.set_script_timeout(300)
            rss = []
            for k in range(2):
                values = [round(0.1 + 0.8 * ((i * 37 + k) % 200) / 199, 4) for i in range(200)]
                values[-1] = 0.6 + 0.1 * k
                drv.execute_async_script(_DRAG, values)
                _wait(lambda: drv.execute_script("return window.trame.state.get('roughness')")
                      == values[-1], 120, "the last value in the page")
                _wait(lambda: f"r={values[-1]:.2f}" in drv.find_element(By.ID, "pane-lobe").text,
                      300, "the lobe of the last value")
                _wait(lambda: drv.execute_script(
                    "return document.querySelector('#img-pbr').src.startsWith('data:image/png')"),
                    120, "the lossless pictures at rest")
                rss.append(_rss_mb(srv.proc.pid))
            assert rss[1] - rss[0] < 100.0, rss

            ctl = Controller(pane_size=n)
            ctl.set("roughness", values[-1])
            ctl.update()

            def shown(driver):
                src = driver.execute_script("return document.querySelector('#img-pbr').src")
                return np.asarray(Image.open(io.BytesIO(b64.b64decode(src.split(",", 1)[1])))
                                  .convert("RGB"))

            np.testing.assert_array_equal(shown(drv), ctl.image("pbr"))
            # a second tab: the same server, the same state
            first = drv.current_window_handle
            drv.switch_to.new_window("tab")
            drv.get(srv.url)
            B.wait_for_panes(drv, timeout=180)
            assert drv.execute_script("return window.trame.state.get('roughness')") == values[-1]
            np.testing.assert_array_equal(shown(drv), ctl.image("pbr"))
            second = drv.current_window_handle
            drv.switch_to.window(first)
            drv.execute_script("window.trame.state.set('roughness', 0.25)")
            drv.switch_to.window(second)
            _wait(lambda: drv.execute_script("return window.trame.state.get('roughness')") == 0.25,
                  120, "the other tab's change in this tab")
            _wait(lambda: "r=0.25" in drv.find_element(By.ID, "pane-lobe").text, 120,
                  "the other tab's lobe in this tab")
            print(f"server RSS after each 200-step drag: {rss[0]:.0f}, {rss[1]:.0f} MB")
        finally:
            drv.quit()
