"""The HTML report (``limmt report``): its summary against the corpus, notes for missing inputs, the command for a
store and for a run directory, and the page as a browser shows it."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.synthetic import write_corpus
from limmt.jsonable import jsonable
from limmt.pipeline.executor import make_executor
from limmt.pipeline.lock import LOCK_NAME
from limmt.plugins import get_registry
from limmt.report import cache, clips, figures
from limmt.report.cache import figure_png
from limmt.report.gather import Chosen, Gathered, Skip
from limmt.report.page import build_report
from limmt.report.selections import _less_complex
from limmt.stages.embed.embedder import make_embedder
from limmt.stages.embed.run import embed_corpus
from limmt.stages.score.run import score_corpus
from limmt.stages.score.scorer import Scorer, make_scorer, scorer_roles, stored_scorer
from limmt.stages.select.ars import adaptive_ratio
from limmt.stages.select.sampler import SamplerConfig, candidates_of, make_sampler, select_clips
from limmt.testing import make_clip, make_corpus
from tests.browser import launched, watch

SCREENSHOT = Path("/tmp/limmt-report-screenshot.png")


def run(*args: object) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args])


def scored_store(path: Path, clips: int) -> Corpus:
    """Synthetic clips (seed 0) through Stage I, in this process."""
    corpus = write_corpus(path, clips, seed=0)
    with make_executor("local", workers=1) as executor:
        score_corpus(corpus, make_scorer(get_registry(), None, corpus.robot), executor)
    return Corpus.open(path, writable=True)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> Corpus:
    """40 synthetic clips through all three stages (the quick ``stats`` embedding): selections ``auto`` (WFPS, ARS)
    and ``rand`` (5 random), and ``hand``, a selection no sampler made."""
    corpus = scored_store(tmp_path_factory.mktemp("report") / "full.zarr", 40)
    registry, roles = get_registry(), scorer_roles(get_registry())
    embed_corpus(corpus, make_embedder(registry, {"type": "stats"}, corpus.robot), roles)
    select_clips(corpus, make_sampler(registry, {"type": "wfps", "ratio": "auto", "embedding": "stats"}), "auto",
                 roles)
    select_clips(corpus, make_sampler(registry, {"type": "random", "count": 5, "embedding": "stats"}), "rand", roles)
    corpus.write_selection("hand", [0, 1, 2], Producer(name="hand", version="1"))
    return Corpus.open(corpus.path)


@pytest.fixture(scope="module")
def report(corpus: Corpus, tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("out") / "report.html"
    return build_report(corpus, out, scorer=stored_scorer(get_registry(), corpus), title="Test report"), out


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A store Stage I scored and nothing else."""
    return scored_store(tmp_path_factory.mktemp("scored") / "scored.zarr", 12).path


