"""Stage III's common part: candidates read through a scorer's column roles, complexity computed and cached here,
selection size (ratio, count, ARS), the written selection and the errors that say what to run."""

from __future__ import annotations

import dataclasses
import os
import pickle
from pathlib import Path

import numpy as np
import pytest
import yaml

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.plugins import get_registry
from limmt.robot.spec import ROOT_DIM
from limmt.stages.select.ars import adaptive_ratio
from limmt.stages.select.complexity import COMPLEXITY_COLUMN, corpus_complexity, motion_complexity
from limmt.stages.select.exclusion import clip_keys, normalise_name
from limmt.stages.select.sampler import (
    SUMMARY_PERCENTILES,
    SamplerConfig,
    candidates_of,
    corpus_ars,
    embedding_name,
    make_sampler,
    select_clips,
    selection_size,
    selection_summary,
)
from limmt.testing import make_clip, make_corpus
from limmt.timeseries import finite_differences

N = 50
ROLES = {"keep": "scores/test/keep", "valid": "scores/test/valid", "score": "scores/test/score"}
"""A scorer of no particular kind: Stage III reads only what its roles name."""
REGISTRY = get_registry()


def sampler(settings: dict) -> object:
    return make_sampler(REGISTRY, settings)


@pytest.fixture
def corpus(tmp_path: Path) -> Corpus:
    """A store with hand-written Stage I and II columns: 40 kept clips of 50, 45 valid, a 4-D embedding."""
    store = make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=i) for i in range(N)])
    store = Corpus.open(store.path, writable=True)
    rng = np.random.default_rng(0)
    made = Producer(name="test", version="1")
    keep, valid = np.arange(N) < 40, np.arange(N) < 45
    store.write_columns({ROLES["keep"]: keep, ROLES["valid"]: valid, ROLES["score"]: rng.uniform(90, 100, N),
                         "embeddings/pae": rng.normal(size=(N, 4)) * [10.0, 1.0, 1.0, 0.1]}, made)
    return store


def test_candidates_are_the_kept_clips_standardised(corpus):
    candidates = candidates_of(corpus, SamplerConfig(), ROLES)
    assert candidates.clips.tolist() == list(range(40))
    np.testing.assert_allclose(candidates.embeddings.std(axis=0), 1.0)
    raw = candidates_of(corpus, SamplerConfig(standardize=False), ROLES)
    np.testing.assert_array_equal(raw.embeddings, corpus.read_column("embeddings/pae")[:40])
    assert candidates_of(corpus, SamplerConfig(candidates="valid"), ROLES).clips.size == 45  # the filter ablated
    assert candidates_of(corpus, SamplerConfig(candidates="all"), ROLES).clips.size == N  # no Stage I
    without_valid = {"keep": ROLES["keep"]}
    assert candidates_of(corpus, SamplerConfig(candidates="valid"), without_valid, frozenset()).clips.size == N


def test_selection_size(corpus):
    candidates = candidates_of(corpus, SamplerConfig(), ROLES)
    assert selection_size(candidates, SamplerConfig())[0] == 4  # 10 % by default
    assert selection_size(candidates, SamplerConfig(ratio=0.25))[0] == 10
    assert selection_size(candidates, SamplerConfig(count=7))[0] == 7
    count, ars = selection_size(candidates, SamplerConfig(ratio="auto"))
    assert ars is not None and ars.n == 40 and ars.dimension == 4 and count == ars.count
    with pytest.raises(LimmtError, match="count 41 is larger than the 40 candidates"):
        selection_size(candidates, SamplerConfig(count=41))
    with pytest.raises(ValueError, match="ratio or count, not both"):
        SamplerConfig(ratio=0.1, count=3)
    with pytest.raises(ValueError, match=r"ratio must lie in \(0, 1\]"):
        SamplerConfig(ratio=1.5)


