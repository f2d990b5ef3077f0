"""Small statistics shared by the ensembles (:mod:`.ensemble`) and the Hill-side controls
(:mod:`.hill_controls`): the Wilson score interval of a fraction. A module of its own so that both
can import it without an import cycle (ensemble imports the scenario registry, which imports the
protocols that use the controls)."""

from __future__ import annotations

import math
import statistics

__all__ = ["Z95", "wilson"]

#: the two-sided 95 % normal quantile, 1.95996...
Z95 = statistics.NormalDist().inv_cdf(0.975)


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n`` (Wilson 1927): the ``p`` with
    ``|k/n - p| <= z sqrt(p (1 - p) / n)``; ``z`` = 1.96 gives 95 %."""
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"wilson: need 0 <= k <= n and n >= 1 (k = {k}, n = {n})")
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / d
    return (0.0 if k == 0 else max(0.0, c - h)), (1.0 if k == n else min(1.0, c + h))
