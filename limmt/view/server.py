"""The HTTP side of ``limmt view``: a :class:`http.server.ThreadingHTTPServer` that answers a fixed set of routes.

Routes (GET only):

- ``/``, ``/view.js``, ``/view.css``: the page, from :data:`ASSETS`, read from the package once at start;
- ``/api/corpus``, ``/api/clips?...``, ``/api/clip/<index>``: JSON (:class:`~limmt.view.api.ViewData`);
- ``/api/clip/<index>/qpos``: the clip's (T, nq) float32 little-endian qpos, with ``X-Limmt-Shape: T,nq`` and
  ``X-Limmt-Fps`` headers.
- ``/api/clip/<index>/traces``: JSON, the clip's per-frame Stage I traces (:mod:`limmt.view.traces`).
- ``/api/robot/mesh``: the robot's triangle meshes per body, in the binary layout of :mod:`limmt.view.scene`;
- ``/api/clip/<index>/poses``: the clip's (T, B, 7) float32 little-endian body poses (position m, quaternion wxyz),
  with ``X-Limmt-Shape: T,B,7`` and ``X-Limmt-Fps`` headers.
- ``/api/clip/<index>/joints``: a human clip's (T, J, 3) float32 little-endian joint positions (m, z up), with the
  same headers; ``/api/clip/<index>/beside``: those of a robot clip's human source in the ``--beside`` store, on the
  robot clip's timeline (404 with a message where that store has none).
- ``/report``: the HTML report of the run directory opened (its path fixed at start-up), 404 without one.

Nothing else: the request's path is only ever compared with these, never joined to a file path, so no request can
reach the file system. Errors are JSON ``{"message": ...}``: 400 for a bad request (a ``where`` that does not parse
gives its message), 404 for a route or clip that is not there. Bound to a loopback address, the server also answers
only requests whose ``Host`` names that address, so a web page elsewhere cannot read the corpus by pointing a host
name of its own at 127.0.0.1 (DNS rebinding).
"""

from __future__ import annotations

import ipaddress
import json
import re
import socket
import sys
import traceback
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib.resources import files
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from limmt.errors import LimmtError
from limmt.view.api import NotFound, ViewData

ASSETS: dict[str, tuple[str, str]] = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/view.js": ("view.js", "text/javascript; charset=utf-8"),
    "/view.css": ("view.css", "text/css; charset=utf-8"),
    "/traces.js": ("traces.js", "text/javascript; charset=utf-8"),
    "/player.js": ("player.js", "text/javascript; charset=utf-8"),
    "/player.css": ("player.css", "text/css; charset=utf-8"),
    "/skeleton.js": ("skeleton.js", "text/javascript; charset=utf-8"),
}
"""Route -> (file in ``limmt/view/assets``, content type): every file the server ever sends."""
_CLIP = re.compile(r"/api/clip/(\d{1,12})(/qpos|/traces|/poses|/joints|/beside)?")
_SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    # The page loads nothing from elsewhere: it works offline, and a clip name can never pull in a script.
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'",
    "Cache-Control": "no-store",
}
# The report is one file with inline style, script and data-URL figures; sandboxed (an origin of its own, no fetch),
# its script can sort its table but never read the corpus through this server's API.
_REPORT_POLICY = ("default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:; "
                  "sandbox allow-scripts; frame-ancestors 'none'")


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or ``localhost``) is reachable only from this machine."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to any interface


