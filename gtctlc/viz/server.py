"""The Meshcat server gtctlc talks to: a loopback subprocess, always shut down.

The server (Meshcat's ZMQ/websocket bridge) is started once per :class:`MeshcatServer`
(~0.3-0.5 s), bound to the loopback interface only (127.0.0.1, both its ZeroMQ and its
HTTP port), and always shut down when the ``with`` block ends, also on an exception or a
``KeyboardInterrupt``; on Linux it also dies with the thread that started it. It answers
scene commands (:meth:`MeshcatServer.send`, :meth:`MeshcatServer.send_raw`) and makes the
offline page (:meth:`MeshcatServer.static_html`). :class:`~gtctlc.viz.exporter.
MeshcatExporter` is a server that exports animations.
"""

from __future__ import annotations

import atexit
import math
import os
import signal
import subprocess
import sys
import time
from typing import Any, Self

from gtctlc.errors import ArgumentError, VizError

__all__ = ["MeshcatServer"]

# Run as the server subprocess. Meshcat's ZMQWebSocketBridge binds its ZMQ REP socket
# to tcp://127.0.0.1 (first free port from 6000), but its tornado file server calls
# Application.listen(port) with no address, i.e. on every interface: pin that one to
# 127.0.0.1 too (first free port from 7000). Nothing else is changed.
_SERVER_CODE = """
import sys
import tornado.web
_listen = tornado.web.Application.listen
def _loopback_listen(self, port, address=None, **kwargs):
    return _listen(self, port, address="127.0.0.1", **kwargs)
tornado.web.Application.listen = _loopback_listen
from meshcat.servers import zmqserver
sys.argv = ["meshcat-server"]
zmqserver.main()
"""


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Ask Linux to SIGTERM the server if the Python process that started it dies."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _is_loopback(url: str) -> bool:
    """Whether a ``tcp://host:port`` or ``http://host:port/...`` URL is on 127.0.0.1."""
    from urllib.parse import urlsplit

    return urlsplit(url).hostname == "127.0.0.1"


