"""Stage III speed: ``weighted_fps`` (limmt.wfps) against the straightforward per-step form
``weighted_fps_direct`` run in the same process on the same data, with the selections compared.

    python benchmarks/select.py                    # N = 100,000 at 10 % and N = 1,000,000 at 1 %, D = 16
    python benchmarks/select.py --direct-steps 300 # how many picks of the 1 M case the direct form runs

Embeddings are a seeded mixture of Gaussian clusters (like motion embeddings: dense families and rare outliers);
complexity is gamma-distributed. The direct form at N = 1,000,000 would take many minutes, so it runs the first
``--direct-steps`` picks there; their identity with the fast form's first picks is checked, and its full time
extrapolated.
"""

from __future__ import annotations

import sys
from pathlib import Path

# Run as a script, this folder comes first on sys.path, and this file's name would shadow the standard library's
# select module, which the imports below need (socket, through importlib.metadata).
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from limmt.wfps import weighted_fps, weighted_fps_direct  # noqa: E402

GOAL_S = 10.0


def embeddings(n: int, dimension: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(50, dimension)) * 4.0
    weights = rng.dirichlet(np.full(50, 0.5))
    labels = rng.choice(50, n, p=weights)
    return centres[labels] + rng.normal(size=(n, dimension)), rng.gamma(2.0, size=n)


def timed(run):
    started = time.perf_counter()
    result = run()
    return result, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dimension", type=int, default=16)
    parser.add_argument("--direct-steps", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"weighted_fps vs weighted_fps_direct, D = {args.dimension}, alpha = 0.99, one process")
    for n, share in ((100_000, 0.10), (1_000_000, 0.01)):
        points, complexity = embeddings(n, args.dimension, args.seed)
        count = round(share * n)
        fast, fast_s = timed(lambda: weighted_fps(points, complexity, count))
        goal = f"goal under {GOAL_S:g} s  " + ("met" if fast_s < GOAL_S else "NOT met") if n == 100_000 else ""
        print(f"  N = {n:>9,}  K = {count:>6,}  weighted_fps         {fast_s:8.2f} s   {goal}")
        steps = count if n <= 100_000 else min(count, args.direct_steps)
        direct, direct_s = timed(lambda: weighted_fps_direct(points, complexity, steps))
        full = direct_s * count / steps
        what = "" if steps == count else f" (first {steps} picks; the full run extrapolated)"
        same = "yes" if np.array_equal(direct, fast[:steps]) else "NO"
        print(f"  {'':>27}  weighted_fps_direct  {full:8.2f} s{what}")
        print(f"  {'':>27}  speed-up {full / fast_s:6.1f}x   identical selections: {same}")


if __name__ == "__main__":
    main()