class ViewServer(ThreadingHTTPServer):
    """The server of ``limmt view``: binds ``host``:``port`` (0: any free port) when made; ``serve_forever`` serves
    until ``shutdown`` (from another thread) or Ctrl-C, then ``server_close`` frees the port.

    Raises:
        OSError: the address cannot be bound (the port is taken, or the host is not this machine's).
    """

    daemon_threads = True  # a browser's kept-alive connection must not hold the process open after Ctrl-C

    def __init__(self, data: ViewData, host: str = "127.0.0.1", port: int = 0) -> None:
        self.address_family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self.data = data
        self.assets = {route: (files("limmt.view").joinpath("assets", name).read_bytes(), kind)
                       for route, (name, kind) in ASSETS.items()}
        super().__init__((host, port), _Handler)
        self.host = host
        bound = self.server_address[1]
        named = f"[{host}]" if ":" in host else host
        self.url = f"http://{named}:{bound}/"
        # The Host headers a browser sends for this server's loopback address; None: any (bound beyond loopback).
        self.hosts = ({f"{name}:{bound}" for name in (named, "localhost", "127.0.0.1", "[::1]")}
                      if is_loopback(host) else None)


class _Handler(BaseHTTPRequestHandler):
    """One request: routed by its exact path, answered from the server's assets and :class:`ViewData`."""

    server: ViewServer
    protocol_version = "HTTP/1.1"
    server_version = "limmt-view"
    sys_version = ""

    def do_GET(self) -> None:
        try:
            self._answer()
        except (ConnectionError, TimeoutError):
            pass  # the browser went away mid-answer: nothing to tell it
        except NotFound as error:
            self._json({"message": str(error)}, HTTPStatus.NOT_FOUND)
        except LimmtError as error:
            self._json({"message": str(error)}, HTTPStatus.BAD_REQUEST)
        except Exception as error:  # a bug: the page shows it, the terminal gets the traceback to report
            traceback.print_exc(file=sys.stderr)
            self._json({"message": f"internal error: {type(error).__name__}: {error}"},
                       HTTPStatus.INTERNAL_SERVER_ERROR)

    def _answer(self) -> None:
        hosts = self.server.hosts
        if hosts is not None and self.headers.get("Host", "") not in hosts:
            self._json({"message": f"Host {self.headers.get('Host')!r} is not this server's address; open "
                                   f"{self.server.url}"}, HTTPStatus.FORBIDDEN)
            return
        split = urlsplit(self.path)
        route = split.path
        data = self.server.data
        clip = _CLIP.fullmatch(route)
        if route in self.server.assets:
            body, kind = self.server.assets[route]
            self._send(body, kind)
        elif route == "/api/corpus":
            self._json(data.corpus_info())
        elif route == "/api/clips":
            self._json(data.clips(dict(parse_qsl(split.query, keep_blank_values=True))))
        elif clip is not None and clip.group(2) == "/traces":
            self._json(data.traces(int(clip.group(1))))
        elif route == "/report":
            self._send(data.report_html(), "text/html; charset=utf-8", {"Content-Security-Policy": _REPORT_POLICY})
        elif route == "/api/robot/mesh":
            self._send(data.robot_mesh, "application/octet-stream")
        elif clip is not None and clip.group(2):
            frames = {"/poses": data.poses, "/qpos": data.qpos, "/joints": data.joints,
                      "/beside": data.beside_joints}[clip.group(2)](int(clip.group(1)))
            self._send(frames.data, "application/octet-stream",
                       {"X-Limmt-Shape": ",".join(map(str, frames.shape)), "X-Limmt-Fps": repr(frames.fps)})
        elif clip is not None:
            self._json(data.clip(int(clip.group(1))))
        else:
            raise NotFound(f"no such page or endpoint: {route}")

    def _json(self, value: Any, status: HTTPStatus = HTTPStatus.OK) -> None:
        self._send(json.dumps(value, allow_nan=False).encode(), "application/json", status=status)

    def _send(self, body: bytes, kind: str, headers: dict[str, str] | None = None,
              status: HTTPStatus = HTTPStatus.OK) -> None:
        self.send_response(status)
        for name, value in {"Content-Type": kind, "Content-Length": str(len(body)), **_SECURITY_HEADERS,
                            **(headers or {})}.items():
            self.send_header(name, value)
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: a line per request would bury the URL and the warnings the command prints."""
