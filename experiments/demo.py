"""``tilemover demo``: run the paper's algorithms on a bundled instance,
verify each schedule and print a comparison table."""

from __future__ import annotations

import sys

from instances.ascii import render
from instances.verify import verify

DEMO_ALGORITHMS = ("ch2c", "glc", "mwpm")


def run_demo(set_name: str = "boxy", index: int | None = None,
             time_limit: float = 10.0) -> int:
    import lower_bounds as lb
    from instances.generators import load_bundled
    from solvers.registry import solve

    insts = load_bundled(set_name)
    if index is None:  # the first instance small enough to draw
        index = next((i for i, x in enumerate(insts) if x.n <= 40), 0)
    if not 0 <= index < len(insts):
        print(f"tilemover: error: {set_name} has {len(insts)} instances",
              file=sys.stderr)
        return 2
    inst = insts[index]
    print(f"instance {inst.name} (bundled set {set_name!r}, #{index}): "
          f"n = {inst.n}, robot at {list(inst.robot)}")
    if inst.n <= 60:
        print(render(inst))
    print()
    bound = lb.best_lower_bound(inst)
    tsp = lb.tsp_paper(inst, time_limit=time_limit)
    rows = []
    for name in DEMO_ALGORITHMS:
        res = solve(inst, name, time_limit=time_limit)
        ok = "-"
        if res.schedule is not None:
            # solve() already verified; verify again here so the table only
            # shows what this command itself checked.
            v = verify(inst, res.schedule)
            ok = "yes" if v.ok else "NO"
        c = res.counters or {}
        rows.append((name, str(res.status), ok,
                     _fmt(res.cost), _fmt(c.get("pickup")),
                     _fmt(c.get("move_empty")), _fmt(c.get("move_loaded")),
                     f"{res.runtime_s:.3f}",
                     res.meta.get("reason", "") if res.schedule is None
                     else ""))
    head = ("algorithm", "status", "verified", "cost", "pickups",
            "empty", "loaded", "seconds", "note")
    widths = [max(len(str(r[i])) for r in [head, *rows])
              for i in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(str(v).ljust(w) for v, w in zip(r, widths,
                                                          strict=True)))
    print()
    print(f"best proven lower bound (unit cost): {bound:g}")
    print(f"TSP baseline of the paper (not a lower bound): {tsp.value:g}"
          f" ({tsp.status})")
    return 0


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)