def _stop_process(proc: subprocess.Popen[bytes], timeout: float = 5.0) -> None:
    """Terminate a server process and reap it (SIGKILL if SIGTERM is ignored)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


class MeshcatServer:
    """A loopback Meshcat server process and the connection to it.

    Use it as a context manager; the server starts on ``__enter__`` and is always
    stopped (SIGTERM, then SIGKILL) and reaped on ``__exit__``, whatever ended the
    block (``start()``/``close()`` do the same by hand, and an ``atexit`` hook
    catches a forgotten ``close()``). On Linux the server also gets SIGTERM when the
    thread that started it ends, so a SIGKILLed Python leaves no orphan: start and use
    a server in one thread.

    Args:
        timeout: How long to wait for the server to start or answer one request [s].

    Attributes:
        zmq_url: The server's ZeroMQ address (``tcp://127.0.0.1:…``) while running.
        web_url: Its HTTP address (``http://127.0.0.1:…``) while running.
    """

    def __init__(self, *, timeout: float = 30.0) -> None:
        if not (timeout > 0 and math.isfinite(timeout)):
            raise ArgumentError(f"timeout={timeout!r} s; expected a finite number > 0")
        self.timeout = float(timeout)
        self._proc: subprocess.Popen[bytes] | None = None
        self._atexit: Any = None
        self._vis: Any = None
        self._socket: Any = None
        self.zmq_url: str | None = None
        self.web_url: str | None = None

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The running server's process handle, or None before start / after close."""
        return self._proc

    @property
    def running(self) -> bool:
        """Whether the server process is alive and connected."""
        return self._proc is not None and self._proc.poll() is None and self._vis is not None

    def start(self) -> Self:
        """Start the loopback Meshcat server and connect to it (no-op if running).

        Returns:
            self.

        Raises:
            VizError: The server did not come up within ``timeout``.
        """
        if self.running:
            return self
        self.close()
        import meshcat
        import zmq
        from meshcat.visualizer import ViewerWindow

        env = dict(os.environ, PYTHONUNBUFFERED="1")
        proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_CODE],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            start_new_session=True,  # a Ctrl-C in a notebook/terminal is ours to handle
            preexec_fn=_die_with_parent,
        )
        self._proc = proc
        self._atexit = lambda: _stop_process(proc)  # in case close() is never reached
        atexit.register(self._atexit)
        try:
            lines = self._read_server_urls(proc)
            self.zmq_url = lines["zmq_url"]
            self.web_url = lines["web_url"]
            if not all(_is_loopback(url) for url in (self.zmq_url, self.web_url)):
                raise VizError(
                    f"the Meshcat server is not on loopback: {self.zmq_url}, {self.web_url}"
                )
            socket: Any = zmq.Context.instance().socket(zmq.REQ)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
            socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
            socket.connect(self.zmq_url)
            self._socket = socket
            # Bypass ViewerWindow.__init__ (it prints and reconnects); send() only needs
            # the socket.
            window = ViewerWindow.__new__(ViewerWindow)
            window.server_proc = proc
            window.zmq_url = self.zmq_url
            window.web_url = self.web_url
            window.zmq_socket = socket
            self._vis = meshcat.Visualizer(window=window)
        except BaseException:
            self.close()
            raise
        return self

    def _read_server_urls(self, proc: subprocess.Popen[bytes]) -> dict[str, str]:
        """Read the ``zmq_url=`` and ``web_url=`` lines the server prints on start."""
        import selectors

        found: dict[str, str] = {}
        deadline = time.monotonic() + self.timeout
        assert proc.stdout is not None
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            buf = b""
            while len(found) < 2:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise VizError(f"the Meshcat server did not start within {self.timeout} s")
                if not sel.select(timeout=min(remaining, 0.5)):
                    if proc.poll() is not None:
                        break
                    continue
                chunk = os.read(proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                buf += chunk
                *complete, buf = buf.split(b"\n")
                for line in complete:
                    key, sep, value = line.decode("utf-8", "replace").strip().partition("=")
                    if sep and key in ("zmq_url", "web_url"):
                        found[key] = value
        if len(found) < 2:
            raise VizError(
                f"the Meshcat server exited before it was ready (exit code {proc.poll()})"
            )
        return found

    def close(self) -> None:
        """Disconnect and stop the server; safe to call twice."""
        socket, self._socket, self._vis = self._socket, None, None
        if socket is not None:
            socket.close(linger=0)
        proc, self._proc = self._proc, None
        if proc is not None:
            _stop_process(proc)
        hook, self._atexit = self._atexit, None
        if hook is not None:
            atexit.unregister(hook)

    def require_running(self) -> Any:
        """The connected visualizer; VizError if the server is not running."""
        if not self.running:
            raise VizError(
                "the Meshcat exporter is not running; use `with MeshcatExporter() as ex:`"
            )
        return self._vis

    # ------------------------------------------------------------------ commands
    def send(self, command: Any) -> None:
        """Send one Meshcat command object (``meshcat.commands``) and wait for the reply."""
        import zmq

        vis = self.require_running()
        try:
            vis.window.send(command)
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc

    def send_raw(self, command: str, payload: bytes) -> None:
        """Send one pre-packed Meshcat command, exactly as ``ViewerWindow.send`` does."""
        import zmq

        vis = self.require_running()
        socket = vis.window.zmq_socket
        try:
            socket.send_multipart([command.encode("utf-8"), b"", payload])
            reply = socket.recv()
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc
        if reply != b"ok":
            raise VizError(f"the Meshcat server refused {command}: {reply!r}")

    def static_html(self) -> str:
        """The offline page of the current scene (Meshcat's ``static_html``)."""
        import zmq

        vis = self.require_running()
        try:
            return str(vis.static_html())
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc
