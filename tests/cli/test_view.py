"""``limmt view``: the URL it prints, the corpus it opens (a store or a run directory's), its warning beyond
loopback, its errors, and Ctrl-C stopping it with exit code 0."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from limmt.formats.producer import Producer
from limmt.testing import invoke, make_clip, make_corpus
from limmt.view.server import ViewServer


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli-view") / "two.zarr"
    make_corpus(path, [make_clip(frames=20, seed=i) for i in range(2)])
    return path


@pytest.fixture
def served(monkeypatch: pytest.MonkeyPatch) -> list[ViewServer]:
    """The servers ``limmt view`` makes in this process; each stops at once as if Ctrl-C were pressed."""
    made: list[ViewServer] = []

    def interrupted(self: ViewServer, poll_interval: float = 0.5) -> None:
        made.append(self)
        raise KeyboardInterrupt

    monkeypatch.setattr(ViewServer, "serve_forever", interrupted)
    return made


def test_ctrl_c_stops_a_running_server_with_exit_code_0(store):
    process = subprocess.Popen([sys.executable, "-m", "limmt", "view", str(store), "--port", "0", "--no-browser"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = process.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and url.endswith("/")
        with urllib.request.urlopen(url + "api/clips?columns=name", timeout=5) as answer:
            assert json.load(answer)["rows"] == [["clip_0"], ["clip_1"]]
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 0, stderr
    assert stderr.strip() == f"Stopped serving {store}"


def test_the_default_is_loopback_and_the_port_is_freed(store, served):
    result = invoke(["view", store, "--port", "0", "--no-browser"])
    assert result.exit_code == 0, result.output
    (server,) = served
    assert server.server_address[0] == "127.0.0.1" and result.stdout == server.url + "\n"
    assert "Warning" not in result.stderr
    assert server.socket.fileno() == -1  # closed on the way out


def test_another_host_is_served_with_a_warning(store, served):
    result = invoke(["view", store, "--host", "0.0.0.0", "--port", "0", "--no-browser"])
    assert result.exit_code == 0, result.output
    port = served[0].server_address[1]
    assert result.stdout == f"http://0.0.0.0:{port}/\n"
    assert f"Warning: serving on 0.0.0.0, beyond this machine: anyone who can reach 0.0.0.0:{port} can read " \
           f"{store}" in result.stderr


def test_a_run_directory_opens_its_store_and_selection(served, tmp_path):
    store = make_corpus(tmp_path / "run.zarr", [make_clip(frames=20, seed=i) for i in range(2)])
    store.write_selection("first", [0], Producer(name="hand", version="1"))
    run = tmp_path / "run"
    run.mkdir()
    (run / "limmt.lock").write_text(json.dumps({"store": str(store.path)}))
    result = invoke(["view", run, "--selection", "first", "--port", "0", "--no-browser"])
    assert result.exit_code == 0, result.output
    info = served[0].data.corpus_info()
    assert (info["path"], info["run_dir"], info["selection"]) == (str(store.path), str(run), "first")


def test_what_cannot_be_viewed_or_served_is_an_error_naming_it(store, served, tmp_path):
    result = invoke(["view", store, "--selection", "best", "--no-browser"])
    assert result.exit_code == 2 and f"{store} has no selection 'best'" in result.stderr
    result = invoke(["view", tmp_path, "--no-browser"])
    assert result.exit_code == 2 and "neither a run directory" in result.stderr
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = invoke(["view", store, "--port", str(port), "--no-browser"])
    assert result.exit_code == 2 and f"cannot serve on 127.0.0.1:{port}: Address already in use" in result.stderr
    assert "choose another --port (0 picks a free one)" in result.stderr and served == []
