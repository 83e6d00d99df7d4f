"""Issue 20's "Done when", in a browser: `limmt view` on a synthetic scored store, filtered to the dropped clips, one
opened and scrubbed to its worst frame, shows the G1 drawn, the clip's name and reason and no page error; and a run
directory's page links its report, which opens and works under its own policy.

``LIMMT_WRITE_SCREENSHOT=1`` also saves the scrubbed page as ``docs/limmt-view.png``, the screenshot in README; it is
not rewritten otherwise, as it is a tracked file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.testing import invoke
from limmt.view.api import ViewData
from tests.browser import WEBGL_ARGS, launched, watch
from tests.view.conftest import serving
from tests.view.test_scene import READ_CANVAS

SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "limmt-view.png"
SLOW_MS = 30_000


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """40 synthetic clips scored by Stage I (12 of them dropped, for being too short, on S_phy or on joint speed)."""
    store = tmp_path_factory.mktemp("done-when") / "synth.zarr"
    for args in (["corpus", "synth", "--clips", "40", "--seed", "0", "--out", store], ["score", store]):
        result = invoke(args)
        assert result.exit_code == 0, result.output
    return store


@pytest.fixture
def browser():
    with launched(WEBGL_ARGS) as started:
        yield started


def test_a_dropped_clip_scrubbed_to_its_worst_frame_shows_the_robot_name_and_reason(synthetic, browser):
    from playwright.sync_api import expect

    corpus = Corpus.open(synthetic)
    keep = corpus.read_column("scores/physics/keep")
    start_s = corpus.read_column("scores/physics/worst_window_start_s")
    dropped = np.flatnonzero(~keep)
    # The dropped clip whose worst window starts latest: scrubbing there is a real move, not the first frame.
    chosen = int(dropped[np.argmax(start_s[dropped])])
    name = str(corpus.clip_column("name")[chosen])
    reason = str(corpus.read_column("scores/physics/reason")[chosen])
    frames, fps = int(corpus.clip_column("length")[chosen]), float(corpus.clip_column("fps")[chosen])
    worst = round(start_s[chosen] * fps)
    assert 0 < worst < frames - 1 and reason
    label = f"frame {worst} / {frames - 1} \u00b7 {worst / fps:.2f} s"

    problems: list[str] = []
    with serving(ViewData.open(synthetic)) as server:
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        watch(page, problems)
        page.goto(server.url)
        rows = page.locator("#clips tbody tr")
        expect(rows).to_have_count(40)
        expect(page.locator("#report-link")).to_be_hidden()  # a store, not a run directory: no report to link
        page.fill("#where", "keep == false")
        page.click("#filter button[type=submit]")
        expect(rows).to_have_count(len(dropped))
        expect(page.locator("#range")).to_have_text(f"clips 1\u2013{len(dropped)} of {len(dropped)} matching "
                                                    f"(40 in all)")
        page.locator(f'#clips tbody tr[data-index="{chosen}"]').click()
        expect(page.locator("#clip-name")).to_have_text(name)
        expect(page.locator("#clip-reason")).to_have_text(f"Dropped: {reason}")
        # The first clip's answers are the slow ones (the robot's meshes built, the clip replayed for its traces),
        # more so on a busy machine.
        expect(page.locator("#player-play")).to_have_text("Pause", timeout=SLOW_MS)  # the poses came: it plays
        expect(page.locator("#traces-status")).to_contain_text("worst window", timeout=SLOW_MS)
        page.locator("#player-scrub").fill(str(worst))  # the slider, as a hand drags it: it holds the frame
        expect(page.locator("#player-frame")).to_have_text(label)
        expect(page.locator("#player-play")).to_have_text("Play")
        # The traces' cursor follows the player's frame (limmt:frame), here one the slider chose.
        expect(page.locator("#traces-status")).to_contain_text(f"Frame {worst} ({worst / fps:.2f} s)")
        shot = page.evaluate(READ_CANVAS)
        expect(page.locator("#player-frame")).to_have_text(label)  # still there after the read
        if os.environ.get("LIMMT_WRITE_SCREENSHOT") == "1":
            SCREENSHOT.parent.mkdir(exist_ok=True)
            page.screenshot(path=SCREENSHOT)
    assert shot["robot"] > 1000 and shot["shades"] > 20  # the G1 drawn and shaded, not a blank canvas
    assert problems == []


def test_a_run_directory_links_its_report_which_works_under_its_policy(synthetic, browser, tmp_path):
    from playwright.sync_api import expect

    run = tmp_path / "run"
    run.mkdir()
    (run / "limmt.lock").write_text(json.dumps({"store": str(synthetic)}))
    result = invoke(["report", run])
    assert result.exit_code == 0 and (run / "report.html").is_file(), result.output
    problems: list[str] = []
    with serving(ViewData.open(run)) as server:
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        watch(page, problems)
        page.context.on("page", lambda opened: watch(opened, problems))  # the report's tab, from its first moment
        page.goto(server.url)
        link = page.locator("#report-link")
        expect(link).to_have_text("Report")
        with page.expect_popup() as opened:
            link.click()
        report = opened.value
        report.wait_for_load_state()
        assert report.url == server.url + "report"
        # The report's own inline script fills its clip table: the sandbox lets it run.
        expect(report.locator("#clips-status")).to_contain_text("of 40 matching", timeout=SLOW_MS)
        expect(report.locator("#clips-table tbody tr").first).to_be_visible()
        assert report.evaluate("document.images.length") > 0
        # Its embedded figures are drawn (data URLs the policy allows), not broken images.
        assert report.evaluate("[...document.images].every((image) => image.naturalWidth > 0)")
    assert problems == []
