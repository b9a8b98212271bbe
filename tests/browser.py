"""Headless Chromium for the tests: open local HTML files offline, drive them, collect errors.

Drives Chromium over the DevTools protocol on a pipe (``--remote-debugging-pipe``, no
extra packages). :class:`Page` opens a file with the network emulated offline (so a page
that needs the network fails), evaluates JavaScript in it, takes screenshots and
collects uncaught exceptions, ``console.error``/``console.assert``, browser error log
entries and every requested URL. :func:`render` opens any page, waits until it stops
changing and screenshots it; :func:`open_animation` waits for a gtctlc animation's
``window.gtctlc.ready``. Without a chromium binary, tests skip, unless
GTCTLC_REQUIRE_BROWSER=1 (set by CI), which makes them fail instead.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",  # WebGL on the CPU (SwiftShader), no GPU needed
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--mute-audio",
    "--window-size=800,600",
    # no multisampling in software WebGL: the tests look at what is drawn and where, and
    # Meshcat's 4x MSAA made a third of the browser tests' CPU time
    "--webgl-antialiasing-mode=none",
]
WIDTH, HEIGHT = 800, 600
ALLOWED_SCHEMES = ("file:", "data:", "blob:", "about:")
PIXEL_DELTA = 30  # an RGB channel must move by more than this (0..255) to count
MIN_CHANGED_FRACTION = 0.01  # the arm must change >= 1% of the pixels
#: Chromium's own note about the screenshots' pixel read-back, not the page's doing.
IGNORED_LOG = ("GPU stall due to ReadPixels",)


def chromium_binary() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    reason = "no chromium binary on PATH (apt-get install chromium)"
    if os.environ.get("GTCTLC_REQUIRE_BROWSER") == "1":
        pytest.fail(f"GTCTLC_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


class Chromium:
    """Headless Chromium driven over DevTools on fds 3/4 (``--remote-debugging-pipe``)."""

    def __init__(self, binary: str, profile: Path) -> None:
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def wire_fds() -> None:  # runs in the child: Chromium reads fd 3, writes fd 4
            # Move the pipe ends off 3/4 first: os.pipe() fds are close-on-exec, and in a
            # fresh process the pipes get fds 3..6, where dup2(3, 3) would be a no-op that
            # leaves fd 3 close-on-exec. os.dup gives new fds; dup2 clears the flag.
            r, w = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(r, 3)
            os.dup2(w, 4)

        self.proc = subprocess.Popen(
            [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-pipe",
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=wire_fds, start_new_session=True,
        )
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, params: dict[str, Any] | None = None,
             session: str | None = None, timeout: float = 30.0) -> dict[str, Any]:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method,
                                   "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._to_chrome, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def _read(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError("no answer from chromium")
            ready, _, _ = select.select([self._from_chrome], [], [], remaining)
            if ready:
                chunk = os.read(self._from_chrome, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def pump(self, seconds: float) -> None:
        """Collect events for a while."""
        deadline = time.monotonic() + seconds
        while True:
            try:
                self.events.append(self._read(deadline))
            except TimeoutError:
                return

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=5)
        except Exception:  # noqa: BLE001 - it may already be gone
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)
        for fd in (self._to_chrome, self._from_chrome):
            os.close(fd)


class Page:
    """One file opened in its own tab, network off, at width × height CSS pixels."""

    def __init__(self, browser: Chromium, path: Path, *, width: int = WIDTH,
                 height: int = HEIGHT) -> None:
        self.browser, self.path, self.width, self.height = browser, Path(path), width, height
        self.target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = browser.send("Target.attachToTarget",
                                    {"targetId": self.target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page", "Network"):
            browser.send(f"{domain}.enable", session=self.session)
        browser.send("Network.emulateNetworkConditions",
                     {"offline": True, "latency": 0, "downloadThroughput": -1,
                      "uploadThroughput": -1}, session=self.session)
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": width, "height": height, "deviceScaleFactor": 1,
                      "mobile": False}, session=self.session)
        browser.send("Page.navigate", {"url": self.path.resolve().as_uri()},
                     session=self.session)

    def evaluate(self, expression: str, *, await_promise: bool = False,
                 timeout: float = 120.0) -> Any:
        reply = self.browser.send("Runtime.evaluate",
                                  {"expression": expression, "returnByValue": True,
                                   "awaitPromise": await_promise},
                                  session=self.session, timeout=timeout)
        if "exceptionDetails" in reply:
            raise RuntimeError(f"{expression}: {reply['exceptionDetails']}")
        return reply["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 120.0) -> Any:
        """Poll a JS expression until it is truthy; its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            assert time.monotonic() < deadline, f"{self.path.name}: never {expression}"
            self.browser.pump(0.1)

    def screenshot(self) -> bytes:
        """A PNG of the tab after two more animation frames."""
        self.evaluate("new Promise(r => requestAnimationFrame(() => "
                      "requestAnimationFrame(r)))", await_promise=True)
        shot = self.browser.send("Page.captureScreenshot", {"format": "png"},
                                 session=self.session, timeout=180)
        return base64.b64decode(shot["data"])

    def _events(self) -> list[tuple[str, dict]]:
        return [(e.get("method", ""), e.get("params", {})) for e in self.browser.events
                if e.get("sessionId") == self.session]

    def errors(self) -> list[str]:
        """Exceptions, console errors and assertions, and browser error log entries."""
        self.browser.pump(0.2)
        found = []
        for method, params in self._events():
            if method == "Runtime.exceptionThrown":
                details = params["exceptionDetails"]
                text = details.get("exception", {}).get("description") or details.get("text")
                found.append(f"exception: {text}")
            elif method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
                args = " ".join(str(a.get("value", a.get("description", "")))
                                for a in params["args"])
                found.append(f"console.{params['type']}: {args}")
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error" and \
                    not params["entry"].get("text", "").startswith(IGNORED_LOG):
                entry = params["entry"]
                found.append(f"log: {entry.get('text')} {entry.get('url', '')}")
        return found

    def requests(self) -> list[str]:
        """Every URL the page asked for."""
        return [params["request"]["url"] for method, params in self._events()
                if method == "Network.requestWillBeSent"]

    def close(self) -> None:
        self.browser.send("Target.closeTarget", {"targetId": self.target})
        self.browser.events.clear()


