"""The HTTP server of ``limmt view`` on a small scored store, from a thread: its routes, its errors, that no request
reaches the file system, the loopback default and a clean shutdown; and the page in a browser where one is here."""

from __future__ import annotations

import http.client
import json
import socket
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.view.api import ViewData
from limmt.view.server import ASSETS, ViewServer
from tests.browser import launched, watch
from tests.view.conftest import REASONS, serving


def get(server: ViewServer, path: str, headers: dict[str, str] | None = None) -> tuple[int, dict[str, str], bytes]:
    """``GET path`` sent as written (no client tidies it), with the status, headers and body of the answer."""
    host, port = server.server_address[:2]
    connection = http.client.HTTPConnection(host, port, timeout=5)
    try:
        connection.request("GET", path, headers=headers or {})
        response = connection.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        connection.close()


def get_json(server: ViewServer, path: str) -> tuple[int, dict]:
    status, headers, body = get(server, path)
    assert headers["Content-Type"] == "application/json"
    return status, json.loads(body)


def test_the_page_and_its_assets_are_served_and_load_nothing_from_elsewhere(server):
    for route, (_, kind) in ASSETS.items():
        status, headers, body = get(server, route)
        assert (status, headers["Content-Type"]) == (200, kind) and body
        assert b"://" not in body  # no CDN, no font service: the page works offline
        assert "default-src 'self'" in headers["Content-Security-Policy"]
    page = get(server, "/")[2].decode()
    assert '<script src="/view.js">' in page and 'href="/view.css"' in page


def test_the_api_answers_pages_sorted_and_filtered(server):
    status, info = get_json(server, "/api/corpus")
    assert status == 200 and info["clips"] == 6 and info["roles"]["reason"] == "scores/physics/reason"
    status, page = get_json(server, "/api/clips?where=keep%20%3D%3D%20false&sort=s_phy:desc&columns=name,reason")
    assert status == 200 and page["indices"] == [1, 3] and page["rows"][0] == ["clip_1", REASONS[1]]
    status, page = get_json(server, "/api/clips?offset=5&limit=3")
    assert page["indices"] == [5] and page["matched"] == 6
    status, clip = get_json(server, "/api/clip/3")
    assert status == 200 and (clip["name"], clip["reason"]) == ("clip_3", REASONS[3])


def test_errors_are_json_with_a_message_and_status(server):
    status, answer = get_json(server, "/api/clips?where=s_phy%20%3E")
    assert status == 400 and "invalid syntax" in answer["message"] and "s_phy >" in answer["message"]
    status, answer = get_json(server, "/api/clips?limit=lots")
    assert status == 400 and answer["message"] == "limit='lots': must be a whole number from 1 to 1000"
    status, answer = get_json(server, "/api/clip/6")
    assert status == 404 and answer["message"] == "no clip 6: six.zarr has clips 0 to 5"
    assert get_json(server, "/api/clip/6/qpos")[0] == 404
    assert get_json(server, "/api/clips/")[0] == 404


@pytest.mark.parametrize("path", [
    "/assets/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd", "/etc/passwd", "//etc/passwd",
    "/view.js/../../../../etc/passwd", "/api/clip/../../../etc/passwd", "/index.html", "/assets/view.js",
    "/limmt/view/assets/view.js", "/api.py", "http://{address}/etc/passwd", "/%2fetc%2fpasswd",
])
def test_no_path_of_a_request_reaches_the_file_system(server, path):
    status, headers, body = get(server, path.format(address="127.0.0.1:%d" % server.server_address[1]))
    assert status == 404 and headers["Content-Type"] == "application/json"
    assert b"root:" not in body and json.loads(body)["message"].startswith("no such page or endpoint")


def test_qpos_is_the_clip_exact_frames(server, store):
    status, headers, body = get(server, "/api/clip/2/qpos")
    expected = Corpus.open(store).read_clip(2).qpos
    assert (status, headers["Content-Type"]) == (200, "application/octet-stream")
    assert headers["X-Limmt-Shape"] == "40,36" and float(headers["X-Limmt-Fps"]) == 30.0
    assert body == np.ascontiguousarray(expected, dtype="<f4").tobytes()


def test_the_server_binds_loopback_by_default(store):
    server = ViewServer(ViewData.open(store))
    try:
        assert server.server_address[0] == "127.0.0.1" and server.url.startswith("http://127.0.0.1:")
    finally:
        server.server_close()


def test_a_loopback_server_refuses_requests_for_other_host_names(server):
    port = server.server_address[1]
    assert get(server, "/api/corpus", {"Host": f"localhost:{port}"})[0] == 200
    status, _, body = get(server, "/", {"Host": f"rebound.example:{port}"})  # DNS rebinding: a foreign page's name
    assert status == 403 and json.loads(body)["message"] == (f"Host 'rebound.example:{port}' is not this server's "
                                                             f"address; open {server.url}")


