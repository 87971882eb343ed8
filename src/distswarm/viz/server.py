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
import socket
import sys
import threading
from collections import OrderedDict
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from ..errors import ParameterError
from .view import CSP, clean_json, page_html, scene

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
        The root, an absolute folder (a file's own folder), and the files under it,
        as sorted POSIX paths relative to it (a file: its name alone; a folder: every
        ``*.nc`` under it, links that lead outside it left out).

    Raises
    ------
    ParameterError
        If ``path`` does not exist or a folder holds no ``.nc`` file.
    """
    path = Path(path)
    if path.is_file():
        path = path.resolve()
        return path.parent, [path.name]
    if not path.is_dir():
        raise ParameterError(f"no such file or folder: {path}")
    path = path.resolve()
    files = sorted(
        p.relative_to(path).as_posix()
        for p in path.rglob("*.nc")
        # a link that leads out of the folder is not offered
        if p.is_file() and p.resolve().is_relative_to(path)
    )
    if not files:
        raise ParameterError(f"{path} holds no run file (*.nc)")
    return path, files


class ViewerServer(ThreadingHTTPServer):
    """The viewer's HTTP server: ``root`` and the relative ``files`` it may serve.

    Parameters
    ----------
    address : tuple
        ``(host, port)`` to bind to; a host with a ``:`` is bound as IPv6.
    root : Path
        The folder the files are relative to (:func:`run_files`).
    files : list of str
        The run files it may serve, POSIX paths relative to ``root``; a request for
        any other is refused (403).
    """

    daemon_threads = True

    def __init__(self, address, root: Path, files: list[str]):
        self.root, self.files = root, list(files)
        if ":" in address[0]:
            self.address_family = socket.AF_INET6
        self._scenes: OrderedDict[str, object] = OrderedDict()
        self._lock = threading.Lock()
        super().__init__(address, _Handler)

    @property
    def url(self) -> str:
        """The page's address, ``http://HOST:PORT/`` (a wildcard host as 127.0.0.1)."""
        host, port = self.server_address[:2]
        if host in ("0.0.0.0", "", "::"):
            host = "127.0.0.1"
        return f"http://[{host}]:{port}/" if ":" in host else f"http://{host}:{port}/"

    @property
    def loopback(self) -> bool:
        """Whether the server is bound to a loopback address (127.0.0.1 or ::1)."""
        return self.server_address[0] in ("127.0.0.1", "::1")

    def host_allowed(self, header: str | None) -> bool:
        """Served on loopback, a request must name loopback in its ``Host`` (a page of
        another site that rebinds its name to 127.0.0.1 gets 403, not the runs).

        Parameters
        ----------
        header : str or None
            The request's ``Host`` header (None: it sent none).

        Returns
        -------
        bool
            True if the request may be answered: always when the server is not on
            loopback, else only for ``127.0.0.1``, ``localhost`` or ``[::1]`` with
            the server's port.
        """
        if not self.loopback:
            return True
        port = self.server_address[1]
        return header in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}")

    def handle_error(self, request, client_address):
        """A browser that closed its tab mid-transfer is not an error to print.

        Other errors are printed as ``socketserver.BaseServer.handle_error`` does.

        Parameters
        ----------
        request : socket.socket
            The request's connection.
        client_address : tuple
            The client's ``(host, port)``.
        """
        exc = sys.exc_info()[1]
        if isinstance(exc, ConnectionError):
            return
        super().handle_error(request, client_address)

    def scene_of(self, rel: str):
        """The scene of an offered file (cached: the last four opened).

        Parameters
        ----------
        rel : str
            The file, one of ``files`` (relative to ``root``).

        Returns
        -------
        Scene
            The file's run as :func:`distswarm.viz.view.scene` gives it.

        Raises
        ------
        PermissionError
            If ``rel`` is not one of ``files``.
        """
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
        try:
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.send_header("Content-Security-Policy", CSP)
            self.end_headers()
            self.wfile.write(body)
        except ConnectionError:  # the page went away mid-answer: nothing to say to it
            self.close_connection = True

    def _json(self, status, obj):
        body = json.dumps(clean_json(obj), allow_nan=False).encode()
        self._send(status, body, "application/json")

    def do_GET(self):
        if not self.server.host_allowed(self.headers.get("Host")):
            return self._json(
                HTTPStatus.FORBIDDEN,
                {"error": "this viewer answers requests for 127.0.0.1 or localhost only"},
            )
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
        except ConnectionError:
            self.close_connection = True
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
        The port (0: any free one). A busy port: the first free one of the next
        ``PORT_TRIES − 1``, said through ``say``.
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
            if exc.errno == errno.EADDRINUSE:
                continue
            if exc.errno == errno.EACCES:
                raise ParameterError(
                    f"port {p} on {host} needs privileges this user lacks: give --port 1024 or "
                    "above (or 0: any free port)"
                ) from None
            raise ParameterError(f"cannot serve on {host}:{p}: {exc}") from None
        if p != port and say is not None:
            say(f"port {port} is in use: serving on {p}")
        return srv
    raise ParameterError(
        f"ports {tries[0]}-{tries[-1]} on {host} are all in use: give another with --port"
    )
