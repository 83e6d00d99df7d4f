"""Human corpus stores (``kind: human``): the layout, the writer, the kind checks, import routing and the CLI."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import zarr
from click.testing import CliRunner

import limmt
from limmt.cli import cli
from limmt.errors import CorpusError, LimmtError, MotionFileError
from limmt.formats import layout
from limmt.formats.clip import motion_id
from limmt.formats.corpus import BETAS, Corpus
from limmt.formats.importer import import_files
from limmt.formats.validate import validate_corpus
from limmt.human.motion import HumanMotion, Skeleton
from limmt.robot.spec import load_robot
from limmt.stages.export import export_clips
from limmt.testing import make_clip, make_corpus

SKELETON = Skeleton(name="toy", joints=("pelvis", "spine", "head", "left_hand"), parents=np.array([-1, 0, 1, 1]),
                    offsets=np.array([[0.0, 0.0, 0.9], [0.0, 0.0, 0.2], [0.0, 0.0, 0.3], [0.0, 0.2, 0.1]]))
JOINTS = len(SKELETON.joints)


def make_human(frames: int = 40, fps: float = 30.0, seed: int = 0, name: str | None = None, **labels) -> HumanMotion:
    """A deterministic human motion on SKELETON: random float64 positions and unit quaternions."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(frames, JOINTS, 4))
    fields = {"source": "toy", "file": f"/data/{name or seed}.toyh", "height": 1.7, "gender": "female",
              "betas": rng.normal(size=10), **labels}
    return HumanMotion(skeleton=SKELETON, positions=rng.normal(size=(frames, JOINTS, 3)),
                       rotations=quats / np.linalg.norm(quats, axis=2, keepdims=True), fps=fps,
                       name=name or f"human_{seed}", **fields)


def make_human_corpus(path: Path, motions: list[HumanMotion]) -> Corpus:
    corpus = Corpus.create_human(path, SKELETON)
    with corpus.writer() as writer:
        for motion in motions:
            writer.append(motion)
    return corpus


def test_create_append_and_read_back_exactly(tmp_path):
    motions = [make_human(seed=0), make_human(frames=25, fps=120.0, seed=1, height=None, gender="", betas=np.zeros(0)),
               make_human(frames=60, seed=2, betas=np.arange(16.0))]
    make_human_corpus(tmp_path / "h.zarr", motions)
    corpus = Corpus.open(tmp_path / "h.zarr")
    assert corpus.kind == "human" and corpus.format_version == "1.2"
    assert corpus.n_clips == 3 and corpus.n_frames == 125
    assert corpus.frames.shape == (125, 7 * JOINTS) and corpus._root["clips/betas"].shape == (3, BETAS)
    assert corpus.attrs["skeleton"] == {"name": "toy", "joints": list(SKELETON.joints), "parents": [-1, 0, 1, 1],
                                        "offsets": SKELETON.offsets.tolist()}
    skeleton = corpus.skeleton
    assert (skeleton.name, skeleton.joints) == (SKELETON.name, SKELETON.joints)
    np.testing.assert_array_equal(skeleton.parents, SKELETON.parents)
    np.testing.assert_array_equal(skeleton.offsets, SKELETON.offsets)
    for i, motion in enumerate(motions):
        back = corpus.read_human(i)
        assert back.positions.dtype == back.rotations.dtype == np.float32
        np.testing.assert_array_equal(back.positions, motion.positions.astype(np.float32))
        np.testing.assert_array_equal(back.rotations, motion.rotations.astype(np.float32))
        assert (back.name, back.fps, back.source, back.file, back.height, back.gender) == (
            motion.name, motion.fps, motion.source, motion.file, motion.height, motion.gender)
        np.testing.assert_array_equal(back.betas, np.pad(motion.betas, (0, BETAS - motion.betas.size)))
        assert back.skeleton is skeleton
    assert corpus.clip_column("split").tolist() == ["train"] * 3
    assert corpus.clip_column("missing_joints").tolist() == [""] * 3
    assert np.isnan(corpus.clip_column("height")[1]) and corpus.clip_column("gender")[1] == ""
    assert [m.name for m in corpus.iter_human([2, 0])] == ["human_2", "human_0"]
    assert corpus.read_human("human_1").length == 25
    assert corpus.read_human(corpus.clip_column("clip_id")[2]).name == "human_2"
    assert validate_corpus(corpus) == []


