"""The per-frame traces of ``limmt view``: for one robot clip, the series Stage I's penalty terms reduce to numbers,
from a replay made the way the physics scorer makes it, with the clip's worst window and the frames that decided its
drop.

Every series is read from the scorer's own replay and the terms' own helpers (``Replay.sole_height``,
``lowest_point``, ``floor_penetration``, ``self_penetration``, :func:`limmt.robot.contact.planted_slips`,
:meth:`limmt.stages.score.terms.VelocityViolation.per_frame`), in the unit of the term it feeds, so a trace shows
what was scored, not a look-alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from limmt.robot.contact import planted_slips
from limmt.stages.score.penalty import PenaltyTerm
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.terms import Floating, FootSliding, Penetration, SelfCollision, VelocityViolation

if TYPE_CHECKING:  # the scorer's replayer loads MuJoCo when a trace is asked for, not when the server starts
    from limmt.robot.replay import Replay


@dataclass(frozen=True)
class Series:
    """One per-frame trace.

    Attributes:
        name: its key, e.g. ``sole_height/left``.
        label: what it shows, for people.
        unit: the unit of ``values`` and ``limit``.
        values: (T,) float64, one per frame; NaN where the frame has no value (a foot not planted has no slip).
        limit: the level it is judged against (drawn as a line), or None where the scorer judges it against none.
        term: the penalty term it feeds, or None.
    """

    name: str
    label: str
    unit: str
    values: np.ndarray
    limit: float | None
    term: str | None


@dataclass(frozen=True)
class Window:
    """The clip's worst window, as the scorer found it.

    Attributes:
        start: its first frame.
        length: its frames (the clip's length when the clip is shorter than a window).
        start_s: s, its start as stored (``worst_window_start``).
        length_s: s, the window length of the scorer's config.
    """

    start: int
    length: int
    start_s: float
    length_s: float


@dataclass(frozen=True)
class Drop:
    """What dropped the clip and where.

    Attributes:
        rule: ``too short``, ``velocity`` (the hard constraint), ``clip`` (S_phy below the threshold) or ``window``
            (the worst window's S_phy below it, ``keep_rule: window``).
        term: the term that decided it (the hard constraint's, or the largest loss), None for ``too short``.
        series: the names of the series that term is measured from.
        frames: (K,) int64 the frames that term counts against the clip (within the worst window for ``window``);
            empty where it counts no single frames (``too short``, jerk, a plugin's term).
    """

    rule: str
    term: str | None
    series: tuple[str, ...]
    frames: np.ndarray


@dataclass(frozen=True)
class ClipTraces:
    """Everything ``/api/clip/<index>/traces`` answers.

    Attributes:
        frames: T.
        fps: frames per second.
        series: the traces, each of T values.
        window: the worst window, None for an unscored store (or a clip whose scoring failed).
        drop: why Stage I dropped the clip, None when it kept it or has not scored it.
    """

    frames: int
    fps: float
    series: tuple[Series, ...]
    window: Window | None
    drop: Drop | None

    def as_json(self) -> dict[str, Any]:
        """The answer as JSON-ready data (NaN left in: the caller makes it null)."""
        window = self.window
        drop = self.drop
        return {
            "frames": self.frames, "fps": self.fps,
            "series": [{"name": s.name, "label": s.label, "unit": s.unit, "limit": s.limit, "term": s.term,
                        "values": s.values.tolist()} for s in self.series],
            "window": None if window is None else {"start": window.start, "length": window.length,
                                                   "start_s": window.start_s, "length_s": window.length_s},
            "drop": None if drop is None else {"rule": drop.rule, "term": drop.term, "series": list(drop.series),
                                               "frames": drop.frames.tolist()},
        }


def clip_traces(scorer: PhysicsScorer, qpos: np.ndarray, fps: float, *, worst_window_start_s: float | None = None,
                dropped: bool = False) -> ClipTraces:
    """The traces of one clip, replayed by ``scorer`` (the one that scored the store, as it did).

    Args:
        qpos: (T, nq) the clip's frames (root position m, quaternion wxyz, joints rad).
        fps: frames per second.
        worst_window_start_s: s, the stored start of the clip's worst window; None (or NaN) for none.
        dropped: whether Stage I dropped the clip: then :attr:`ClipTraces.drop` says which term did and where.
    """
    replay = scorer.replayer.replay(qpos, fps)
    robot = scorer.robot
    terms = {term.name: term for term in scorer.terms}
    sliding, floating = terms.get("foot_sliding"), terms.get("floating")
    planted = sliding.config.contact_height if isinstance(sliding, FootSliding) else None
    series = [Series(f"sole_height/{foot}", f"sole height, {foot}", "m", replay.sole_height[:, f], planted,
                     "foot_sliding") for f, foot in enumerate(replay.foot_names)]
    series.append(Series("lowest_point", "lowest point of the robot", "m", replay.lowest_point,
                         floating.config.contact_height if isinstance(floating, Floating) else None, "floating"))
    series.append(Series("floor_penetration", "deepest floor penetration", "m", replay.floor_penetration, None,
                         "penetration"))
    if isinstance(sliding, FootSliding) and replay.length >= 2:
        slip, standing = planted_slips(replay, sliding.config.contact_height, sliding.config.max_vertical_speed)
        # dm/s, the term's unit; a foot with no planted point in a frame has no slip there.
        series += [Series(f"slip/{foot}", f"planted-foot slip, {foot}", "dm/s",
                          np.where(standing[:, f], slip[:, f] * 10.0, np.nan), None, "foot_sliding")
                   for f, foot in enumerate(replay.foot_names)]
    series.append(Series("self_penetration", "self-contact depth (summed)", "cm", replay.self_penetration * 100.0,
                         None, "self_collision"))
    excess, count = VelocityViolation.per_frame(replay, robot)
    # The frame's own mean excess over the joints past their limits: the term's reduction, one frame at a time.
    series.append(Series("joint_speed_over_limit", "joint speed over limit (mean over the joints past it)", "rad/s",
                         np.divide(excess, count, out=np.zeros_like(excess), where=count > 0),
                         scorer.config.velocity_margin, "velocity"))
    window = _window(scorer, replay.length, fps, worst_window_start_s)
    drop = _drop(scorer, replay, series, window) if dropped else None
    return ClipTraces(replay.length, float(fps), tuple(series), window, drop)


def _window(scorer: PhysicsScorer, frames: int, fps: float, start_s: float | None) -> Window | None:
    """The worst window from its stored start, its length as :meth:`PhysicsScorer.replay_windows` takes it."""
    if start_s is None or not np.isfinite(start_s):
        return None
    length = min(scorer.window_frames(fps), frames)
    return Window(int(round(start_s * fps)), length, float(start_s), scorer.config.windows.length_s)


def _drop(scorer: PhysicsScorer, replay: Replay, series: list[Series], window: Window | None) -> Drop | None:
    """Which rule and term dropped the clip, decided as :meth:`PhysicsScorer.score` decides it, and the frames that
    term counts against it. None when the replay passes (the store was scored with other settings)."""
    config, robot = scorer.config, scorer.robot
    terms = {term.name: term for term in scorer.terms}
    if replay.length / replay.fps < config.min_duration_s:
        return Drop("too short", None, (), np.empty(0, dtype=np.int64))
    velocity = terms.get("velocity") or VelocityViolation()
    if velocity(replay, robot) > config.velocity_margin:
        return _decided("velocity", velocity, scorer, replay, series, 0, replay.length)
    losses = {name: term.weight * term(replay, robot) for name, term in terms.items()}
    if 100.0 - sum(losses.values()) < config.threshold:
        return _decided("clip", terms[max(losses, key=losses.__getitem__)], scorer, replay, series, 0, replay.length)
    if config.keep_rule == "window" and window is not None:
        start = np.array([window.start])
        # As the scorer weighs a window: each term's own windows(), not a cut replay.
        losses = {name: term.weight * float(term.windows(replay, robot, start, window.length)[0])
                  for name, term in terms.items()}
        if 100.0 - sum(losses.values()) < config.threshold:
            return _decided("window", terms[max(losses, key=losses.__getitem__)], scorer, replay, series,
                            window.start, window.start + window.length)
    return None


def _decided(rule: str, term: PenaltyTerm, scorer: PhysicsScorer, replay: Replay, series: list[Series], start: int,
             stop: int) -> Drop:
    """The drop by ``term`` over frames ``start`` to ``stop`` (the clip, or its worst window): the frames there that
    it counts against the clip."""
    counted = _counted(term, scorer, replay, start, stop)
    frames = np.flatnonzero(counted) if counted is not None else np.empty(0, dtype=np.int64)
    return Drop(rule, term.name, tuple(s.name for s in series if s.term == term.name), frames.astype(np.int64))


def _counted(term: PenaltyTerm, scorer: PhysicsScorer, replay: Replay, start: int, stop: int) -> np.ndarray | None:
    """(T,) bool: the frames from ``start`` to ``stop`` that ``term`` counts against them, or None for a term that
    counts no single frames (jerk, a plugin's).

    Floating counts the frames of unsupported stretches longer than its ``window_s``, cut to the frames as its
    windows are; penetration and self collision the frames with any depth; velocity the frames with a joint past its
    limit; foot sliding, a median, the planted frames slipping at least that median (the half it is set by)."""
    inside = np.zeros(replay.length, dtype=bool)
    inside[start:stop] = True
    if isinstance(term, Floating):
        airborne = inside & (replay.lowest_point > term.config.contact_height)
        edges = np.diff(np.concatenate([[0], airborne.astype(np.int8), [0]]))
        counted = np.zeros(replay.length, dtype=bool)
        for first, last in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            if last - first > term.config.window_s * replay.fps:
                counted[first:last] = True
        return counted
    if isinstance(term, Penetration):
        return inside & (replay.floor_penetration > 0)
    if isinstance(term, SelfCollision):
        return inside & (replay.self_penetration > 0)
    if isinstance(term, VelocityViolation):
        return inside & (term.per_frame(replay, scorer.robot)[1] > 0)
    if isinstance(term, FootSliding) and replay.length >= 2:
        median = float(term.windows(replay, scorer.robot, np.array([start]), stop - start)[0])  # dm/s
        slip, standing = planted_slips(replay, term.config.contact_height, term.config.max_vertical_speed)
        # In dm/s as the term takes it (slip × 10), so that the median's own (frame, foot) is at it, not past it.
        return inside & (standing & (slip * 10.0 >= median)).any(axis=1)
    return None
