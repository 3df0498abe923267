"""Self-gravity wake wavelength and pitch angle from the 2D power spectrum of surface density.

The shear-periodic patch is periodic in the lattice coordinates a = x / L_x + 1/2, b = (y + s x / L_x) / L_y
(mod 1), so the mass is binned on an (a, b) grid and Fourier transformed there: mode (m, n) is the exact lattice
wave with k.e_radial = 2 pi m, k.e_azimuthal = 2 pi n (see :meth:`ShearLattice.reciprocal_wavevector`). No
taper or cut-out is needed. The dominant mode (excluding k = 0 and wavelengths shorter than
``min_wavelength_cells`` grid cells) is refined by the power-weighted mean wavevector over its 3 x 3 mode
neighbourhood. Wavelength = 2 pi / |k|; pitch angle = angle of the crests from +y, positive trailing, in
[-90, 90) deg (crests are perpendicular to k, so pitch = atan2(k_y, k_x) folded).

How strong the structure is (``strength``): the power of the peak's 3 x 3 neighbourhood over the Poisson level
sum m_i^2 (flat for nearest-cell binning), less the noise of the 8 neighbours, so one clean mode gives its own
power over Poisson and an irregular wake spread over neighbouring modes is counted whole. ``amplitude``: the
relative surface-density amplitude of that wave, A = 2 sqrt((strength - 1) / N) / W: a layer n0 (1 + A cos k.r)
of N particles has power (A N / 2)^2 + N, W = sinc(m / n_grid) sinc(n / n_grid) undoes the cells' smoothing of
mode (m, n) (0.81 at the shortest allowed wavelength), and unequal masses count N = (sum m)^2 / sum m^2. A
structureless layer's strongest mode is noise: strength ~ ln(modes) ~ 7, A ~ 2 sqrt(7 / N).
``structure_label`` names each frame's state as the paper does: "wakes" (A >= STRUCTURE_AMPLITUDE, strength >=
STRUCTURE_STRENGTH, trailing pitch within WAKE_PITCH_DEG), "aggregates" (as strong, another orientation) and
"structureless" (neither: the paper's uniform layer of small clumps); the run's label is its frames' commonest,
and ``wake_frames_share`` the share of its frames labelled "wakes" (a layer whose bodies turn from trailing wakes
to unoriented clumps shows it falling).
Calibration (docs/analysis.md): structureless layers and 7 Pa clumps A = 0.02-0.11, strength 1-24; self-gravity
wakes A = 0.3-1.3, strength 500-12 000.
"""
from __future__ import annotations

from collections import Counter
from typing import NamedTuple

import numpy as np

from .base import AnalysisBase, quantity
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.ring import toomre_wavelength

STRUCTURE_AMPLITUDE = 0.3  # relative surface-density amplitude of a real structure
STRUCTURE_STRENGTH = 50.0  # ... and power over Poisson, far above the ~10 of the strongest noise mode
WAKE_PITCH_DEG = (5.0, 60.0)  # trailing pitch of self-gravity wakes (~20-30 deg in the wake regime)


def lattice_cell_masses(positions_hill, mass, lattice: ShearLattice, cells: tuple[int, int]) -> np.ndarray:
    """(n_a, n_b) mass [kg] per cell of the shear lattice's coordinates a = x / L_x + 1/2, b = (y + s x / L_x) / L_y
    (mod 1): the patch's periodic cells, whatever its shear."""
    n_a, n_b = cells
    a = positions_hill[:, 0] / lattice.length_radial + 0.5
    b = (positions_hill[:, 1] + lattice.shear_offset * positions_hill[:, 0] / lattice.length_radial) \
        / lattice.length_azimuthal
    i = np.mod(np.floor(a * n_a), n_a).astype(np.int64)
    j = np.mod(np.floor(b * n_b), n_b).astype(np.int64)
    return np.bincount(i * n_b + j, weights=mass, minlength=n_a * n_b).reshape(n_a, n_b)


