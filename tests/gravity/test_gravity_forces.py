"""ringlmp's PPPM gravity against independent answers: direct summation, two bodies, a uniform sheet."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from gravity_patch import lammps_gravity, patch_config, random_layer
from gravity_reference import G_NEWTON, sheet_forces, two_body_force
from ringlmp import load
from ringlmp.physics.hill import hill_to_lammps
from ringlmp.model import gravity

ACCURACY = 1e-3
STATES = Path(__file__).resolve().parents[2] / "benchmarks" / "states"


@pytest.fixture(scope="module")
def sheet_case():
    """~400 particles in a 30 m x 30 m patch (tau 1.4), layer 6 R thick, at tilt 0.3 L_X."""
    config = patch_config(30.0, accuracy=ACCURACY)
    length_x, length_y, _ = gravity.box_lammps(config)
    tilt = 0.3 * length_x
    positions = random_layer(config.physics.n_particles, length_x, length_y, tilt, 6.0, config.physics.particles.radius, seed=7)
    return config, positions, tilt


def _rms_error(forces, reference, scale):
    return float(np.sqrt(np.mean(np.sum((forces - reference) ** 2, axis=1))) / scale)


def test_reference_is_converged(sheet_case):
    config, positions, tilt = sheet_case
    length_x, length_y, _ = gravity.box_lammps(config)
    masses = np.full(len(positions), config.physics.particle_mass)
    subset = positions[:150]
    narrow = sheet_forces(subset, masses[:150], length_x, length_y, tilt)
    wide = sheet_forces(subset, masses[:150], length_x, length_y, tilt, r_mid_sides=10.0, width_sides=2.0)
    assert _rms_error(narrow, wide, gravity.reference_force(config)) < 1e-6


@pytest.mark.parametrize("tilt_fraction", [0.0, 0.3, -0.45])
def test_forces_match_direct_summation(sheet_case, tilt_fraction):
    config, positions, tilt0 = sheet_case
    length_x, length_y, _ = gravity.box_lammps(config)
    tilt = tilt_fraction * length_x
    # the same particles, re-expressed in the cell of this tilt (shift along the tilted lattice vector's X)
    shifted = positions.copy()
    shifted[:, 0] += (tilt - tilt0) * (shifted[:, 1] / length_y)
    forces, x_after, _ = lammps_gravity(config, shifted, tilt)
    reference = sheet_forces(x_after, np.full(len(x_after), config.physics.particle_mass), length_x, length_y, tilt)
    error = _rms_error(forces, reference, gravity.reference_force(config))
    estimate = gravity.choose_pppm(config).error_total
    assert error < ACCURACY, f"rms error {error:.3g} of F_ref at tilt {tilt_fraction} L_X (estimate {estimate:.3g})"


def test_forces_match_direct_summation_after_box_flip(sheet_case):
    config, positions, tilt0 = sheet_case
    length_x, length_y, _ = gravity.box_lammps(config)
    start_tilt = 0.49 * length_x
    shifted = positions.copy()
    shifted[:, 0] += (start_tilt - tilt0) * (shifted[:, 1] / length_y)
    # 3 steps of 1 ms at a tilt rate of 10 L_X per s carry xy past +L_X/2: LAMMPS flips it to about -0.48 L_X
    forces, x_after, tilt = lammps_gravity(config, shifted, start_tilt, deform_steps=3,
                                           deform_rate=10.0 * length_x)
    assert tilt < 0.0, f"box did not flip (xy = {tilt:g})"
    reference = sheet_forces(x_after, np.full(len(x_after), config.physics.particle_mass), length_x, length_y, tilt)
    error = _rms_error(forces, reference, gravity.reference_force(config))
    assert error < ACCURACY, f"rms error {error:.3g} of F_ref after the flip (xy = {tilt / length_x:.3f} L_X)"


def test_two_bodies_attract_newtonian():
    """Two particles alone in a 200 m box, with the PPPM settings ringlmp picks for a tau = 1.4 patch of that box.

    Touching (r = 2R) the pull is G m^2 / r^2 to the relative accuracy; at every separation the absolute error is
    below accuracy x F_ref, the convention of `[gravity] accuracy` (the pair force at 20 m is 1e-3 F_ref).
    """
    side = 200.0
    pair_config = patch_config(side, tau_dyn=2.0 * math.pi / side**2)  # N = 2
    assert pair_config.physics.n_particles == 2
    tuned = gravity.choose_pppm(patch_config(side))
    settings = gravity.settings_for(pair_config, tuned.g_ewald, tuned.mesh, tuned.cutoff, tuned.order)
    f_ref = gravity.reference_force(patch_config(side))
    for separation in (2.0, 5.0, 10.0, 20.0):
        positions = np.array([[-0.5 * separation, 3.0, 0.2], [0.5 * separation, 3.0, 0.2]])
        forces, _, _ = lammps_gravity(pair_config, positions, 0.0, settings=settings)
        expected = two_body_force(pair_config.physics.particle_mass, separation)
        # attraction along the line of centres (+X on the left particle); the images 200 m away change it by
        # (r / L)^3 ~ 1e-3 of itself at 20 m, 1e-6 F_ref
        assert abs(forces[0, 0] - expected) < ACCURACY * f_ref
        assert abs(forces[1, 0] + expected) < ACCURACY * f_ref
        assert np.all(np.abs(forces[:, 1:]) < ACCURACY * f_ref)
        if separation == 2.0 * pair_config.physics.particles.radius:
            assert forces[0, 0] == pytest.approx(expected, rel=ACCURACY)


def _lattice_sheet(config, spacing_count: int, probe_heights):
    length_x, length_y, _ = gravity.box_lammps(config)
    grid = (np.arange(spacing_count) + 0.5) / spacing_count - 0.5
    xs, ys = np.meshgrid(grid * length_x, grid * length_y, indexing="ij")
    sheet = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    probes = np.array([[0.13 * length_x, 0.21 * length_y, h] for h in probe_heights])
    return np.vstack([sheet, probes])


def test_uniform_sheet_pulls_with_two_pi_g_sigma():
    side = 40.0
    count = 20  # 20 x 20 lattice, spacing 2 m
    config = patch_config(side, tau_dyn=(count * count + 2) * math.pi / side**2, height_factor=1.3)
    heights = (8.0, -8.0)
    positions = _lattice_sheet(config, count, heights)
    forces, x_after, _ = lammps_gravity(config, positions, 0.0)
    sigma_sheet = count * count * config.physics.particle_mass / side**2
    expected = 2.0 * math.pi * G_NEWTON * sigma_sheet * config.physics.particle_mass
    # each probe also feels the other probe's sheet of images 16 m away: -2 pi G (m / A) m sign(dz)
    probe_pair = 2.0 * math.pi * G_NEWTON * config.physics.particle_mass**2 / side**2
    for k, height in enumerate(heights):
        fz = forces[count * count + k, 2]
        target = -math.copysign(expected + probe_pair, height)
        assert fz == pytest.approx(target, rel=0.01), f"probe at z = {height}: {fz:g} N, expected {target:g} N"


def test_background_correction_only_changes_vertical_forces(sheet_case):
    config, positions, tilt = sheet_case
    with_fix, x, _ = lammps_gravity(config, positions, tilt, background=True)
    without, _, _ = lammps_gravity(config, positions, tilt, background=False)
    scale = gravity.reference_force(config)
    np.testing.assert_allclose(with_fix[:, :2], without[:, :2], rtol=0, atol=1e-12 * scale)
    # the difference is exactly the neutralising background's field, -(4 pi G m M / V)(z - z_cm), plus the vertical
    # pull of the erfc pair forces cut beyond rc, -2 pi G m (M / A) erfc(g rc) / rc (z - z_cm)
    settings = gravity.choose_pppm(config)
    length_x, length_y, length_z = gravity.box_lammps(config)
    mass = config.physics.particle_mass
    total_mass = mass * len(x)
    area = length_x * length_y
    coefficient = (4.0 * math.pi * G_NEWTON * total_mass / (area * length_z)
                   + 2.0 * math.pi * G_NEWTON * total_mass / area
                   * math.erfc(settings.g_ewald * settings.cutoff) / settings.cutoff)
    expected = -coefficient * mass * (x[:, 2] - x[:, 2].mean())
    np.testing.assert_allclose(with_fix[:, 2] - without[:, 2], expected, rtol=1e-9, atol=1e-12 * scale)



def test_forces_in_a_clumped_state_of_the_science_runs_meet_the_accuracy():
    """Issue 31: a 7 Pa clump state at paper stiffness (benchmarks/states/clump7_s1.h5: 7,493 particles, 1 lambda_c,
    2.7 contacts per particle, 2x the uniform layer's neighbours within the gravity cutoff). gravity.py picks its PPPM
    for a uniform layer; on this state its forces meet the accuracy, and its estimate predicts their error within
    10 %, measured on all particles against PPPM at 1e-5. That reference is itself checked against direct summation
    over the sheared images on 50 particles (within 0.1 of the accuracy, so it measures the 1e-3 choice's error to
    10 %). Measured: 0.969e-3 against the estimate 0.964e-3; the 1e-5 reference 2.0e-5 from direct summation."""
    config = load(STATES / "clump7_s1.toml")
    with h5py.File(STATES / "clump7_s1.h5") as frames:
        positions = hill_to_lammps(np.array(frames["particles/ring/position/value"][-1]))
    length_x, length_y, _ = gravity.box_lammps(config)
    positions[:, 0] -= np.round(positions[:, 0] / length_x) * length_x  # the state in the untilted cell
    positions[:, 1] -= np.round(positions[:, 1] / length_y) * length_y
    chosen = gravity.choose_pppm(config)
    forces, _, _ = lammps_gravity(config, positions, 0.0, settings=chosen)
    reference, x_after, _ = lammps_gravity(config, positions, 0.0,
                                           settings=gravity.choose_pppm(config.replace(gravity={"accuracy": 1e-5})))
    scale = gravity.reference_force(config)
    targets = np.random.default_rng(31).choice(len(x_after), 50, replace=False)
    direct = sheet_forces(x_after, np.full(len(x_after), config.physics.particle_mass), length_x, length_y, 0.0,
                          r_mid_sides=4.0, width_sides=1.0, targets=targets)
    reference_error = _rms_error(reference[targets], direct, scale)
    error = _rms_error(forces, reference, scale)
    print(f"clumped state: rms error {error:.4g} of F_ref, estimate {chosen.error_total:.4g}; "
          f"the 1e-5 reference {reference_error:.3g} from direct summation")
    assert reference_error < 0.1 * config.physics.gravity.accuracy
    assert error < config.physics.gravity.accuracy
    assert error == pytest.approx(chosen.error_total, rel=0.1)
