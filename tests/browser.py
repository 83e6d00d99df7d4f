"""Headless Chromium for the tests of limmt's pages (the report, `limmt view`): Debian's /usr/bin/chromium driven by
playwright, a test skipped where either is absent."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WEBGL_ARGS = [*CHROMIUM_ARGS, "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
"""Chromium's flags for a page with the player: the others turn the GPU off, SwiftShader then draws WebGL on the
CPU."""


@contextmanager
def launched(args: list[str] = CHROMIUM_ARGS) -> Iterator[Any]:
    """A headless Chromium started with ``args``, closed when the block ends; the test is skipped where Chromium or
    playwright is absent."""
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is absent (Debian's chromium package)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is a dev extra")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=args)
        try:
            yield browser
        finally:
            browser.close()


def watch(page: Any, problems: list[str], *, console: Callable[[Any], bool] = lambda message: message.type == "error",
          error: Callable[[Any], bool] = lambda error: True) -> None:
    """Collect into ``problems`` the page's console messages that ``console`` picks (its errors: a policy violation is
    one) and the script errors that ``error`` picks."""
    page.on("console", lambda message: problems.append(message.text) if console(message) else None)
    page.on("pageerror", lambda raised: problems.append(str(raised)) if error(raised) else None)