def test_the_summary_holds_the_corpus_numbers(corpus, report):
    summary, out = report
    assert json.loads(out.with_suffix(".json").read_text()) == summary
    assert summary["title"] == "Test report" and summary["skipped"].keys() <= {"run", "exports", "gallery", "tracking"}
    if "gallery" in summary["skipped"]:  # where no OpenGL backend renders; the picks are summarised all the same
        assert "rendering" in summary["skipped"]["gallery"]
    assert summary["overview"]["clips"] == 40 and summary["overview"]["frames"] == corpus.n_frames
    assert summary["overview"]["sources"] == {"synthetic": {"clips": 40, "hours": pytest.approx(
        (corpus.clip_column("length") / corpus.clip_column("fps")).sum() / 3600)}}
    behaviour = corpus.read_column("labels/behaviour")
    assert summary["overview"]["labels"]["behaviour"] == Counter(behaviour.tolist())

    roles = scorer_roles(get_registry())
    keep, valid = corpus.read_column(roles["keep"]), corpus.read_column(roles["valid"])
    reason = corpus.read_column(roles["reason"]).tolist()
    physics = summary["physics"]
    assert physics["threshold"] == 90
    assert physics["counts"] == {"clips": 40, "kept": int(keep.sum()), "dropped": int((~keep).sum()),
                                 "invalid": int((~valid).sum()), "below_threshold": int((valid & ~keep).sum()),
                                 "failed": 0}
    assert 0 < physics["counts"]["kept"] < 40 and physics["counts"]["invalid"] > 0
    # Every dropped clip is in exactly one reason group, and the group is what its reason names first.
    assert sum(group["clips"] for group in physics["reasons"]) == physics["counts"]["dropped"]
    expected = Counter()
    for text in np.array(reason)[~keep]:
        below = re.match(r"S_phy \S+ < 90: (\w+)", text)
        hard = re.split(r"[\d:]", text)[0].strip()  # a hard constraint names itself before its first number
        expected[("below threshold", below.group(1)) if below else ("invalid", hard)] += 1
    assert {(g["kind"], g["group"]): g["clips"] for g in physics["reasons"]} == expected
    for group in physics["reasons"]:
        assert group["example"]["reason"] in reason
    terms = {term["term"]: term for term in physics["terms"]}
    assert list(terms) == ["floating", "penetration", "velocity", "foot_sliding", "self_collision", "jerk"]
    jerk = corpus.read_column("scores/physics/jerk")
    assert terms["jerk"]["p50"] == pytest.approx(np.percentile(jerk, 50)) and terms["jerk"]["max"] == jerk.max()
    assert terms["jerk"]["unit"] == "100 rad/s³" and terms["floating"]["drops_alone_at"] == pytest.approx(10 / 24.19)
    # Per-term figures and decisive drops are the scorer summary's, not recounted by the report.
    scorer = stored_scorer(get_registry(), corpus)
    rows = scorer.summary({path: corpus.read_column(path) for path in scorer.columns()}, corpus.clip_column("name"))
    assert [{k: v for k, v in term.items() if k not in ("drops_alone_at", "zero_share")} for term in terms.values()] \
        == jsonable(rows["terms"])
    assert sum(term["decisive"] for term in terms.values()) == physics["counts"]["below_threshold"]
    assert terms["velocity"]["limit"] == 0.05 and terms["jerk"]["limit"] is None

    selections = {entry["name"]: entry for entry in summary["selections"]}
    assert selections.keys() == {"auto", "rand"}
    assert summary["other_selections"] == [{"name": "hand", "size": 3, "producer": "hand"}]
    candidates = candidates_of(corpus, SamplerConfig(embedding="stats"), roles)
    ars = adaptive_ratio(candidates.embeddings, standardize=False)
    assert selections["auto"]["ars"]["d_eff"] == ars.d_eff == summary["embeddings"][0]["d_eff"]
    assert summary["embeddings"][0]["explained"][ars.d_eff - 1] >= 0.95
    for name, entry in selections.items():
        chosen = corpus.read_selection(name)
        assert entry["size"] == chosen.size and entry["candidates"] == keep.sum() == candidates.clips.size
        assert entry["stale_inputs"] == [] and entry["outside_candidates"] == 0
        assert entry["by_behaviour"] == {value: {"chosen": int((behaviour[chosen] == value).sum()),
                                                 "candidates": int((behaviour[keep] == value).sum())}
                                         for value in summary["overview"]["labels"]["behaviour"]}
        assert entry["distance"]["min"] > 0  # measured over the clips not chosen
        # The chosen clips' spacing: the distance to the nearest other chosen clip, never to itself.
        embedded = candidates.embeddings[np.searchsorted(candidates.clips, chosen)]
        apart = np.linalg.norm(embedded[:, None] - embedded[None], axis=2) + np.diag(np.full(chosen.size, np.inf))
        assert entry["spacing"]["min"] == pytest.approx(apart.min(axis=1).min()) and entry["spacing"]["min"] > 0
        complexity = corpus.read_column("scores/complexity")
        assert entry["most_complex"]["complexity"] == complexity[chosen].max()
        assert entry["least_complex"]["complexity"] == complexity[chosen].min()
    assert selections["auto"]["size"] == ars.count and selections["rand"]["size"] == 5
    assert (selections["auto"]["alpha"], selections["rand"]["alpha"]) == (0.99, None)
    # WFPS starts at the most complex candidate.
    assert selections["auto"]["most_complex"]["complexity"] == corpus.read_column("scores/complexity")[keep].max()


