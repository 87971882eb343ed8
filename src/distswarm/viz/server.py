"""``distswarm view``: a local web server for the viewer page (issue 17, item 2).

It serves one run file, or every run file under a folder, and nothing else: the page
asks for a file by its path relative to what it was given (``api/meta?file=...``,
``api/frames?file=...&start=k&count=c``), and any other path is refused (403). It binds
to 127.0.0.1 unless told another interface. Built on :mod:`http.server` (the standard
library's threading server): the page is :func:`distswarm.viz.view.page_html`, the data
:class:`distswarm.viz.view.Scene`.
"""

from __future__ import annotations

import errno
import json
import math
import threading
from collections import OrderedDict
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from ..errors import ParameterError
from .view import page_html, scene

__all__ = ["ViewerServer", "run_files", "serve"]

#: Ports tried after a busy one before giving up.
PORT_TRIES = 20


def run_files(path) -> tuple[Path, list[str]]:
    """The root and the run files (relative, POSIX) :func:`serve` offers for ``path``.

    Parameters
    ----------
    path : str or Path
        A run file, or a folder: every ``*.nc`` under it.

    Returns
    -------
    (Path, list of str)

    Raises
    ------
    ParameterError
        If ``path`` does not exist or a folder holds no ``.nc`` file.
    """
    path = Path(path).resolve()
    if path.is_file():
        return path.parent, [path.name]
    if not path.is_dir():
        raise ParameterError(f"no such file or folder: {path}")
    files = sorted(p.relative_to(path).as_posix() for p in path.rglob("*.nc") if p.is_file())
    if not files:
        raise ParameterError(f"{path} holds no run file (*.nc)")
    return path, files


def _clean(x):
    """JSON without NaN or infinity (the page's JSON.parse rejects them): null instead."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


class ViewerServer(ThreadingHTTPServer):
    """The viewer's HTTP server: ``root`` and the relative ``files`` it may serve."""

    daemon_threads = True

    def __init__(self, address, root: Path, files: list[str]):
        self.root, self.files = root, list(files)
        self._scenes: OrderedDict[str, object] = OrderedDict()
        self._lock = threading.Lock()
        super().__init__(address, _Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{port}/"

    def scene_of(self, rel: str):
        """The scene of an offered file (cached: the last four opened)."""
        if rel not in self.files:
            raise PermissionError(rel)
        with self._lock:
            if rel in self._scenes:
                self._scenes.move_to_end(rel)
                return self._scenes[rel]
        from ..sim.files import load

        sc = scene(load(self.root / rel))
        with self._lock:
            self._scenes[rel] = sc
            while len(self._scenes) > 4:
                self._scenes.popitem(last=False)
        return sc


class _Handler(BaseHTTPRequestHandler):
    server: ViewerServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args):  # quiet: the CLI prints the address only
        pass

    def _send(self, status, body: bytes, ctype: str):
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status, obj):
        self._send(status, json.dumps(_clean(obj)).encode(), "application/json")

    def do_GET(self):
        url = urlsplit(self.path)
        q = {k: v[-1] for k, v in parse_qs(url.query).items()}
        try:
            if url.path in ("/", "/index.html"):
                page = page_html({"mode": "server", "files": self.server.files})
                return self._send(HTTPStatus.OK, page.encode(), "text/html; charset=utf-8")
            if url.path == "/favicon.ico":
                return self._send(HTTPStatus.NO_CONTENT, b"", "image/x-icon")
            if url.path == "/api/files":
                return self._json(HTTPStatus.OK, {"files": self.server.files})
            if url.path in ("/api/meta", "/api/frames"):
                rel = q.get("file", "")
                try:
                    sc = self.server.scene_of(rel)
                except PermissionError:
                    return self._json(
                        HTTPStatus.FORBIDDEN,
                        {"error": f"not a file this viewer was given: {rel!r}"},
                    )
                if url.path == "/api/meta":
                    return self._json(HTTPStatus.OK, sc.meta())
                start, count = int(q.get("start", "0")), int(q.get("count", "1"))
                return self._send(
                    HTTPStatus.OK, sc.frames(start, count), "application/octet-stream"
                )
            return self._json(HTTPStatus.NOT_FOUND, {"error": f"no such page: {url.path}"})
        except (ParameterError, ValueError) as exc:
            return self._json(HTTPStatus.UNPROCESSABLE_ENTITY, {"error": str(exc)})
        except Exception as exc:  # any failure is said to the page, never a dropped connection
            return self._json(
                HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"{type(exc).__name__}: {exc}"}
            )


def serve(path, *, host: str = "127.0.0.1", port: int = 8765, say=None) -> ViewerServer:
    """Start (not yet run) the viewer's server for a run file or a folder of them.

    Parameters
    ----------
    path : str or Path
        A run file or a folder (every ``*.nc`` under it).
    host : str, keyword-only
        The interface (default loopback only).
    port : int, keyword-only
        The port (0: any free one). A busy port: the next free one of the
        :data:`PORT_TRIES` after it, said through ``say``.
    say : callable, optional, keyword-only
        Called with a line for the user.

    Returns
    -------
    ViewerServer
        Call ``serve_forever()`` (or run it in a thread); ``url`` is its address.

    Raises
    ------
    ParameterError
        For a bad path, a bad port, or no free port among those tried.
    """
    if not (isinstance(port, int) and 0 <= port <= 65535):
        raise ParameterError(f"port must be in [0, 65535], got port={port!r}")
    root, files = run_files(path)
    tries = [port] if port == 0 else list(range(port, min(port + PORT_TRIES, 65536)))
    for p in tries:
        try:
            srv = ViewerServer((host, p), root, files)
        except OSError as exc:
            if exc.errno in (errno.EADDRINUSE, errno.EACCES):
                continue
            raise ParameterError(f"cannot serve on {host}:{p}: {exc}") from None
        if p != port and say is not None:
            say(f"port {port} is in use: serving on {p}")
        return srv
    raise ParameterError(
        f"ports {tries[0]}-{tries[-1]} on {host} are all in use: give another with --port"
    )