def test_the_same_motion_is_stored_once(tmp_path):
    motion = make_human(seed=3)
    corpus = make_human_corpus(tmp_path / "h.zarr", [motion])
    packed = np.concatenate([motion.positions, motion.rotations], axis=2).astype(np.float32).reshape(40, -1)
    assert corpus.clip_column("clip_id")[0] == motion_id(30.0, packed)
    with Corpus.open(tmp_path / "h.zarr", writable=True).writer(provenance={"command": "again"}) as writer:
        assert not writer.append(dataclasses.replace(motion, name="renamed", source="other"))
        assert writer.append(dataclasses.replace(motion, fps=60.0))  # another rate is another motion
        assert writer.append(make_human(seed=4), split="val")
    back = Corpus.open(tmp_path / "h.zarr")
    assert back.n_clips == 3 and back.clip_column("split").tolist() == ["train", "train", "val"]
    assert len(set(back.clip_column("clip_id").tolist())) == 3


def test_an_interrupted_writer_keeps_its_commits(tmp_path, monkeypatch):
    monkeypatch.setattr(layout, "FRAME_CHUNK", 50)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 100)
    corpus = Corpus.create_human(tmp_path / "h.zarr", SKELETON)
    motions = [make_human(frames=45, seed=i) for i in range(7)]
    with pytest.raises(KeyboardInterrupt), corpus.writer() as writer:
        for i, motion in enumerate(motions):
            writer.append(motion)
            if i == 4:
                # Two shard boundaries (100, 200) were crossed: clips ending by frame 200 are committed already.
                assert Corpus.open(tmp_path / "h.zarr").n_clips == 4
                raise KeyboardInterrupt
    back = Corpus.open(tmp_path / "h.zarr")
    assert back.n_clips == 5 and back.n_frames == 225
    np.testing.assert_array_equal(back.read_human(4).positions, motions[4].positions.astype(np.float32))
    np.testing.assert_array_equal(back.read_human(4).betas[:10], motions[4].betas)

    with Corpus.open(tmp_path / "h.zarr", writable=True).writer() as writer:
        writer.append(motions[5])
        writer.abort()
    assert Corpus.open(tmp_path / "h.zarr").n_clips == 5


def test_rows_an_interrupted_writer_left_past_the_counts_are_invisible_and_overwritten(tmp_path):
    make_human_corpus(tmp_path / "h.zarr", [make_human(frames=20, seed=0)])
    # A writer that died after writing frames and clip rows but before moving the counts.
    root = zarr.open_group(tmp_path / "h.zarr", mode="r+")
    root["frames/joints"].resize((60, 7 * JOINTS))
    root["frames/joints"][20:] = np.nan
    for name, (_, row) in layout.clip_columns("human").items():
        root[f"clips/{name}"].resize((2, *row))
    root["clips/betas"][1] = np.nan
    assert Corpus.open(tmp_path / "h.zarr").n_clips == 1
    with Corpus.open(tmp_path / "h.zarr", writable=True).writer() as writer:
        writer.append(make_human(frames=10, seed=1))
    back = Corpus.open(tmp_path / "h.zarr")
    assert back.frames.shape[0] == 30 and np.isfinite(back.read_human(1).positions).all()
    assert back._root["clips/betas"].shape == (2, BETAS) and validate_corpus(back) == []