def test_the_page_is_one_self_contained_file(report):
    summary, out = report
    page = out.read_text()
    # Its one script is inline, beside the table's rows, and fetches nothing.
    assert re.findall(r"<script[^>]*>", page) == ['<script type="application/json" id="clips-data">', "<script>"]
    assert "fetch(" not in page and "XMLHttpRequest" not in page and "import(" not in page
    assert not re.search(r"(src|href)=\"(?!data:image/png;base64,|#)", page)
    images = re.findall(r'<img src="data:image/png;base64,', page)
    # The dropped clips' worst windows, S_phy, terms, embedding, distance, ARS, composition; a contact sheet of each
    # selection's most and least complex clip where the machine renders
    assert len(images) == 7 + (4 if "gallery" not in summary["skipped"] else 0)
    for section in ("overview", "drops", "physics", "selections", "embedding", "distance", "ars", "composition",
                    "gallery", "exports", "clips", "run"):
        assert f'<section id="{section}">' in page
    assert "S_phy" in page and "&lt; 90" in page and "<code>limmt apply</code>" in page


def test_a_weighted_fps_selection_less_complex_than_its_candidates_gets_a_note_saying_why():
    def chosen(name: str, alpha: float | None, median: float) -> Chosen:
        entry = {"alpha": alpha, "complexity": {"chosen": {"p50": median}, "candidates": {"p50": 4.0}}}
        return Chosen(name, "#000000", None, np.arange(3), np.arange(3), entry)

    note = _less_complex([chosen("auto", 0.99, 3.0), chosen("top", 0.5, 5.0), chosen("rand", None, 1.0)])
    assert "less complex in the median than their candidates: auto (α = 0.99)." in note
    assert "only breaks near-ties" in note and "top" not in note and "rand" not in note
    assert _less_complex([chosen("top", 0.5, 5.0), chosen("rand", None, 1.0)]) == ""


def test_missing_inputs_leave_a_note_naming_the_command(scored, tmp_path):
    summary = build_report(Corpus.open(scored), tmp_path / "r.html", scorer=stored_scorer(get_registry(),
                                                                                          Corpus.open(scored)))
    assert summary["skipped"].keys() == {"selections", "embedding", "distance", "ars", "composition", "gallery",
                                         "exports", "tracking", "run"}
    assert f"run `limmt embed {scored}`" in summary["skipped"]["embedding"]
    assert f"run `limmt select {scored}`" in summary["skipped"]["selections"]
    assert summary["physics"]["counts"]["clips"] == 12 and "selections" not in summary
    assert f"<code>limmt embed {scored}</code>" in (tmp_path / "r.html").read_text()

    bare = make_corpus(tmp_path / "bare.zarr", [make_clip(frames=30, seed=i) for i in range(2)])
    # Nothing scored it: the physics scorer with its defaults, whose keep column the store lacks.
    summary = build_report(bare, tmp_path / "bare.html", scorer=make_scorer(get_registry(), None, bare.robot))
    assert {"drops", "physics", "embedding"} <= summary["skipped"].keys()
    assert summary["skipped"]["physics"] == f"No Stage I scores: run `limmt score {bare.path}`."
    assert summary["overview"]["clips"] == 2 and "physics" not in summary


class KeepOnly(Scorer):
    """A scorer that declares only the required ``keep`` role: no ``valid``, ``score`` or ``reason`` column, no terms,
    no threshold, the default summary."""

    name = "keep-only"
    roles: ClassVar[dict[str, str]] = {"keep": "scores/keep-only/keep"}

    def columns(self) -> dict[str, type]:
        return {"scores/keep-only/keep": bool}

    def score(self, clip: Clip) -> dict[str, object]:
        return {"scores/keep-only/keep": clip.length % 3 != 0}


