"""limmt.formats.where: ``--where`` conditions over clip and derived columns, parsed with ast, never evaluated."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.synthetic import write_corpus
from limmt.formats.where import clips_where, where_columns
from tests.formats.test_human_corpus import make_human, make_human_corpus

SCORER = Producer(name="scorer", version="1", config={})


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Corpus:
    corpus = write_corpus(tmp_path_factory.mktemp("where") / "s.zarr", clips=24, seed=5)
    n = corpus.n_clips
    rng = np.random.default_rng(0)
    corpus.write_columns({"scores/physics/s_phy": rng.uniform(80, 100, n), "scores/physics/keep": rng.random(n) < 0.6,
                          "scores/physics-v2/s.phy": rng.uniform(0, 1, n)}, SCORER)
    corpus.write_column("embeddings/pae", rng.normal(size=(n, 4)), SCORER)
    splits = np.where(np.arange(n) % 3 == 0, "val", "train")
    corpus._root["clips/split"][...] = splits.astype(np.dtypes.StringDType())  # noqa: SLF001 - a second split
    return Corpus.open(corpus.path)


def column(store: Corpus, name: str) -> np.ndarray:
    return store.read_column(name) if "/" in name else store.clip_column(name)


@pytest.mark.parametrize(("expr", "expected"), [
    ('split == "train"', lambda c: column(c, "split") == "train"),
    ('labels/behaviour == "walk" and split != "val"',
     lambda c: (column(c, "labels/behaviour") == "walk") & (column(c, "split") != "val")),
    ("scores/physics/s_phy >= 95 and not scores/physics/keep",
     lambda c: (column(c, "scores/physics/s_phy") >= 95) & ~column(c, "scores/physics/keep")),
    ("length > 150 or fps == 120", lambda c: (column(c, "length") > 150) | (column(c, "fps") == 120)),
    ("not (length > 150 or scores/physics/s_phy < 85)",
     lambda c: ~((column(c, "length") > 150) | (column(c, "scores/physics/s_phy") < 85))),
    ('labels/artifact in ("none", "jitter") and labels/behaviour not in ["stand"]',
     lambda c: np.isin(column(c, "labels/artifact"), ["none", "jitter"]) & (column(c, "labels/behaviour") != "stand")),
    ("100 <= length < 200", lambda c: (column(c, "length") >= 100) & (column(c, "length") < 200)),
    ("-labels/artifact_magnitude < -0.1", lambda c: column(c, "labels/artifact_magnitude") > 0.1),
    ("scores/physics-v2/s.phy>0.5", lambda c: column(c, "scores/physics-v2/s.phy") > 0.5),
    ("scores/physics/keep", lambda c: column(c, "scores/physics/keep")),
    ('name >= "synth_000010" or start in (0, 1, 2)',
     lambda c: (column(c, "name") >= "synth_000010") | np.isin(column(c, "start"), [0, 1, 2])),
    ("True", lambda c: np.ones(c.n_clips, dtype=bool)),
    ('split == "nonesuch"', lambda c: np.zeros(c.n_clips, dtype=bool)),
])
def test_where_selects_what_numpy_selects(store: Corpus, expr: str, expected) -> None:
    mask = expected(store)
    assert 0 < mask.sum() < store.n_clips or expr in ("True", 'split == "nonesuch"')
    got = clips_where(store, expr)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, np.flatnonzero(mask))


def test_slashes_and_keywords_inside_strings_are_left_alone(store: Corpus) -> None:
    assert clips_where(store, 'labels/behaviour == "scores/physics/s_phy or 1"').size == 0
    assert clips_where(store, "labels/behaviour != 'a/b'").size == store.n_clips


def test_unknown_columns_are_errors_listing_the_available_ones(store: Corpus) -> None:
    listing = ", ".join(where_columns(store))
    assert "scores/physics/s_phy" in listing and "embeddings/pae" not in listing and "height" not in listing
    with pytest.raises(LimmtError, match=rf"unknown column 'scores/physics/nope'; columns: {listing}"):
        clips_where(store, "scores/physics/nope > 1")
    with pytest.raises(LimmtError, match="unknown column 'lenght'; columns: clip_id, name, source"):
        clips_where(store, "lenght > 1")
    with pytest.raises(LimmtError, match=r"embeddings/pae has rows of \(4,\) values; --where takes \(N,\) columns"):
        clips_where(store, "embeddings/pae > 0")


@pytest.mark.parametrize(("expr", "message"), [
    ('__import__("os").system("true")', "a function call is not allowed"),
    ("().__class__", "attribute access is not allowed"),
    ("source.upper", "attribute access is not allowed"),
    ("length + 1 > 3", "arithmetic is not allowed"),
    ("length[0] > 3", "indexing is not allowed"),
    ("(lambda: 1)()", "a function call is not allowed"),
    ("length if fps else fps", "if-else is not allowed"),
    ("length is None", "is is not allowed"),
    ("length > None", "the constant None is not allowed"),
    ("length in (1, fps)", "in takes constants only, not fps"),
    ("length in fps", r"in takes a tuple or list of constants"),
    ('source == 3', "cannot compare source \\(strings\\) with 3 \\(numbers\\)"),
    ('length in ("a", 1)', "mixes strings and numbers"),
    ("not source", 'the operand of not must be a condition, but source is strings; compare it, e.g. source != ""'),
    ("length and fps > 3", "each side of and must be a condition, but length is numbers"),
    ("length", "the expression must be a condition"),
    ("~scores/physics/keep", "~ is not allowed"),
])
def test_anything_outside_the_language_is_refused(store: Corpus, expr: str, message: str) -> None:
    with pytest.raises(LimmtError, match=message):
        clips_where(store, expr)


def test_a_syntax_error_points_at_the_expression(store: Corpus) -> None:
    with pytest.raises(LimmtError) as error:
        clips_where(store, 'scores/physics/s_phy >= 95 and and split == "x"')
    lines = str(error.value).splitlines()
    assert lines[0] == "--where (column 32): invalid syntax"
    assert lines[1] == '  scores/physics/s_phy >= 95 and and split == "x"'
    assert lines[2] == "  " + " " * 31 + "^"
    with pytest.raises(LimmtError, match=r"\(column 11\): invalid syntax: unterminated string literal"):
        clips_where(store, 'source == "amass')
    with pytest.raises(LimmtError, match=r"\(column 9\): invalid syntax\n  length >\n {10}\^"):
        clips_where(store, "length >")
    np.testing.assert_array_equal(clips_where(store, "length > 150\n\tor fps == 120"),
                                  clips_where(store, "length > 150 or fps == 120"))


def test_an_unknown_height_compares_false(tmp_path: Path) -> None:
    human = make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0, height=1.8), make_human(seed=1, height=None),
                                                    make_human(seed=2, height=1.5, gender="male")])
    np.testing.assert_array_equal(clips_where(human, "height > 1.6"), [0])
    np.testing.assert_array_equal(clips_where(human, "not height > 1.6"), [1, 2])
    np.testing.assert_array_equal(clips_where(human, 'gender == "male" or height < 1.6'), [2])


def test_an_error_names_the_eleventh_column_as_written(tmp_path: Path) -> None:
    # The eleventh column path stands in as `_limmt_column_10` while parsing; the message must not read it as the
    # second one's placeholder followed by a 0.
    corpus = write_corpus(tmp_path / "s.zarr", clips=4, seed=0)
    corpus.write_columns({f"extra/c{i}": np.arange(4.0) for i in range(10)}, SCORER)
    conditions = [f"extra/c{i} >= 0" for i in range(10)] + ['-labels/behaviour == 1']
    with pytest.raises(LimmtError, match=r"unary minus takes a number, not labels/behaviour\n"):
        clips_where(Corpus.open(corpus.path), " and ".join(conditions))