class PageResult:
    def __init__(self) -> None:
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.png = b""
        self.probe: dict[str, Any] = {}


PROBE = """(() => {
  const ready = document.readyState === "complete";
  if (typeof viewer === "undefined") return {ready, meshes: -1};
  let meshes = 0, transparent = 0;
  viewer.scene.traverse(o => {
    if (o.isMesh) { meshes++; if (o.material && o.material.transparent) transparent++; }
  });
  return {ready, meshes, transparent,
          actions: viewer.animator.actions.length, duration: viewer.animator.duration};
})()"""


def render(browser: Chromium, path: Path, *, width: int = WIDTH,
           height: int = HEIGHT) -> PageResult:
    """Open a file offline, wait until it stops changing, screenshot it."""
    page = Page(browser, path, width=width, height=height)
    result = PageResult()
    last, stable, deadline = None, 0, time.monotonic() + 120
    while stable < 5:
        assert time.monotonic() < deadline, f"{path.name} never settled: {last}"
        browser.pump(0.2)
        probe = page.evaluate(PROBE) or {}
        stable = stable + 1 if (probe == last and probe.get("ready")) else 0
        last = probe
    result.probe = last or {}
    result.png = page.screenshot()
    result.errors = page.errors()
    result.requests = page.requests()
    page.close()
    return result


def open_animation(browser: Chromium, path: Path, *, width: int = WIDTH,
                   height: int = HEIGHT, timeout: float = 180.0, paused: bool = False) -> Page:
    """Open a gtctlc animation and wait until its player is ready (or has failed).

    With ``paused``, the poll that finds the player ready also pauses it. A playing page
    redraws every frame, and software WebGL takes up to 2 s a frame on the UR5. Each later
    call into the page waits for that frame, and the drawing takes CPU from the other tests.
    """
    pause = "gtctlc.ready && gtctlc.pause(), " if paused else ""
    page = Page(browser, path, width=width, height=height)
    state = page.wait_for("window.gtctlc && (window.gtctlc.ready || window.gtctlc.error) ? "
                          f"({pause}{{ready: !!gtctlc.ready, error: gtctlc.error || null}}) "
                          ": null", timeout=timeout)
    assert state["error"] is None, (path.name, state["error"], page.errors())
    return page


def decode_png(png: bytes) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    return np.asarray(Image.open(BytesIO(png)).convert("RGB"), dtype=np.int16)


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of the pixels that differ by more than PIXEL_DELTA in some channel."""
    assert a.shape == b.shape and a.ndim == 3, (a.shape, b.shape)
    return float((np.abs(a - b).max(axis=2) > PIXEL_DELTA).mean())


def open_browser(profile: Path) -> Chromium:
    """Start headless Chromium (skips or fails the test when there is none)."""
    chromium = Chromium(chromium_binary(), profile)
    chromium.send("Browser.getVersion", timeout=60)
    return chromium
