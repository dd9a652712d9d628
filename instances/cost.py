"""Cost models: four non-negative weights over the operation counters.

The *makespan* is the unit model. Every result keeps the raw counters, so any
weighting can be recomputed afterwards with :meth:`CostModel.weigh`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

COUNTERS = ("move_empty", "move_loaded", "pickup", "dropoff")


@dataclass(frozen=True)
class CostModel:
    """Weights of empty moves, loaded moves, pickups and dropoffs (stored as
    floats)."""

    move_empty: float = 1.0
    move_loaded: float = 1.0
    pickup: float = 1.0
    dropoff: float = 1.0

    def __post_init__(self) -> None:
        for name in COUNTERS:
            w = getattr(self, name)
            if isinstance(w, bool) or not isinstance(w, (int, float)):
                raise ValueError(f"cost weight {name} must be a number")
            if not math.isfinite(w) or w < 0:
                raise ValueError(f"cost weight {name} must be finite and >= 0")
            # Always floats: ``CostModel(1, 2, 1, 1)`` equals
            # ``CostModel(1.0, 2.0, 1.0, 1.0)`` and the compiled kernels
            # that take the weights are compiled once, not once for ints
            # and once for floats.
            object.__setattr__(self, name, float(w))

    # ------------------------------------------------------------ presets
    @classmethod
    def unit(cls) -> CostModel:
        """All operations cost 1: the cost is the makespan."""
        return cls()

    @classmethod
    def lam(cls, lam: float) -> CostModel:
        """Becker et al.'s λ-model: empty moves λ ∈ [0, 1], loaded moves 1,
        pickups and dropoffs free."""
        if not 0 <= lam <= 1:
            raise ValueError("lambda must be in [0, 1]")
        return cls(move_empty=lam, move_loaded=1.0, pickup=0.0, dropoff=0.0)

    @classmethod
    def expensive_pickup(cls, k: float) -> CostModel:
        """Moves cost 1; pickups and dropoffs cost ``k`` each."""
        return cls(pickup=k, dropoff=k)

    @classmethod
    def parse(cls, text: str) -> CostModel:
        """Parse a command-line cost spec.

        Accepted: ``unit``; ``lambda=L``; ``pickup=K`` (expensive pickups:
        pickup = dropoff = K); or explicit weights
        ``move_empty=a,move_loaded=b,pickup=c,dropoff=d`` (missing ones are 1).
        """
        text = text.strip()
        if text in ("", "unit", "makespan"):
            return cls.unit()
        try:
            pairs = [(k.strip(), float(v)) for k, v in
                     (p.split("=", 1) for p in text.split(","))]
        except ValueError:
            raise ValueError(f"cannot parse cost model {text!r}") from None
        parts = dict(pairs)
        if len(parts) != len(pairs):
            raise ValueError(f"cost model {text!r} repeats a weight")
        if set(parts) == {"lambda"}:
            return cls.lam(parts["lambda"])
        if set(parts) == {"pickup"}:
            return cls.expensive_pickup(parts["pickup"])
        unknown = set(parts) - set(COUNTERS)
        if unknown:
            raise ValueError(
                f"unknown cost weight(s) {sorted(unknown)}; "
                f"use unit, lambda=L, pickup=K or {','.join(COUNTERS)}"
            )
        return cls(**parts)

    # ------------------------------------------------------------ use
    def weigh(self, counters: Mapping[str, int]) -> float:
        """The weighted cost of a counter dict (keys of :data:`COUNTERS`)."""
        return sum(getattr(self, k) * counters.get(k, 0) for k in COUNTERS)

    @property
    def is_unit(self) -> bool:
        return all(getattr(self, k) == 1 for k in COUNTERS)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)
