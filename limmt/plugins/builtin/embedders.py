"""The built-in embedders: ``pae``, the paper's Periodic Autoencoder (§3.2), and ``stats``, a cheap baseline for
ablations."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

import limmt
from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.plugins.hookspecs import Register
from limmt.robot.spec import ROOT_DIM
from limmt.stages.embed.embedder import Embedder, FitProgress
from limmt.stages.embed.features import feature_count, frames_at, motion_features, window_count, window_starts, windows
from limmt.stages.embed.pae_config import PAEConfig

if TYPE_CHECKING:  # the network (and torch) is imported when a model is fitted or loaded, not to read a spec
    from limmt.stages.embed.pae import TrainedPAE


class StatsConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    rate_hz: float = Field(30.0, gt=0, description="Hz: clips are resampled to this rate first")
    dimension: int = Field(16, ge=1, description="D, as the PAE's 2k, so the two are interchangeable downstream")


class StatsEmbedder(Embedder):
    """Per joint, the mean speed and the standard deviation of the velocity over the clip (2n numbers), standardised
    over the training clips and projected on their first D principal components. No notion of rhythm or phase: the
    baseline the PAE has to beat."""

    name = "stats"
    version = "1"
    description = "joint-velocity statistics reduced by PCA (a baseline)"
    Config = StatsConfig
    suffix = ".npz"

    def __init__(self, config: StatsConfig | None = None, robot: Any = "g1") -> None:
        super().__init__(config, robot)
        self._mean = self._scale = self._components = None

    @property
    def dimension(self) -> int:
        return self.config.dimension

    def _statistics(self, clips: Sequence[Clip]) -> np.ndarray:
        """(len(clips), 2n) mean |q̇| and std q̇ per joint."""
        rows = []
        for clip in clips:
            features = motion_features(clip.qpos, clip.fps, self.config.rate_hz, min_frames=2)
            n = clip.qpos.shape[1] - ROOT_DIM
            velocity = features[:, n : 2 * n].astype(np.float64)
            rows.append(np.concatenate([np.abs(velocity).mean(axis=0), velocity.std(axis=0)]))
        return np.array(rows)

    def fit(self, corpus: Corpus, clips: np.ndarray, on_progress: FitProgress | None = None) -> dict[str, Any]:
        raw = self._statistics(list(corpus.iter_clips(clips)))
        self._mean = raw.mean(axis=0)
        self._scale = np.where(raw.std(axis=0) > 1e-9, raw.std(axis=0), 1.0)
        _, singular, vt = np.linalg.svd((raw - self._mean) / self._scale, full_matrices=False)
        components = np.zeros((self.dimension, raw.shape[1]))
        rank = min(self.dimension, vt.shape[0])
        components[:rank] = vt[:rank]  # fewer training clips than D: the missing components stay 0
        self._components = components
        variance = singular**2
        explained = float(variance[:rank].sum() / variance.sum()) if variance.sum() > 0 else 1.0
        if on_progress is not None:
            on_progress("pca", 1, 1, None)
        return {"explained_variance": explained}

    def save(self, path: Path) -> None:
        temporary = path.with_name(path.name + ".tmp.npz")
        np.savez(temporary, mean=self._mean, scale=self._scale, components=self._components,
                 config=np.array(json.dumps(self.config.model_dump(mode="json"), sort_keys=True)))
        os.replace(temporary, path)

    def load(self, path: Path) -> dict[str, Any]:
        try:
            with np.load(path, allow_pickle=False) as saved:
                config = json.loads(str(saved["config"]))
                mean, scale, components = saved["mean"], saved["scale"], saved["components"]
        except (OSError, ValueError, KeyError) as error:
            raise LimmtError(f"{path} is not a model of the stats embedder: {error}") from None
        if config != self.config.model_dump(mode="json"):
            raise LimmtError(f"{path} was made with other settings ({config}); train again with --retrain")
        self._mean, self._scale, self._components = mean, scale, components
        return {}

    def embed(self, clips: Sequence[Clip]) -> np.ndarray:
        if self._components is None:
            raise LimmtError("the stats embedder has no model yet: fit or load one first")
        return (self._statistics(clips) - self._mean) / self._scale @ self._components.T


class PaeSettings(PAEConfig):
    max_windows: int = Field(50_000, ge=1, description="training windows at most: drawn uniformly (by the seed) "
                                                        "from every window of the kept clips when there are more")


class PaeEmbedder(Embedder):
    """The paper's Harmonic Motion Embedding: a Periodic Autoencoder (:mod:`limmt.stages.embed.pae`) trained on windows
    of the kept clips' motion features (:mod:`limmt.stages.embed.features`); a clip's embedding is the mean over its
    windows of ``[A_w, F_w]``, D = 2k (amplitudes in latent units, then frequencies in Hz).

    Windows start every ``stride_s`` seconds, and one more ends flush with the clip's end. A clip shorter than one
    window is one window, padded by holding its first and last poses (see ``motion_features``).
    """

    name = "pae"
    version = "1"
    description = "Periodic Autoencoder amplitudes and frequencies, averaged over windows (paper §3.2)"
    Config = PaeSettings
    suffix = ".pt"

    def __init__(self, config: PaeSettings | None = None, robot: Any = "g1") -> None:
        super().__init__(config, robot)
        self._trained: TrainedPAE | None = None

    @property
    def dimension(self) -> int:
        return 2 * self.config.channels

    @property
    def _network_config(self) -> PAEConfig:
        return PAEConfig.model_validate(self.config.model_dump(exclude={"max_windows"}))

    def _features(self, clip: Clip) -> np.ndarray:
        return motion_features(clip.qpos, clip.fps, self.config.rate_hz, min_frames=self.config.frames)

    def fit(self, corpus: Corpus, clips: np.ndarray, on_progress: FitProgress | None = None) -> dict[str, Any]:
        config = self.config
        length, stride, rate = config.frames, config.stride, config.rate_hz
        fps, frames = corpus.clip_column("fps")[clips], corpus.clip_column("length")[clips]
        counts = np.array([window_count(max(frames_at(int(n), float(f), rate), length), length, stride)
                           for n, f in zip(frames, fps)])
        total = int(counts.sum())
        chosen = np.arange(total)
        if total > config.max_windows:
            chosen = np.sort(np.random.default_rng(config.seed).choice(total, config.max_windows, replace=False))
        first = np.concatenate([[0], np.cumsum(counts)])
        cut = np.empty((chosen.size, feature_count(self.robot.ndof), length), dtype=np.float32)
        filled = 0
        for number, clip in enumerate(corpus.iter_clips(clips)):
            lo, hi = np.searchsorted(chosen, [first[number], first[number + 1]])
            if hi > lo:
                features = self._features(clip)
                starts = window_starts(features.shape[0], length, stride)[chosen[lo:hi] - first[number]]
                cut[filled : filled + hi - lo] = windows(features, length, stride, starts)
                filled += hi - lo
            if on_progress is not None:
                on_progress("cutting windows", number + 1, len(clips), None, unit="clips")
        epochs, batches = config.epochs, -(-chosen.size // config.batch_size)

        def batch_done(done: int, count: int, loss: float) -> None:
            # In windows trained on over all epochs (a short last batch counts what it holds), for a windows/s rate.
            epoch, batch = divmod(done - 1, batches)
            trained = epoch * chosen.size + min((batch + 1) * config.batch_size, chosen.size)
            if on_progress is not None:
                on_progress(f"epoch {epoch + 1}/{epochs}", trained, epochs * chosen.size, loss, unit="windows")

        from limmt.stages.embed.pae import train_pae

        self._trained = train_pae(cut, self._network_config, on_batch=batch_done)
        # Named to read as table rows (`limmt embed` prints the keys): the sample trained on, then all there were.
        return {"windows_trained_on": int(chosen.size), "windows_in_training_clips": total,
                "final_loss": self._trained.final_loss, "losses": self._trained.losses}

    def save(self, path: Path) -> None:
        self._model.save(path)

    def load(self, path: Path) -> dict[str, Any]:
        from limmt.stages.embed.pae import TrainedPAE

        trained = TrainedPAE.load(path)
        mine, theirs = (c.model_dump(exclude={"device"}) for c in (self._network_config, trained.config))
        if mine != theirs:
            differing = ", ".join(f"{key} {theirs[key]!r}" for key in mine if mine[key] != theirs.get(key))
            raise LimmtError(f"{path} was trained with other settings ({differing}); train again with --retrain or "
                             f"name another --checkpoint")
        if trained.features != feature_count(self.robot.ndof):
            raise LimmtError(f"{path} reads {trained.features} features; {self.robot.name} clips have "
                             f"{feature_count(self.robot.ndof)}")
        self._trained = trained
        return {"final_loss": trained.final_loss, "losses": trained.losses}

    @property
    def _model(self) -> TrainedPAE:
        if self._trained is None:
            raise LimmtError("the pae embedder has no model yet: fit or load one first")
        return self._trained

    def embed(self, clips: Sequence[Clip]) -> np.ndarray:
        model, config = self._model, self.config
        cut = [windows(self._features(clip), config.frames, config.stride) for clip in clips]
        amplitude, frequency = model.encode(np.concatenate(cut))
        owner = np.repeat(np.arange(len(clips)), [len(w) for w in cut])
        count = np.bincount(owner, minlength=len(clips))[:, None]
        per_clip = [np.add.reduceat(values, np.concatenate([[0], np.cumsum(count[:-1, 0])]), axis=0) / count
                    for values in (amplitude, frequency)]
        return np.concatenate(per_clip, axis=1)


@limmt.hookimpl
def register_embedders(register: Register) -> None:
    for embedder in (PaeEmbedder, StatsEmbedder):
        register(embedder)