def surface_density_spectrum(positions_hill, mass, lattice: ShearLattice, n_grid: int):
    """(power, k_x, k_y): |FFT|^2 of the mean-subtracted mass per lattice cell, and each mode's wavevector [rad m-1]."""
    mass_grid = lattice_cell_masses(positions_hill, mass, lattice, (n_grid, n_grid))
    power = np.abs(np.fft.fft2(mass_grid - mass_grid.mean())) ** 2
    modes = np.fft.fftfreq(n_grid, 1.0 / n_grid)
    k_x, k_y = np.broadcast_arrays(*lattice.reciprocal_wavevector(modes[:, None], modes[None, :]))
    return power, k_x, k_y


def wave_amplitude(strength, n_effective: float, window=1.0):
    """Relative amplitude A of a surface-density wave whose power over the Poisson level is `strength`;
    n_effective = (sum m)^2 / sum m^2 (the particle number for equal masses), window: the binning's attenuation W of
    the mode's amplitude (see the module docstring)."""
    excess = np.maximum(np.asarray(strength, dtype=float) - 1.0, 0.0)
    return 2.0 * np.sqrt(excess / n_effective) / np.asarray(window, dtype=float)


def structure_label(amplitude: float, strength: float, pitch_deg: float) -> str:
    """ "wakes", "aggregates" or "structureless" (see the module docstring)."""
    if not (amplitude >= STRUCTURE_AMPLITUDE and strength >= STRUCTURE_STRENGTH):
        return "structureless"
    return "wakes" if WAKE_PITCH_DEG[0] <= pitch_deg <= WAKE_PITCH_DEG[1] else "aggregates"


def dominant_wave(positions_hill, mass, lattice: ShearLattice, n_grid: int = 64, min_wavelength_cells: float = 4.0):
    """(wavelength [m], pitch angle [deg]) of the strongest surface-density wave."""
    power, k_x, k_y = surface_density_spectrum(positions_hill, mass, lattice, n_grid)
    peak = spectrum_peak(power, k_x, k_y, lattice, n_grid, min_wavelength_cells)
    return peak.wavelength, peak.pitch_deg


class SpectrumPeak(NamedTuple):
    """The strongest wave of a surface_density_spectrum."""

    wavelength: float  # m
    pitch_deg: float  # crest angle from +y, positive trailing
    power: float  # kg^2: summed over the allowed modes of the peak's 3 x 3 neighbourhood
    modes: int  # how many modes that sum holds
    window: float  # W = sinc(m / n_grid) sinc(n / n_grid) of the peak mode (m, n): the cells' smoothing


def spectrum_peak(power, k_x, k_y, lattice: ShearLattice, n_grid: int, min_wavelength_cells: float) -> SpectrumPeak:
    """The strongest mode of a surface_density_spectrum, refined over its 3 x 3 mode neighbourhood."""
    k = np.hypot(k_x, k_y)
    cell = max(lattice.length_radial, lattice.length_azimuthal) / n_grid
    allowed = (k > 0) & (k < 2 * np.pi / (min_wavelength_cells * cell))
    peak_m, peak_n = np.unravel_index(np.argmax(np.where(allowed, power, -1.0)), power.shape)
    rows = (peak_m + np.arange(-1, 2)[:, None]) % n_grid
    cols = (peak_n + np.arange(-1, 2)[None, :]) % n_grid
    weights = np.where(allowed[rows, cols], power[rows, cols], 0.0)
    # fold each neighbour onto the peak's half-plane (k and -k are the same real wave)
    sign = np.sign(k_x[rows, cols] * k_x[peak_m, peak_n] + k_y[rows, cols] * k_y[peak_m, peak_n])
    mean_kx = np.sum(weights * sign * k_x[rows, cols]) / weights.sum()
    mean_ky = np.sum(weights * sign * k_y[rows, cols]) / weights.sum()
    pitch = (np.degrees(np.arctan2(mean_ky, mean_kx)) + 90.0) % 180.0 - 90.0
    modes = np.fft.fftfreq(n_grid, 1.0 / n_grid)
    window = float(np.sinc(modes[peak_m] / n_grid) * np.sinc(modes[peak_n] / n_grid))
    return SpectrumPeak(float(2 * np.pi / np.hypot(mean_kx, mean_ky)), float(pitch), float(weights.sum()),
                        int(np.count_nonzero(allowed[rows, cols])), window)


