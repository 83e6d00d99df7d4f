"""Stage II speed: PAE training throughput (windows/s) and embedding throughput (clips/s), on the CPU and on a GPU
when torch sees one, with the feature extraction alone and the ``stats`` embedder measured in the same run as
baselines.

    python benchmarks/embed.py                 # 300 synthetic clips (2-10 s at 30 fps), the default PAE settings
    python benchmarks/embed.py --clips 1000 --epochs 2

The corpus is a temporary store; every clip counts as kept. Training runs ``--epochs`` epochs over every window of
the clips; embedding runs over every clip in batches of 64, as ``limmt embed`` does.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from limmt.formats.producer import Producer
from limmt.formats.synthetic import write_corpus
from limmt.plugins.builtin.embedders import PaeEmbedder, PaeSettings, StatsEmbedder
from limmt.stages.embed.features import motion_features, windows
from limmt.stages.embed.pae import train_pae
from limmt.stages.embed.run import EMBED_BATCH

perf = time.perf_counter


def row(name: str, value: str, note: str = "") -> None:
    print(f"  {name:<44} {value:>18}   {note}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=300)
    parser.add_argument("--epochs", type=int, default=2, help="training epochs timed per device")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    workdir = Path(tempfile.mkdtemp(prefix="limmt-bench-embed-"))
    try:
        corpus = write_corpus(workdir / "corpus.zarr", args.clips, args.seed)
        corpus.write_column("scores/physics/keep", np.ones(corpus.n_clips, dtype=bool),
                            Producer(name="benchmark", version="1"))
        clips = list(corpus.iter_clips())
        frames = sum(clip.length for clip in clips)
        devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
        print(f"{len(clips)} synthetic clips, {frames:,} frames at 30 fps; torch {torch.__version__}, "
              f"{torch.get_num_threads()} CPU threads" + (f", GPU {torch.cuda.get_device_name()}" if
                                                          "cuda" in devices else ", no GPU"))
        settings = PaeSettings()
        t0 = perf()
        features = [motion_features(c.qpos, c.fps, settings.rate_hz, min_frames=settings.frames) for c in clips]
        feature_s = perf() - t0
        cut = np.concatenate([windows(f, settings.frames, settings.stride) for f in features])
        print(f"default PAE: {settings.window_s:g} s windows at {settings.rate_hz:g} Hz (T = {settings.frames}), "
              f"k = {settings.channels}, kernel {settings.kernel} frames; {len(cut):,} windows")
        row("motion features, all clips", f"{len(clips) / feature_s:,.0f} clips/s", f"{frames / feature_s:,.0f} "
            "frames/s (one core)")
        for device in devices:
            config = settings.model_copy(update={"epochs": args.epochs, "device": device})
            network = PaeEmbedder(config)._network_config
            t0 = perf()
            trained = train_pae(cut, network)
            train_s = perf() - t0
            row(f"PAE training on {device}", f"{len(cut) * args.epochs / train_s:,.0f} windows/s",
                f"{args.epochs} epochs in {train_s:.1f} s, final loss {trained.final_loss:.3f}")
        embedder = PaeEmbedder()
        embedder._trained = trained
        t0 = perf()
        for start in range(0, len(clips), EMBED_BATCH):
            embedder.embed(clips[start : start + EMBED_BATCH])
        pae_s = perf() - t0
        stats = StatsEmbedder()
        stats.fit(corpus, np.arange(corpus.n_clips))
        t0 = perf()
        for start in range(0, len(clips), EMBED_BATCH):
            stats.embed(clips[start : start + EMBED_BATCH])
        stats_s = perf() - t0
        row("PAE embedding (features, windows, encode)", f"{len(clips) / pae_s:,.0f} clips/s",
            f"{frames / pae_s:,.0f} frames/s; features are {feature_s / pae_s:.0%} of it")
        row("stats embedding (baseline)", f"{len(clips) / stats_s:,.0f} clips/s",
            f"PAE / stats = {stats_s / pae_s:.2f}")
        minutes = 4_000_000 / (frames / pae_s) / 60
        row("extrapolated: embed 4 M frames (AMASS-sized)", f"{minutes:.1f} min", "at this rate")
    finally:
        shutil.rmtree(workdir)


if __name__ == "__main__":
    main()
