"""Lower bounds that hold for every plan of an instance, and the gap of a plan to them.

The engine computes bounds on `J_dist` and `J_time` separately (see `crates/engine/src/bounds.rs`
for the arguments); a bound on `J` follows for any `mu`. The exact solver can prove a
stronger bound on `J`, which is then carried in `proven`.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _engine
from .evaluation import DEFAULT_MU, check_mu
from .model import Problem


@dataclass(frozen=True)
class LowerBound:
    distance: float
    """Bound on J_dist (m)."""
    time: float
    """Bound on J_time (s)."""
    mu: float = DEFAULT_MU
    proven: float | None = None
    """A bound on J proven by the exact solver, if it ran."""

    @property
    def cost(self) -> float:
        """Bound on J = mu J_dist + (1 - mu) J_time."""
        combined = self.mu * self.distance + (1.0 - self.mu) * self.time
        return combined if self.proven is None else max(combined, self.proven)

    def gap(self, cost: float) -> float:
        """Relative gap `(J - bound) / J` of a plan costing `cost` (0 means proven optimal)."""
        if cost <= 0.0:
            return 0.0
        return max(0.0, (cost - self.cost) / cost)

    def with_proven(self, proven: float) -> LowerBound:
        return LowerBound(self.distance, self.time, self.mu, proven)


def lower_bound(problem: Problem, mu: float = DEFAULT_MU) -> LowerBound:
    distance, time = _engine.lower_bounds(problem.engine)
    return LowerBound(distance, time, check_mu(mu))