def test_a_selection_is_written_with_its_inputs(corpus):
    run = select_clips(corpus, sampler({"type": "wfps", "count": 5}), "main", ROLES)
    stored = corpus.read_selection("main")
    assert stored.tolist() == run.clips.tolist() and len(stored) == 5 and set(stored) <= set(range(40))
    producer = {s.name: s for s in corpus.selections()}["main"].producer
    assert producer["name"] == "wfps" and producer["config"]["count"] == 5
    assert set(producer["config"]["inputs"]) == {ROLES["keep"], COMPLEXITY_COLUMN, "embeddings/pae"}
    assert producer["config"]["embedding"] == "pae"  # resolved: the store's only embedding


def test_errors_say_what_to_run(tmp_path, corpus):
    bare = make_corpus(tmp_path / "bare.zarr", [make_clip(frames=20, seed=i) for i in range(3)])
    with pytest.raises(LimmtError, match="no scores/test/keep column; run `limmt score"):
        candidates_of(bare, SamplerConfig(), ROLES)
    with pytest.raises(LimmtError, match="no embeddings/stats column; choose one of the embeddings there: pae"):
        candidates_of(corpus, SamplerConfig(embedding="stats"), ROLES)
    with pytest.raises(LimmtError, match="declares no 'score' column"):
        candidates_of(corpus, SamplerConfig(), {"keep": ROLES["keep"]}, frozenset({"score"}))
    broken = corpus.read_column("embeddings/pae")
    broken[3] = np.nan
    corpus.write_column("embeddings/pae", broken, Producer(name="test", version="1"))
    with pytest.raises(LimmtError, match="non-finite rows for 1 candidates .*--retrain"):
        candidates_of(corpus, SamplerConfig(), ROLES)


def test_complexity_is_computed_from_the_joints_and_cached(corpus):
    assert COMPLEXITY_COLUMN not in {info.path for info in corpus.columns()}
    expected = [motion_complexity(*finite_differences(clip.qpos[:, ROOT_DIM:], clip.fps), 0.01)
                for clip in corpus.iter_clips()]
    candidates = candidates_of(corpus, SamplerConfig(), ROLES)
    np.testing.assert_allclose(candidates.complexity, expected[:40])
    select_clips(corpus, sampler({"type": "complexity", "count": 3}), "top", ROLES)
    stored = {info.path: info for info in corpus.columns()}[COMPLEXITY_COLUMN]
    assert stored.producer["name"] == "complexity" and stored.producer["config"] == {"acceleration_weight": 0.01}
    np.testing.assert_allclose(corpus.read_column(COMPLEXITY_COLUMN), expected)
    assert corpus.read_selection("top").tolist() == sorted(np.argsort(expected[:40])[::-1][:3].tolist())
    # Another λ is another column value: recomputed, not read from the cache.
    heavier = candidates_of(corpus, SamplerConfig(complexity_lambda=1.0), ROLES)
    assert (heavier.complexity > candidates.complexity).all()


def test_a_sampler_gets_only_what_it_uses(tmp_path):
    store = make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=i) for i in range(10)])
    store = Corpus.open(store.path, writable=True)
    store.write_columns({ROLES["keep"]: np.arange(10) < 8, ROLES["score"]: np.arange(10.0)},
                        Producer(name="test", version="1"))
    # No embedding in the store: samplers that read none still choose.
    best = select_clips(store, sampler({"type": "physics-top", "count": 2}), "best", ROLES)
    assert best.clips.tolist() == [6, 7]
    assert select_clips(store, sampler({"type": "random", "count": 3}), "rand", ROLES).clips.size == 3
    assert COMPLEXITY_COLUMN not in {info.path for info in store.columns()}  # nobody asked for it
    with pytest.raises(LimmtError, match="holds no embedding; run `limmt embed"):
        select_clips(store, sampler({"type": "wfps", "count": 3}), "w", ROLES)
    with pytest.raises(LimmtError, match="holds no embedding"):  # ratio: auto sizes by the embedding (ARS)
        select_clips(store, sampler({"type": "random", "ratio": "auto"}), "r", ROLES)


def test_the_embedding_defaults_to_the_stores_only_one(corpus):
    assert embedding_name(corpus, SamplerConfig()) == "pae"
    assert embedding_name(corpus, SamplerConfig(embedding="other")) == "other"
    corpus.write_column("embeddings/stats", np.zeros((N, 2)), Producer(name="test", version="1"))
    with pytest.raises(LimmtError, match="several embeddings; choose one of: pae, stats"):
        embedding_name(corpus, SamplerConfig())