def test_a_scorer_with_only_a_keep_role_leaves_out_what_it_lacks(corpus, tmp_path):
    shutil.copytree(corpus.path, tmp_path / "keep-only.zarr")
    store = Corpus.open(tmp_path / "keep-only.zarr", writable=True)
    scorer = KeepOnly(robot=store.robot)
    with make_executor("local", workers=1) as executor:
        score_corpus(store, scorer, executor)
    store = Corpus.open(store.path)
    keep = store.read_column("scores/keep-only/keep")
    assert 0 < keep.sum() < keep.size

    summary = build_report(store, tmp_path / "r.html", scorer=scorer)
    page = (tmp_path / "r.html").read_text()
    # Counts from the scorer's own summary; no reasons, no histogram, no terms.
    assert summary["physics"] == {"scorer": "keep-only", "threshold": None,
                                  "counts": {"clips": 40, "kept": int(keep.sum()), "dropped": int((~keep).sum())}}
    assert summary["skipped"].keys() <= {"physics", "gallery", "exports", "tracking", "run"}
    assert "physics" in summary["skipped"]
    assert "declares no score column" in summary["skipped"]["physics"]
    assert "declares no reason column" in page and "S_phy" not in page
    # The candidates are rebuilt through its roles: its kept clips; the scores it lacks are left out.
    selections = {entry["name"]: entry for entry in summary["selections"]}
    assert selections.keys() == {"auto", "rand"}
    for name, entry in selections.items():
        chosen = store.read_selection(name)
        assert entry["candidates"] == keep.sum() and entry["outside_candidates"] == int((~keep[chosen]).sum())
        assert "s_phy" not in entry and entry["most_complex"].keys() == {"clip", "complexity"}
    assert summary["embeddings"][0]["n"] == keep.sum()
    images = re.findall(r'<img src="data:image/png;base64,', page)
    assert len(images) == 4 + (4 if "gallery" not in summary["skipped"] else 0)  # embedding, distance, ARS, composition


def fake_sheet(clip: Clip, robot: str, sheet: dict, distance: float) -> bytes:
    """Stands in for a rendered contact sheet (no OpenGL needed), recording which clip it drew."""
    sheets_drawn.append(clip.name)
    return b"sheet of " + clip.name.encode()


sheets_drawn: list[str] = []


def test_a_rebuilt_report_draws_only_the_figures_whose_inputs_changed(corpus, tmp_path, monkeypatch):
    shutil.copytree(corpus.path, tmp_path / "store.zarr")
    store = Corpus.open(tmp_path / "store.zarr", writable=True)
    scorer, out = stored_scorer(get_registry(), store), tmp_path / "report.html"
    drawn = []
    monkeypatch.setattr(cache, "figure_png", lambda figure: drawn.append(figure) or figure_png(figure))
    monkeypatch.setattr(figures, "contact_sheet", fake_sheet)

    def build() -> tuple[dict[str, str], set[str], dict[str, int]]:
        """(each image of the page by its alt text, the clips of its contact sheets, the cached files' mtimes)."""
        drawn.clear()
        sheets_drawn.clear()
        summary = build_report(Corpus.open(store.path), out, scorer=scorer, cache_figures=True)
        images = {alt: src for src, alt in re.findall(r'<img src="([^"]+)" alt="([^"]+)"', out.read_text())}
        files = {path.name: path.stat().st_mtime_ns for path in out.with_suffix(".figures").iterdir()}
        # The folder holds this page's pictures, each once.
        assert {base64.b64decode(src.split(",", 1)[1]) for src in images.values()} == {
            path.read_bytes() for path in out.with_suffix(".figures").iterdir()}
        picks = {entry[role]["clip"] for entry in summary["selections"] for role in ("most_complex", "least_complex")}
        return images, picks, files

    images, picks, files = build()
    assert len(drawn) == 7 and sorted(sheets_drawn) == sorted(picks)
    assert build() == (images, picks, files) and drawn == sheets_drawn == []  # nothing changed: nothing drawn

    select_clips(store, make_sampler(get_registry(), {"type": "random", "count": 8, "embedding": "stats"}), "rand",
                 scorer_roles(get_registry()))
    changed, new_picks, new_files = build()
    redrawn = {alt for alt in images if changed[alt] != images[alt]}
    # The figures that show "rand": the embedding, the distances and the composition, and its contact sheets.
    assert {alt for alt in redrawn if not alt.endswith("complex clip")} == {
        "embeddings/stats over the kept train clips in 2-D", "composition",
        "complexity against distance: coverage and spacing of each selection"}
    assert len(drawn) == 3 and sorted(sheets_drawn) == sorted(new_picks - picks)
    assert all(new_files[name] == files[name] for name in new_files.keys() & files.keys())  # the rest not rewritten


