"""Every table a command prints keeps its numbers and names whole: piped or in a CI log (no terminal, 80 columns) a
table is as wide as its cells, on a narrow terminal a cell folds; never a cell cut with "…"."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from rich.console import Console
from rich.table import Table

from limmt.cli import common
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.testing import invoke, make_clip, make_corpus

REASON = "S_phy 74.5 < 90: floating 1 (-24.2), self_collision 6.46 (-1.1), jerk 0.866 (-0.2)"


@pytest.fixture(autouse=True)
def ci_log(monkeypatch: pytest.MonkeyPatch) -> None:
    """stdout as in a CI log: no terminal, COLUMNS=80, the data console made as `limmt` makes it."""
    monkeypatch.setenv("COLUMNS", "80")
    monkeypatch.setattr(common, "out", Console(soft_wrap=True))


def whole(result, *texts: str) -> None:  # noqa: ANN001 - Click's result
    assert result.exit_code == 0, result.output
    assert "…" not in result.stdout
    for text in texts:
        assert text in result.stdout, text


def test_corpus_ls_and_info_show_whole_ids_paths_and_reasons_under_short_headers(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=30, seed=i) for i in range(4)])
    corpus.write_columns({"scores/physics/s_phy": np.array([95.25, 80.5, 74.47, 99.0]),
                          "scores/physics/keep": np.array([True, False, False, True]),
                          "scores/physics/reason": np.array(["", REASON, REASON, ""]),
                          "scores/other-scorer/keep": np.ones(4, dtype=bool)}, Producer(name="physics", version="1"))
    corpus.write_selection("chosen", [1, 2], Producer(name="test", version="1"))
    listed = invoke(["corpus", "ls", corpus.path])
    whole(listed, *Corpus.open(corpus.path).clip_column("clip_id").tolist(), REASON, "74.47")
    header = listed.stdout.splitlines()[1]
    # The term's own name; keep is two columns' last part, so those two keep the part before it.
    assert [cell.strip() for cell in header.split("┃")[1:-1]] == [
        "clip_id", "name", "source", "fps", "length", "other-scorer/keep", "physics/keep", "reason", "s_phy", "chosen"]
    assert "scores/" not in listed.stdout
    whole(invoke(["corpus", "info", corpus.path]), "scores/other-scorer/keep (4,) bool", "chosen (2 clips)")


@pytest.fixture
def config(tmp_path):
    """Stage I keeping these smooth, partly floating clips, and the quick stats embedder."""
    spec = tmp_path / "spec.yaml"
    spec.write_text("score: {type: physics, threshold: 50}\nembed: {type: stats}\n")
    return spec


def scored_store(path, config):
    store = make_corpus(path, [make_clip(frames=40, seed=i) for i in range(6)]).path
    return store, invoke(["score", store, "--workers", 1, "--config", config])


def test_score_tables_show_whole_terms_units_and_weights(tmp_path, config):
    store, terms = scored_store(tmp_path / "s.zarr", config)
    whole(terms, "penetration", "self_collision", "100 rad/s³", "fraction", "below_threshold")
    weight = Corpus.open(store).columns()[0].producer["config"]["terms"]["penetration"]["weight"]
    assert f" {weight:.3g} " in terms.stdout  # 217: once cut to "0.00…"


def test_embed_select_and_analyze_tables_show_whole_figures(tmp_path, config):
    scored, _ = scored_store(tmp_path / "s.zarr", config)
    whole(invoke(["embed", scored, "--config", config]), "components for 95 percent")
    whole(invoke(["select", scored, "--sampler", "random", "--count", 2]), "complexity (candidates)", "share chosen")
    whole(invoke(["analyze", "ars", scored]), "dimension")
    whole(invoke(["analyze", "calibrate", scored, "--clusters", 2, "--no-selections"]), "self_collision", "boundary")


def test_plugins_and_robot_info_show_whole_names_and_descriptions():
    rows = json.loads(invoke(["plugins", "--json"]).stdout)
    longest = max(rows, key=lambda row: len(row["description"]))
    whole(invoke(["plugins"]), longest["description"], longest["name"])
    whole(invoke(["robot", "info", "g1"]), "left_shoulder_roll_joint", "velocity (rad/s)", "effort (N·m)")


def test_a_dry_runs_plan_of_one_run_has_no_empty_run_column(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.yaml").write_text("corpus:\n  source: {type: synthetic, clips: 4, seed: 1}\n"
                                        "score: {type: physics}\n")
    plan = invoke(["apply", "tiny.yaml", "--dry-run"])
    whole(plan, "ingest", "would run")
    header = next(line for line in plan.stdout.splitlines() if "step" in line)
    assert [cell.strip() for cell in header.split("┃")[1:-1]] == ["step", "action", "reason"]


def test_on_a_narrow_terminal_a_wide_table_folds_its_cells_instead_of_cutting_them(monkeypatch):
    screen = io.StringIO()
    monkeypatch.setattr(common, "out", Console(file=screen, force_terminal=True, width=80, color_system=None))
    table = Table("clip_id", "reason", title="worst clips")
    table.add_column("s_phy", no_wrap=True)  # no_wrap would have it cut
    table.add_row("94ce7fa0221357e8", REASON * 2, "74.46903597752126")
    common.print_table(table)
    lines = screen.getvalue().splitlines()
    assert "…" not in screen.getvalue() and max(map(len, lines)) <= 80
    cells = "".join(line.split("│")[2].strip() for line in lines if line.startswith("│"))
    assert cells.replace(" ", "") == (REASON * 2).replace(" ", "")  # the reason, folded over lines, whole
    assert "".join(line.split("│")[3].strip() for line in lines if line.startswith("│")) == "74.46903597752126"
