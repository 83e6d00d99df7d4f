"""What the tests of ``limmt view`` share: a small scored store with a selection, and a server on it."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.testing import make_clip, make_corpus
from limmt.view.api import ViewData
from limmt.view.server import ViewServer

KEEP = [True, False, True, False, True, True]
REASONS = ["", "floor penetration 4.1 cm at 0.5-1.5 s", "", "foot sliding 0.3 m/s at 0.0-1.0 s", "", ""]
S_PHY = [99.0, 52.5, 97.0, float("nan"), 96.0, 98.5]


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Six 40-frame clips with Stage I's keep, reason and S_phy columns (clip 3's score unknown) and the selection
    ``hand`` of clips 0 and 2."""
    path = tmp_path_factory.mktemp("view") / "six.zarr"
    make_corpus(path, [make_clip(frames=40, seed=i) for i in range(6)])
    corpus = Corpus.open(path, writable=True)
    corpus.write_columns({"scores/physics/keep": np.array(KEEP), "scores/physics/reason": np.array(REASONS),
                          "scores/physics/s_phy": np.array(S_PHY)}, Producer(name="physics", version="1"))
    corpus.write_selection("hand", [0, 2], Producer(name="hand", version="1"))
    return path


@contextmanager
def serving(data: ViewData, host: str = "127.0.0.1", port: int = 0) -> Iterator[ViewServer]:
    """A server on ``data`` at ``port`` (0: a free one), serving from a thread until the block ends, then shut
    down."""
    server = ViewServer(data, host, port)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="module")
def server(store: Path) -> Iterator[ViewServer]:
    with serving(ViewData.open(store)) as running:
        yield running
