from __future__ import annotations

import limmt_example
import numpy as np

from limmt.formats import Corpus
from limmt.formats.importer import import_files
from limmt.plugins import get_registry
from limmt.robot import load_robot
from limmt.testing import make_clip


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
    report = import_files([tmp_path], tmp_path / "c.zarr", registry=get_registry(), robot=load_robot())
    assert report.clips_added == 3
    assert [path.endswith("other.json") for path, _ in report.failures] == [True]
    assert Corpus.open(tmp_path / "c.zarr").summary()["sources"] == {"motion_json": 3}
