"""Generator speed and bundled-set summary.

Run: ``python benchmarks/bench_generators.py [--large N]``. Prints the time
to generate 1000 default instances per family, the time for single shapes
and instances of ``--large`` tiles (default 10,000), and per bundled set:
mean/min/max n, separation-case counts, mean gaps and shape mix.
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from collections import Counter

from instances.generators import (
    DEFAULT_SETS,
    FAMILIES,
    boxy,
    generate,
    generate_one,
    load_bundled,
    separation_case,
    snakey,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--large", type=int, default=10_000)
    ap.add_argument("--no-instance", action="store_true",
                    help="skip the large instance (default_robot is O(n^2))")
    args = ap.parse_args()

    print("family        1000 instances (default params)")
    for fam in FAMILIES:
        t = time.perf_counter()
        generate(fam, 1000, 1)
        print(f"  {fam:12s} {time.perf_counter() - t:6.2f} s")

    n = args.large
    print(f"single shape, n = {n}")
    for fn in (boxy, snakey):
        times = []
        for s in range(3):
            t = time.perf_counter()
            fn(n, random.Random(s))
            times.append(time.perf_counter() - t)
        print(f"  {fn.__name__:12s} {min(times) * 1e3:7.1f} ms (best of 3)")
    if not args.no_instance:
        print(f"single instance, n = {n} (includes Instance validation)")
        for fam in ("boxy", "snakey"):
            t = time.perf_counter()
            generate_one(fam, 1, 0, tiles=n)
            print(f"  {fam:12s} {time.perf_counter() - t:7.2f} s")

    print("bundled sets")
    for name, spec in DEFAULT_SETS.items():
        insts = load_bundled(name)
        ns = [i.n for i in insts]
        cases = Counter(separation_case(i) for i in insts)
        gx = [i.meta["gap_x"] for i in insts]
        gy = [i.meta["gap_y"] for i in insts]
        shapes = Counter(s for i in insts for s in i.meta["shapes"])
        d = [a - b for a, b in zip(gx, gy, strict=True)]
        print(f"  {name:12s} seed={spec['seed']} tiles={spec['tiles']} "
              f"gap={spec['gap']} count={len(insts)}")
        print(f"    n mean {statistics.mean(ns):.1f} min {min(ns)} "
              f"max {max(ns)}; cases {dict(cases)}")
        print(f"    gap_x mean {statistics.mean(gx):.2f}, gap_y mean "
              f"{statistics.mean(gy):.2f}, gap_x-gap_y in "
              f"[{min(d)}, {max(d)}]; shapes {dict(shapes)}")


if __name__ == "__main__":
    main()