def test_each_store_takes_only_its_own_kind(tmp_path):
    human = make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    robot = make_corpus(tmp_path / "r.zarr", [make_clip(seed=0)])
    with human.writer() as writer, pytest.raises(CorpusError, match="cannot append robot motion 'clip_1' .* "
                                                                     "holds human motion"):
        writer.append(make_clip(seed=1))
    with robot.writer() as writer, pytest.raises(CorpusError, match="cannot append human motion 'human_1' .* "
                                                                     r"holds robot motion.*Corpus\.create_human"):
        writer.append(make_human(seed=1))
    assert (Corpus.open(tmp_path / "h.zarr").n_clips, Corpus.open(tmp_path / "r.zarr").n_clips) == (1, 1)


@pytest.mark.parametrize("operation", [
    lambda c: c.read_clip(0), lambda c: c.read_clips([0]), lambda c: list(c.iter_clips()), lambda c: c.robot,
    lambda c: c.robot_name, lambda c: c.joint_names,
    lambda c: export_clips(c, "unitree_csv", c.path.parent / "out", registry=limmt.plugins.get_registry()),
])
def test_robot_operations_refuse_a_human_store(tmp_path, operation):
    corpus = make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    with pytest.raises(CorpusError, match=r"holds human motion \(toy skeleton\).*`limmt retarget`"):
        operation(corpus)


@pytest.mark.parametrize("command", [("score",), ("embed",), ("corpus", "show", "0", "--out", "x.mp4"),
                                     ("corpus", "export", "--format", "unitree_csv", "--out", "out")])
def test_robot_commands_refuse_a_human_store(tmp_path, command):
    make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    args = [command[0], *command[1:2], str(tmp_path / "h.zarr"), *command[2:]] if command[0] == "corpus" else [
        *command, str(tmp_path / "h.zarr")]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2 and "holds human motion" in result.stderr and "limmt retarget" in result.stderr


def test_human_operations_refuse_a_robot_store(tmp_path):
    corpus = make_corpus(tmp_path / "r.zarr", [make_clip(seed=0)])
    for operation in (lambda: corpus.skeleton, lambda: corpus.read_human(0), lambda: corpus.iter_human()):
        with pytest.raises(CorpusError, match=r"holds robot clips \(g1\), not human motion"):
            operation()


def _other(**changes):
    return dataclasses.replace(make_human(seed=0), **changes)


@pytest.mark.parametrize(("motion", "message"), [
    (_other(skeleton=dataclasses.replace(SKELETON, name="smpl")), "is on skeleton 'smpl'.*holds skeleton 'toy'"),
    (_other(skeleton=dataclasses.replace(SKELETON, parents=np.array([-1, 0, 1, 2]))), "match its name, joints and"),
    (_other(positions=np.zeros((40, JOINTS + 1, 3))), r"positions must be \(T, 4, 3\)"),
    (_other(positions=np.zeros((0, JOINTS, 3)), rotations=np.zeros((0, JOINTS, 4))), "with T >= 1"),
    (_other(fps=0.0), "fps must be positive"),
    (_other(positions=np.full((40, JOINTS, 3), np.nan)), "non-finite"),
    (_other(rotations=np.ones((40, JOINTS, 4))), "non-unit rotation quaternions"),
    (_other(betas=np.zeros(17)), "at most 16 finite numbers"),
    (_other(height=-1.0), "height must be positive"),
])
def test_a_motion_that_does_not_fit_the_store_is_refused(tmp_path, motion, message):
    corpus = Corpus.create_human(tmp_path / "h.zarr", SKELETON)
    with corpus.writer() as writer, pytest.raises(LimmtError, match=message):
        writer.append(motion)
    assert Corpus.open(tmp_path / "h.zarr").n_clips == 0


def test_a_malformed_skeleton_is_refused(tmp_path):
    bad = dataclasses.replace(SKELETON, parents=np.array([-1, 2, 0, 1]))
    with pytest.raises(LimmtError, match="every other joint a parent before it"):
        Corpus.create_human(tmp_path / "h.zarr", bad)
    with pytest.raises(LimmtError, match=r"offsets of shape \(3, 3\)"):
        Corpus.create_human(tmp_path / "h.zarr", dataclasses.replace(SKELETON, offsets=SKELETON.offsets[:3]))
    assert not (tmp_path / "h.zarr").exists()