def test_the_command_on_a_store_writes_beside_it(scored):
    result = run("report", scored, "--json")
    assert result.exit_code == 0, result.output
    out = scored.with_name("scored.zarr.report.html")
    assert out.is_file() and str(out) in result.stderr
    assert json.loads(result.stdout) == json.loads(out.with_suffix(".json").read_text())


def test_the_command_on_a_run_directory_lists_its_stages(scored, tmp_path):
    folder = tmp_path / "runs" / "demo"
    folder.mkdir(parents=True)
    # As limmt.pipeline.apply writes it, the store relative to the run directory here (apply records it relative to
    # where it ran).
    lock = {"limmt_version": "0.1.0", "spec": {"path": "specs/demo.yaml", "sha256": "5f2a"},
            "store": os.path.relpath(scored, folder), "view_of": None, "sweep": None, "plugins": [],
            "stages": {"score": {"stage": "score", "key": "k1", "config_hash": "ab12cd", "inputs": {"ingest": "k0"},
                                 "status": "done", "action": "ran", "outputs": {"columns": {"scores/x": "h"}},
                                 "seconds": 1.25, "finished": "2026-01-02T03:04:05+0000"},
                       "select.main": {"stage": "select", "key": "k2", "config_hash": "ef34", "status": "failed",
                                       "error": "LimmtError: no embeddings"},
                       "export.0": {"stage": "export", "status": "done",
                                    "outputs": {"file": "exports/main-gmr_pkl/export.json", "clips": 2}},
                       "export.1": {"stage": "export", "status": "done",
                                    "outputs": {"file": "exports/gone-csv/export.json", "clips": 1}}},
            "run_dir": str(folder)}
    (folder / LOCK_NAME).write_text(json.dumps(lock))
    (folder / "exports" / "main-gmr_pkl").mkdir(parents=True)
    (folder / "exports" / "main-gmr_pkl" / "export.json").write_text(json.dumps(
        {"format": "gmr_pkl", "selection": "main", "fps": None, "clips": [{"name": "a"}, {"name": "b"}]}))
    result = run("report", folder)
    assert result.exit_code == 0, result.output
    page = (folder / "report.html").read_text()
    for shown in ("ab12cd", "1.2 s", "finished=2026-01-02T03:04:05+0000", "select.main",
                  "error=LimmtError: no embeddings", "specs/demo.yaml (sha256 5f2a)",
                  "<td>exports/main-gmr_pkl/</td><td>gmr_pkl</td><td>main</td>", "<td>exports/gone-csv/</td>"):
        assert shown in page
    assert (folder / "report.figures").is_dir()
    assert "scores/x" not in page  # outputs stay in the summary
    summary = json.loads((folder / "report.json").read_text())
    assert summary["run"]["stages"][0] == {"step": "score", **lock["stages"]["score"]}
    assert "run" not in summary["skipped"] and summary["store"] == str(folder / lock["store"])
    assert summary["exports"] == [
        {"step": "export.0", "status": "done", "folder": "exports/main-gmr_pkl", "format": "gmr_pkl",
         "selection": "main", "clips": 2, "fps": None},
        {"step": "export.1", "status": "missing", "folder": "exports/gone-csv"}]

    result = run("report", folder, "--out", tmp_path / "elsewhere" / "r.html")
    assert result.exit_code == 0 and (tmp_path / "elsewhere" / "r.json").is_file()


