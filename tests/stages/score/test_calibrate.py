"""Weight calibration, sensitivity subsets, S_phy slices and clip descriptors, on stores whose physics score columns
are written directly with known distributions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.stages.score.calibrate import (
    ROLES,
    calibrate,
    calibrate_store,
    clip_descriptors,
    score_slices,
    sensitivity_subsets,
    write_selections,
)
from limmt.stages.score.physics import PhysicsConfig
from limmt.stages.select.kmeans import kmeans
from limmt.testing import make_clip, make_corpus

PHYSICS = Producer(name="physics", version="1", config={})
N = 40
INVALID = [3, 8, 21]  # failed the hard constraints: extreme values that must not count
FAILED = [5, 30]  # scoring raised: NaN terms, invalid


def synthetic_scores(seed: int = 0) -> dict[str, np.ndarray]:
    """Term values for N clips with known distributions; the invalid clips carry huge values."""
    rng = np.random.default_rng(seed)
    terms = {
        "floating": rng.uniform(0, 1, N),
        "foot_sliding": rng.uniform(0, 10, N),
        "jerk": rng.exponential(2.0, N),
        "velocity": rng.uniform(0, 0.05, N),
        "self_collision": rng.uniform(0, 8, N).round(),  # integers: plenty of ties
        "penetration": np.zeros(N),  # zero on all valid clips but one: its 95th percentile is 0
    }
    terms["penetration"][10] = 0.02
    for values in terms.values():
        values[INVALID] = 1e3
        values[FAILED] = np.nan
    return terms


def write_scores(corpus: Corpus, terms: dict[str, np.ndarray], s_phy: np.ndarray | None = None) -> None:
    valid = np.ones(corpus.n_clips, dtype=bool)
    valid[INVALID + FAILED] = False
    if s_phy is None:
        s_phy = 100.0 - sum(np.nan_to_num(values) for values in terms.values())
        s_phy[FAILED] = np.nan
    for name, values in terms.items():
        corpus.write_column(f"scores/physics/{name}", values, PHYSICS)
    corpus.write_column("scores/physics/s_phy", s_phy, PHYSICS)
    corpus.write_column("scores/physics/valid", valid, PHYSICS)
    corpus.write_column("scores/physics/keep", valid & (s_phy >= 90), PHYSICS)
    corpus.write_column("scores/physics/reason", np.where(valid, "", "invalid"), PHYSICS)


@pytest.fixture
def store(tmp_path) -> Corpus:
    return make_corpus(tmp_path / "c.zarr", [make_clip(frames=12, seed=i) for i in range(N)])


@pytest.fixture
def scored(store) -> tuple[Corpus, dict[str, np.ndarray]]:
    terms = synthetic_scores()
    write_scores(store, terms)
    return store, terms


def usable() -> np.ndarray:
    mask = np.ones(N, dtype=bool)
    mask[INVALID + FAILED] = False
    return mask


def test_boundaries_are_percentiles_of_the_valid_clips_only(scored):
    corpus, terms = scored
    calibration = calibrate(corpus)
    assert (calibration.clips, calibration.valid, calibration.percentile) == (N, N - 5, 95.0)
    assert list(calibration.terms) == sorted(terms)
    for name, values in terms.items():
        row, kept = calibration.terms[name], values[usable()]
        assert row.count == N - 5
        assert row.boundary == pytest.approx(np.percentile(kept, 95))
        assert row.percentiles == pytest.approx({f"p{p}": np.percentile(kept, p) for p in (50, 75, 90, 95, 99)})
        assert row.max == kept.max() < 1e3
        assert row.nonzero_share == pytest.approx(np.count_nonzero(kept) / len(kept))
    assert calibrate(corpus, percentile=80).terms["jerk"].boundary == pytest.approx(
        np.percentile(terms["jerk"][usable()], 80))


def test_toxic_weight_is_10_over_boundary_and_friendly_1_over_boundary(scored):
    corpus, _ = scored
    terms = calibrate(corpus).terms
    for name in ("floating", "foot_sliding"):
        assert terms[name].role == "toxic" and terms[name].weight == pytest.approx(10 / terms[name].boundary)
    for name in ("velocity", "self_collision", "jerk"):
        assert terms[name].role == ROLES[name]
        assert terms[name].weight == pytest.approx(1 / terms[name].boundary)
    assert terms["floating"].default_weight == 24.19 and terms["velocity"].default_weight == 44.22
    assert terms["floating"].unit and terms["floating"].note == ""
    custom = calibrate(corpus, roles={"velocity": "toxic"}, factors={"friendly": 0.5}).terms
    assert custom["velocity"].weight == pytest.approx(10 / custom["velocity"].boundary)
    assert custom["self_collision"].weight == pytest.approx(0.5 / custom["self_collision"].boundary)


def test_a_term_zero_on_most_clips_keeps_its_default_weight(scored):
    corpus, _ = scored
    row = calibrate(corpus).terms["penetration"]
    assert row.boundary == 0 and row.weight is None and row.max == 0.02
    assert row.note == "zero on 97.1 % of clips: keep the default weight"
    assert "    penetration: {weight: 216.62}  # default: zero on 97.1 % of clips" in calibrate(corpus).weights_block()


def test_the_weights_block_is_a_physics_spec_stage_with_the_calibrated_weights(scored):
    corpus, _ = scored
    calibration = calibrate(corpus)
    block = yaml.safe_load(calibration.weights_block())
    assert list(block) == ["score"] and block["score"]["type"] == "physics"
    weights = {name: options["weight"] for name, options in block["score"]["terms"].items()}
    assert all(isinstance(weight, float) for weight in weights.values())
    expected = {name: row.weight if row.weight is not None else row.default_weight
                for name, row in calibration.terms.items()}
    assert weights == pytest.approx(expected, rel=1e-3)  # printed to 4 significant digits
    assert weights["penetration"] == 216.62
    config = PhysicsConfig.model_validate({key: value for key, value in block["score"].items() if key != "type"})
    assert config.terms["floating"]["weight"] == weights["floating"]


def test_to_dict_is_strict_json(scored):
    corpus, terms = scored
    terms["jerk"][:] = np.nan  # no valid value at all
    corpus.write_column("scores/physics/jerk", terms["jerk"], PHYSICS)
    data = calibrate(corpus).to_dict()
    json.dumps(data, allow_nan=False)
    assert data["terms"]["jerk"]["count"] == 0 and data["terms"]["jerk"]["boundary"] is None
    assert data["terms"]["floating"]["weight"] == pytest.approx(10 / data["terms"]["floating"]["boundary"])
    assert data["valid"] == N - 5


def test_an_unscored_store_says_to_score_it_first(store):
    with pytest.raises(LimmtError, match=rf"{store.path}.*run `limmt score {store.path}` first"):
        calibrate(store)
    with pytest.raises(LimmtError, match="limmt score"):
        score_slices(store, np.zeros(N, dtype=int))


def test_calibration_needs_a_valid_clip_and_sane_settings(store):
    terms = synthetic_scores()
    write_scores(store, terms)
    store.write_column("scores/physics/valid", np.zeros(N, dtype=bool), PHYSICS)
    with pytest.raises(LimmtError, match="no scored clip passed the hard constraints"):
        calibrate(store)
    with pytest.raises(LimmtError, match="percentile"):
        calibrate(store, percentile=0)
    write_scores(store, terms)
    with pytest.raises(LimmtError, match="unknown role of term 'jerk' 'bad'"):
        calibrate(store, roles={"jerk": "bad"})
    with pytest.raises(LimmtError, match="factor must be positive"):
        calibrate(store, factors={"toxic": 0})


def test_sensitivity_subsets_keep_exactly_the_best_90_percent_per_term(scored):
    corpus, terms = scored
    subsets = sensitivity_subsets(corpus)
    assert sorted(subsets) == sorted(f"calib-{name}-best90" for name in terms)
    candidates = np.flatnonzero(usable())
    for name, values in terms.items():
        chosen = subsets[f"calib-{name}-best90"]
        ranked = sorted(candidates.tolist(), key=lambda i: (values[i], i))  # ties to the lower index
        assert chosen.tolist() == sorted(ranked[: round(0.9 * len(candidates))])
        dropped = np.setdiff1d(candidates, chosen)
        assert len(chosen) == 32 and len(dropped) == 3 and values[chosen].max() <= values[dropped].min()
    assert len(sensitivity_subsets(corpus, keep_share=0.5)["calib-jerk-best50"]) == 18  # round(17.5): even


def test_calibration_selections_are_written_with_their_producer(scored):
    corpus, _ = scored
    subsets = sensitivity_subsets(corpus)
    write_selections(corpus, subsets, {"keep_share": 0.9})
    reopened = Corpus.open(corpus.path)
    for name, indices in subsets.items():
        np.testing.assert_array_equal(reopened.read_selection(name), indices)
    info = {selection.name: selection for selection in reopened.selections()}
    assert info["calib-floating-best90"].producer["name"] == "calibrate"
    assert info["calib-floating-best90"].producer["config"] == {"keep_share": 0.9}


def test_score_slices_partition_the_scored_clips_best_first_within_each_cluster(store):
    rng = np.random.default_rng(3)
    s_phy = rng.uniform(50, 100, N).round(1)
    s_phy[[0, 1]] = s_phy[2]  # a tie
    s_phy[FAILED] = np.nan
    write_scores(store, synthetic_scores(), s_phy)
    clusters = np.repeat([0, 1, 2], [20, 13, 7])
    slices = score_slices(store, clusters)
    names = ["sphy-slice-00-10", *(f"sphy-slice-{10 * b}-{10 * b + 10}" for b in range(1, 10))]
    assert list(slices) == names
    together = np.concatenate(list(slices.values()))
    np.testing.assert_array_equal(np.sort(together), np.flatnonzero(np.isfinite(s_phy)))  # each exactly once
    for cluster in range(3):
        members = np.flatnonzero((clusters == cluster) & np.isfinite(s_phy))
        per_bin = [np.intersect1d(indices, members) for indices in slices.values()]
        assert max(map(len, per_bin)) - min(map(len, per_bin)) <= 1
        top = members[np.argsort(-s_phy[members], kind="stable")][: len(per_bin[0])]
        np.testing.assert_array_equal(per_bin[0], np.sort(top))  # 00-10 holds the cluster's highest scores
        for better, worse in zip(per_bin, per_bin[1:]):
            if len(better) and len(worse):
                assert s_phy[better].min() >= s_phy[worse].max()
    assert list(score_slices(store, clusters, bins=4)) == [f"sphy-slice-{a}-{b}" for a, b in
                                                          [("00", "25"), ("25", "50"), ("50", "75"), ("75", "100")]]
    with pytest.raises(LimmtError, match="one label per clip"):
        score_slices(store, clusters[:-1])


def test_clip_descriptors_are_standardised_per_dimension(store):
    descriptors = clip_descriptors(store)
    ndof = len(store.joint_names)
    assert descriptors.shape == (N, 4 * ndof)
    np.testing.assert_allclose(descriptors.mean(axis=0), 0, atol=1e-9)
    np.testing.assert_allclose(descriptors.std(axis=0), 1, rtol=1e-9)
    raw = []
    for clip in store.iter_clips():
        joints = clip.qpos[:, 7:].astype(float)
        speed = np.abs(np.diff(joints, axis=0)) * clip.fps
        raw.append(np.concatenate([joints.mean(0), joints.std(0), speed.mean(0), speed.std(0)]))
    raw = np.array(raw)
    np.testing.assert_allclose(descriptors, (raw - raw.mean(0)) / raw.std(0), atol=1e-9)


def test_a_constant_dimension_becomes_zero(tmp_path):
    clips = [make_clip(frames=10, seed=i) for i in range(4)]
    for clip in clips:
        clip.qpos[:, 7] = 0.1  # the first joint never moves in any clip
    descriptors = clip_descriptors(make_corpus(tmp_path / "c.zarr", clips))
    ndof = descriptors.shape[1] // 4
    assert np.all(descriptors[:, [0, ndof, 2 * ndof, 3 * ndof]] == 0) and np.isfinite(descriptors).all()


def test_calibrating_a_store_scored_by_the_physics_scorer(tmp_path):
    scoring = pytest.importorskip("limmt.stages.score.run")
    from limmt.pipeline.executor import InlineExecutor
    from limmt.stages.score.physics import PhysicsScorer

    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=45, seed=i) for i in range(6)])
    scoring.score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    corpus.refresh()
    calibration = calibrate(corpus)
    assert set(calibration.terms) >= set(ROLES) and calibration.valid == 6
    assert all(row.weight is None or math.isfinite(row.weight) for row in calibration.terms.values())
    yaml.safe_load(calibration.weights_block())


def test_calibrating_a_store_writes_the_subsets_and_the_slices_within_clusters(scored):
    corpus, _ = scored
    alone = calibrate_store(corpus, percentile=90, roles={"jerk": "toxic"}, selections=False)
    assert alone.selections == {} and not corpus.selections()
    assert alone.to_dict() == {**calibrate(corpus, percentile=90, roles={"jerk": "toxic"}).to_dict(),
                               "weights_block": alone.calibration.weights_block(), "selections": {}}
    done = calibrate_store(corpus, clusters=3)
    labels, _ = kmeans(clip_descriptors(corpus), 3)
    expected = {**sensitivity_subsets(corpus), **score_slices(corpus, labels)}
    assert done.selections == {name: len(indices) for name, indices in expected.items()}
    assert "calib-floating-best90" in done.selections and "sphy-slice-90-100" in done.selections
    for name, indices in expected.items():
        np.testing.assert_array_equal(corpus.read_selection(name), indices)
    producer = {info.name: info.producer for info in corpus.selections()}["sphy-slice-00-10"]
    assert producer["name"] == "calibrate" and producer["config"] == {
        "percentile": 95.0, "keep_share": 0.9, "clusters": 3, "clusters_from": "joint statistics"}
    json.dumps(done.to_dict(), allow_nan=False)


def test_a_column_to_cluster_by_may_be_one_dimensional(scored):
    corpus, _ = scored
    corpus.write_column("labels/group", np.arange(N) % 2 * 1.0, Producer(name="test", version="1"))
    done = calibrate_store(corpus, clusters=50, cluster_column="labels/group")  # at most one cluster per clip
    expected = score_slices(corpus, np.arange(N) % 2)
    assert {name: done.selections[name] for name in expected} == {name: len(v) for name, v in expected.items()}
    assert {info.name: info.producer for info in corpus.selections()}["sphy-slice-00-10"]["config"][
        "clusters_from"] == "labels/group"
    with pytest.raises(LimmtError, match="has no column 'embeddings/pae'"):
        calibrate_store(corpus, cluster_column="embeddings/pae")


@pytest.fixture(scope="module")
def hovering(tmp_path_factory) -> Corpus:
    """Six clean 5 s clips, one 30 s clip with 4 s of hovering in the middle and a 0.4 s (invalid) clip, scored."""
    scoring = pytest.importorskip("limmt.stages.score.run")
    from limmt.formats.clip import Clip
    from limmt.pipeline.executor import InlineExecutor
    from limmt.stages.score.physics import PhysicsScorer
    from tests.poses import ROBOT, standing

    long = standing(900)
    long[400:520, 2] += 0.3
    corpus = Corpus.create(tmp_path_factory.mktemp("hover") / "c.zarr", ROBOT)
    with corpus.writer() as writer:
        for i in range(6):
            still = standing(150)
            still[:, 0] += i  # stood elsewhere: the store takes the same frames once
            writer.append(Clip(name=f"still{i}", fps=30.0, qpos=still, source="test"))
        writer.append(Clip(name="hover", fps=30.0, qpos=long, source="test"))
        writer.append(Clip(name="short", fps=30.0, qpos=standing(12), source="test"))
    scoring.score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    corpus.refresh()
    return corpus


def test_per_window_the_bad_stretch_of_a_long_clip_is_not_diluted(hovering):
    per_clip, per_window = calibrate(hovering), calibrate(hovering, per="window")
    assert (per_clip.per, per_clip.windows) == ("clip", None) and per_window.per == "window"
    assert per_clip.valid == per_window.valid == 7  # the short clip failed a hard constraint
    clip_row, window_row = per_clip.terms["floating"], per_window.terms["floating"]
    assert clip_row.max == pytest.approx(120 / 900, abs=0.01)  # the clip mean: 4 s of 30
    assert window_row.max > 0.5  # a window holding most of the hover
    assert window_row.boundary > 3 * clip_row.boundary > 0
    assert window_row.weight < clip_row.weight  # so the per-window weight is lighter
    assert list(per_window.terms) == list(per_clip.terms)


def test_per_window_the_population_is_every_window_of_every_valid_clip(hovering):
    from limmt.stages.score.physics import PhysicsScorer

    valid = hovering.read_column("scores/physics/valid")
    lengths, fps = hovering.clip_column("length"), hovering.clip_column("fps")

    def window_count(scorer: PhysicsScorer) -> int:
        return sum(len(scorer.window_starts(int(lengths[i]), float(fps[i]))) for i in np.flatnonzero(valid))

    calls = []
    calibration = calibrate(hovering, per="window", on_clip=lambda done, total: calls.append((done, total)))
    assert calibration.windows == window_count(PhysicsScorer()) == 6 * 2 + 27
    assert all(row.count == calibration.windows for row in calibration.terms.values())
    assert calls == [(done, 7) for done in range(8)]
    assert calibration.weights_block().startswith(f"# physics weights calibrated from 39 windows of 7 valid clips of "
                                                  f"{hovering.path}:")
    data = calibration.to_dict()
    assert (data["per"], data["windows"]) == ("window", 39)
    json.dumps(data, allow_nan=False)
    shorter = PhysicsScorer(PhysicsConfig(windows={"length_s": 2.0}))  # the scorer's windows are the ones counted
    assert calibrate(hovering, per="window", scorer=shorter).windows == window_count(shorter) > 39


def test_per_must_be_clip_or_window(scored):
    corpus, _ = scored
    with pytest.raises(LimmtError, match="unknown per 'frame'; choose one of: clip, window"):
        calibrate(corpus, per="frame")
