"""The explorer in a browser or a notebook (``pbrviz explore --web``): a trame page.

The page is another view of the same :class:`~.state.Controller` the desktop
window uses: its controls are built from the same settings table (a select
for each choice, a slider for each number, a switch for each flag, buttons for
the lobe term), every change goes through :meth:`Controller.try_set` — a
refused value (out of range, not a number, sent straight through the web
socket) gets the message ``--set`` prints, shown in the page, and the control
snaps back — and the panes are what :mod:`.panes` computed:

* the sphere panes (pbrviz, Phong, VTK) are images, sent as PNG data URLs
  exactly as computed (no resampling, no lossy compression);
* the lobe pane is a server-side VTK render streamed by trame-vtk
  (``VtkRemoteView``), or, with ``lobe_view="local"``, the mesh shipped to the
  browser and drawn there by vtk.js (``VtkLocalView``). ``pbrviz bench``
  measures both; the remote view is the default (see :data:`LOBE_VIEWS`).

The VTK pane catches up when the controls have paused (:attr:`Controller.vtk_lag`),
from a task on the server's event loop, never in the control's own round trip.

Entry points: :func:`serve` (the command line: blocks until stopped) and
:func:`explorer` (a notebook: starts the server as a task on the kernel's
event loop and shows the page inline).

Length: one page over one controller -- its state sync, its transport (JPEG while
moving, PNG at rest), the VTK catch-up task, the layout and the pixel probe's click
share the trame state; a third of the lines are docstrings.
"""

from __future__ import annotations

import asyncio
import base64
import io
import math
import time

import numpy as np

from .state import FAST_PANES, Controller, ExplorerState

__all__ = ["WebExplorer", "serve", "explorer", "LOBE_VIEWS", "png_data_url", "jpeg_data_url",
           "DRAG_QUALITY", "web_problem", "render_size",
           "WEB_MODULES"]

#: What the page imports (the ``web`` extra): trame, its Vuetify widgets, its VTK views.
WEB_MODULES = ("trame", "trame_vuetify", "trame_vtk")


def web_problem() -> str | None:
    """Why the web page cannot be served here (one line saying how to install what is
    missing), or None when it can.

    Each of :data:`WEB_MODULES` is imported (not only looked up: a half-installed
    package that fails to import counts as missing).

    Examples
    --------
    >>> web_problem() is None or web_problem().startswith("the web explorer needs")
    True
    """
    import importlib

    missing = []
    for name in WEB_MODULES:
        try:
            importlib.import_module(name)
        except ImportError:   # absent, or present but broken: the page cannot be built either way
            missing.append(name.replace("_", "-"))
    if not missing:
        return None
    return (f"the web explorer needs {', '.join(missing)} (the web extra): "
            f'pip install "pbrviz[web]"')

#: How the lobe pane reaches the browser: ``remote`` (rendered by VTK on the server, sent
#: as images) or ``local`` (geometry sent, rendered by vtk.js in the browser).
LOBE_VIEWS = ("remote", "local")
#: What the probe's readout says before a pixel is probed.
PROBE_HINT = "click the pbrviz pane: that pixel's lobe and numbers"


