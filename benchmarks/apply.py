"""`limmt apply specs/demo.yaml`: the first run, a second run with nothing changed (goal: under a tenth of the first),
and a run after changing one selection's ratio (re-runs only that selection, its export and the report).

Each run is the real command in a fresh process, timed wall-clock, in a scratch directory; the spec is the shipped
demo with its run directory moved there.

    python benchmarks/apply.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEMO = Path(__file__).resolve().parents[1] / "specs" / "demo.yaml"


def run(spec: Path, cwd: Path) -> tuple[float, list[str]]:
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "limmt", "apply", str(spec), "--json"], cwd=cwd, check=True,
                          capture_output=True, text=True)
    seconds = time.perf_counter() - started
    outcome = json.loads(done.stdout)
    return seconds, [step["name"] for r in outcome["runs"] for step in r["steps"] if step["action"] == "ran"]


def main() -> None:
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        spec = folder / "demo.yaml"
        spec.write_text(DEMO.read_text())
        first, ran_first = run(spec, folder)
        second, ran_second = run(spec, folder)
        spec.write_text(DEMO.read_text().replace("ten: {type: wfps, ratio: 0.1}", "ten: {type: wfps, ratio: 0.2}"))
        changed, ran_changed = run(spec, folder)
    print(f"first run:            {first:7.1f} s  ran {', '.join(ran_first)}")
    print(f"second run:           {second:7.1f} s  ran {', '.join(ran_second) or 'nothing'}  "
          f"({second / first:.3f} of the first; goal < 0.1)")
    print(f"ratio of 'ten' 0.1→0.2: {changed:5.1f} s  ran {', '.join(ran_changed)}")


if __name__ == "__main__":
    main()
