"""The bench's internal heading autopilot: PID on the heading error with a rudder limit."""
from __future__ import annotations

import math
from dataclasses import dataclass


def heading_error(course: float, psi: float) -> float:
    """course - psi wrapped to [-pi, pi) [rad]: the short way round (psi is unwrapped)."""
    return (course - psi + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Autopilot:
    """rudder = kp e + ki integral(e) - kd psi', limited to +-rudder_limit (SI: rad, s).

    e = course - psi (wrapped); psi' the heading rate (r cos phi), so the derivative term does not
    kick when the course is changed. The integral only runs while the rudder is not at its
    limit (or when it winds the rudder back off the limit), so a large course change does not
    wind it up. Defaults, tuned on the SR-108 FMU at 70 rpm (a 30 deg course change settles to
    1 deg in about 100 s with 1 deg overshoot): kp 1.0, kd 30 s, ki 0.
    """

    kp: float = 1.0
    kd: float = 30.0
    ki: float = 0.0
    rudder_limit: float = math.radians(20.0)
    integral: float = 0.0

    def __post_init__(self):
        gains = (self.kp, self.kd, self.ki)
        if not (all(math.isfinite(g) and g >= 0 for g in gains) and 0 < self.rudder_limit <= math.pi / 2):
            # a negative gain steers away from the course
            raise ValueError(f"autopilot gains kp, kd, ki {gains} must be finite and >= 0, the rudder "
                             f"limit {self.rudder_limit!r} rad in (0, pi/2]")

    def update(self, course: float, psi: float, psi_dot: float, dt: float) -> float:
        """Rudder order [rad] for the heading psi [rad] and its rate psi_dot [rad/s]; dt [s] since the last call."""
        e = heading_error(course, psi)
        raw = self.kp * e + self.ki * self.integral - self.kd * psi_dot
        lim = self.rudder_limit
        if abs(raw) < lim or (raw > 0) != (e > 0):
            self.integral += e * dt
        return max(-lim, min(lim, raw))
