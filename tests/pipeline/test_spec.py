"""Tests of limmt.pipeline.spec: loading, validation against a registry, and located error messages."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from pydantic import BaseModel

import limmt
from limmt.errors import LimmtError, SpecError
from limmt.pipeline.spec import load_spec, load_stage, parse_spec, spec_json_schema
from limmt.plugins.manager import build_plugin_manager, set_plugin_manager
from limmt.plugins.registry import Registry


class FakeScorer:
    name = "fake"

    class Config(BaseModel, extra="forbid"):
        threshold: float = 90


class PlainScorer:
    """A scorer without options."""

    name = "plain"


class FakeSampler:
    name = "toy-sampler"

    class Config(BaseModel, extra="forbid"):
        alpha: float = 0.99


class FakePlugin:
    @limmt.hookimpl
    def register_scorers(register):
        register(FakeScorer)
        register(PlainScorer)

    @limmt.hookimpl
    def register_samplers(register):
        register(FakeSampler)


@pytest.fixture
def registry() -> Registry:
    pm = build_plugin_manager(load_entrypoints=False)
    pm.register(FakePlugin, name="fake-plugin")
    return pm.registry


def problems(text: str, registry: Registry, tmp_path: Path) -> list[tuple[int, int, str]]:
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(text))
    with pytest.raises(SpecError) as info:
        load_spec(path, registry)
    assert info.value.path == path
    return info.value.problems


VALID = """\
corpus:
  store: runs/demo.zarr
  source:
    type: files
    paths: [data/*.csv]
    format: unitree_csv
    source: lafan1
executor: {type: local, workers: 4}
score: {type: fake, threshold: 85}
select:
  main: {type: toy-sampler, alpha: 0.5}
export:
  - {type: unitree_csv, out: out/main, selection: main}
"""


def test_valid_spec_loads(registry: Registry, tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text(VALID)
    spec = load_spec(path, registry)
    assert spec.corpus.store == Path("runs/demo.zarr")
    assert spec.corpus.source.paths == ["data/*.csv"]
    assert (spec.corpus.source.format, spec.corpus.source.source, spec.corpus.source.split) == (
        "unitree_csv", "lafan1", "train")
    assert spec.executor.workers == 4
    assert isinstance(spec.score, FakeScorer.Config)
    assert spec.score.threshold == 85.0
    assert isinstance(spec.select["main"], FakeSampler.Config)
    assert spec.select["main"].alpha == 0.5
    assert spec.export[0].selection == "main"
    assert spec.embed is None and spec.track is None


def test_defaults_and_component_without_config(registry: Registry) -> None:
    spec = parse_spec("corpus: {store: s}\nscore: {type: fake}\n", registry=registry)
    assert spec.score.threshold == 90
    assert parse_spec("corpus: {store: s}\nscore: {type: plain}\n", registry=registry).score.type == "plain"
    with pytest.raises(SpecError) as info:
        parse_spec("corpus: {store: s}\nscore: {type: plain, threshold: 1}\n", registry=registry)
    assert info.value.problems == [(2, 22, "unknown key 'threshold'; valid keys: type")]


def test_all_problems_reported_at_once_in_file_order(registry: Registry, tmp_path: Path) -> None:
    found = problems("""\
        corpus:
          source: {type: files, paths: []}
        score:
          type: fake
          threshold: high
        select:
          main: {type: toy-sampler, alpha: 0.5, beta: 1}
        export:
          - {type: unitree_csv, out: o, selection: main}
          - {type: unitree_csv, selection: [main]}
        """, registry, tmp_path)
    assert found == [
        (2, 32, "corpus.source.paths: List should have at least 1 item after validation, not 0"),
        (5, 14, "score.threshold: Input should be a valid number, unable to parse string as a number"),
        (7, 41, "unknown key 'beta'; valid keys: alpha, type"),
        (10, 36, "export[1].selection: Input should be a valid string"),
    ]


def test_error_message_names_file_line_and_column(registry: Registry, tmp_path: Path) -> None:
    path = tmp_path / "spec.yaml"
    path.write_text("corpus: {store: s}\nscore: {type: fake, threshold: [1]}\n")
    with pytest.raises(SpecError, match=r"spec\.yaml:2:32: score\.threshold: Input should be a valid number"):
        load_spec(path, registry)


def test_unknown_key_suggests_the_closest(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus:\n  stor: s\nscore: {type: fake, treshold: 80}\n", registry, tmp_path)
    assert found == [
        (2, 3, "unknown key 'stor' (did you mean 'store'?); valid keys: store, source"),
        (3, 21, "unknown key 'treshold' (did you mean 'threshold'?); valid keys: threshold, type"),
    ]
    top = problems("corpus: {store: s}\nscroe: {type: fake}\n", registry, tmp_path)
    assert top[0][:2] == (2, 1)
    assert top[0][2].startswith(
        "unknown key 'scroe' (did you mean 'score'?); valid keys: run_dir, corpus, executor, retarget, transform, "
        "split, score")


def test_unknown_type_lists_the_choices(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus: {store: s}\nscore:\n  type: physic\nselect:\n  main: {type: fsp}\n",
                     registry, tmp_path)
    assert found == [
        (3, 9, "unknown scorer type 'physic'; choose one of: fake, physics, plain"),
        (5, 16, "unknown sampler type 'fsp'; choose one of: all, cluster-wfps, complexity, fps, physics-top, random, "
                "toy-sampler, wfps"),
    ]


def test_missing_type_lists_the_choices(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus: {store: s}\nscore:\n  threshold: 80\nexecutor: local\n", registry, tmp_path)
    assert found == [
        (2, 1, "missing key 'type' naming the scorer; choose one of: fake, physics, plain"),
        (4, 11, "expected a mapping with a 'type' key naming the executor; choose one of: dask, local"),
    ]


def without_trackers() -> Registry:
    pm = build_plugin_manager(load_entrypoints=False)
    for module in ("limmt.plugins.builtin.trackers", "limmt.plugins.builtin.command_tracker"):
        pm.unregister(name=module)
    return pm.registry


def test_stage_of_a_kind_with_no_components(tmp_path: Path) -> None:
    found = problems("corpus: {store: s}\ntrack: {type: mjlab}\n", without_trackers(), tmp_path)
    assert found == [(2, 1, "no trackers are registered; install a plugin that provides one")]


def test_duplicate_key_is_reported_with_the_other_problems(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus: {store: s}\nscore: {type: fake}\nscore: {type: plain}\nexport: 3\n",
                     registry, tmp_path)
    assert found == [(3, 1, "duplicate key 'score'"), (4, 9, "export: Input should be a valid list")]


def test_yaml_syntax_error_is_one_problem_at_the_parser_mark(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus:\n  store: s: t\n", registry, tmp_path)
    assert len(found) == 1
    assert found[0][:2] == (2, 11)
    assert "mapping values are not allowed here" in found[0][2]


@pytest.mark.parametrize(("text", "message"), [
    ("", "the spec is empty; expected a mapping with at least a 'corpus' key"),
    ("# nothing here\n", "the spec is empty; expected a mapping with at least a 'corpus' key"),
    ("- corpus\n", "the top level must be a mapping of stages, not a list"),
])
def test_empty_or_non_mapping_top_level(registry: Registry, tmp_path: Path, text: str, message: str) -> None:
    assert problems(text, registry, tmp_path) == [(1, 1, message)]


def test_export_selection_must_name_a_select_key(registry: Registry, tmp_path: Path) -> None:
    found = problems("""\
        corpus: {store: s}
        select:
          main: {type: toy-sampler}
        export:
          - {type: unitree_csv, out: o, selection: mian}
        """, registry, tmp_path)
    assert found == [(5, 44, "unknown selection 'mian'; choose one of: main")]
    without_select = problems("corpus: {store: s}\nexport:\n  - {type: unitree_csv, out: o, selection: main}\n",
                              registry, tmp_path)
    assert without_select == [(3, 44, "unknown selection 'main'; the spec has no 'select' stage")]


def test_unknown_format_names_the_registered_ones(registry: Registry, tmp_path: Path) -> None:
    formats = ", ".join(sorted(["auto", *registry.names("formats")]))
    found = problems("corpus:\n  store: s\n  source: {type: files, paths: [a.csv], format: csv}\n",
                     registry, tmp_path)
    assert found == [(3, 49, f"unknown format 'csv'; choose one of: {formats}")]
    assert "unitree_csv" in formats
    export = problems("corpus: {store: s}\nexport:\n  - {type: csv, out: o}\n", registry, tmp_path)
    writers = ", ".join(sorted(c.name for c in registry.components("formats") if c.obj.can_write))
    assert export == [(3, 12, f"unknown format 'csv'; choose one of: {writers}")]  # human formats only read


def test_missing_file_is_a_limmt_error_naming_it(registry: Registry, tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(LimmtError, match="nope.yaml") as info:
        load_spec(missing, registry)
    assert not isinstance(info.value, SpecError)


def test_json_schema_follows_the_registry(registry: Registry) -> None:
    schema = spec_json_schema(registry)
    configs = {name: d for name, d in schema["$defs"].items() if d.get("properties", {}).get("type", {}).get("const")}
    fake = next(d for d in configs.values() if d["properties"]["type"]["const"] == "fake")
    assert fake["properties"]["threshold"] == {"default": 90, "title": "Threshold", "type": "number"}
    assert fake["additionalProperties"] is False
    assert {d["properties"]["type"]["const"] for d in configs.values()} >= {"fake", "plain", "toy-sampler", "files",
                                                                         "local"}
    assert {d["properties"]["type"]["const"] for d in configs.values()} >= {"pd-replay", "command"}
    assert spec_json_schema(without_trackers())["properties"]["track"]["anyOf"][0] == {"not": {}}
    assert schema["required"] == ["corpus"]


def test_wrong_value_type_is_prefixed_by_its_key_path(registry: Registry, tmp_path: Path) -> None:
    text = "corpus: {store: s}\nexport:\n  - {type: unitree_csv, out: o}\n  - {type: unitree_csv, out: [x]}\n"
    found = problems(text, registry, tmp_path)
    assert len(found) == 1 and found[0][:2] == (4, 30)
    assert found[0][2].startswith("export[1].out: Input is not a valid path")


def test_default_registry_is_the_process_wide_one(tmp_path: Path) -> None:
    pm = build_plugin_manager(load_entrypoints=False)
    pm.register(FakePlugin, name="fake-plugin")
    previous = set_plugin_manager(pm)
    try:
        assert parse_spec("corpus: {store: s}\nscore: {type: fake, threshold: 1}\n").score.threshold == 1
    finally:
        set_plugin_manager(previous)


def test_executor_is_local_or_dask():
    registry = build_plugin_manager(load_entrypoints=False).registry
    spec = parse_spec("corpus: {store: c.zarr}\nexecutor: {type: dask, address: 'tcp://10.0.0.5:8786'}\n",
                      registry=registry)
    assert spec.executor.type == "dask" and spec.executor.address == "tcp://10.0.0.5:8786"
    with pytest.raises(SpecError) as caught:
        parse_spec("corpus: {store: c.zarr}\nexecutor: {type: ray}\n", registry=registry)
    assert caught.value.problems == [(2, 18, "unknown executor type 'ray'; choose one of: dask, local")]


def test_load_stage_reads_a_block_or_a_whole_spec(registry: Registry, tmp_path: Path) -> None:
    block = tmp_path / "score.yaml"
    block.write_text("score: {type: fake, threshold: 70}\n")
    assert load_stage(block, "score", registry).threshold == 70
    whole = tmp_path / "spec.yaml"
    whole.write_text("corpus: {store: s}\nscore:\n  type: fake\n  treshold: 1\n")
    with pytest.raises(SpecError) as caught:
        load_stage(whole, "score", registry)
    assert caught.value.problems[0][:2] == (4, 3) and "did you mean 'threshold'" in caught.value.problems[0][2]
    other = tmp_path / "other.yaml"
    other.write_text("corpus: {store: s}\n")
    with pytest.raises(SpecError, match="expected a mapping with a 'score' key"):
        load_stage(other, "score", registry)


def test_a_selection_reads_the_embedding_the_spec_makes(registry: Registry, tmp_path: Path) -> None:
    """A selection names no embedding: it gets the spec's embedder's (so `embed: {type: stats}` is what WFPS reads)."""
    spec = parse_spec("corpus: {store: c.zarr}\nscore: {type: physics}\nembed: {type: stats}\n"
                      "select: {main: {type: wfps}, auto: {type: random, ratio: auto}, top: {type: physics-top}}\n",
                      registry=registry)
    assert spec.select["main"].embedding == "stats"
    assert spec.select["auto"].embedding == "stats"  # ratio: auto sizes it by the embedding (ARS)
    assert spec.select["top"].embedding is None  # physics-top reads no embedding, so needs none


def test_a_selection_naming_an_embedding_the_spec_does_not_make_is_reported(registry: Registry,
                                                                            tmp_path: Path) -> None:
    found = problems("""\
        corpus: {store: c.zarr}
        score: {type: physics}
        embed: {type: stats}
        select:
          main: {type: wfps, embedding: pae}
          top: {type: physics-top, embedding: pae}
        """, registry, tmp_path)
    assert found == [(5, 22, "selection 'main' reads embeddings/pae, which the spec does not produce (its embed stage "
                              "makes embeddings/stats); drop 'embedding' to use the spec's embedder")]
    found = problems("""\
        corpus: {store: c.zarr}
        score: {type: physics}
        select:
          main: {type: wfps}
          top: {type: physics-top}
        """, registry, tmp_path)
    assert found == [(4, 3, "selection 'main' (wfps) reads an embedding, but the spec has no 'embed' stage; add one "
                            "(e.g. 'embed: {type: pae}')")]


def test_transform_steps_are_checked(registry: Registry, tmp_path: Path) -> None:
    found = problems("corpus: {store: s}\ntransform:\n  - {type: slice, frames: 5}\n  - {type: segment}\n"
                     "  - {type: segment, frames: 10, overlap: 10}\n", registry, tmp_path)
    assert [(line, text) for line, _, text in found] == [
        (3, "unknown transform type 'slice'; choose one of: mirror, segment"),
        (4, "missing required key 'frames'"),
        (5, "overlap (10) must be below frames (10)"),
    ]
    twice = problems("corpus: {store: s}\ntransform: [{type: segment, frames: 9}, {type: segment, frames: 5}]\n",
                     registry, tmp_path)
    assert [text for *_, text in twice] == ["transform: a segment store's clips cannot be cut again; keep one "
                                            "'segment' step"]


def test_a_selection_among_all_clips_that_reads_no_score_needs_no_score_stage(registry: Registry,
                                                                              tmp_path: Path) -> None:
    from limmt.pipeline.plan import plan_runs

    text = ("corpus:\n  source: {type: synthetic, clips: 5}\n"
            "select:\n  raw: {type: random, ratio: 0.1, candidates: all}\n")
    spec = parse_spec(text, registry=registry)
    _, [run] = plan_runs(spec, tmp_path / "spec.yaml", tmp_path / "run", registry)
    assert [(step.name, step.inputs) for step in run.steps] == [("ingest", ()), ("select.raw", ("ingest",))]
    assert run.steps[-1].config["candidates"] == "all"
    for block in ("{type: random, ratio: 0.1}", "{type: random, candidates: valid}",
                  "{type: physics-top, candidates: all}"):  # kept or valid clips, or a score, need Stage I
        needy = parse_spec(text.replace("{type: random, ratio: 0.1, candidates: all}", block), registry=registry)
        with pytest.raises(LimmtError, match="chooses among the clips Stage I keeps, so it needs a 'score' stage"):
            plan_runs(needy, tmp_path / "spec.yaml", tmp_path / "run", registry)


def test_an_exclusion_list_is_read_with_the_spec_and_keys_the_selection(registry: Registry, tmp_path: Path) -> None:
    from limmt.pipeline.plan import plan_runs

    names = tmp_path / "phc.txt"
    names.write_text("0-CMU_01_01_01_poses\n")
    text = (f"corpus:\n  source: {{type: synthetic, clips: 5}}\nselect:\n"
            f"  phc: {{type: all, candidates: all, exclude: {{names_file: {names}}}}}\n")

    def key() -> str:
        _, [run] = plan_runs(parse_spec(text, registry=registry), tmp_path / "spec.yaml", tmp_path / "run", registry)
        return run.keys["select.phc"]

    first = key()
    assert key() == first
    names.write_text("0-CMU_01_01_02_poses\n")  # an edited list re-runs the selection
    assert key() != first
    names.unlink()
    [(line, column, message)] = problems(text, registry, tmp_path)
    assert (line, message) == (4, f"select.phc.exclude: exclusion file not found: {names}")


def test_a_problem_inside_a_penalty_term_points_at_its_own_key(registry: Registry, tmp_path: Path) -> None:
    """The physics scorer validates each term's settings itself: every bad term is reported, at the line of the
    offending key (``weight: -1``), not at ``terms:``; in block and in flow style."""
    found = problems("""\
        corpus: {store: s}
        score:
          type: physics
          terms:
            jerkk: {weight: 1}
            jerk:
              weight: -1
        """, registry, tmp_path)
    assert [(line, message.split(":")[0]) for line, _, message in found] == [
        (5, "score.terms.jerkk"), (7, "score.terms.jerk.weight")]
    assert "unknown penalty term 'jerkk'; choose one of: floating" in found[0][2]
    assert found[1][1:] == (15, "score.terms.jerk.weight: Input should be greater than or equal to 0")
    flow = problems("corpus: {store: s}\nscore: {type: physics, terms: {jerk: {weight: -1}}}\n", registry, tmp_path)
    assert [problem[:2] for problem in flow] == [(2, 47)]


def test_two_exports_into_one_folder_are_refused(registry: Registry, tmp_path: Path) -> None:
    found = problems("""\
        corpus: {store: s}
        score: {type: physics}
        select: {a: {type: fps}}
        export:
          - {type: gmr_pkl, selection: a, out: exports/x}
          - {type: unitree_csv, out: ./exports/x}
        """, registry, tmp_path)
    assert [problem[2] for problem in found] == [
        "export[1] writes exports/x, as export[0] does; give one of them another out"]
