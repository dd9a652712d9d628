"""The one result type every algorithm returns, and its status enum."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from instances.schedule import Schedule


class Status(StrEnum):
    """Outcome of a run (MODEL.md §3)."""

    OPTIMAL = "optimal"        # proven optimal
    FEASIBLE = "feasible"      # valid, not proven optimal
    FAILED = "failed"          # gave up; meta["reason"] says why
    TIMEOUT = "timeout"        # limit hit; schedule = best known or None
    INFEASIBLE = "infeasible"  # proven that no schedule exists

    def __str__(self) -> str:
        return self.value


@dataclass
class Result:
    """What every algorithm returns.

    ``cost`` is the weighted cost under ``cost_model`` and ``counters`` the
    raw operation counts, both ``None`` when there is no schedule (never 0).
    ``lower_bound`` is a proven bound under the same cost model, if known.
    """

    algorithm: str
    instance: str
    status: Status
    schedule: Schedule | None = None
    counters: dict[str, int] | None = None
    cost: float | None = None
    lower_bound: float | None = None
    runtime_s: float = 0.0
    params: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def has_schedule(self) -> bool:
        return self.schedule is not None

    @property
    def gap(self) -> float | None:
        """``(cost − lower_bound) / cost`` when both are known."""
        if self.cost is None or self.lower_bound is None or self.cost == 0:
            return None if self.cost != 0 else 0.0
        return (self.cost - self.lower_bound) / self.cost

    def summary(self) -> str:
        parts = [f"{self.algorithm}: {self.status}"]
        if self.cost is not None:
            parts.append(f"cost {self.cost:g}")
        if self.lower_bound is not None:
            parts.append(f"lower bound {self.lower_bound:g}")
        if self.counters:
            parts.append(f"pickups {self.counters.get('pickup')}")
        parts.append(f"{self.runtime_s:.3f} s")
        if "reason" in self.meta:
            parts.append(f"reason: {self.meta['reason']}")
        return ", ".join(parts)
