"""A fresh start's velocities and spins (patch.velocity_distribution, velocity_half_width, initial_spin): the uniform
draw against the uniform law (bounds, rms, KS), the default Gaussian start pinned bit for bit to the start of a
record without these fields, spins in either frame, bad values named, and such records keeping their statepoint ids."""

from __future__ import annotations

import hashlib
import math
import tomllib

import numpy as np
import pytest
from scipy.stats import kstest

from ringlmp.config import RECORD_DEFAULTS, ConfigError, Patch, from_dict, from_record
from ringlmp.model.initial_state import jittered_lattice, random_packing
from ringlmp.physics.hill import shear_velocity_hill
from ringlmp.model.statepoint import physics_dict, same_physics, statepoint_id

NEW_FIELDS = ("velocity_distribution", "velocity_half_width", "initial_spin")
# ~8000 identical 1 m spheres: N = tau L^2 / (pi R^2)
UNIFORM_PATCH = {"size_m": [224.0, 224.0], "tau_dyn": 0.5, "velocity_distribution": "uniform"}
POLYDISPERSE = {"particles": {"radius_min": 0.5, "radius_max": 1.5, "size_index": 3.0},
                "patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.5}, "gravity": {"enabled": False}}
# sha256 of positions, velocities, spins, radii, masses (little-endian float64) of a start made without the three
# fields: the default start is that one, so a record without them (config.RECORD_DEFAULTS) starts the same
DEFAULT_LATTICE_DIGEST = "7b7a57f0750b4dbe0b96bfaf2c2631a1d7a9fd8d7ea679fffcc95a897286f33c"
# The polydisperse packing draws its radii through numpy's power, whose SIMD kernels differ by an ulp between CPUs
# (AVX-512 or not): pinned by moments to 1e-9 instead of bit for bit (any other draw moves them by ~1e-3):
# N, sum R, sum R^3 [m^3], sum m [kg], sum x^2, y^2, z^2 [m^2], sum x R [m^2], sum v_x^2, v_y^2, v_z^2 [m^2 s^-2],
# sum v.x [m^2 s^-1]
POLYDISPERSE_MOMENTS = (412.0, 308.989539180814, 231.739932161781, 970709.957897131, 53316.8952443712,
                        54080.6744191291, 6422.35508371895, 21.8653145716489, 0.000139850162409399,
                        0.00474575287641097, 0.000139946403014846, -0.535081903523362)


def _digest(state) -> str:
    digest = hashlib.sha256()
    for array in (state.positions, state.velocities, state.spins, state.radii, state.masses):
        digest.update(np.ascontiguousarray(array, dtype="<f8").tobytes())
    return digest.hexdigest()


def _moments(state) -> list[float]:
    x, v, r, m = state.positions, state.velocities, state.radii, state.masses
    return [len(r), r.sum(), (r**3).sum(), m.sum(), *(x**2).sum(axis=0), (x[:, 0] * r).sum(), *(v**2).sum(axis=0),
            (v * x).sum()]


def _peculiar(config, state) -> np.ndarray:
    return state.velocities - shear_velocity_hill(state.positions, config.physics.omega_orbit)


@pytest.mark.parametrize("half_width", [Patch.velocity_half_width, 1.0])
def test_uniform_start_is_uniform_within_the_half_width(half_width):
    config = from_dict({"patch": {**UNIFORM_PATCH, "velocity_half_width": half_width}})
    state = jittered_lattice(config)
    n = state.n_particles
    assert 7500 < n < 8500
    w = half_width * config.physics.omega_orbit * config.physics.particles.radius
    v_peculiar = _peculiar(config, state)
    assert np.abs(v_peculiar).max() <= w
    assert np.abs(v_peculiar).max(axis=0) == pytest.approx(w, rel=1e-2)  # the draw fills the interval
    # sampling error of the rms of a uniform law: sigma sqrt(0.8 / N) / 2 (0.5 % here); 5 of them allowed
    assert v_peculiar.std(axis=0) == pytest.approx(np.full(3, w / math.sqrt(3.0)), rel=5 * 0.5 * math.sqrt(0.8 / n))
    assert np.abs(v_peculiar.mean(axis=0)).max() < 5 * w / math.sqrt(3.0 * n)
    for axis in range(3):
        assert kstest(v_peculiar[:, axis], "uniform", args=(-w, 2 * w)).pvalue > 1e-3


def test_default_start_equals_the_gaussian_start_before_the_fields():
    config = from_dict({})
    assert (config.physics.patch.velocity_distribution, config.physics.patch.initial_spin) == ("gaussian", "hill")
    state = jittered_lattice(config)
    assert _digest(state) == DEFAULT_LATTICE_DIGEST
    sigma = config.physics.patch.velocity_dispersion * config.physics.omega_orbit * config.physics.particles.radius
    assert _peculiar(config, state).std(axis=0) == pytest.approx(np.full(3, sigma), rel=0.01)
    assert _moments(random_packing(from_dict(POLYDISPERSE))) == pytest.approx(POLYDISPERSE_MOMENTS, rel=1e-9)


@pytest.mark.parametrize("initial_spin", ["hill", "inertial"])
def test_spins_are_zero_in_the_chosen_frame(initial_spin):
    config = from_dict({"patch": {"size_m": [60.0, 60.0], "tau_dyn": 0.5, "initial_spin": initial_spin}})
    spins = jittered_lattice(config).spins
    # the Hill frame turns at +Omega z-hat: a spin zero in the inertial frame is -Omega z-hat in it
    expected = np.zeros(3) if initial_spin == "hill" else np.array([0.0, 0.0, -config.physics.omega_orbit])
    np.testing.assert_array_equal(spins, np.broadcast_to(expected, spins.shape))


def test_size_distribution_start_honours_the_fields():
    config = from_dict({**POLYDISPERSE, "patch": {**POLYDISPERSE["patch"], "velocity_distribution": "uniform",
                                                  "velocity_half_width": 3.0, "initial_spin": "inertial"}})
    state = random_packing(config)
    w = 3.0 * config.physics.omega_orbit * config.physics.particles.radius_max  # widths count in Omega R_max
    v_peculiar = _peculiar(config, state)
    assert np.abs(v_peculiar).max() <= w
    assert np.abs(v_peculiar).max() > 0.95 * w
    np.testing.assert_array_equal(state.spins[:, 2], -config.physics.omega_orbit)
    np.testing.assert_array_equal(state.spins[:, :2], 0.0)


@pytest.mark.parametrize(("patch", "named", "allowed"), [
    ({"velocity_distribution": "maxwell"}, "patch.velocity_distribution", "'gaussian', 'uniform'"),
    ({"initial_spin": "body"}, "patch.initial_spin", "'hill', 'inertial'"),
    ({"velocity_distribution": "uniform", "velocity_half_width": -1.0}, "patch.velocity_half_width", "[0, 1000]"),
    ({"velocity_half_width": 1.0}, "patch.velocity_half_width", "'uniform' only"),
    ({"velocity_distribution": "uniform", "velocity_dispersion": 5.0}, "patch.velocity_dispersion", "'gaussian' only"),
])
def test_bad_values_name_the_field(patch, named, allowed):
    with pytest.raises(ConfigError) as err:
        from_dict({"patch": patch})
    assert named in str(err.value) and allowed in str(err.value)


def test_a_written_config_reads_back(tmp_path):
    for patch in ({}, {"velocity_distribution": "uniform", "velocity_half_width": 1.0, "initial_spin": "inertial"}):
        config = from_dict({"patch": patch})
        path = tmp_path / "config.toml"
        path.write_text(config.to_toml())
        assert from_record(tomllib.loads(path.read_text())) == config


def test_records_without_the_fields_keep_their_ids():
    assert RECORD_DEFAULTS[("patch", "velocity_half_width")] == Patch.velocity_half_width
    config = from_dict({"patch": {"tau_dyn": 0.9}})
    record = physics_dict(config)
    for name in NEW_FIELDS:
        del record["patch"][name]
    assert same_physics(record, physics_dict(config))
    restored = from_record({**record, "run": {}})
    assert restored.physics == config.physics
    assert statepoint_id(restored) == statepoint_id(config)
    uniform_inertial = config.replace(patch={"velocity_distribution": "uniform", "initial_spin": "inertial"})
    assert statepoint_id(uniform_inertial) != statepoint_id(config)
    assert not same_physics(record, physics_dict(uniform_inertial))
