"""Tolerances relative to the assembly's size, shared by the contact graph and the verifier.

Defaults are 0.25 % of the bounding-box diagonal for both contact and
penetration. On the real assets in ``shared/data/real`` (diagonals 187-304 mm)
that is 0.47-0.76 mm: above every measured mate gap (<= 0.43 mm) and below the
closest non-mate pair (1.28 mm), so the contact graph equals the listed mates.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    contact_rel: float = 0.0025
    penetration_rel: float = 0.0025
    contact_abs: float | None = None  # metres; overrides the relative value
    penetration_abs: float | None = None

    def contact(self, diagonal: float) -> float:
        return self.contact_abs if self.contact_abs is not None else self.contact_rel * diagonal

    def penetration(self, diagonal: float) -> float:
        if self.penetration_abs is not None:
            return self.penetration_abs
        return self.penetration_rel * diagonal
