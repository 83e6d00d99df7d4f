"""Issue 18, "Tracebacks where a one-line error belongs": a bad file fails alone, a full disk and Ctrl-C are one
line each, with what was committed kept."""

from __future__ import annotations

import errno
import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import zarr.storage
from click.testing import CliRunner, Result

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.importer import import_files
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.plugins import get_registry
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_corpus


def run(*args: object) -> Result:
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_item_7_a_file_whose_name_is_not_utf8_fails_alone(tmp_path):
    """7: "A non-UTF-8 file name among good files aborts the whole import at commit (`UnicodeEncodeError`)"."""
    robot = load_robot()
    folder = tmp_path / "motions"
    folder.mkdir()
    UnitreeCsv().write(make_clip(frames=20, seed=1), folder / "good.csv", robot)
    UnitreeCsv().write(make_clip(frames=20, seed=2), Path(os.fsdecode(os.fsencode(folder) + b"/bad\xff.csv")), robot)
    report = import_files([folder], tmp_path / "c.zarr", formats=get_registry().objects("formats"), robot=robot)
    assert report.clips_added == 1 and len(report.failures) == 1
    shown, reason = report.failures[0]
    assert shown.endswith("bad\ufffd.csv") and "not valid UTF-8" in reason
    shown.encode("utf-8")  # prints and serialises


class Raising:
    """Pickles as a call that raises when loaded: ``set(1, 2)`` (a TypeError, through a global the data unpickler
    allows) or ``divmod(1, 0)`` (a ZeroDivisionError, which only a trusted load runs)."""

    def __init__(self, call: tuple) -> None:
        self.call = call

    def __reduce__(self):
        return self.call


@pytest.mark.parametrize("trusted, call, raised", [(False, (set, (1, 2)), "set expected at most 1 argument"),
                                                   (True, (divmod, (1, 0)), "raised ZeroDivisionError")])
def test_item_8_a_pickle_whose_loading_raises_fails_alone(tmp_path, trusted, call, raised):
    """8: "A pickle whose loading raises outside the caught exceptions (e.g. `TypeError`) aborts the rest of the
    folder"."""
    robot = load_robot()
    folder = tmp_path / "motions"
    folder.mkdir()
    GmrPkl().write(make_clip(frames=20, seed=1), folder / "a.pkl", robot)
    (folder / "b.pkl").write_bytes(pickle.dumps({"fps": 30, "root_pos": Raising(call)}))
    GmrPkl().write(make_clip(frames=20, seed=2), folder / "c.pkl", robot)
    report = import_files([folder], tmp_path / "c.zarr", formats=get_registry().objects("formats"), robot=robot,
                          trust_pickles=trusted)
    assert report.clips_added == 2 and [Path(f).name for f, _ in report.failures] == ["b.pkl"]
    assert raised in report.failures[0][1]


def test_item_10_a_full_disk_stops_an_import_with_one_line_and_keeps_the_store(tmp_path, monkeypatch):
    """10: "Disk full: 433 lines of traceback on import"."""
    store = tmp_path / "c.zarr"
    make_corpus(store, [make_clip(frames=30, seed=seed) for seed in range(2)])
    before = Corpus.open(store).clip_column("clip_id").tolist()
    folder = tmp_path / "motions"
    folder.mkdir()
    for seed in range(3):
        UnitreeCsv().write(make_clip(frames=30, seed=10 + seed), folder / f"m{seed}.csv", load_robot())
    failed = []

    async def full(self, key, value, *args, **kwargs):
        failed.append(key)
        raise OSError(errno.ENOSPC, "No space left on device", str(self.root / key))

    monkeypatch.setattr(zarr.storage.LocalStore, "set", full)
    result = run("corpus", "import", folder, "--out", store)
    assert result.exit_code == 1 and failed
    # strip(): the progress bar, once gone, leaves a blank line where stderr is no terminal
    assert result.stderr.strip() == (f"Error: cannot write {store / failed[0]}: No space left on device; what was "
                                     f"written before is kept: free some space and run the same command again")
    with pytest.raises(OSError, match="No space left"):  # --debug: the traceback
        run("--debug", "corpus", "import", folder, "--out", store)
    monkeypatch.undo()
    assert Corpus.open(store).clip_column("clip_id").tolist() == before


def test_item_10_a_full_disk_fails_an_export_with_one_line_and_keeps_the_previous(tmp_path, monkeypatch):
    """10: "Disk full: ... a traceback on export (the store and the previous export stay intact, which is right)"."""
    store, out = tmp_path / "c.zarr", tmp_path / "out"
    make_corpus(store, [make_clip(frames=30, seed=seed) for seed in range(2)])
    assert run("corpus", "export", store, "--format", "unitree_csv", "--out", out).exit_code == 0
    previous = {path.name: path.read_bytes() for path in out.iterdir()}

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")  # as a failed write() says it: naming no file

    monkeypatch.setattr(UnitreeCsv, "write", full)
    result = run("corpus", "export", store, "--format", "unitree_csv", "--out", out)
    assert result.exit_code == 1
    assert result.stderr.strip() == (f"Error: cannot write {out}: No space left on device; what was written before "
                                     f"is kept: free some space and run the same command again")
    assert {path.name: path.read_bytes() for path in out.iterdir()} == previous
    assert sorted(path.name for path in tmp_path.iterdir()) == ["c.zarr", "out"]  # no staging folder left
    assert Corpus.open(store).n_clips == 2


def test_item_11_ctrl_c_exits_130_with_a_line_in_every_command(tmp_path, monkeypatch):
    """11: "Ctrl-C exits 1 "Aborted!" in import and embed but 130 with a message in score and apply"."""
    from limmt.formats import importer

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(importer, "import_files", interrupted)
    result = run("corpus", "import", tmp_path, "--out", tmp_path / "c.zarr")
    assert result.exit_code == 130 and "Aborted" not in result.output
    assert result.stderr.strip() == ("Interrupted: what was already written is kept; run the same command again to "
                                     "go on.")


INTERRUPT_AT_START_UP = textwrap.dedent("""
    import os, runpy, signal, sys

    class InterruptAt:
        '''Sends this process SIGINT as soon as the command line starts to import Rich: mid start-up.'''

        def find_spec(self, name, path=None, target=None):
            if name == "rich":
                os.kill(os.getpid(), signal.SIGINT)
            return None

    sys.meta_path.insert(0, InterruptAt())
    sys.argv = ["limmt", "corpus", "info", "c.zarr"]
    runpy.run_module("limmt", run_name="__main__", alter_sys=True)  # python -m limmt
""")


def test_item_11_sigint_during_start_up_exits_130_with_the_same_line(tmp_path):
    """11: "SIGINT during start-up prints `KeyboardInterrupt`"."""
    result = subprocess.run([sys.executable, "-c", INTERRUPT_AT_START_UP], cwd=tmp_path, capture_output=True,
                            text=True, timeout=60)
    assert (result.returncode, result.stdout) == (130, "")
    assert result.stderr.splitlines() == ["Interrupted: what was already written is kept; run the same command "
                                          "again to go on."]
