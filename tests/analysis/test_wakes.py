"""Wake wavelength and pitch angle from a planted sinusoidal density wave on a sheared lattice."""
import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, sample_wave
from ringlmp.analysis import ShearLattice, Trajectory, WakeSpectrum


@pytest.mark.parametrize("mode", [(3, 1), (4, -1), (2, 3)])
def test_sinusoidal_wave_recovered(write_trajectory, mode):
    """The wave must be periodic on the sheared lattice: k.e_radial = 2 pi m, k.e_azimuthal = 2 pi n."""
    rng = np.random.default_rng(11)
    length_x, length_y, shear = 400.0, 360.0, 0.3 * 360.0
    m, n = mode
    k_x = 2 * np.pi * (m + n * shear / length_y) / length_x  # solves k_x L_x - k_y s = 2 pi m
    k_y = 2 * np.pi * n / length_y
    wavelength = 2 * np.pi / np.hypot(k_x, k_y)
    pitch_deg = np.degrees(np.arctan(k_y / k_x))  # crests perpendicular to k; from +y, positive trailing
    lattice = ShearLattice(length_x, length_y, shear)
    positions = sample_wave(rng, 30000, lattice, k_x, k_y)
    mass = 500.0
    path = write_trajectory(positions, 1.0, box_edges(length_x, length_y, shear), mass=mass)
    result = WakeSpectrum(Trajectory(path)).run().results
    assert result.wavelength[0] == pytest.approx(wavelength, rel=0.05)
    assert result.pitch_angle_deg[0] == pytest.approx(pitch_deg, rel=0.05)
    lambda_c = 4 * np.pi**2 * 6.674e-11 * (30000 * mass / (length_x * length_y)) / OMEGA**2
    assert result.wavelength_over_toomre[0] == pytest.approx(result.wavelength[0] / lambda_c, rel=1e-12)
    # the density wave's Fourier amplitude is A N / 2 particles: power over the Poisson level N is A^2 N / 4 (+1)
    assert result.strength[0] == pytest.approx(0.9**2 * 30000 / 4 + 1, rel=0.06)
    assert result.amplitude[0] == pytest.approx(0.9, rel=0.03)


def test_a_structureless_layer_has_wake_strength_near_the_largest_of_its_noise_modes(write_trajectory):
    """Randomly placed particles: each mode's power over N is exponential with mean 1, so the strongest of the
    ~2000 allowed modes lies near ln(2000) = 7.6 and above 20 with probability 2000 e^-20 = 4e-6."""
    rng = np.random.default_rng(5)
    length = 300.0
    positions = np.column_stack([(rng.random((20000, 2)) - 0.5) * length, np.zeros(20000)])
    path = write_trajectory(positions, 1.0, box_edges(length, length, 0.2 * length), mass=500.0)
    spectrum = WakeSpectrum(Trajectory(path))
    strength = spectrum.run().results.strength[0]
    assert 3.0 < strength < 20.0
    assert spectrum.results.amplitude[0] < 2 * np.sqrt(20.0 / 20000)
    assert spectrum.summary()["structure"]["value"] == "structureless"


def test_the_amplitude_of_a_short_wave_is_corrected_for_the_cells_smoothing(write_trajectory):
    """Mode (12, 4) of a 64-cell grid: the cells shrink its amplitude by sinc(12/64) sinc(4/64) = 0.937."""
    rng = np.random.default_rng(9)
    length = 300.0
    lattice = ShearLattice(length, length, 0.0)
    k_x, k_y = 2 * np.pi * 12 / length, 2 * np.pi * 4 / length
    positions = sample_wave(rng, 30000, lattice, k_x, k_y, amplitude=0.9)
    path = write_trajectory(positions, 1.0, box_edges(length, length, 0.0), mass=500.0)
    assert WakeSpectrum(Trajectory(path)).run().results.amplitude[0] == pytest.approx(0.9, rel=0.03)


@pytest.mark.parametrize("mode, label", [((3, 1), "wakes"), ((1, -3), "aggregates")])
def test_a_strong_wave_is_named_by_its_pitch(write_trajectory, mode, label):
    """A 50 % density wave of 20 000 particles: trailing (pitch ~20 deg) is "wakes", leading is "aggregates"."""
    rng = np.random.default_rng(8)
    length = 300.0
    lattice = ShearLattice(length, length, 0.0)
    k_x, k_y = 2 * np.pi * mode[0] / length, 2 * np.pi * mode[1] / length
    positions = sample_wave(rng, 20000, lattice, k_x, k_y, amplitude=0.5)
    path = write_trajectory(positions, 1.0, box_edges(length, length, 0.0), mass=500.0)
    spectrum = WakeSpectrum(Trajectory(path)).run()
    assert spectrum.results.amplitude[0] == pytest.approx(0.5, rel=0.05)
    assert spectrum.summary()["structure"]["value"] == label


def test_the_share_of_wake_frames_counts_the_frames_with_a_strong_trailing_wave(write_trajectory):
    """Four frames: two trailing waves (mode (3, 1)), one leading (1, -3) and one random layer: half are wakes."""
    rng = np.random.default_rng(12)
    length = 300.0
    lattice = ShearLattice(length, length, 0.0)
    waves = [sample_wave(rng, 20000, lattice, 2 * np.pi * m / length, 2 * np.pi * n / length, amplitude=0.5)
             for m, n in ((3, 1), (1, -3), (3, 1))]
    random_layer = np.column_stack([(rng.random((20000, 2)) - 0.5) * length, np.zeros(20000)])
    path = write_trajectory(np.stack(waves + [random_layer]), 1.0, box_edges(length, length, 0.0), mass=500.0,
                            times=np.arange(4) * 100.0)
    spectrum = WakeSpectrum(Trajectory(path)).run()
    assert spectrum.results.structure == ["wakes", "aggregates", "wakes", "structureless"]
    assert spectrum.summary()["wake_frames_share"]["value"] == pytest.approx(0.5)
