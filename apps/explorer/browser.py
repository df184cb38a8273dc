"""Driving the web explorer from a real headless browser (tests and ``pbrviz bench``).

:class:`WebServer` runs ``pbrviz explore --web`` in a child process on
127.0.0.1 (a free port) and stops it — it also stops by itself once no
browser has been connected for ``idle_timeout`` seconds. :func:`chrome`
opens Debian's Chromium through the system chromedriver (Selenium; nothing is
downloaded). The page's own clock measures latency: :func:`timed_change`
changes a control through the page's trame state and waits, in the page,
until the affected panes show new pixels.

Every wait here is bounded.
"""

from __future__ import annotations

import base64
import io
import os
import select
import shutil
import socket
import subprocess
import sys
import time

import numpy as np

__all__ = ["WebServer", "chrome", "free_port", "wait_for_panes", "element_pixels",
           "timed_change", "timed_change_panes", "wait_at_rest", "browser_errors",
           "measure_web_latency", "CHROMIUM", "CHROMEDRIVER"]

CHROMIUM = os.environ.get("PBRVIZ_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("PBRVIZ_CHROMEDRIVER", "/usr/bin/chromedriver")


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on ``host`` right now."""
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class WebServer:
    """``pbrviz explore --web`` in a child process, on 127.0.0.1 and a free port.

    Use as a context manager: entering waits (at most ``start_timeout`` s) for
    the URL line; leaving stops the server if it has not stopped by itself.
    """

    def __init__(self, settings=(), *, pane_size: int = 256, idle_timeout: int = 0,
                 lobe_view: str = "remote", start_timeout: float = 180.0, scene=None):
        self.port = free_port()
        self.args = [sys.executable, "-m", "pbrviz_apps.cli", "explore", "--web",
                     "--host", "127.0.0.1", "--port", str(self.port),
                     "--pane-size", str(int(pane_size)), "--idle-timeout", str(int(idle_timeout)),
                     "--lobe-view", lobe_view]
        for s in settings:
            self.args += ["--set", s]
        if scene is not None:
            self.args += ["--scene", str(scene)]
        self.start_timeout = float(start_timeout)
        self.proc = None
        self.url = None
        self.output: list[str] = []

    def __enter__(self):
        self.proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1)
        deadline = time.monotonic() + self.start_timeout
        while time.monotonic() < deadline:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.5)
            if ready:
                line = self.proc.stdout.readline()
                if not line and self.proc.poll() is not None:
                    break
                self.output.append(line)
                if line.startswith("pbrviz explorer: http://"):
                    self.url = line.split()[2]
                    return self
            elif self.proc.poll() is not None:
                break
        self.stop()
        raise RuntimeError("the web explorer did not start: " + "".join(self.output)[-2000:])

    def wait_exit(self, timeout: float) -> int | None:
        """Wait (at most ``timeout`` s) for the server to stop by itself; its exit status or None."""
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self):
        if self.proc is None or self.proc.poll() is not None:
            return
        self.proc.terminate()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=15)

    def __exit__(self, *exc):
        self.stop()
        if self.proc is not None and self.proc.stdout is not None:
            self.proc.stdout.close()
        return False


def chrome(user_data_dir, *, width: int = 1400, height: int = 1100):
    """Headless Debian Chromium through the system chromedriver (Selenium), console logged.

    Raises RuntimeError naming what is missing (``make test`` installs both).
    """
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not shutil.which(p)]
    if missing:
        raise RuntimeError(f"not installed: {', '.join(missing)} (apt-get install chromium "
                           f"chromium-driver; `make chromium` does it)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              f"--window-size={width},{height}", f"--user-data-dir={user_data_dir}",
              "--no-first-run", "--disable-extensions", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--metrics-recording-only",
              "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"):
        opts.add_argument(a)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


#: CSS selectors of the panes' images (the lobe's: the remote view's streamed frame).
PANE_IMAGES = {"lobe": "#lobe-view img", "pbr": "#img-pbr", "phong": "#img-phong",
               "vtk": "#img-vtk"}

_PANES_READY = """
const sels = arguments[0];
return sels.every(s => { const i = document.querySelector(s);
  return !!(i && i.complete && i.naturalWidth > 0); });
"""


def wait_for_panes(driver, ids=tuple(PANE_IMAGES.values()), timeout=120.0):
    """Wait until every image pane (CSS selectors) has loaded pixels; TimeoutError otherwise."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if driver.execute_script(_PANES_READY, list(ids)):
            return
        time.sleep(0.1)
    raise TimeoutError(f"panes not shown after {timeout:.0f} s: {', '.join(ids)}")


def element_pixels(driver, selector) -> np.ndarray:
    """The pixels of one element (a CSS selector) as the browser shows it, (H, W, 3) uint8."""
    from PIL import Image
    from selenium.webdriver.common.by import By

    png = driver.find_element(By.CSS_SELECTOR, selector).screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


_TIMED = """
const [key, value, sels, imgs, timeout, done] = arguments;
const look = s => { const e = document.querySelector(s);
  return e.tagName === "IMG" ? e.src : e.textContent; };
const ready = s => { const e = document.querySelector(s);
  return e.tagName !== "IMG" || (e.complete && e.naturalWidth > 0); };
const before = sels.map(look);
const t0 = performance.now();
window.trame.state.set(key, value);
function poll() {
  const now = performance.now();
  const ok = sels.every((s, k) => look(s) !== before[k]) && imgs.every(ready);
  if (ok) { requestAnimationFrame(() => done(performance.now() - t0)); return; }
  if (now - t0 > timeout) {
    window.pbrvizStale = sels.filter((s, k) => look(s) === before[k]);
    done(-1); return; }
  requestAnimationFrame(poll);
}
requestAnimationFrame(poll);
"""


#: What a roughness change redraws at once, as the page shows it: the lobe's streamed frame
#: and the redraw counters of the pbrviz and Phong panes (an identical image keeps its URL).
FAST_SELECTORS = ("#lobe-view img", "#seq-pbr", "#seq-phong")


def timed_change(driver, key, value, ids=FAST_SELECTORS,
                 imgs=("#img-pbr", "#img-phong"), timeout_ms: float = 15000.0) -> float:
    """Set a control through the page's trame state; ms (page clock) until the elements
    ``ids`` (CSS selectors: an image's picture or an element's text) have changed, the
    images ``imgs`` are decoded, and the next frame is drawn; -1 if not within ``timeout_ms``."""
    driver.set_script_timeout(timeout_ms / 1e3 + 10.0)
    return float(driver.execute_async_script(_TIMED, key, value, list(ids), list(imgs),
                                             float(timeout_ms)))


_TIMED_PANES = """
const [key, value, sels, timeout, done] = arguments;
const t0 = performance.now(); const epoch0 = Date.now();
const out = {}; let left = sels.length; let finished = false;
const obs = [];
function finish() { if (finished) return; finished = true; obs.forEach(o => o.disconnect());
  out.server_ms = window.trame.state.get('server_ms');
  out.up_ms = window.trame.state.get('server_t0') - epoch0; done(out); }
sels.forEach(s => {
  const e = document.querySelector(s);
  const before = e.tagName === "IMG" ? e.src : e.textContent;
  const o = new MutationObserver(() => {
    const now = e.tagName === "IMG" ? e.src : e.textContent;
    if (now === before || out[s]) return;
    const dom = performance.now() - t0;
    out[s] = {dom: dom};
    o.disconnect();
    const painted = () => requestAnimationFrame(() => {
      out[s].paint = performance.now() - t0; if (--left === 0) finish(); });
    if (e.tagName === "IMG") {
      e.decode().then(() => { out[s].decoded = performance.now() - t0; painted(); },
                      () => { out[s].decoded = -1; painted(); });
    } else { painted(); }
  });
  o.observe(e, {attributes: true, childList: true, subtree: true, characterData: true});
  obs.push(o);
});
window.trame.state.set(key, value);
setTimeout(() => { out.timed_out = true; finish(); }, timeout);
"""


def timed_change_panes(driver, key, value, sels=tuple(PANE_IMAGES[p] for p in ("lobe", "pbr", "phong")),
                       timeout_ms: float = 20000.0) -> dict:
    """Set a control through the page's trame state and time, per pane (CSS selectors of
    its image), on the page's clock: ``dom`` (ms until the new picture is in the page),
    ``decoded`` (until the browser has decoded it) and ``paint`` (the next frame drawn
    after that). Also the server's own time for the change (``server_ms``), the time from
    the page's change to the server taking it (``up_ms``, wall clocks: page and server on
    one machine); ``timed_out`` when a pane did not change within ``timeout_ms``."""
    driver.set_script_timeout(timeout_ms / 1e3 + 10.0)
    return driver.execute_async_script(_TIMED_PANES, key, value, list(sels), float(timeout_ms))


def browser_errors(driver) -> list:
    """The browser log's entries of level SEVERE (console errors, failed requests)."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


_AT_REST = """
const [vtkBefore] = arguments;
const png = s => (document.querySelector(s).src || "").startsWith("data:image/png");
const vtk = document.querySelector('#seq-vtk').textContent;
return png('#img-pbr') && png('#img-phong') && vtk !== vtkBefore;
"""


def wait_at_rest(driver, vtk_before: str, timeout: float = 60.0) -> bool:
    """Wait until the page is at rest after a change: the sphere panes lossless again (PNG)
    and the VTK pane redrawn (its counter no longer ``vtk_before``); False on timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if driver.execute_script(_AT_REST, vtk_before):
            return True
        time.sleep(0.05)
    return False


def measure_web_latency(size: int = 512, n: int = 10, *, lobe_view: str = "remote",
                        width: int = 1400, height: int = 1400) -> dict:
    """Median ms, measured in the page, from a roughness change to each fast pane shown anew
    (``lobe_ms``, ``pbr_ms``, ``phong_ms``: the new picture decoded and the next frame
    drawn; ``web_ms``: all three), with ``size``² panes asked for in a ``width`` x ``height``
    window. The page renders its panes at the size they are shown, at most ``size``
    (``pane_px``: the size they had); the default window shows 512² panes whole.

    ``n`` changes after two warm-up changes, each from rest (the previous change's
    lossless pictures and VTK pane arrived). Also the server's own parts (``server``:
    medians of ``server_parts``, ms) and the page's time to the new picture in the
    DOM per pane (``dom``), and the machine's load average while it ran (``load``).
    ``path``: per pane, where its time went (medians, ms): ``up`` (the page's change to
    the server taking it), ``server`` (until the pane's state was sent), ``down`` (until
    the new picture was in the page: the wire and the page applying the state) and
    ``decode_paint`` (decoding it and the next frame).
    """
    import statistics
    import tempfile

    sels = {"lobe": "#lobe-view img" if lobe_view == "remote" else "#lobe-seq",
            "pbr": "#img-pbr", "phong": "#img-phong"}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp, WebServer(pane_size=size, lobe_view=lobe_view) as srv:
        drv = chrome(os.path.join(tmp, "chrome"), width=width, height=height)
        try:
            drv.get(srv.url)
            wait_for_panes(drv, ("#img-pbr", "#img-phong", "#img-vtk")
                           + (("#lobe-view img",) if lobe_view == "remote" else ()))
            runs, parts = [], []
            for i in range(int(n) + 2):
                v = (0.2, 0.4)[i] if i < 2 else round(0.15 + 0.7 * (i - 2) / max(n - 1, 1), 4)
                vtk0 = drv.execute_script("return document.querySelector('#seq-vtk').textContent")
                r = timed_change_panes(drv, "roughness", v, tuple(sels.values()))
                wait_at_rest(drv, vtk0)
                if i >= 2:
                    runs.append(r)
                    parts.append(drv.execute_script("return window.trame.state.get('server_parts')")
                                 or {})
            # the size the panes were drawn at (the page's own, once the server followed it)
            pane_px = drv.execute_script("return document.querySelector('#img-pbr').naturalWidth")
        finally:
            drv.quit()
    med = statistics.median

    def pane(name, k="paint"):
        vals = [r[sels[name]][k] for r in runs if sels[name] in r]
        return med(vals) if vals else float("nan")

    whole = [max(r[s]["paint"] for s in sels.values()) for r in runs
             if all(s in r for s in sels.values())]
    keys = sorted({k for p in parts for k in p})
    up = [float(r["up_ms"]) for r in runs if r.get("up_ms") is not None]

    def path(name):   # where one pane's time went, medians (ms): the page's clock split up
        sent = [p.get(f"{name}_sent") for p in parts]
        rows = [(r["up_ms"], s, r[sels[name]]["dom"], r[sels[name]]["paint"]) for r, s in zip(runs, sent)
                if s is not None and sels[name] in r and r.get("up_ms") is not None]
        if not rows:
            return {}
        return {"up": med([a for a, _, _, _ in rows]), "server": med([b for _, b, _, _ in rows]),
                "down": med([c - a - b for a, b, c, _ in rows]),
                "decode_paint": med([d - c for _, _, c, d in rows])}

    return {"web_ms": med(whole) if whole else float("nan"),
            "up_ms": med(up) if up else float("nan"),
            "path": {k: path(k) for k in sels},
            "web_max_ms": max(whole) if whole else float("nan"),
            "timeouts": sum(1 for r in runs if r.get("timed_out")),
            **{f"{k}_ms": pane(k) for k in sels},
            "dom": {k: pane(k, "dom") for k in sels},
            "server_ms": med([float(r.get("server_ms") or 0) for r in runs]) if runs else float("nan"),
            "server": {k: med([p[k] for p in parts if k in p]) for k in keys},
            "load": (load0, os.getloadavg()[0]),
            "size": size, "pane_px": pane_px, "n": int(n), "lobe_view": lobe_view,
            "window": (width, height)}
