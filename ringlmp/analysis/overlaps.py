"""How far soft spheres sink into each other: overlap statistics per frame.

Hard-sphere codes let particles interpenetrate in dense self-gravitating aggregates (REBOUND issue #865); a
soft-sphere code should keep the overlaps at the spring's design scale (x_max = 1 % of R for the paper's k_n).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ringlmp.physics.overlaps import overlap_statistics

from .base import AnalysisBase, quantity
from .figures import save

THRESHOLDS = (0.01, 0.05)  # overlap in diameters of the particle


class OverlapStatistics(AnalysisBase):
    """Per frame: the fraction of particles overlapping a neighbour by more than 1 % and 5 % of their diameter,
    the largest overlap (m, and in diameters of the smaller sphere) and the contacts per particle.

    Results, each (F,): ``time`` [s], ``fraction_above_1pct``, ``fraction_above_5pct``, ``max_overlap`` [m],
    ``max_overlap_diameters``, ``contacts_per_particle``.
    """

    key = "overlaps"
    frames_used = "all"
    order = 60
    columns = {"max_overlap_diameters": ("max_overlap_diameters", "max"),
               "fraction_overlap_above_1pct": ("fraction_above_1pct", "value")}

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        stats = overlap_statistics(frame.positions_hill, self.trajectory.radius, frame.lattice, THRESHOLDS)
        self._rows.append((stats["fraction_above"][THRESHOLDS[0]], stats["fraction_above"][THRESHOLDS[1]],
                           stats["max_overlap"], stats["max_overlap_diameters"], stats["contacts_per_particle"]))

    def _conclude(self):
        names = ["fraction_above_1pct", "fraction_above_5pct", "max_overlap", "max_overlap_diameters",
                 "contacts_per_particle"]
        for name, column in zip(names, np.array(self._rows).T):
            self.results[name] = column

    def summary(self) -> dict:
        r = self.results
        entry = {name: {**quantity(r[name], unit), "max": float(np.max(r[name]))}
                 for name, unit in (("fraction_above_1pct", ""), ("fraction_above_5pct", ""), ("max_overlap", "m"),
                                    ("max_overlap_diameters", ""), ("contacts_per_particle", ""))}
        entry["thresholds_diameters"] = list(THRESHOLDS)
        return entry

    def figures(self, out_dir) -> dict[str, str]:
        figure = Figure(figsize=(6, 4.5), layout="constrained")
        draw_overlaps(figure.subplots(2, 1, sharex=True), self.results, self.trajectory.omega_orbit)
        save(figure, Path(out_dir) / "overlaps.png")
        return {"overlaps": "overlaps.png"}


def draw_overlaps(axes, results, omega_orbit):
    """OverlapStatistics results against time [orbits] on two Axes: the fractions of particles overlapping by more
    than 1 % and 5 % of a diameter on axes[0], the largest overlap [diameters] with the thresholds on axes[1];
    omega_orbit [s-1]; returns axes."""
    top, bottom = axes
    orbits = np.asarray(results.time) * omega_orbit / (2 * np.pi)
    top.plot(orbits, results.fraction_above_1pct, label="overlap > 1 % of a diameter")
    top.plot(orbits, results.fraction_above_5pct, label="overlap > 5 % of a diameter")
    top.set(ylabel="fraction of particles", title="overlaps of touching spheres",
            ylim=(0.0, max(1e-3, 1.2 * float(np.max(results.fraction_above_1pct)))))
    top.legend(fontsize=8)
    bottom.semilogy(orbits, np.maximum(results.max_overlap_diameters, 1e-6), color="k", label="largest overlap")
    for threshold, style in zip(THRESHOLDS, ("--", ":")):
        bottom.axhline(threshold, color="tab:red", ls=style, lw=0.8, label=f"{threshold:.0%} of a diameter")
    bottom.set(xlabel="time [orbits]", ylabel="largest overlap [diameters]")
    bottom.legend(fontsize=8)
    return axes