class WakeSpectrum(AnalysisBase):
    """Dominant wake wavelength and pitch angle per frame.

    Parameters
    ----------
    trajectory, frames : see :class:`AnalysisBase`
    n_grid : lattice grid cells per axis (default 64)
    min_wavelength_cells : shortest wavelength considered, in grid cells (default 4)

    Results, each (F,): ``time`` [s], ``wavelength`` [m], ``pitch_angle_deg`` [deg], ``strength`` (power over
    Poisson, ~7 for a structureless layer, A^2 N / 4 + 1 for a wave of relative amplitude A), ``amplitude`` (A),
    ``structure`` (label), and when masses are known ``toomre_wavelength`` lambda_c [m] and
    ``wavelength_over_toomre`` = wavelength / lambda_c (see the module docstring).
    """

    key = "wakes"
    order = 70
    version = 2  # 2: wake_frames_share
    columns = {"wake_wavelength_m": ("wavelength", "value"), "wake_pitch_angle_deg": ("pitch_angle_deg", "value"),
               "wake_strength": ("strength", "value"), "wake_amplitude": ("amplitude", "value"),
               "wake_amplitude_err": ("amplitude", "error"),
               "structure": ("structure", "value"), "wake_frames_share": ("wake_frames_share", "value")}

    def __init__(self, trajectory, frames=None, n_grid=64, min_wavelength_cells=4.0):
        super().__init__(trajectory, frames)
        self.n_grid, self.min_wavelength_cells = int(n_grid), float(min_wavelength_cells)

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        mass = self.trajectory.mass
        power, k_x, k_y = surface_density_spectrum(frame.positions_hill, mass, frame.lattice, self.n_grid)
        peak = spectrum_peak(power, k_x, k_y, frame.lattice, self.n_grid, self.min_wavelength_cells)
        strength = peak.power / np.sum(mass**2) - (peak.modes - 1)
        lambda_c = np.nan
        if self.trajectory.has_mass:
            lambda_c = toomre_wavelength(self.trajectory.surface_density(frame), self.trajectory.omega_orbit,
                                         self.trajectory.gravitational_constant)
        self._rows.append((peak.wavelength, peak.pitch_deg, strength, peak.window, lambda_c))

    def _conclude(self):
        wavelength, pitch, strength, window, lambda_c = np.array(self._rows).T
        self.results.wavelength, self.results.pitch_angle_deg, self.results.strength = wavelength, pitch, strength
        mass = np.asarray(self.trajectory.mass, dtype=float)
        self.results.amplitude = wave_amplitude(strength, mass.sum() ** 2 / np.sum(mass**2), window)
        self.results.structure = [structure_label(a, s, p)
                                  for a, s, p in zip(self.results.amplitude, strength, pitch)]
        if self.trajectory.has_mass:
            self.results.toomre_wavelength = lambda_c
            self.results.wavelength_over_toomre = wavelength / lambda_c

    def summary(self) -> dict:
        summary = {"wavelength": quantity(self.results.wavelength, "m"),
                   "pitch_angle_deg": quantity(self.results.pitch_angle_deg, "deg"),
                   "strength": quantity(self.results.strength, ""),
                   "amplitude": quantity(self.results.amplitude, "")}
        counts = Counter(self.results.structure)
        summary["structure"] = {"value": counts.most_common(1)[0][0], "unit": "", "frames": dict(counts)}
        summary["wake_frames_share"] = {"value": counts["wakes"] / len(self.results.structure), "unit": ""}
        if self.trajectory.has_mass:
            summary["wavelength_over_toomre"] = quantity(self.results.wavelength_over_toomre, "")
        return summary
