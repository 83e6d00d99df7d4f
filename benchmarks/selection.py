"""Selection speed: ``weighted_fps`` (Global Weighted FPS, paper Algorithm 1) against ``weighted_fps_direct`` (the
same algorithm, ``‖x − p‖`` to every point each step) on the same data in the same run, with whether they select
the same clips.

    python benchmarks/selection.py                        # N = 100,000 at 10 % and N = 1,000,000 at 1 %, D = 16
    python benchmarks/selection.py --data normal          # plain normal points only
    python benchmarks/selection.py --n 0                  # the 1,000,000 case only
    python benchmarks/selection.py --direct-budget 60     # run the direct form in full only where it takes < ~60 s

Two kinds of 16-dimensional data, fixed seed: plain normal points (every direction alike: the hard case for
skipping points), and a mixture of Gaussian clusters of unequal sizes, each spread along a few directions of its own
(shaped more like real motion embeddings). Complexities are gamma-distributed. The direct form costs about the same
every pick, so where its whole run would take longer than ``--direct-budget`` seconds (estimated from a few picks)
it runs the first ``--prefix`` picks only: the identity check covers that prefix and its time is scaled up to all
picks. The goal (issue): N = 100,000 at 10 % in under 10 s.
"""

from __future__ import annotations

import os
import sys

# Run as a script, this file's folder leads sys.path, where its name would shadow the standard library's ``select``
# (which the imports below need): take the folder out.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [entry for entry in sys.path if os.path.abspath(entry or os.curdir) != _HERE]

import argparse
import time
from collections.abc import Callable

import numpy as np

from limmt.stages.select.wfps import weighted_fps, weighted_fps_direct

DIMS = 16
GOAL_S = 10.0
ESTIMATE_PICKS = 20  # picks of the direct form timed to estimate its whole run


def normal_points(n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.normal(size=(n, DIMS))


def clustered_points(n: int, rng: np.random.Generator, clusters: int = 64, spread_dims: int = 4) -> np.ndarray:
    """A mixture of ``clusters`` Gaussians of Dirichlet-distributed sizes, each stretched along ``spread_dims``
    random directions of its own (at its own scale) plus a little isotropic noise."""
    centres = 3.0 * rng.normal(size=(clusters, DIMS))
    labels = rng.choice(clusters, size=n, p=rng.dirichlet(np.full(clusters, 0.5)))
    points = centres[labels] + 0.05 * rng.normal(size=(n, DIMS))
    for c in range(clusters):
        members = np.flatnonzero(labels == c)
        basis = rng.gamma(2.0, 0.3) * rng.normal(size=(spread_dims, DIMS))
        points[members] += rng.normal(size=(members.size, spread_dims)) @ basis
    return points


DATA: dict[str, tuple[str, Callable[[int, np.random.Generator], np.ndarray]]] = {
    "normal": ("normal points", normal_points),
    "clusters": ("a mixture of 64 Gaussian clusters, each spread along 4 directions", clustered_points),
}


def best_of(repeats: int, run: Callable[[], np.ndarray]) -> tuple[float, np.ndarray]:
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - t0)
    return min(times), result


def compare(n: int, count: int, kind: str, args: argparse.Namespace, repeats: int, goal: bool) -> None:
    what, make = DATA[kind]
    rng = np.random.default_rng(args.seed)
    points, complexity = make(n, rng), rng.gamma(2.0, size=n)
    fast_s, fast = best_of(repeats, lambda: weighted_fps(points, complexity, count, args.alpha))
    print(f"  {what}")
    best = f"(best of {repeats})" if repeats > 1 else ""
    verdict = f"goal < {GOAL_S:g} s  {'met' if fast_s < GOAL_S else 'NOT met'}" if goal else ""
    print(f"    weighted_fps                {fast_s:9.2f} s   {best:14s}{verdict}".rstrip())
    t0 = time.perf_counter()
    weighted_fps_direct(points, complexity, ESTIMATE_PICKS + 1, args.alpha)
    estimate = (time.perf_counter() - t0) / ESTIMATE_PICKS * (count - 1)
    if estimate <= args.direct_budget or args.prefix >= count:
        direct_s, direct = best_of(1, lambda: weighted_fps_direct(points, complexity, count, args.alpha))
        print(f"    weighted_fps_direct         {direct_s:9.2f} s   (all {count:,} picks)")
        print(f"    identical selections        {'yes' if np.array_equal(fast, direct) else 'no'}")
        print(f"    speed-up                    {direct_s / fast_s:9.1f}x")
    else:
        picks = max(2, args.prefix)
        prefix_s, direct = best_of(1, lambda: weighted_fps_direct(points, complexity, picks, args.alpha))
        whole_s = prefix_s / (picks - 1) * (count - 1)
        print(f"    weighted_fps_direct         {prefix_s:9.2f} s   for the first {picks:,} picks only (the whole run "
              f"would take ~{estimate:.0f} s); scaled to all {count:,} picks: {whole_s:.0f} s")
        same = np.array_equal(fast[:picks], direct)
        print(f"    identical selections        {'yes' if same else 'no'} (the first {picks:,} picks)")
        print(f"    speed-up                    {whole_s / fast_s:9.1f}x   (against the scaled-up direct time)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="points of the goal case (0: skip it)")
    parser.add_argument("--share", type=float, default=0.10, help="share of them selected")
    parser.add_argument("--big-n", type=int, default=1_000_000, help="points of the large case (0: skip it)")
    parser.add_argument("--big-share", type=float, default=0.01, help="share of them selected")
    parser.add_argument("--data", default="normal,clusters", help="comma-separated: normal, clusters")
    parser.add_argument("--alpha", type=float, default=0.99)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3, help="runs of weighted_fps in the goal case (the best)")
    parser.add_argument("--direct-budget", type=float, default=300.0,
                        help="seconds: a longer (estimated) direct run is cut to its first --prefix picks")
    parser.add_argument("--prefix", type=int, default=300)
    args = parser.parse_args()
    kinds = [kind.strip() for kind in args.data.split(",") if kind.strip()]
    for kind in kinds:
        if kind not in DATA:
            parser.error(f"unknown data {kind!r}: choose from {', '.join(DATA)}")
    print(f"Global Weighted FPS, alpha {args.alpha:g}, float64, seed {args.seed}, numpy {np.__version__}")
    cases = [(args.n, args.share, args.repeats, True)] if args.n else []
    if args.big_n:
        cases.append((args.big_n, args.big_share, 1, False))
    for n, share, repeats, goal in cases:
        count = max(1, round(n * share))
        print(f"N = {n:,}, D = {DIMS}, K = {count:,} ({share:.0%})")
        for kind in kinds:
            compare(n, count, kind, args, repeats, goal)


if __name__ == "__main__":
    main()