def test_validate_finds_damage_in_a_human_store(tmp_path):
    path = tmp_path / "h.zarr"
    make_human_corpus(path, [make_human(frames=20, seed=i, name=f"h{i}") for i in range(3)])

    def corrupt(edit):
        edit(zarr.open_group(path, mode="r+"))
        return validate_corpus(Corpus.open(path))

    def damage_frames(root):
        block = root["frames/joints"][:]
        block[25, 2] = np.nan
        block[45:47, 7 * 2 + 3 : 7 * 2 + 7] = [0.5, 0.5, 0.5, 0.0]  # joint 2's orientation
        root["frames/joints"][:] = block

    assert corrupt(damage_frames) == ["clip 1 (h1): 1 frames with non-finite values",
                                      "clip 2 (h2): 2 frames with non-unit joint quaternions"]
    assert corrupt(lambda root: root["clips/height"].__setitem__(0, -1.0)) == [
        "clip 0 (h0): height is neither positive nor unknown (NaN)", "clip 1 (h1): 1 frames with non-finite values",
        "clip 2 (h2): 2 frames with non-unit joint quaternions"]

    def add_a_joint(root):
        root.attrs["skeleton"] = {**root.attrs["skeleton"], "joints": [*SKELETON.joints, "right_hand"]}

    problems = corrupt(add_a_joint)
    assert "frames/joints has 28 columns; skeleton 'toy' with 5 joints needs 35 (x,y,z then w,x,y,z per joint)" in (
        problems)
    assert any("has 5 joints but 4 parents" in p for p in problems)


# ---------------------------------------------------------------------------------------------------- import


class ToyHuman:
    """A human format for the tests: each ``.toyh`` file holds seeds, one per line, each a motion."""

    name = "toy_human"
    suffixes = (".toyh",)
    kind = "human"

    def sniff(self, path: Path) -> bool:
        return True

    def read_human(self, path: Path, body_models: object = None) -> list[HumanMotion]:
        try:
            seeds = [int(line) for line in path.read_text().split()]
        except ValueError:
            raise MotionFileError(path, "not a list of seeds") from None
        return [make_human(seed=seed, name=f"{path.stem}#{seed}", file=str(path), source="") for seed in seeds]


class ToyHumanPlugin:
    @limmt.hookimpl
    def register_formats(self, register):
        register(ToyHuman())


@pytest.fixture
def registry(limmt_plugin_manager):
    limmt_plugin_manager.register(ToyHumanPlugin(), name="toy-human")
    return limmt.plugins.get_registry()


def _human_files(folder: Path, **files: str) -> Path:
    folder.mkdir(exist_ok=True)
    for stem, text in files.items():
        (folder / f"{stem}.toyh").write_text(text)
    return folder


def _import(paths, store, registry, **kwargs):
    return import_files(paths, store, formats=registry.objects("formats"), robot=load_robot(), **kwargs)


def test_human_files_go_to_a_human_store(tmp_path, registry):
    folder = _human_files(tmp_path / "in", a="1\n2\n", b="3\n", broken="x\n")
    report = _import([folder], tmp_path / "h.zarr", registry, split="val")
    assert (report.files, report.clips_added, report.frames_added) == (3, 3, 120)
    assert report.failures == [(str(folder / "broken.toyh"), "not a list of seeds")]
    corpus = Corpus.open(tmp_path / "h.zarr")
    assert corpus.kind == "human" and corpus.skeleton.name == "toy"
    assert corpus.clip_column("name").tolist() == ["a#1", "a#2", "b#3"]
    assert set(corpus.clip_column("source").tolist()) == {"toy_human"}  # the format's name by default
    assert set(corpus.clip_column("split").tolist()) == {"val"}
    np.testing.assert_array_equal(corpus.read_human("b#3").positions, make_human(seed=3).positions.astype(np.float32))
    again = _import([folder], tmp_path / "h.zarr", registry)
    assert (again.clips_added, again.clips_skipped) == (0, 3)