def test_ars_of_the_candidates_is_the_ars_that_sizes_a_selection(corpus):
    config = SamplerConfig(ratio="auto")
    ars = corpus_ars(corpus, config, ROLES)
    candidates = candidates_of(corpus, config, ROLES)
    assert ars == selection_size(candidates, config)[1]
    # The candidates' embeddings are standardised once, by candidates_of, not again by ARS.
    assert ars == adaptive_ratio(candidates.embeddings, c=0.5, variance=0.95, standardize=False)
    assert corpus_ars(corpus, SamplerConfig(ratio="auto", candidates="valid"), ROLES).n == 45
    assert corpus_ars(corpus, SamplerConfig(ratio="auto", ars_c=1.0), ROLES).ratio == pytest.approx(2 * ars.ratio)


def test_the_selection_summary_compares_the_chosen_clips_with_the_candidates(corpus):
    run = select_clips(corpus, sampler({"type": "random", "count": 10, "seed": 1}), "some", ROLES)
    summary = selection_summary(corpus, run, SamplerConfig(), ROLES)
    assert {key: summary[key] for key in ("selection", "sampler", "candidates", "chosen", "ars")} == {
        "selection": "some", "sampler": "random", "candidates": 40, "chosen": 10, "ars": None}
    assert summary["by_source"] == {"test": {"chosen": 10, "candidates": 40}} and "by_behaviour" not in summary
    complexity = corpus_complexity(corpus)
    for label, values in (("complexity", complexity), ("score", corpus.read_column(ROLES["score"]))):
        for group, rows in (("chosen", run.clips), ("candidates", run.candidates)):
            assert list(summary[label][group]) == list(SUMMARY_PERCENTILES) == ["p10", "p50", "p90"]
            np.testing.assert_allclose(list(summary[label][group].values()), np.percentile(values[rows], [10, 50, 90]))
    # A behaviour label is counted too; a scorer without a score has no score figures.
    corpus.write_column("labels/behaviour", np.where(np.arange(N) % 2, "walk", "jump"), Producer(name="t", version="1"))
    labelled = selection_summary(corpus, run, SamplerConfig(), {"keep": ROLES["keep"]})
    behaviours = {"jump": {"chosen": int((run.clips % 2 == 0).sum()), "candidates": 20},
                  "walk": {"chosen": int((run.clips % 2 == 1).sum()), "candidates": 20}}
    assert labelled["by_behaviour"] == behaviours and "score" not in labelled
    auto = select_clips(corpus, sampler({"type": "random", "ratio": "auto"}), "auto", ROLES)
    assert selection_summary(corpus, auto, SamplerConfig(), ROLES)["ars"]["count"] == auto.clips.size


def test_candidates_all_needs_no_stage_one(tmp_path):
    bare = make_corpus(tmp_path / "bare.zarr", [make_clip(frames=20, seed=i) for i in range(12)])
    bare = Corpus.open(bare.path, writable=True)
    with pytest.raises(LimmtError, match="no scores/test/keep column; run `limmt score"):
        select_clips(bare, sampler({"type": "random", "count": 3}), "kept", ROLES)  # kept, the default
    run = select_clips(bare, sampler({"type": "random", "count": 3, "candidates": "all"}), "raw", ROLES)
    assert run.candidates.tolist() == list(range(12)) and run.clips.size == 3
    full = select_clips(bare, sampler({"type": "all", "candidates": "all"}), "full", ROLES)
    assert full.clips.tolist() == list(range(12))
    producer = {s.name: s for s in bare.selections()}["raw"].producer
    assert producer["config"]["candidates"] == "all" and producer["config"]["inputs"] == {}
    summary = selection_summary(bare, run, sampler({"type": "random", "candidates": "all"}).config, ROLES)
    assert summary["pool"] == "all" and summary["split"] == "train" and summary["exclusion"] is None
    assert "score" not in summary and summary["candidates"] == 12  # no Stage I, so no score figures
    with pytest.raises(LimmtError, match="holds no embedding"):  # a sampler that reads an embedding still needs one
        select_clips(bare, sampler({"type": "wfps", "count": 3, "candidates": "all"}), "w", ROLES)
    with pytest.raises(ValueError, match="'kept', 'valid' or 'all'"):
        SamplerConfig(candidates="raw")


