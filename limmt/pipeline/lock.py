"""The run record ``limmt.lock``: the spec's hash, limmt and plugin versions, and per step its key, config hash,
inputs, outputs, status and timings; rewritten atomically after every step."""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any

import limmt
from limmt.errors import LimmtError
from limmt.pipeline.plan import Run
from limmt.plugins import get_plugin_manager

LOCK_NAME = "limmt.lock"


def read_lock(run_dir: Path) -> dict[str, Any]:
    """The run record in ``run_dir`` (an empty one when there is none or it cannot be read)."""
    path = run_dir / LOCK_NAME
    try:
        lock = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return lock if isinstance(lock, dict) else {}


def write_lock(run: Run) -> None:
    run.run_dir.mkdir(parents=True, exist_ok=True)
    run.lock["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    temporary = run.run_dir / (LOCK_NAME + ".tmp")
    temporary.write_text(json.dumps(run.lock, indent=2, default=str) + "\n")
    os.replace(temporary, run.run_dir / LOCK_NAME)  # a reader never sees half a record


def plugin_versions() -> list[dict[str, str]]:
    pm = get_plugin_manager()
    return [{"plugin": name, "package": package, "version": version}
            for name, (package, version) in sorted(pm.origins.items())]


def new_lock(run: Run, spec_path: Path, text: str) -> dict[str, Any]:
    old = read_lock(run.run_dir)
    return {"limmt_version": limmt.__version__,
            "spec": {"path": str(spec_path), "sha256": hashlib.sha256(text.encode()).hexdigest()},
            "run_dir": str(run.run_dir), "store": str(run.store), "view_of": str(run.base) if run.base else None,
            "sweep": {"label": run.label, "values": run.values} if run.label else None,
            "plugins": plugin_versions(), "stages": old.get("stages", {})}


def locate_run(run: Path) -> tuple[Path, dict[str, Any] | None, Path]:
    """What ``limmt report RUN`` reads: ``(store, lock, default out)`` for a run directory of ``limmt apply``
    (holding ``limmt.lock``) or for a corpus store (no lock; the report goes beside it as ``<store>.report.html``)."""
    run = Path(run)
    lock_file = run / LOCK_NAME
    if lock_file.is_file():
        try:
            lock = json.loads(lock_file.read_text(encoding="utf-8"))
            store = Path(lock["store"])
        except (ValueError, KeyError, TypeError) as error:
            raise LimmtError(f"{lock_file}: not a limmt run record (JSON with a 'store' key): {error}") from None
        # apply records the store relative to where it ran; from elsewhere, try it relative to the run directory.
        if not store.is_absolute() and not store.exists() and (run / store).exists():
            store = run / store
        return store, lock, run / "report.html"
    if (run / "zarr.json").is_file():
        return run, None, run.with_name(run.name + ".report.html")
    if not run.exists():
        raise LimmtError(f"{run}: no such run directory or corpus store")
    raise LimmtError(f"{run} is neither a run directory of `limmt apply` (it holds no {LOCK_NAME}) nor a corpus store "
                     f"(no zarr.json)")