def test_a_human_import_that_reads_nothing_creates_no_store(tmp_path, registry):
    folder = _human_files(tmp_path / "in", broken="x\n")
    assert _import([folder], tmp_path / "h.zarr", registry).clips_added == 0
    with pytest.raises(MotionFileError, match="not a list of seeds"):
        _import([folder], tmp_path / "h.zarr", registry, strict=True)
    assert not (tmp_path / "h.zarr").exists()


def test_strict_human_import_keeps_nothing_of_the_run(tmp_path, registry):
    _import([_human_files(tmp_path / "a", a="1\n")], tmp_path / "h.zarr", registry)
    with pytest.raises(MotionFileError, match="z.toyh"):
        _import([_human_files(tmp_path / "b", b="2\n", z="x\n")], tmp_path / "h.zarr", registry, strict=True)
    assert Corpus.open(tmp_path / "h.zarr").n_clips == 1


def test_kinds_are_not_mixed(tmp_path, registry):
    human = _human_files(tmp_path / "in", a="1\n")
    registry.get("formats", "unitree_csv").obj.write(make_clip(frames=30), tmp_path / "in" / "walk.csv", load_robot())
    with pytest.raises(LimmtError, match=r"cannot import human motion \(1 files of toy_human, e.g. .*a.toyh\) and "
                                         r"robot motion \(1 files of unitree_csv, e.g. .*walk.csv\) together"):
        _import([human], tmp_path / "x.zarr", registry)
    assert not (tmp_path / "x.zarr").exists()

    make_corpus(tmp_path / "r.zarr", [make_clip(seed=0)])
    with pytest.raises(LimmtError, match=r"r.zarr holds robot motion; the files hold human motion .*toy_human.*: "
                                         r"import them into a human store"):
        _import([human / "a.toyh"], tmp_path / "r.zarr", registry)
    make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    with pytest.raises(LimmtError, match=r"h.zarr holds human motion \(retarget it with `limmt retarget`\); the files "
                                         r"hold robot motion"):
        _import([human / "walk.csv"], tmp_path / "h.zarr", registry)
    assert Corpus.open(tmp_path / "r.zarr").n_clips == Corpus.open(tmp_path / "h.zarr").n_clips == 1


def test_cli_import_info_ls_and_validate_of_a_human_store(tmp_path, registry):
    def run(*args):
        return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)

    store = tmp_path / "h.zarr"
    imported = run("corpus", "import", _human_files(tmp_path / "in", a="1\n2\n"), "--out", store)
    assert imported.exit_code == 0 and "Imported 2 clips (80 frames) from 1 file" in imported.stderr
    info = json.loads(run("corpus", "info", store, "--json").output)
    assert info["kind"] == "human" and info["skeleton"] == {"name": "toy", "joints": 4} and "robot" not in info
    assert (info["clips"], info["frames"], info["fps"], info["format_version"]) == (2, 80, {"30": 2}, "1.2")
    assert "(human: toy skeleton, 4 joints)" in run("corpus", "info", store).output
    rows = json.loads(run("corpus", "ls", store, "--json").output)
    assert [(r["name"], r["length"], r["height"], r["gender"]) for r in rows] == [
        ("a#1", 40, 1.7, "female"), ("a#2", 40, 1.7, "female")]
    assert "a#2" in run("corpus", "ls", store).output
    assert run("corpus", "validate", store).exit_code == 0
    zarr.open_group(store, mode="r+")["frames/joints"][3, 0] = np.inf
    result = run("corpus", "validate", store, "--json")
    assert result.exit_code == 1 and json.loads(result.output)["problems"] == [
        "clip 0 (a#1): 1 frames with non-finite values"]