def test_valid_candidates_are_read_from_the_valid_column(corpus):
    kept = select_clips(corpus, sampler({"type": "all"}), "kept", ROLES)
    valid = select_clips(corpus, sampler({"type": "all", "candidates": "valid"}), "valid", ROLES)
    assert kept.clips.tolist() == list(range(40)) and valid.clips.tolist() == list(range(45))
    inputs = {s.name: set(s.producer["config"]["inputs"]) for s in corpus.selections()}
    assert inputs == {"kept": {ROLES["keep"]}, "valid": {ROLES["valid"]}}


def split_corpus(tmp_path: Path) -> Corpus:
    """10 clips, the last 4 in split test, all kept."""
    store = Corpus.create(tmp_path / "split.zarr", make_corpus(tmp_path / "x.zarr", []).robot)
    with store.writer() as writer:
        for i in range(10):
            writer.append(make_clip(frames=20, seed=i), split="test" if i >= 6 else None)
    store = Corpus.open(store.path, writable=True)
    store.write_columns({ROLES["keep"]: np.ones(10, bool), ROLES["valid"]: np.ones(10, bool)},
                        Producer(name="test", version="1"))
    return store


def test_the_split_keeps_held_out_clips_out(tmp_path):
    store = split_corpus(tmp_path)
    assert store.clip_column("split").tolist() == ["train"] * 6 + ["test"] * 4
    assert select_clips(store, sampler({"type": "all"}), "train", ROLES).clips.tolist() == list(range(6))
    assert candidates_of(store, SamplerConfig(split="test"), ROLES, frozenset()).clips.tolist() == [6, 7, 8, 9]
    assert candidates_of(store, SamplerConfig(split=None), ROLES, frozenset()).clips.size == 10  # any split
    with pytest.raises(LimmtError, match=r"no clip is a candidate: 10 kept clips; 0 of them in split 'valid' \(the "
                                         r"store's clips by split: test 4, train 6\); set 'split' to one of"):
        candidates_of(store, SamplerConfig(split="valid"), ROLES, frozenset())


AMASS = "/data/AMASS/{}.npz"
SEQUENCES = ["CMU/01/01_01_poses", "CMU/01/01_02_poses", "KIT/3/walking_slow08_poses", "ACCAD/Female1/A1 - Stand_poses",
             "HDM05/bk/HDM_bk_01-01_01_120_stageii"]
"""AMASS files as the importer stores them: name the file stem, file its path."""


def amass_corpus(tmp_path: Path) -> Corpus:
    store = make_corpus(tmp_path / "amass.zarr", [
        dataclasses.replace(make_clip(frames=20, seed=i, name=Path(seq).name), file=AMASS.format(seq))
        for i, seq in enumerate(SEQUENCES)])
    return Corpus.open(store.path, writable=True)


def test_exclusion_names_match_by_name_file_stem_or_amass_path():
    assert normalise_name("0-CMU_01_01_01_poses") == normalise_name("cmu\\01\\01_01_poses.npz") == "cmu_01_01_01"
    assert normalise_name("walk[0:120]") == "walk" and normalise_name("  A1 - Stand_poses.NPZ ") == "a1 - stand"
    keys = clip_keys("01_01_poses", AMASS.format("CMU/01/01_01_poses"))
    assert {"01_01", "01_01_01", "cmu_01_01_01", "amass_cmu_01_01_01"} <= keys
    assert clip_keys("01_01_poses[0:120]", "") == {"01_01"}  # a segment goes with its sequence