def test_the_command_says_what_it_cannot_read(tmp_path):
    result = run("report", tmp_path / "missing")
    assert result.exit_code == 2 and "no such run directory or corpus store" in result.stderr
    result = run("report", tmp_path)
    assert result.exit_code == 2 and "neither a run directory of `limmt apply`" in result.stderr
    (tmp_path / LOCK_NAME).write_text("{not json")
    result = run("report", tmp_path)
    assert result.exit_code == 2 and "not a limmt run record" in result.stderr


def test_selections_among_valid_or_all_clips_less_a_list_are_rebuilt_as_made(corpus, tmp_path):
    shutil.copytree(corpus.path, tmp_path / "pools.zarr")
    store = Corpus.open(tmp_path / "pools.zarr", writable=True)
    registry, roles = get_registry(), scorer_roles(get_registry())
    listed = tmp_path / "out.txt"
    listed.write_text("\n".join(store.clip_column("name")[:2].tolist()))
    raw = {"type": "random", "count": 5, "embedding": "stats", "candidates": "all", "exclude": {"names_file": listed}}
    select_clips(store, make_sampler(registry, raw), "raw", roles)
    select_clips(store, make_sampler(registry, {"type": "all", "embedding": "stats", "candidates": "valid"}), "valid",
                 roles)
    scorer = stored_scorer(registry, store)

    def entries() -> dict[str, dict]:
        return {item.name: {**item.entry, "among": item.view.among} for item in Gathered(store, scorer, None).chosen}

    found = entries()
    valid = store.read_column("scores/physics/valid")
    assert {key: found["raw"][key] for key in ("pool", "split", "candidates", "among", "stale_inputs")} == {
        "pool": "all", "split": "train", "candidates": 38, "among": "all train clips not in out.txt",
        "stale_inputs": []}
    assert (found["valid"]["pool"], found["valid"]["candidates"]) == ("valid", valid.sum())
    listed.write_text("nothing\n")  # the list edited since: the selection is flagged
    assert entries()["raw"]["stale_inputs"] == [str(listed)]
    listed.unlink()
    with pytest.raises(Skip, match=f"exclusion file not found: {listed}"):
        entries()


@contextmanager
def browsing(out: Path) -> Iterator[tuple[object, list[str]]]:
    """The page ``out`` open in headless Chromium, from file:// (skipped where Chromium or playwright is absent),
    with the errors its console and scripts report so far."""
    problems: list[str] = []
    with launched() as browser:
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        watch(page, problems)
        page.goto(out.resolve().as_uri())
        yield page, problems


def test_a_browser_shows_the_page_without_errors(report, tmp_path):
    _, out = report
    with browsing(out) as (page, problems):
        widths = page.evaluate("Array.from(document.images, image => image.complete ? image.naturalWidth : 0)")
        page.screenshot(path=tmp_path / "report.png", full_page=True)
    assert problems == []
    assert len(widths) >= 6 and all(width > 0 for width in widths)
    shutil.copyfile(tmp_path / "report.png", SCREENSHOT)


def clip_table(page: str) -> dict[str, list]:
    """The per-clip table as the page holds it: each column's values by its key, rows in the page's order."""
    found = re.search(r'<script type="application/json" id="clips-data">(.*?)</script>', page, re.DOTALL)
    assert found and "<" not in found.group(1)  # no text in it can close the script element
    data = json.loads(found.group(1))
    return {column["key"]: [row[i] for row in data["rows"]] for i, column in enumerate(data["columns"])}


