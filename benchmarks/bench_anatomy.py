"""What the best-known schedules are made of (docs/best_known/<set>.jsonl.gz).

Per set and size band, means over the stored schedules of: trips per
tile, loaded moves per trip ``L/T``, empty ÷ loaded moves ``E/L``, the
carried distance ``D`` (sum of the pickup-to-dropoff Manhattan distances)
÷ ``L + 2T`` (1 when every trip moves its tile as far as its loaded walk
and both hand-overs allow), and the cost ÷ ``D``.

Why it matters: a trip moves its tile at most ``L_k + 2`` cells (one at
the pickup, one at the dropoff), and where the tiles all flow one way
the robot walks back about as far as it carried (``E ≈ L``), so the cost
is about ``Σ (2 L_k + 2)`` for ``D = Σ (L_k + 2)``: ``1 + L/(L + 2T)``
× D, which only shorter trips (more relays) lower. The stored schedules
sit on that line (``E/L`` ≈ 1, ``D/(L + 2T)`` ≈ 1); the columns show how
far each set is from shorter-trip regimes (a 3-tile crawl along a rail
costs 1.0 × D, rolling 3-tall slabs or passes with ``L = 2`` about 1.5).

    python benchmarks/bench_anatomy.py [--first 100] [--sets boxy,snakey]
"""

from __future__ import annotations

import argparse
import gzip
import json
import statistics
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs" / "best_known"
SETS = ("boxy", "snakey", "overlapping", "bisector")


def anatomy(row: dict) -> dict[str, float]:
    trips = []
    walk: list = []
    p = None
    empty = 0
    for kind, x, y in row["operations"]:
        if kind == "move":
            walk.append((x, y))
        elif kind == "pickup":
            empty, p, walk = len(walk), (x, y), []
        else:
            trips.append((empty, p, len(walk), (x, y)))
            walk, p = [], None
    T = len(trips)
    E = sum(t[0] for t in trips)
    L = sum(t[2] for t in trips)
    D = sum(abs(t[1][0] - t[3][0]) + abs(t[1][1] - t[3][1]) for t in trips)
    n = row["n"]
    return {"n": n, "trips/tile": T / n, "L/T": L / T, "E/L": E / max(L, 1),
            "D/(L+2T)": D / (L + 2 * T), "cost/D": row["weighted_cost"] / D,
            "cost/bound": row["weighted_cost"] / row["lower_bound"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=100)
    ap.add_argument("--sets", default=",".join(SETS))
    a = ap.parse_args()
    cols = ("trips/tile", "L/T", "E/L", "D/(L+2T)", "cost/D", "cost/bound")
    print("| set | n | instances | " + " | ".join(cols) + " |")
    print("|---|---|---|" + "---|" * len(cols))
    for s in a.sets.split(","):
        with gzip.open(DOCS / f"{s}.jsonl.gz", "rt") as f:
            rows = [json.loads(line) for line in f][:a.first]
        rows = [anatomy(r) for r in rows if r.get("operations")]
        for lo, hi in ((1, 24), (25, 49), (50, 74), (75, 10**9)):
            band = [r for r in rows if lo <= r["n"] <= hi]
            if not band:
                continue
            cells = " | ".join(
                f"{statistics.mean(r[c] for r in band):.2f}" for c in cols)
            label = f"{lo}–{hi}" if hi < 10**9 else f"≥ {lo}"
            print(f"| {s} | {label} | {len(band)} | {cells} |")


if __name__ == "__main__":
    main()
