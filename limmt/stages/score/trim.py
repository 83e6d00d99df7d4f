"""Salvage: a store of the good stretches of a corpus's clips, cut where the physics scorer's windows fail.

Neither the paper nor PHC keeps part of a clip: a long take with one bad stretch is dropped whole, or kept with it.
:func:`trim_corpus` scores every window of every clip (:meth:`PhysicsScorer.windows`), takes out the frames of
each window below the threshold, and keeps each remaining stretch at least ``min_frames`` long as a clip of its own
in a segment store (:mod:`limmt.formats.segments`: the parent's frames shared, ``clips/parent`` and
``clips/parent_start`` recorded). A clip without a failing window comes through whole.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from limmt.formats.corpus import Corpus
from limmt.formats.segments import Segment, write_segments
from limmt.stages.score.physics import PhysicsScorer


def good_stretches(frames: int, starts: np.ndarray, s_phy: np.ndarray, length: int, threshold: float,
                   min_frames: int) -> list[tuple[int, int]]:
    """(start, stop) of each run of frames (of ``frames``) that no window below ``threshold`` covers, at least
    ``min_frames`` long; windows of ``length`` frames from ``starts`` (W,) with their (W,) ``s_phy``."""
    failing = starts[s_phy < threshold]
    bad = np.zeros(frames + 1, dtype=np.int64)  # +1 where a failing window begins, -1 where it ends
    np.add.at(bad, failing, 1)
    np.add.at(bad, np.minimum(failing + length, frames), -1)
    good = np.cumsum(bad[:frames]) == 0
    edges = np.diff(np.concatenate([[0], good.astype(np.int8), [0]]))
    runs = zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True)
    return [(a, b) for a, b in runs if b - a >= min_frames]


def trim_corpus(corpus: Corpus, path: str | Path, scorer: PhysicsScorer | None = None, *,
                min_frames: int | None = None, provenance: dict | None = None,
                on_clip: Callable[[int], None] | None = None) -> Corpus:
    """The good stretches of ``corpus``'s clips as a segment store at ``path``; ``min_frames`` defaults to one
    window of the scorer's at the clips' frame rate. ``on_clip`` is called with the clips done so far."""
    scorer = scorer or PhysicsScorer()
    pieces = []
    for index, clip in enumerate(corpus.iter_clips()):
        windows = scorer.windows(clip)
        least = min_frames if min_frames is not None else scorer.window_frames(clip.fps)
        pieces += [Segment(index, a, b) for a, b in good_stretches(clip.length, windows.starts, windows.s_phy,
                                                                   windows.length, scorer.config.threshold, least)]
        if on_clip is not None:
            on_clip(index + 1)
    details = {"threshold": scorer.config.threshold, "min_frames": min_frames, **(provenance or {})}
    return write_segments(corpus, path, pieces, action="trim", details=details)
