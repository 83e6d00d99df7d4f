"""A third-party scorer drives Stage III: installed as a distribution with a ``limmt`` entry point and declaring the
roles of its columns, it decides through ``limmt apply`` what Stage II trains on and what WFPS chooses from, including
clips the physics scorer would drop."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from limmt.formats.corpus import Corpus
from limmt.stages.score.physics import PhysicsScorer
from tests.plugin_helpers import install_fake_plugin

LENIENT = """
    import zlib

    from limmt.plugin_api import Scorer, hookimpl

    class Lenient(Scorer):
        '''Keeps the clips whose name hashes even, whatever their physics.'''
        name = "lenient"
        roles = {"keep": "scores/lenient/keep", "score": "scores/lenient/score"}

        def columns(self):
            return {"scores/lenient/keep": bool, "scores/lenient/score": float}

        def score(self, clip):
            digest = zlib.crc32(clip.name.encode())
            return {"scores/lenient/keep": digest % 2 == 0, "scores/lenient/score": float(digest % 1000)}

    @hookimpl
    def register_scorers(register):
        register(Lenient)
"""


def test_a_plugin_scorer_decides_what_wfps_chooses_from(tmp_path: Path) -> None:
    site = tmp_path / "site"
    install_fake_plugin(site, "limmt-lenient", "limmt_lenient", LENIENT)
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"run_dir: {tmp_path / 'run'}\n"
                    "corpus: {source: {type: synthetic, clips: 60, seed: 5, artifact_share: 0.5}}\n"
                    "executor: {type: local, workers: 1}\n"
                    "score: {type: lenient}\n"
                    "embed: {type: stats}\n"
                    "select: {main: {type: wfps, ratio: 0.5}}\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-m", "limmt", "apply", str(spec), "--json"], capture_output=True,
                          text=True, env=env, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    assert {step["name"] for run in json.loads(done.stdout)["runs"] for step in run["steps"]} >= {"score", "embed",
                                                                                               "select.main"}
    corpus = Corpus.open(tmp_path / "run" / "corpus.zarr")
    columns = {info.path: info for info in corpus.columns()}
    assert not any(path.startswith("scores/physics/") for path in columns)  # the physics scorer never ran
    kept = np.flatnonzero(corpus.read_column("scores/lenient/keep"))
    chosen = corpus.read_selection("main")
    assert 0 < kept.size < corpus.n_clips and chosen.size == round(0.5 * kept.size)
    assert set(chosen.tolist()) <= set(kept.tolist())
    assert columns["embeddings/stats"].producer["config"]["trained_on"] == kept.size
    physics = PhysicsScorer()
    dropped_by_physics = [int(i) for i, clip in zip(chosen, corpus.iter_clips(chosen), strict=True)
                          if not physics.score(clip)["scores/physics/keep"]]
    assert dropped_by_physics, "the selection should hold clips only the plugin's scorer keeps"
