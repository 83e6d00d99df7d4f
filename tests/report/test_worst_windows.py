"""The "Kept and dropped" section's worst windows: where in each dropped clip its worst window lies, read through the
scorer's ``worst_window_score`` and ``worst_window_start`` roles and its summary's ``window_s``, and left out for a
scorer without them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.pipeline.executor import make_executor
from limmt.report.page import build_report
from limmt.report.sections import WINDOWS_SHOWN
from limmt.stages.score.physics import COLUMN_PREFIX, PhysicsScorer
from limmt.stages.score.run import score_corpus
from limmt.stages.score.scorer import Scorer
from limmt.testing import make_clip, make_corpus
from tests.poses import standing

FIGURE = 'alt="where in each dropped clip its worst window lies"'
FLOATING_WEIGHT = 24.19
"""The paper's weight of the floating term: a window that hovers throughout scores 100 minus it."""


def scored(path: Path, clips: list[Clip], scorer: Scorer) -> Corpus:
    corpus = make_corpus(path, clips)
    with make_executor("local", workers=1) as executor:
        score_corpus(corpus, scorer, executor)
    return Corpus.open(path)


@pytest.fixture(scope="module")
def hovering(tmp_path_factory: pytest.TempPathFactory) -> Corpus:
    """Physics-scored: a 9 s stand that hovers from 4 s to 8 s (dropped: S_phy 89.2; its worst window, 4-8 s, all
    hovering), a 0.4 s stand (too short: dropped, one window that is the clip) and a 5 s stand (kept)."""
    hover = standing(270)
    hover[120:240, 2] += 0.3
    clips = [Clip(name="still", fps=30.0, qpos=standing(150), source="test"),
             Clip(name="hover", fps=30.0, qpos=hover, source="test"),
             Clip(name="short", fps=30.0, qpos=standing(12), source="test")]
    return scored(tmp_path_factory.mktemp("windows") / "hover.zarr", clips, PhysicsScorer())


def test_a_dropped_clip_shows_where_its_worst_window_lies(hovering, tmp_path):
    summary = build_report(hovering, tmp_path / "r.html", scorer=PhysicsScorer())
    s_phy = hovering.read_column(COLUMN_PREFIX + "s_phy")
    assert summary["physics"]["dropped_windows"] == [
        {"clip": "hover", "duration_s": 9.0, "score": pytest.approx(s_phy[1]), "window_start_s": 4.0,
         "window_end_s": 8.0, "window_score": pytest.approx(100 - FLOATING_WEIGHT, abs=0.01)},
        # Shorter than a window: the window is the clip.
        {"clip": "short", "duration_s": pytest.approx(0.4), "score": pytest.approx(s_phy[2]), "window_start_s": 0.0,
         "window_end_s": pytest.approx(0.4), "window_score": pytest.approx(s_phy[2])}]
    page = (tmp_path / "r.html").read_text()
    assert page.count(FIGURE) == 1
    assert "2 of the 2 dropped clips, lowest S_phy first." in page
    drops = page[page.index('<section id="drops">'):page.index('<section id="physics">')]
    assert FIGURE in drops and "4.0–8.0" in drops and "0.0–0.4" in drops


class NoWindowRoles(PhysicsScorer):
    """The physics scorer without the worst-window roles (its columns are still written)."""

    name = "physics-no-window-roles"
    roles: ClassVar[dict[str, str]] = {role: path for role, path in PhysicsScorer.roles.items()
                                       if not role.startswith("worst_window")}


class NoWindowLength(PhysicsScorer):
    """The physics scorer whose summary does not say how long its windows are."""

    name = "physics-no-window-length"

    def summary(self, values: dict[str, np.ndarray], names: np.ndarray, worst: int = 10) -> dict[str, Any]:
        return {key: value for key, value in super().summary(values, names, worst).items() if key != "window_s"}


@pytest.mark.parametrize("scorer", [NoWindowRoles, NoWindowLength])
def test_without_the_roles_or_the_window_length_the_section_has_no_figure(hovering, tmp_path, scorer):
    summary = build_report(hovering, tmp_path / "r.html", scorer=scorer())
    assert "drops" not in summary["skipped"] and "dropped_windows" not in summary["physics"]
    assert summary["physics"]["counts"]["dropped"] == 2 and summary["physics"]["reasons"]  # the rest is there
    page = (tmp_path / "r.html").read_text()
    assert FIGURE not in page and "worst-window" not in page


class Windowed(Scorer):
    """A plugin scorer with the worst-window roles: drops every clip, scores it by its length in frames, places its
    worst 2 s window at 0.5 s, and raises on the clip named ``broken``."""

    name = "windowed"
    roles: ClassVar[dict[str, str]] = {"keep": "scores/windowed/keep", "score": "scores/windowed/score",
                                       "worst_window_score": "scores/windowed/window_score",
                                       "worst_window_start": "scores/windowed/window_start"}

    def columns(self) -> dict[str, type]:
        return {path: bool if role == "keep" else float for role, path in self.roles.items()}

    def score(self, clip: Clip) -> dict[str, Any]:
        if clip.name == "broken":
            raise ValueError("cannot score this clip")
        return {"scores/windowed/keep": False, "scores/windowed/score": float(clip.length),
                "scores/windowed/window_score": clip.length / 2, "scores/windowed/window_start": 0.5}

    def summary(self, values: dict[str, np.ndarray], names: np.ndarray) -> dict[str, Any]:
        return {**super().summary(values, names), "window_s": 2.0}


def test_a_plugin_scorers_windows_are_drawn_for_its_lowest_scoring_dropped_clips(tmp_path):
    # Lengths 100 down to 61 frames at 30 fps: the score falls with the clip index; clip 7 fails.
    clips = [make_clip(frames=100 - i, seed=i, name="broken" if i == 7 else f"clip_{i:02d}") for i in range(40)]
    corpus = scored(tmp_path / "plugin.zarr", clips, Windowed())
    summary = build_report(corpus, tmp_path / "r.html", scorer=Windowed())
    rows = summary["physics"]["dropped_windows"]
    assert [row["clip"] for row in rows] == [f"clip_{i:02d}" for i in range(39, -1, -1) if i != 7]  # lowest first
    assert rows[0] == {"clip": "clip_39", "duration_s": pytest.approx(61 / 30), "score": 61.0,
                       "window_start_s": 0.5, "window_end_s": pytest.approx(61 / 30), "window_score": 30.5}
    assert rows[-1]["window_end_s"] == 2.5  # a clip longer than start + window: the window ends inside it
    page = (tmp_path / "r.html").read_text()
    assert page.count(FIGURE) == 1
    assert f"{WINDOWS_SHOWN} of the 40 dropped clips, lowest Score first; 1 whose scoring failed have no window" \
        in page
    after = page[page.index(FIGURE):]
    table = after[after.index("<table>"):after.index("</table>")]
    assert len(re.findall("<tr>", table)) == 1 + WINDOWS_SHOWN  # the header and the clips drawn
    assert "clip_39" in table and f"clip_{39 - WINDOWS_SHOWN:02d}" not in table
