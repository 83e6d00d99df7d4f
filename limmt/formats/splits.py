"""Train/test splits: which clips a store holds out, in ``clips/split``.

The paper trains on AMASS's training split (and its mirrored copy) and reports on the held-out test motions. AMASS's
import writes its official split (``train``, ``valid``, ``test`` by sub-dataset); any other store starts all
``train``, and :func:`assign_split` holds out a share of it. Clips are held out in groups so that what is related
never straddles the split: by default every clip of one source file together (the segments of one take, a clip and
its mirrored copy), or per ``source`` (whole datasets), or per clip (a segment or a mirrored copy still goes with its
parent clip, by ``clips/parent``).

The stages read it (:func:`split_mask`): the embedder trains on ``train`` clips, samplers choose among them, and
``track`` evaluates on the ``test`` clips Stage I keeps.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from limmt.errors import CorpusError, LimmtError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.layout import STRING

TRAIN, TEST = "train", "test"
GROUPINGS = ("file", "source", "clip")
"""What a split keeps together: every clip of one source file, of one source, or one clip with its derived copies."""


@dataclass(frozen=True)
class SplitResult:
    """What :func:`split_corpus` wrote: clips per split value, and how many groups were held out of how many."""

    counts: dict[str, int]
    test_groups: int
    groups: int
    by: str


def split_counts(corpus: Corpus) -> dict[str, int]:
    """Clips per value of ``clips/split``, most first."""
    return dict(Counter(corpus.clip_column("split").tolist()).most_common())


def split_mask(corpus: Corpus, split: str | None) -> np.ndarray:
    """(N,) bool: the clips of ``split`` (every clip for None).

    Raises:
        LimmtError: no clip has ``split``; the message gives the clips per split.
    """
    values = corpus.clip_column("split")
    if split is None:
        return np.ones(values.size, dtype=bool)
    mask = values == split
    if not mask.any():
        counts = ", ".join(f"{name} {count:,}" for name, count in split_counts(corpus).items()) or "no clips"
        raise LimmtError(f"{corpus.path} has no {split!r} clips (clips per split: {counts}); split it with "
                         f"`limmt corpus split {corpus.path} --test 0.2` or choose another split")
    return mask


def group_keys(corpus: Corpus, by: str) -> np.ndarray:
    """(N,) the key of each clip's group under grouping ``by`` (see :data:`GROUPINGS`): its file, its source, or the
    clip it derives from (``clips/parent`` of a segment or a mirrored copy, else its own id), which also stands in for
    a file a clip does not name."""
    if by not in GROUPINGS:
        raise UnknownChoiceError("split grouping", by, GROUPINGS)
    if by == "source":
        return corpus.clip_column("source")
    ids = corpus.clip_column("clip_id")
    try:
        origins = np.where(corpus.clip_column("parent") != "", corpus.clip_column("parent"), ids)
    except LimmtError:  # a store of clips of its own
        origins = ids
    if by == "clip":
        return origins
    files = corpus.clip_column("file")
    return np.where(files != "", files, origins)


def assign_split(keys: np.ndarray, test: float, seed: int) -> tuple[np.ndarray, int, int]:
    """(N,) ``train``/``test`` per clip, holding out whole groups (clips with equal ``keys``) until the test share of
    the clips is as near ``test`` as whole groups allow; the groups are taken in an order shuffled by ``seed``. Also
    the number of test groups and of groups.

    Raises:
        LimmtError: ``test`` not in (0, 1), or fewer than two groups.
    """
    if not 0 < test < 1:
        raise LimmtError(f"the test share must lie in (0, 1), got {test:g}")
    groups, inverse, sizes = np.unique(keys, return_inverse=True, return_counts=True)
    if groups.size < 2:
        raise LimmtError(f"the clips form {groups.size} group: nothing to hold out; split by a finer grouping")
    target = test * keys.size
    held = np.zeros(groups.size, dtype=bool)
    count = 0
    # A group goes to test when it brings the count nearer the target, so one large group cannot overshoot it.
    for group in np.random.default_rng(seed).permutation(groups.size).tolist():
        if abs(count + sizes[group] - target) < abs(count - target):
            held[group] = True
            count += int(sizes[group])
    if not held.any():  # every group is larger than twice the target: hold out the smallest
        held[int(np.argmin(sizes))] = True
    return np.where(held[inverse], TEST, TRAIN).astype(STRING), int(held.sum()), int(groups.size)


def split_corpus(corpus: Corpus, test: float, *, by: str = "file", seed: int = 0, force: bool = False) -> SplitResult:
    """Hold out about ``test`` of a writable ``corpus``'s clips as ``test`` (the rest ``train``), in groups ``by``
    (see :func:`assign_split`), and write ``clips/split``.

    Raises:
        CorpusError: the store already holds a split (values other than ``train``, e.g. AMASS's official one) and
            ``force`` is not given.
        LimmtError: as :func:`assign_split`.
        UnknownChoiceError: ``by`` is not one of :data:`GROUPINGS`.
    """
    existing = {name: count for name, count in split_counts(corpus).items() if name != TRAIN}
    if existing and not force:
        held = ", ".join(f"{count:,} {name}" for name, count in existing.items())
        raise CorpusError(f"{corpus.path} already holds a split ({held} clips; AMASS's import writes its official "
                          f"one); give --force to replace it")
    values, test_groups, groups = assign_split(group_keys(corpus, by), test, seed)
    corpus.write_clip_column("split", values, {"action": "split", "test": test, "by": by, "seed": seed})
    return SplitResult(split_counts(corpus), test_groups, groups, by)
