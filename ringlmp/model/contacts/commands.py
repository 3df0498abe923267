"""What a deck needs for a run's contacts, whatever the law: LAMMPS pair sub-styles with their arguments, pair_coeff
lines, their rRESPA levels and the commands they require."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ringlmp.config import ConfigError


@dataclass(frozen=True)
class ContactCommands:
    """What a deck needs for contacts.

    styles: names of the pair sub-styles, in pair_style order (e.g. ("ring/contact",)).
    pair_style: the sub-styles with their arguments, to put inside ``pair_style hybrid/overlay ... [coul/long rc]``.
    pair_coeffs: arguments of each ``pair_coeff`` line (without the word pair_coeff).
    respa_levels: rRESPA level of each sub-style in pair_style order (contacts on the inner level 1).
    requirements: other commands contacts need, once, before the run.
    parameters: the law's numbers (the law module's parameter class).
    """

    styles: tuple[str, ...]
    pair_style: str
    pair_coeffs: tuple[str, ...]
    respa_levels: tuple[int, ...]
    requirements: tuple[str, ...]
    parameters: Any

    @property
    def fused(self) -> bool:
        """Whether the contacts are the one plugin style ring/contact (its stress accumulator and counts)."""
        return self.styles == ("ring/contact",)

    def lines(self) -> list[str]:
        """Full commands for a stand-alone deck with contacts only (pair_style hybrid/overlay + pair_coeff)."""
        return ([f"pair_style hybrid/overlay {self.pair_style}"]
                + [f"pair_coeff {line}" for line in self.pair_coeffs] + list(self.requirements))


def coefficient(value: float) -> str:
    """A number for a pair_coeff line, exact to the last bit."""
    return f"{value:.17g}"


def check_respa_inner(respa_inner) -> int:
    """The contact steps per LAMMPS step M a law's numbers are for: ConfigError unless an integer >= 1."""
    if isinstance(respa_inner, bool) or not isinstance(respa_inner, int) or respa_inner < 1:
        raise ConfigError(f"respa_inner = {respa_inner!r}: must be an integer >= 1")
    return respa_inner