def test_shutdown_stops_the_threads_and_frees_the_port(store):
    data = ViewData.open(store)  # first, so that threads the store's reading starts are there before
    before = set(threading.enumerate())
    with serving(data) as server:
        port = server.server_address[1]
        with urllib.request.urlopen(server.url + "api/corpus", timeout=5) as answer:
            assert answer.status == 200
    for thread in set(threading.enumerate()) - before:
        thread.join(timeout=2)  # a request's thread may still be closing its connection
        assert not thread.is_alive(), f"{thread.name} outlived the server"
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
    with serving(ViewData.open(store), port=port) as again:  # the port is free to take again
        assert get(again, "/api/corpus")[0] == 200


def test_methods_other_than_get_are_refused(server):
    request = urllib.request.Request(server.url + "api/corpus", data=b"{}", method="POST")
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(request, timeout=5)
    assert refused.value.code == 501


def test_a_browser_filters_to_dropped_clips_and_opens_one(server, tmp_path: Path):
    problems: list[str] = []
    with launched() as browser:
        from playwright.sync_api import expect

        page = browser.new_page(viewport={"width": 1200, "height": 800})
        watch(page, problems)
        page.goto(server.url)
        rows = page.locator("#clips tbody tr")
        # Locator expectations, not wait_for_function: the page's policy forbids evaluating strings as script.
        expect(rows).to_have_count(6)
        page.fill("#where", "keep == false")
        page.click("#filter button[type=submit]")
        expect(rows).to_have_count(2)
        expect(page.locator("#range")).to_have_text("clips 1\u20132 of 2 matching (6 in all)")
        rows.nth(1).click()
        expect(page.locator("#clip-name")).to_have_text("clip_3")
        expect(page.locator("#clip-reason")).to_have_text(f"Dropped: {REASONS[3]}")
        page.click("#clips thead th:has-text('s_phy')")
        expect(page.locator("#clips thead th[aria-sort=ascending]")).to_have_text("s_phy")
        page.fill("#where", "s_phy >")
        page.click("#filter button[type=submit]")
        expect(page.locator("#error")).to_contain_text("invalid syntax")
        page.screenshot(path=tmp_path / "view.png", full_page=True)
    # The refused filter's 400 is the one error the browser itself logs (a failed fetch); the page reports it.
    assert [problem for problem in problems if "400" not in problem] == []


def test_a_run_directory_serves_its_report_at_a_fixed_route(server, store, tmp_path):
    status, answer = get_json(server, "/report")
    assert status == 404 and answer["message"] == f"no report: {store} is no run directory (`limmt apply` writes one)"
    assert get_json(server, "/api/corpus")[1]["report"] is None
    run = tmp_path / "run"
    run.mkdir()
    (run / "limmt.lock").write_text(json.dumps({"store": str(store)}))
    assert ViewData.open(run).report is None  # a run that wrote no report: no link, and /report is 404
    page = b"<!doctype html><title>run</title><style>p{}</style><p>kept 4 of 6</p><script>sort()</script>"
    (run / "report.html").write_bytes(page)
    (run / "limmt.html").write_bytes(b"not the report")
    with serving(ViewData.open(run)) as served:
        assert get_json(served, "/api/corpus")[1]["report"] == str(run / "report.html")
        status, headers, body = get(served, "/report")
        assert (status, headers["Content-Type"], body) == (200, "text/html; charset=utf-8", page)
        # Its own inline style and script run, sandboxed: it cannot read the corpus through the API.
        policy = headers["Content-Security-Policy"]
        assert "script-src 'unsafe-inline'" in policy and "sandbox allow-scripts" in policy
        for path in ("/report/", "/report.html", "/report/../limmt.lock", "/report?file=limmt.html", "/limmt.html"):
            status, _, body = get(served, path)
            assert body != b"not the report" and (status == 404 or body == page), path
        (run / "report.html").write_bytes(page + b"<p>rebuilt</p>")  # read at each request: a rebuild shows
        assert get(served, "/report")[2].endswith(b"<p>rebuilt</p>")
        (run / "report.html").unlink()
        status, answer = get_json(served, "/report")
        assert status == 404 and "has been deleted since" in answer["message"]
    # A spec's `report.out` names another file: the run's record of its report step says which.
    (run / "other.html").write_bytes(page)
    (run / "limmt.lock").write_text(json.dumps({"store": str(store),
                                                "stages": {"report": {"outputs": {"file": "other.html"}}}}))
    assert ViewData.open(run).report == run / "other.html"