#: The order a change's fast panes are drawn and sent in, each as soon as it is drawn,
#: with a probed pixel (the pbrviz pane first: that pixel's lobe reads the pbrviz frame).
PUSH_ORDER = (("pbr",), ("phong",), ("lobe",))
#: The order without a probed pixel: the lobe, the longest (its compute, VTK's render and
#: the JPEG trame-vtk encodes in a thread), first, so its encoding overlaps the other
#: panes' compute and the last pane is sent sooner (``pbrviz bench --only latency``).
PUSH_ORDER_UNPROBED = (("lobe",), ("pbr",), ("phong",))
#: Longest wait (s) for a pane's state to be sent before the next pane is drawn.
SEND_WAIT_S = 0.25
#: Seconds between asks for a lobe frame whose JPEG trame-vtk is still encoding (in a
#: thread): its own delivery asks again after 0.5 s (which made the lobe the slowest pane
#: by that much: ``pbrviz bench --only latency``) and gives up when the second ask finds it
#: still encoding; the page's own asks (:meth:`WebExplorer._lobe_frame`) go on, bounded by
#: :data:`LOBE_ASKS`. The encoding takes a few ms at 512².
LOBE_STALE_S = 0.004
LOBE_ASKS = 500
#: JPEG quality of the sphere panes while a control moves (lossless PNG once it rests).
#: Measured (``pbrviz bench --only latency``; 512² pbrviz pane, PIL): JPEG q90 ~1 ms and
#: 15 KB against PNG level 1 ~25 ms and 87 KB, decoded by Chromium in ~3 ms either way.
DRAG_QUALITY = 90


def jpeg_data_url(image: np.ndarray, quality: int = DRAG_QUALITY) -> str:
    """An (H, W, 3) uint8 image as a ``data:image/jpeg;base64,...`` URL (lossy: for a drag)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="JPEG", quality=int(quality))
    return "data:image/jpeg;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def png_data_url(image: np.ndarray) -> str:
    """An (H, W, 3) uint8 image as a ``data:image/png;base64,...`` URL (lossless, fast level)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", compress_level=1)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


#: Height of the page around the four panes (CSS px): the toolbar, the padding and each
#: pane row's two caption lines (the lobe's title is two lines, the others one).
PAGE_CHROME_PX = 200
#: Width of the page beside the panes: the control column (at least 260 px wide; it scrolls
#: on its own when taller than the page) and the padding.
CONTROLS_PX = 300
#: Rendered pane sizes are multiples of this (px): a page resized by dragging re-renders at
#: a few sizes, not at every pixel.
RESIZE_STEP = 16
_ONE_LINE = "white-space: nowrap; overflow: hidden; text-overflow: ellipsis;"


def pane_css(n: int) -> str:
    """The panes' CSS size (``--pane``): the largest that fits two rows of panes and the
    control column in the viewport, at most ``n`` (the rendered size: no upscaling).

    Examples
    --------
    >>> pane_css(512)
    '--pane: min(calc((100vh - 200px) / 2), calc((100vw - 300px) / 2 - 6px), 512px);'
    """
    return (f"--pane: min(calc((100vh - {PAGE_CHROME_PX}px) / 2), "
            f"calc((100vw - {CONTROLS_PX}px) / 2 - 6px), {int(n)}px);")


