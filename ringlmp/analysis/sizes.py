"""Size-resolved structure of a patch with a size distribution: velocity dispersion, rms height and filling
factor per radius bin (small particles form a thicker, hotter layer: Salo 1992, Salo et al. 2018)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ringlmp.physics.hill import peculiar_velocities

from .base import AnalysisBase, quantity
from .figures import plot_snapshot, save

DEFAULT_BINS = 4
IDENTICAL_SPREAD = 1e-9  # relative radius spread below which the particles count as identical (one bin)


def radius_bins(radius, n_bins: int = DEFAULT_BINS) -> np.ndarray:
    """Geometric bin edges (m) from the smallest to the largest radius (one bin for identical particles)."""
    low, high = float(np.min(radius)), float(np.max(radius))
    if high <= low * (1.0 + IDENTICAL_SPREAD):
        return np.array([low * (1 - 1e-12), high * (1 + 1e-12)])
    edges = np.geomspace(low, high, n_bins + 1)
    edges[0], edges[-1] = low * (1 - 1e-12), high * (1 + 1e-12)
    return edges


def size_resolved_frame(positions_hill, velocities_hill, radius, mass, omega_orbit, area, edges):
    """Per radius bin: (velocity dispersion per axis (B, 3) m/s, rms height about the whole layer's mass-weighted
    mean height (B,) m, midplane filling factor of the bin's particles (B,), dynamical optical depth (B,)).

    The dispersion is the rms of the peculiar velocity about the bin's mean; the filling factor the area fraction
    of the plane z = <z>_mass cut by the bin's spheres (so the bins add up to the whole layer's)."""
    v_pec = peculiar_velocities(positions_hill, velocities_hill, omega_orbit)
    z = positions_hill[:, 2]
    z_mid = np.average(z, weights=mass)
    which = np.clip(np.digitize(radius, edges) - 1, 0, len(edges) - 2)
    n_bins = len(edges) - 1
    dispersion = np.full((n_bins, 3), np.nan)
    height = np.full(n_bins, np.nan)
    filling = np.zeros(n_bins)
    tau = np.zeros(n_bins)
    for b in range(n_bins):
        members = which == b
        if not members.any():
            continue
        v = v_pec[members]
        dispersion[b] = np.sqrt(np.mean((v - v.mean(axis=0)) ** 2, axis=0))
        height[b] = np.sqrt(np.mean((z[members] - z_mid) ** 2))
        dz2 = (z[members] - z_mid) ** 2
        r2 = radius[members] ** 2
        cut = dz2 < r2
        filling[b] = np.pi * np.sum(r2[cut] - dz2[cut]) / area
        tau[b] = np.pi * np.sum(r2) / area
    return dispersion, height, filling, tau


class SizeResolved(AnalysisBase):
    """Velocity dispersion, rms height, midplane filling factor and optical depth per radius bin, per frame.

    Results: ``edges`` (B+1,) m, ``counts`` (B,); per frame ``dispersion`` (F, B, 3) m/s, ``height`` (F, B) m,
    ``filling_factor`` (F, B), ``tau_dyn`` (F, B). Summary: the per-bin means over frames and the smallest to
    largest bin ratios of height and of the 3-d dispersion.
    """

    key = "sizes"
    order = 85
    columns = {"size_height_ratio": ("height_ratio_small_to_large", "value"),
               "size_dispersion_ratio": ("dispersion_ratio_small_to_large", "value")}

    def __init__(self, trajectory, frames=None, n_bins: int = DEFAULT_BINS):
        super().__init__(trajectory, frames)
        self.edges = radius_bins(self.trajectory.radius, n_bins)

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        self._rows.append(size_resolved_frame(frame.positions_hill, frame.velocities_hill, self.trajectory.radius,
                                              self.trajectory.mass, self.trajectory.omega_orbit,
                                              frame.lattice.area, self.edges))
        self._last = frame

    def _conclude(self):
        self.results.edges = self.edges
        which = np.clip(np.digitize(self.trajectory.radius, self.edges) - 1, 0, len(self.edges) - 2)
        self.results.counts = np.bincount(which, minlength=len(self.edges) - 1)
        for k, name in enumerate(["dispersion", "height", "filling_factor", "tau_dyn"]):
            self.results[name] = np.array([row[k] for row in self._rows])

    @property
    def polydisperse(self) -> bool:
        return len(self.edges) > 2

    def summary(self) -> dict:
        r = self.results
        if len(r.height) == 0:
            return {}
        speed = np.sqrt(np.sum(r.dispersion**2, axis=2))  # (F, B) 3-d dispersion
        out = {"bin_edges": {"value": r.edges.tolist(), "error": None, "unit": "m"},
               "counts": {"value": r.counts.tolist(), "error": None, "unit": ""},
               "dispersion": quantity(r.dispersion, "m/s", axes=["x", "y", "z"]),
               "height": quantity(r.height, "m"), "filling_factor": quantity(r.filling_factor, ""),
               "tau_dyn": quantity(r.tau_dyn, "")}
        if self.polydisperse:
            out["height_ratio_small_to_large"] = quantity(r.height[:, 0] / r.height[:, -1], "")
            out["dispersion_ratio_small_to_large"] = quantity(speed[:, 0] / speed[:, -1], "")
        return out

    def figures(self, out_dir) -> dict[str, str]:
        if not self.polydisperse or len(self.results.height) == 0:
            return {}
        out_dir = Path(out_dir)
        figure = Figure(figsize=(6, 6), layout="constrained")
        draw_size_profiles(figure.subplots(2, 1, sharex=True), self.results, self.trajectory.omega_orbit)
        save(figure, out_dir / "sizes_profiles.png")
        last = self._last
        plot_snapshot(last.positions_hill, self.trajectory.radius, last.box_edges_hill, out_dir / "snapshot_sizes.png",
                      colors=self.trajectory.radius, color_label="radius [m]", cmap="viridis")
        return {"sizes_profiles": "sizes_profiles.png", "snapshot_sizes": "snapshot_sizes.png"}


def draw_size_profiles(axes, results, omega_orbit):
    """SizeResolved results against particle radius (bin centres [m]) on two Axes: the velocity dispersion per
    axis [m s-1] on axes[0], the rms height [m] with sigma_z / Omega (no collisions) on axes[1], each the mean and
    spread over the frames; omega_orbit [s-1]; returns axes."""
    top, bottom = axes
    centres = np.sqrt(results.edges[:-1] * results.edges[1:])
    for axis, label in enumerate("xyz"):
        top.errorbar(centres, results.dispersion[:, :, axis].mean(axis=0),
                     yerr=results.dispersion[:, :, axis].std(axis=0), marker="o", label=f"sigma_{label}")
    top.set(xscale="log", yscale="log", ylabel="velocity dispersion [m/s]")
    top.legend()
    bottom.errorbar(centres, results.height.mean(axis=0), yerr=results.height.std(axis=0), marker="o",
                    label="rms height")
    # harmonic vertical oscillation without collisions: rms height = sigma_z / Omega (docs/sizes.md)
    bottom.plot(centres, results.dispersion[:, :, 2].mean(axis=0) / omega_orbit, "s--", label="sigma_z / Omega")
    bottom.set(xscale="log", yscale="log", xlabel="particle radius (bin centre) [m]", ylabel="height [m]")
    bottom.legend()
    return axes
