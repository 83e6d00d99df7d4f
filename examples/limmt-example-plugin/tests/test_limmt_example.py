from __future__ import annotations

import json

import limmt_example
import numpy as np

from limmt.plugin_api import Corpus, get_registry, load_robot
from limmt.testing import invoke, make_clip


def test_the_format_registers_and_round_trips(limmt_plugin_manager, tmp_path):
    limmt_plugin_manager.register(limmt_example, name="example")
    fmt = get_registry().get("formats", "motion_json").obj
    clip = make_clip(frames=40, seed=3)
    fmt.write(clip, tmp_path / "walk.json", load_robot())
    (back,) = fmt.read(tmp_path / "walk.json", load_robot())
    np.testing.assert_array_equal(back.qpos, clip.qpos)


def test_corpus_import_reads_it_like_a_built_in(limmt_plugin_manager, tmp_path):
    limmt_plugin_manager.register(limmt_example, name="example")
    fmt = get_registry().get("formats", "motion_json").obj
    for seed in range(3):
        fmt.write(make_clip(frames=30, seed=seed), tmp_path / f"m{seed}.json", load_robot())
    (tmp_path / "other.json").write_text('{"unrelated": true}')
    result = invoke(["corpus", "import", tmp_path, "--out", tmp_path / "c.zarr", "--json"])
    assert result.exit_code == 1, result.output  # one file is not a motion: reported, the rest imported
    report = json.loads(result.stdout)
    assert report["clips_added"] == 3
    assert [failure["path"].endswith("other.json") for failure in report["failures"]] == [True]
    assert Corpus.open(tmp_path / "c.zarr").summary()["sources"] == {"motion_json": 3}