def render_size(width, height, pixel_ratio=1.0, n: int = 512) -> int:
    """The pane size (px) to render for a page of ``width`` x ``height`` CSS px (a window, or
    a notebook cell's frame): the CSS size :func:`pane_css` gives the panes there, times the
    device pixel ratio, rounded up to :data:`RESIZE_STEP`, in [64, ``n``].

    Examples
    --------
    >>> render_size(1400, 1000), render_size(800, 900), render_size(800, 900, 2.0)
    (400, 256, 496)
    >>> render_size(3000, 2000), render_size(100, 100)           # never above n, never below 64
    (512, 64)
    """
    css = min((float(height) - PAGE_CHROME_PX) / 2.0, (float(width) - CONTROLS_PX) / 2.0 - 6.0, float(n))
    px = -(-int(math.ceil(css * float(pixel_ratio))) // RESIZE_STEP) * RESIZE_STEP
    return int(max(64, min(int(n), px)))


class WebExplorer:
    """The trame application: one server, one page, one controller.

    Parameters
    ----------
    state : ExplorerState, optional
    pane_size : int, default 512
    lobe_view : {"remote", "local"}
    server : trame server, optional
        A new one (``trame.app.get_server`` with a unique name) by default.
    backend : {"opencl", "numpy"}
    """

    def __init__(self, state: ExplorerState | None = None, *, pane_size: int = 512,
                 lobe_view: str = "remote", server=None, backend: str = "opencl"):
        if lobe_view not in LOBE_VIEWS:
            raise ValueError(f"lobe_view must be one of {', '.join(LOBE_VIEWS)}, got {lobe_view!r}")
        from trame.app import get_server

        self.ctl = Controller(state, pane_size=pane_size, backend=backend)
        self.max_pane = int(pane_size)   # the panes follow the page's size, up to this
        self.lobe_view = lobe_view
        self.server = server or get_server(f"pbrviz-explorer-{id(self):x}", client_type="vue3")
        self.state = self.server.state
        self.timings: dict[str, float] = {}
        self._vtk_task = None
        self._lobe_task = None
        self._delivery = None    # trame-vtk's image delivery (its link protocol), once served
        self._syncing = False
        self._moving = False     # inside a control's change: sphere panes go out as JPEG
        self._lossy: set = set()  # panes last sent as JPEG: sent again losslessly at rest
        self._build_lobe_plotter()
        self._init_state()
        self.ctl.listen(self._on_event)
        self.ctl.update(FAST_PANES)
        self._build_ui()
        self.server.controller.on_server_ready.add(self._on_ready)
        self.server.controller.on_server_bind.add(self._add_routes)

    def _add_routes(self, wslink_server):
        """Answer the page's session request (a POST to ``paraview/``, trame's launcher
        protocol) with this server's own web socket, so the page connects at once
        instead of logging a failed request (405) and falling back to the same address."""
        from aiohttp import web

        async def session(request):
            scheme = "wss" if request.secure else "ws"
            return web.json_response({"sessionURL": f"{scheme}://{request.host}/ws"})

        wslink_server.app.router.add_post("/paraview/", session)

    # ------------------------------------------------------------------ the lobe scene
    def _build_lobe_plotter(self):
        import pyvista as pv

        from .lobe_view import BACKGROUND, lobe_context

        n = self.ctl.pane
        self.plotter = p = pv.Plotter(off_screen=True, window_size=(n, n), lighting="light kit")
        # no multisampling (the window's default 8x): the streamed lobe costs a quarter as
        # much to render offscreen (~190 -> ~55 ms at 512², software GL), as the desktop's
        p.disable_anti_aliasing()
        p.set_background(BACKGROUND)
        self.context = lobe_context(p, self.ctl.state.wi(), labels=False)
        self.lobe_mesh = None
        self.lobe_actor = None

    def _show_lobe(self, res):
        from pbrviz.lobe_plot import add_lobe

        from .lobe_view import fit_lobe, point_arrows, point_view

        mesh = res.mesh.compute_normals(cell_normals=False, split_vertices=False,
                                        consistent_normals=False, auto_orient_normals=False)
        if self.lobe_actor is None:
            self.lobe_mesh = mesh
            self.lobe_actor = add_lobe(self.plotter, mesh, scalar_bar=False)
        else:
            self.lobe_mesh.copy_from(mesh)
        fit_lobe(self.lobe_actor, res.top)
        point_arrows(self.context, res.wi, res.tangent)
        point_view(self.context, res.wo)
        self.state.lobe_title = res.title
        self.state.probe_text = ("\n".join(res.probe.lines()) if res.probe is not None
                                 else self.ctl.probe_message or PROBE_HINT)
        self.state.lobe_seq = int(self.state.lobe_seq or 0) + 1
        view = getattr(self, "lobe_widget", None)
        if view is not None:
            t0 = time.perf_counter()
            view.update()
            self.timings["lobe_view"] = time.perf_counter() - t0
            self._ask_lobe_frame()

    def _ask_lobe_frame(self):
        """Have the lobe's frame sent as soon as its JPEG is encoded (a task on the loop)."""
        if self._delivery is None or (self._lobe_task is not None and not self._lobe_task.done()):
            return
        try:
            self._lobe_task = asyncio.get_running_loop().create_task(self._lobe_frame())
        except RuntimeError:   # no event loop (driven from code): nothing is streamed
            pass

    async def _lobe_frame(self):
        lp = self._delivery
        for _ in range(LOBE_ASKS):
            await asyncio.sleep(LOBE_STALE_S)
            stale = [v for v, t in lp.last_stale_time.items() if t]
            if not stale:
                return
            for v in stale:        # sent now if encoded, else marked stale again
                lp.push_render(v)

    # ------------------------------------------------------------------ state <-> controller
    def _init_state(self):
        st = self.state
        for key in self.ctl.table:
            v = self.ctl.state.get(key)
            st[key] = list(v) if isinstance(v, tuple) else v
        st.error = ""
        st.lobe_title = ""
        st.probe_text = PROBE_HINT
        st.lobe_seq = 0
        for name in ("pbr", "phong", "vtk"):
            st[f"{name}_src"] = ""
            st[f"{name}_title"] = ""
            st[f"{name}_info"] = ""
            st[f"{name}_seq"] = 0
        st.vtk_info = "updating…"
        st.server_ms = 0.0
        st.server_t0 = 0.0     # when the server took the last change (epoch ms: the page's clock too)
        st.server_parts = {}
        for key in self.ctl.table:
            st.change(key)(self._make_handler(key))
        st.viewport = None     # the page's size (trame's SizeObserver): the panes follow it
        st.change("viewport")(self.on_viewport)

    def on_viewport(self, viewport=None, **_):
        """The page's size changed (``{"size": {"width", "height"}, "pixelRatio"}``, CSS px):
        render the panes at the size they are shown (:func:`render_size`)."""
        try:
            size = viewport["size"]
            n = render_size(size["width"], size["height"], viewport.get("pixelRatio") or 1.0,
                            self.max_pane)
        except (TypeError, KeyError, ValueError, AttributeError):   # not a size: nothing to follow
            return None
        if not self.ctl.resize(n):
            return None
        return self._fast_panes(time.perf_counter())

    def _make_handler(self, key):
        def handler(**kwargs):
            if self._syncing:
                return
            value = kwargs.get(key, self.state[key])
            if key == "base_color" and value is None:
                return
            current = self.ctl.state.get(key)
            if value == (list(current) if isinstance(current, tuple) else current):
                return        # the page echoing the controller's own value (after a snap-back)
            t0 = time.perf_counter()
            self.state.server_t0 = round(1e3 * time.time(), 1)   # the wall clock: the page's is the same
            msg = self.ctl.try_set(key, value)
            if msg is not None:              # refused: say so, put the control back
                self._sync(key)
                self.state.error = msg
                return
            self.state.error = ""
            return self._fast_panes(t0)   # a task on the server's loop, or done now

        handler.__name__ = f"on_{key}"
        return handler

    def on_probe_click(self, x, y, width=None, height=None):
        """A click on the pbrviz pane's image at (x, y) CSS pixels of an image shown
        ``width`` x ``height`` CSS pixels: probe the pane pixel under it (the lobe pane then
        shows that pixel's lobe, :meth:`.state.Controller.probe`)."""
        n = self.ctl.pane
        try:
            sx = n / float(width) if width else 1.0
            sy = n / float(height) if height else 1.0
            col = min(max(int(float(x) * sx), 0), n - 1)
            row = min(max(int(float(y) * sy), 0), n - 1)
        except (TypeError, ValueError):   # not numbers (a hand-made message): say so
            self.state.error = f"a click needs pixel numbers, got {x!r}, {y!r}"
            return
        t0 = time.perf_counter()
        self.ctl.probe(col, row)
        self.ctl.last_change = time.perf_counter()   # the lossless images wait for a pause
        self.state.error = ""
        return self._fast_panes(t0)

    def _update_moving(self, panes=FAST_PANES):
        """The fast panes for a change in progress (sphere panes as JPEG)."""
        self._moving = True
        try:
            self.ctl.update(panes)
        finally:
            self._moving = False

    def _fast_panes(self, t0):
        """Redraw the fast panes after a change made at ``t0``: on the server's loop a
        coroutine (trame runs it as a task) that sends each pane as soon as it is drawn
        (:data:`PUSH_ORDER`, :data:`PUSH_ORDER_UNPROBED`); driven from code (no loop), all
        of them now."""
        try:
            asyncio.get_running_loop()
        except RuntimeError:
            self._update_moving()
            self._done_change(t0)
            return None
        return self._fast_panes_sent(t0)

    async def _fast_panes_sent(self, t0):
        self.timings["send_wait"] = 0.0
        for panes in (PUSH_ORDER if self.ctl.probed is not None else PUSH_ORDER_UNPROBED):
            with self.state:              # this pane's state goes out now
                self._update_moving(panes)
            await self._sent()
            self.timings[f"{panes[0]}_sent"] = time.perf_counter() - t0   # since the change arrived
        with self.state:
            self._done_change(t0)

    async def _sent(self):
        """Wait until what was flushed is on the wire (bounded), before the next pane is drawn.

        wslink sends a flushed state from a task scheduled with ``call_later(0)``: one
        ``sleep(0)`` does not reach it, so the pane went out only after the next one's
        compute (the pbrviz pane waited for the Phong pane and the lobe)."""
        t = time.perf_counter()
        try:
            await asyncio.wait_for(self.server.network_completion, SEND_WAIT_S)
        except (asyncio.TimeoutError, AttributeError):   # no client connected yet, or slow: go on
            pass
        self.timings["send_wait"] = self.timings.get("send_wait", 0.0) + time.perf_counter() - t

    def _done_change(self, t0):
        self.state.server_ms = round(1e3 * (time.perf_counter() - t0), 1)
        self._report_parts()
        # the pause before the lossless pictures and the VTK pane counts from here: the lobe's
        # frame is still being encoded and sent (trame-vtk), and their ~200 KB and VTK's render
        # went out ahead of it when the pause counted from the change
        self.ctl.last_change = max(self.ctl.last_change, time.perf_counter())
        self._schedule_vtk()

    def send_lossless(self) -> bool:
        """Send the sphere panes last sent as JPEG again as lossless PNG (the controls
        rest); True if any was sent."""
        sent = False
        for name in sorted(self._lossy):
            res = self.ctl.results.get(name)
            if res is not None:
                self.state[f"{name}_src"] = png_data_url(res.image)
                sent = True
        self._lossy.clear()
        return sent

    def _report_parts(self):
        """The server's parts of the last change, ms (``server_parts``: what the browser
        test and ``pbrviz bench`` read): each pane's compute, each image's encoding, the
        lobe view's render and encoding."""
        parts = {f"{k}_compute": self.ctl.timings.get(k) for k in FAST_PANES}
        parts.update({k: v for k, v in self.timings.items() if k != "vtk"})
        self.state.server_parts = {k: round(1e3 * v, 2) for k, v in parts.items() if v is not None}

    def _sync(self, key):
        """Show the controller's value of ``key`` in the page (without calling the handler)."""
        v = self.ctl.state.get(key)
        self._syncing = True
        try:
            self.state[key] = list(v) if isinstance(v, tuple) else v
            self.state.dirty(key)
            self.state.flush()
        finally:
            self._syncing = False

    def _on_event(self, what, payload):
        if what == "state":
            self._sync(payload)
        elif what == "lobe":
            self._show_lobe(payload)
        elif what in ("pbr", "phong", "vtk"):
            t0 = time.perf_counter()
            if self._moving and what != "vtk":   # a control moves: JPEG now, PNG at rest
                self.state[f"{what}_src"] = jpeg_data_url(payload.image)
                self._lossy.add(what)
            else:
                self.state[f"{what}_src"] = png_data_url(payload.image)
                self._lossy.discard(what)
            self.timings[f"{what}_encode"] = time.perf_counter() - t0
            self.state[f"{what}_title"] = payload.title
            if what != "vtk":
                self.state[f"{what}_info"] = payload.info
            self.state[f"{what}_seq"] = int(self.state[f"{what}_seq"] or 0) + 1
        elif what == "diff":
            from .panes import vtk_caption

            self.state.vtk_info = vtk_caption(self.ctl)

    def _schedule_vtk(self):
        """Let the VTK pane catch up once the controls pause (one pending task at most)."""
        if self._vtk_task is not None and not self._vtk_task.done():
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:        # no event loop (driven from code): catch up now
            self.send_lossless()
            self.catch_up()
            return
        self._vtk_task = loop.create_task(self._vtk_later())

    async def _vtk_later(self):
        """The VTK pane, rendered in a worker thread (its own offscreen window) so that the
        event loop goes on answering controls and streaming the lobe meanwhile."""
        from .panes import vtk_pane

        for _ in range(100):        # bounded: a few catch-ups if the controls keep moving
            for _ in range(1000):   # wait (bounded) for the controls to pause
                await asyncio.sleep(self.ctl.vtk_lag)
                if self.ctl.settled():
                    break
            with self.state:        # at rest: the lossless pictures first, then VTK's
                self.send_lossless()
            if "vtk" not in self.ctl.dirty:
                return
            scene = self.ctl.scene()
            t0 = time.perf_counter()
            res = await asyncio.get_running_loop().run_in_executor(None, vtk_pane, scene,
                                                                   self.ctl.pane)
            self.timings["vtk"] = time.perf_counter() - t0
            with self.state:
                self.ctl.apply("vtk", res, fresh=self.ctl.scene() is scene)

    def catch_up(self) -> bool:
        """Bring the VTK pane up to date now; True if it was redrawn."""
        return self.ctl.catch_up(force=True)

    def _on_ready(self, **_):
        self._tune_image_delivery()
        with self.state:
            self.catch_up()

    def _tune_image_delivery(self):
        """:data:`LOBE_STALE_S` on trame-vtk's image delivery (its link protocol)."""
        root = getattr(self.server, "protocol", None)
        for lp in (root.getLinkProtocols() if root is not None else ()):
            if hasattr(lp, "delta_stale_time_before_render"):
                lp.delta_stale_time_before_render = LOBE_STALE_S
                self._delivery = lp

    # ------------------------------------------------------------------ the page
    def _build_ui(self):
        from trame.ui.vuetify3 import SinglePageLayout
        from trame.widgets import client, html
        from trame.widgets import vtk as vtk_widgets
        from trame.widgets import vuetify3 as v3

        n = self.ctl.pane
        table = self.ctl.table
        with SinglePageLayout(self.server, full_height=True) as layout:
            self.layout = layout
            self._page(layout, n, table, v3, html, vtk_widgets)
            with layout.content, html.Div(style="position: fixed; inset: 0; visibility: hidden; "
                                                "pointer-events: none; z-index: -1;"):
                client.SizeObserver("viewport")   # the window's (or the notebook frame's) size

    def _page(self, layout, n, table, v3, html, vtk_widgets):
        layout.title.set_text("pbrviz explorer")
        layout.toolbar.density = "compact"
        with layout.toolbar:
            v3.VSpacer()
            html.Div("BRDF lobes · OpenCL vs VTK", classes="text-caption mr-4")
        with layout.content:
            with v3.VContainer(fluid=True, classes="pa-2"):
                v3.VAlert(v_if=("error",), text=("error",), type="error", density="compact",
                          id="error", classes="mb-2", closable=False)
                with v3.VRow(dense=True):
                    with v3.VCol(cols="auto"):
                        with html.Div(style=f"display: grid; grid-template-columns: auto auto; "
                                            f"gap: 6px; {pane_css(n)}", id="panes"):
                            self._lobe_cell(n, vtk_widgets, html)
                            for name in ("pbr", "phong", "vtk"):
                                with html.Div(classes="pane", id=f"pane-{name}",
                                              style="width: var(--pane);"):
                                    html.Div("{{ %s_title }}" % name, classes="text-caption",
                                             style=_ONE_LINE)
                                    click = {} if name != "pbr" else dict(  # the pixel probe
                                        click=(self.on_probe_click,
                                               "[$event.offsetX, $event.offsetY, "
                                               "$event.target.clientWidth, "
                                               "$event.target.clientHeight]"))
                                    html.Img(src=(f"{name}_src",), id=f"img-{name}",
                                             style="width: var(--pane); height: var(--pane); "
                                                   "display: block;"
                                             + (" cursor: crosshair;" if name == "pbr" else ""),
                                             **click)
                                    html.Div("{{ %s_info }}" % name, classes="text-caption",
                                             id=f"info-{name}", style=_ONE_LINE)
                                    # redraw counter: an identical image keeps its URL
                                    html.Span("{{ %s_seq }}" % name, id=f"seq-{name}",
                                              style="display: none;")
                    # the controls stay in view: the column scrolls on its own in a short page
                    with v3.VCol(style="min-width: 260px; max-width: 420px; "
                                       "max-height: calc(100vh - 64px); overflow-y: auto;", id="controls"):
                        self._controls(table, v3, html)

    def _lobe_cell(self, n, vtk_widgets, html):
        with html.Div(classes="pane", id="pane-lobe", style="width: var(--pane);"):
            html.Div("{{ lobe_title }}", classes="text-caption",
                     style="white-space: pre; overflow: hidden; line-height: 1.25;")
            html.Div("{{ lobe_seq }}", id="lobe-seq", style="display: none;")
            with html.Div(style="width: var(--pane); height: var(--pane); position: relative;",
                          id="lobe-view"):
                if self.lobe_view == "remote":
                    self.lobe_widget = vtk_widgets.VtkRemoteView(
                        self.plotter.render_window, interactive_ratio=1, still_ratio=1,
                        interactive_quality=80, still_quality=95)
                else:
                    self.lobe_widget = vtk_widgets.VtkLocalView(self.plotter.render_window)

    def _controls(self, table, v3, html):
        for s in table.values():   # one control per setting, by kind (ids on a wrapper)
            if s.kind == "choice" and s.key != "term":
                with html.Div(id=f"ctl-{s.key}"):
                    v3.VSelect(label=s.label, v_model=(s.key,), items=(repr(list(s.choices)),),
                               density="compact", hide_details=True, classes="mb-3")
            elif s.kind == "number":
                with html.Div(id=f"ctl-{s.key}"):
                    v3.VSlider(label=s.label, v_model=(s.key,), min=s.lo, max=s.hi, step=s.step,
                               thumb_label="always", density="compact", hide_details=True,
                               classes="mb-2")
        html.Div("lobe term", classes="text-caption")
        with html.Div(id="ctl-term"), v3.VBtnToggle(v_model=("term",), mandatory=True,
                                                     density="compact", divided=True,
                                                     classes="mb-2"):
            for t in table["term"].choices:
                v3.VBtn(t, value=t, size="small", classes="text-none")
        for s in table.values():
            if s.kind == "flag":
                with html.Div(id=f"ctl-{s.key}"):
                    v3.VSwitch(label=s.label, v_model=(s.key,), density="compact",
                               hide_details=True, color="amber")
        html.Div("pixel probe", classes="text-caption mt-2")
        # the probed pixel's numbers, beside the panes (the lobe pane shows its lobe)
        html.Pre("{{ probe_text }}", id="probe-text",
                 style="margin: 0; font-size: 11px; line-height: 1.25; white-space: pre-wrap; "
                       "word-break: break-word;")
        html.Div("The VTK pane catches up when the controls pause.",
                 classes="text-caption mt-2", style="opacity: 0.7;")
        html.Div("server: {{ server_ms }} ms per change", classes="text-caption", id="server-ms",
                 style="opacity: 0.7;")

    # ------------------------------------------------------------------ running
    def start(self, *, host: str = "127.0.0.1", port: int = 0, exec_mode: str = "main",
              idle_timeout: int = 0, show_info: bool = True):
        """Start the server (``exec_mode="main"`` blocks; ``"task"`` schedules it on the loop)."""
        return self.server.start(host=host, port=int(port), open_browser=False,
                                 show_connection_info=False, exec_mode=exec_mode,
                                 timeout=int(idle_timeout), disable_logging=True)

    async def stop(self):
        await self.server.stop()
        self.plotter.close()


def serve(settings: dict | None = None, *, host: str = "127.0.0.1", port: int = 0,
          pane_size: int = 512, lobe_view: str = "remote", idle_timeout: int = 0,
          announce=print, scene: str | None = None):
    """Serve the explorer page until interrupted (or ``idle_timeout`` s without a browser).

    Prints the URL once the server listens (``announce``), and which address it binds.
    ``scene``: a scene file (or built-in name) the image panes render instead of the sphere.
    """
    app = WebExplorer(ExplorerState(scene_file=scene), pane_size=pane_size, lobe_view=lobe_view)
    app.ctl.set_many(settings or {})
    app.ctl.update(FAST_PANES)

    def ready(**_):
        where = "this machine only" if host in ("127.0.0.1", "localhost", "::1") else \
            "every machine that can reach this one"
        announce(f"pbrviz explorer: http://{host}:{app.server.port}/  (bound to {host}: "
                 f"{where}; Ctrl+C stops it)", flush=True)

    app.server.controller.on_server_ready.add(ready)
    app.start(host=host, port=port, exec_mode="main", idle_timeout=idle_timeout)
    app.plotter.close()
    return app


def explorer(settings: dict | None = None, *, pane_size: int = 384, lobe_view: str = "remote",
             host: str = "127.0.0.1", port: int = 0):
    """The explorer inline in a Jupyter notebook (the page in an output cell).

    Starts the server as a task on the kernel's event loop, bound to ``host``;
    returns the :class:`WebExplorer` (``await app.stop()`` ends it). Display
    it (last expression of a cell) to show the page.

    Examples
    --------
    >>> from pbrviz_apps.explorer import explorer      # doctest: +SKIP
    >>> app = explorer({"roughness": 0.4})              # doctest: +SKIP
    >>> await app.ready                                 # doctest: +SKIP
    >>> app                                             # doctest: +SKIP
    """
    app = WebExplorer(pane_size=pane_size, lobe_view=lobe_view)
    app.ctl.set_many(settings or {})
    app.ctl.update(FAST_PANES)
    app.start(host=host, port=port, exec_mode="task")
    return _Inline(app)


class _Inline:
    """What :func:`explorer` returns: the app, displayable as its page in an iframe."""

    def __init__(self, app):
        self.app = app

    @property
    def ready(self):
        return self.app.server.ready

    @property
    def url(self) -> str:
        return f"http://{self.app.server._server_options.host}:{self.app.server.port}/"

    def set(self, key, value):
        with self.app.state:
            msg = self.app.ctl.try_set(key, value)
            if msg is None:
                self.app.ctl.update(FAST_PANES)
                self.app.catch_up()
            self.app.state.error = msg or ""
        return msg

    async def stop(self):
        await self.app.stop()

    def _repr_html_(self):
        n = self.app.ctl.pane
        return (f'<iframe src="{self.url}" style="width: 100%; height: {2 * n + 140}px; '
                f'border: 0;" title="pbrviz explorer"></iframe>')
