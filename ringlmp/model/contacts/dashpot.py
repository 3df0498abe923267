"""The dashpot of a linear spring contact that gives a coefficient of restitution (both laws use it)."""

from __future__ import annotations

import math


def restitution_damping(restitution: float, mass: float, stiffness: float) -> float:
    """Dashpot coefficient that gives restitution e to a linear spring-dashpot contact of mass m and spring k,
    kg s^-1: eta = sqrt(4 m k / (1 + (pi / ln e)^2)) = 2 |ln e| sqrt(m k / (pi^2 + ln^2 e)); e = 1 gives 0."""
    if restitution >= 1.0:
        return 0.0
    log_e = math.log(restitution)
    return math.sqrt(4.0 * mass * stiffness / (1.0 + (math.pi / log_e) ** 2))