def test_the_clip_table_holds_every_clip_its_scores_and_selections(corpus, report):
    summary, out = report
    page = out.read_text()
    table = clip_table(page)
    terms = ["floating", "penetration", "velocity", "foot_sliding", "self_collision", "jerk"]
    assert list(table) == ["name", "source", "split", "length_s", "behaviour", "artifact", "outcome", "s_phy", "keep",
                           "reason", *terms, "complexity", "selections"]
    assert summary["clips"] == {"clips": 40, "rows": 40, "columns": list(table)}
    for header in ("S_phy", "length (s)", "jerk (100 rad/s³)", "reason", "selections"):
        assert f">{header}</th>" in page
    assert table["name"] == corpus.clip_column("name").tolist()
    np.testing.assert_allclose(table["length_s"], corpus.clip_column("length") / corpus.clip_column("fps"),
                               rtol=1e-5)
    assert table["behaviour"] == corpus.read_column("labels/behaviour").tolist()
    roles = scorer_roles(get_registry())
    keep = corpus.read_column(roles["keep"])
    assert table["keep"] == keep.tolist() and table["reason"] == corpus.read_column(roles["reason"]).tolist()
    assert [outcome == "kept" for outcome in table["outcome"]] == keep.tolist()
    np.testing.assert_allclose(table["s_phy"], corpus.read_column(roles["score"]), rtol=1e-5)
    for term in terms:
        np.testing.assert_allclose(table[term], corpus.read_column(f"scores/physics/{term}"), rtol=1e-5, atol=1e-12)
    for name in ("auto", "rand", "hand"):
        chosen = corpus.read_selection(name)
        assert np.flatnonzero([name in cell for cell in table["selections"]]).tolist() == chosen.tolist()


def test_a_large_store_s_table_holds_a_stable_sample_and_says_so(corpus, monkeypatch):
    monkeypatch.setattr(clips, "TABLE_ROWS", 10)
    gathered = Gathered(corpus, stored_scorer(get_registry(), corpus), None)
    summary: dict = {}
    body = clips.clip_table(gathered, summary)
    names = clip_table(body)["name"]
    assert summary["clips"]["rows"] == len(names) == 10 and "a stable sample of 10 of them" in body
    assert names == [name for name in corpus.clip_column("name").tolist() if name in names]  # in store order
    assert clip_table(clips.clip_table(gathered, {}))["name"] == names


def test_the_report_s_table_filtered_and_sorted_in_headless_chromium(corpus, report):
    _, out = report
    roles = scorer_roles(get_registry())
    names = corpus.clip_column("name")
    score, keep = corpus.read_column(roles["score"]), corpus.read_column(roles["keep"])
    expected = np.flatnonzero(~keep & (score < 95))
    assert 0 < expected.size < 40
    rows = "#clips-table tbody tr"
    with browsing(out) as (page, problems):
        everything = page.locator(rows).count(), page.text_content("#clips-status")
        page.fill("#clips-filter", "keep == false and S_phy < 95")
        shown = page.locator(f"{rows} td:first-child").all_text_contents()
        status = page.text_content("#clips-status")
        header = page.locator('#clips-table th[title="filter as s_phy"]')
        header.click()
        header.click()  # again: descending
        highest = page.locator(f"{rows} td:first-child").first.text_content(), header.get_attribute("aria-sort")
        page.fill("#clips-filter", "selections == rand")
        in_rand = sorted(page.locator(f"{rows} td:first-child").all_text_contents())
        page.fill("#clips-filter", "s_phy < ninety")
        refused = page.locator(rows).count(), page.text_content("#clips-problem")
    assert problems == []
    assert everything == (40, "1–40 of 40 matching (40 in the table)")
    assert sorted(shown) == sorted(names[expected].tolist())
    assert status == f"1–{expected.size} of {expected.size} matching (40 in the table)"
    assert highest == (names[expected[np.argmax(score[expected])]], "descending")
    assert in_rand == sorted(names[corpus.read_selection("rand")].tolist())
    assert refused == (0, 's_phy < needs a number, not "ninety"')