@pytest.mark.parametrize("layout", ["text", "yaml", "pickle-list", "pickle-set", "pickle-dict", "pickle-numpy"])
def test_an_exclusion_list_keeps_the_clips_it_names_out(tmp_path, layout):
    store = amass_corpus(tmp_path)
    names = ["CMU/01/01_01_poses.npz",  # a path, with extension
             "0-KIT_3_walking_slow08_poses",  # PHC's key
             "A1 - Stand_poses",  # a name
             "0-CMU_99_99_01_poses"]  # in no store here
    path = tmp_path / {"text": "x.txt", "yaml": "x.yaml"}.get(layout, "x.pkl")
    if layout == "text":
        path.write_text("# PHC's list\n" + "\n".join(f"{name}  # why\n" for name in names))
    elif layout == "yaml":
        path.write_text(yaml.safe_dump(names))
    else:
        data = {"pickle-list": names, "pickle-set": set(names), "pickle-numpy": np.array(names),
                "pickle-dict": {name: {"issue": "sitting", "idxes": np.arange(3)} for name in names}}[layout]
        path.write_bytes(pickle.dumps(data))
    config = {"type": "all", "candidates": "all", "exclude": {"names_file": str(path)}}
    run = select_clips(store, sampler(config), "kept-out", ROLES)
    assert run.clips.tolist() == [1, 4]
    summary = selection_summary(store, run, sampler(config).config, ROLES)
    assert summary["exclusion"] == {"names_file": str(path), "digest": sampler(config).config.exclude.digest,
                                    "entries": 4, "excluded": 3, "unmatched": 1, "unmatched_first": ["cmu_99_99_01"]}


def test_a_pickle_that_would_run_code_is_refused_unrun(tmp_path):
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return os.system, (f"touch {marker}",)

    path = tmp_path / "evil.pkl"
    path.write_bytes(pickle.dumps([Payload()]))
    with pytest.raises(ValueError, match=rf"exclusion file {path} refused: it refers to (posix|os)\.system"):
        SamplerConfig(exclude={"names_file": path})
    assert not marker.exists()
    path.write_bytes(pickle.dumps(Producer(name="x", version="1")))  # any class: refused too
    with pytest.raises(ValueError, match="refers to limmt.formats.producer.Producer"):
        SamplerConfig(exclude={"names_file": path})


def test_exclusion_file_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match=f"exclusion file not found: {tmp_path / 'gone.txt'}"):
        SamplerConfig(exclude={"names_file": tmp_path / "gone.txt"})
    (tmp_path / "map.yaml").write_text("a: 1\n")
    with pytest.raises(ValueError, match="map.yaml holds a YAML dict; expected a list of names"):
        SamplerConfig(exclude={"names_file": tmp_path / "map.yaml"})
    (tmp_path / "ints.pkl").write_bytes(pickle.dumps([1, 2]))
    with pytest.raises(ValueError, match="ints.pkl: every entry must be a name"):
        SamplerConfig(exclude={"names_file": tmp_path / "ints.pkl"})
    (tmp_path / "cut.pkl").write_bytes(pickle.dumps(["a", "b"])[:-3])
    with pytest.raises(ValueError, match="cut.pkl is not a readable pickle"):
        SamplerConfig(exclude={"names_file": tmp_path / "cut.pkl"})


def test_the_exclusion_lists_content_is_part_of_the_selections_stamp(tmp_path):
    store = amass_corpus(tmp_path)
    path = tmp_path / "x.txt"

    def stamp(text: str) -> str:
        path.write_text(text)
        select_clips(store, sampler({"type": "all", "candidates": "all", "exclude": {"names_file": str(path)}}), "s",
                     ROLES)
        return {s.name: s for s in store.selections()}["s"].producer["config_hash"]

    first = stamp("01_01_poses\n")
    assert stamp("01_01_poses\n") == first  # the same list, the same stamp
    assert stamp("01_01_poses\n01_02_poses\n") != first and store.read_selection("s").tolist() == [2, 3, 4]
    config = SamplerConfig(exclude={"names_file": path})
    assert SamplerConfig.model_validate(config.model_dump()).exclude.digest == config.exclude.digest  # a round trip
    path.write_text("edited\n")
    with pytest.raises(ValueError, match=f"exclusion file {path} changed: its content's digest is"):
        SamplerConfig.model_validate(config.model_dump())
