"""Issue 18, "Races": one `limmt apply` per run directory, and no pool worker outliving its parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from limmt.errors import CorpusLockedError
from limmt.formats.lock import WriterLock
from limmt.pipeline.apply import apply


def test_item_5_one_apply_at_a_time_in_a_run_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """5: "`limmt apply` has no lock: a second apply on the same run dir re-runs a step the first is still running"."""
    monkeypatch.chdir(tmp_path)  # the run directory, runs/spec, is relative to the working directory
    spec = tmp_path / "spec.yaml"
    spec.write_text("corpus:\n  source: {type: synthetic, clips: 3, seed: 0}\n")
    Path("runs").mkdir()
    with WriterLock(Path("runs/spec")), pytest.raises(CorpusLockedError, match=r"runs/spec is being written by "
                                                                                r"another process \(pid \d+"):
        apply(spec)
    assert not Path("runs/spec/limmt.lock").exists()  # nothing was started
    assert [step.action for step in apply(spec, dry_run=True)[0].steps] == ["would run"]
    assert [step.action for step in apply(spec)[0].steps] == ["ran"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_item_6_pool_workers_do_not_outlive_a_killed_parent(tmp_path: Path) -> None:
    """6: "SIGKILL of `score` or `apply` leaves the pool workers and the resource tracker running (parent pid 1)"."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent("""
        import os, time
        from limmt.pipeline.executor import LocalExecutor

        def worker_pid(_):
            time.sleep(0.05)  # so that both workers take tasks
            return os.getpid()

        if __name__ == "__main__":
            pool = LocalExecutor(workers=2)
            print(" ".join(map(str, sorted({pid for _, pid in pool.imap(worker_pid, list(range(8)))}))), flush=True)
            time.sleep(60)
    """))
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = [int(pid) for pid in parent.stdout.readline().split()]
    pids = _children(parent.pid)
    assert workers and parent.pid not in workers
    assert set(workers) < set(pids)  # and multiprocessing's resource tracker
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(pid) for pid in pids):
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in pids)


def _children(parent: int) -> list[int]:
    """The processes whose parent is ``parent``, from /proc."""
    children = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().split(")")[-1].split()
        except OSError:  # gone since the listing
            continue
        if int(fields[1]) == parent:
            children.append(int(stat.parent.name))
    return children


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie is dead, only not yet reaped by its (new) parent
        return stat.read().split(")")[-1].split()[0] != "Z"
