"""`limmt apply` with a `split:` block: a held-out test split before Stage I that every later stage honours."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.pipeline.apply import apply
from limmt.pipeline.lock import read_lock

SPEC = """\
    corpus:
      source: {type: synthetic, clips: 20, seed: 2}
    executor: {type: local, workers: 1}
    split: {test: 0.3, by: clip, seed: 1}
    score: {type: physics}
    embed: {type: stats}
    select:
      gqs: {type: wfps, embedding: stats, count: 3}
    track: {type: pd-replay, root_assist: true}
    """


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def write(folder: Path, text: str) -> Path:
    path = folder / "spec.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_the_split_is_held_out_of_training_and_selection_and_is_what_track_evaluates(workdir: Path) -> None:
    [run] = apply(write(workdir, SPEC))
    steps = {step.name: step.action for step in run.steps}
    assert list(steps) == ["ingest", "split", "score", "embed", "select.gqs", "track.gqs"]
    corpus = Corpus.open(run.store)
    split, keep = corpus.clip_column("split"), corpus.read_column("scores/physics/keep")
    assert (split == "test").sum() == 6
    embedding = {info.path: info for info in corpus.columns()}["embeddings/stats"]
    assert embedding.producer["config"]["trained_on"] == int((keep & (split == "train")).sum())
    assert (split[corpus.read_selection("gqs")] == "train").all()
    results = json.loads((run.run_dir / "track" / "gqs" / "metrics.json").read_text())
    assert results["test_clips"] == int((keep & (split == "test")).sum()) and results["test"] == "test split"
    lock = read_lock(run.run_dir)["stages"]
    assert lock["score"]["inputs"] == {"split": lock["split"]["key"]}
    assert {step.action for step in apply(write(workdir, SPEC))[0].steps} == {"cached"}
    reseeded = {s.name: s.action for s in apply(write(workdir, SPEC.replace("seed: 1}", "seed: 5}")))[0].steps}
    assert reseeded["ingest"] == "cached" and reseeded["split"] == "ran"
    assert not np.array_equal(Corpus.open(run.store).clip_column("split"), split)


def test_a_split_the_import_wrote_is_kept_unless_forced(workdir: Path) -> None:
    apply(write(workdir, SPEC.replace("    split: {test: 0.3, by: clip, seed: 1}\n", "")
                .replace("track: {type: pd-replay, root_assist: true}",
                         "track: {type: pd-replay, allow_overlap: true}")))
    store = Path("runs/spec/corpus.zarr")
    corpus = Corpus.open(store, writable=True)
    corpus.write_clip_column("split", np.where(np.arange(corpus.n_clips) < 5, "test", "train"), {"action": "import"})
    with pytest.raises(LimmtError, match="already holds a split .*--force"):
        apply(write(workdir, textwrap.dedent(f"""\
            corpus: {{store: {store}}}
            split: {{test: 0.2}}
            score: {{type: physics}}
            """)), run_dir=Path("other"))
    [run] = apply(write(workdir, f"corpus: {{store: {store}}}\nsplit: {{test: 0.2, force: true}}\nscore: {{type: "
                                 f"physics}}\n"), run_dir=Path("other"))
    assert run.steps[1].name == "split" and run.steps[1].action == "ran"


def test_a_sweep_over_the_split_seed_gives_each_run_its_own_split(workdir: Path) -> None:
    text = SPEC.rstrip(" ") + "    sweep:\n      split.seed: [1, 2]\n"
    outcomes = apply(write(workdir, text))
    assert {o.label for o in outcomes} == {None, "seed=1", "seed=2"}
    one, two = (Corpus.open(f"runs/spec/seed={seed}/corpus.zarr").clip_column("split") for seed in (1, 2))
    assert not np.array_equal(one, two)
    assert (Corpus.open("runs/spec/corpus.zarr").clip_column("split") == "train").all()  # the base is never split


def test_a_mirror_transform_then_a_split_keeps_each_clip_with_its_mirror(workdir: Path) -> None:
    text = SPEC.replace("    split:", "    transform: [{type: mirror}]\n    split:").replace("by: clip", "by: file")
    [run] = apply(write(workdir, text))
    assert run.store == Path("runs/spec/mirrored.zarr")
    corpus = Corpus.open(run.store)
    assert corpus.n_clips == 40 and corpus.clip_column("mirrored").sum() == 20
    split, parent = corpus.clip_column("split"), corpus.clip_column("parent")
    assert all(len(set(split[parent == p].tolist())) == 1 for p in set(parent.tolist()))
    assert 0.2 <= (split == "test").mean() <= 0.4
