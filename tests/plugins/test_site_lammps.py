"""The plugin built with plain CMake against a site's LAMMPS (CMakeLists.txt outside pip) runs ringlmp's decks in
that LAMMPS as the pip-built plugin does in the wheel.

.ci/run builds it against a second LAMMPS, the oldest supported, 2 Aug 2023 (.ci/site_lammps.sh), and sets
RINGLMP_SITE_LAMMPS_PLUGIN, RINGLMP_SITE_LMP and RINGLMP_SITE_MPIEXEC; without them these tests fail on CI and are
skipped elsewhere. A site checks its own build the same way (docs/guide/install.md)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ringlmp.engine.runtime import lmp_executable, subprocess_environment
from ringlmp.engine.plugin import built_for, version_text, wheel_lammps_version

ROOT = Path(__file__).resolve().parents[2]
SITE_VARIABLES = ("RINGLMP_SITE_LAMMPS_PLUGIN", "RINGLMP_SITE_LMP", "RINGLMP_SITE_MPIEXEC")
OLDEST_SUPPORTED = "2 Aug 2023"  # CMakeLists.txt's RINGLMP_LAMMPS_OLDEST
# a dense, cohesive, self-gravitating patch: contacts (ring/contact with bridge cohesion), PPPM under rRESPA and
# fix hill all act within 0.02 orbits
DECK_CONFIG = """\
[patch]
size_m = [30.0, 30.0]
tau_dyn = 1.2
velocity_dispersion = 5.0
seed = 3
[cohesion]
model = "bridge"
strength = 1.0
[gravity]
enabled = true
[run]
orbits = 0.02
output_interval = "0.005 orbits"
"""


def missing(reason: str):
    """Fail on CI, which must provide the build; skip elsewhere."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason} on CI (.ci/run must build it: .ci/site_lammps.sh)")
    pytest.skip(f"{reason}: set {', '.join(SITE_VARIABLES)} from .ci/site_lammps.sh OUT_DIR's OUT_DIR/env "
                "(CI sets them and fails without them)")


@pytest.fixture(scope="module")
def site():
    """The site build's plugin, lmp and mpiexec, from the environment."""
    unset = [name for name in SITE_VARIABLES if not os.environ.get(name)]
    if unset:
        missing(f"no plugin built against a site LAMMPS ({', '.join(unset)} unset)")
    paths = {name: Path(os.environ[name]) for name in SITE_VARIABLES}
    for name, path in paths.items():
        assert path.is_file(), f"{name}={path} names no file"
    return paths


def cmake() -> str:
    found = shutil.which("cmake")
    if found is None:
        missing("no cmake on PATH")
    return found


def configure(tmp_path: Path, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run([cmake(), "-S", str(ROOT), "-B", str(tmp_path / "build"), *options],
                          capture_output=True, text=True, timeout=300)


def test_plain_cmake_without_a_lammps_names_both_ways(tmp_path):
    result = configure(tmp_path)
    assert result.returncode != 0
    assert "-DLAMMPS_DIR=<prefix>/lib/cmake/LAMMPS" in result.stderr
    assert "-DLAMMPS_SOURCE_DIR=<lammps>/src" in result.stderr


def test_plain_cmake_refuses_a_lammps_older_than_tested(tmp_path):
    # Debian bookworm's liblammps-dev is 20220106 (docs/guide/install.md): a source tree of that version
    source = tmp_path / "lammps" / "src"
    source.mkdir(parents=True)
    (source / "lammps.h").write_text("")
    (source / "version.h").write_text('#define LAMMPS_VERSION "6 Jan 2022"\n')
    result = configure(tmp_path, f"-DLAMMPS_SOURCE_DIR={source}", "-DBUILD_MPI=OFF")
    assert result.returncode != 0
    message = " ".join(result.stderr.split())
    assert "LAMMPS 6 Jan 2022" in message and f"LAMMPS {OLDEST_SUPPORTED} or newer is needed" in message
    assert "22 Jul 2025" in message  # the tested versions are named


def test_plain_cmake_explains_a_wheels_package(tmp_path):
    """A PyPI wheel's CMake package points one folder above the wheel: say so instead of CMake's missing-file error."""
    package = lmp_executable().parent / "cmake" / "LAMMPS"
    result = configure(tmp_path, f"-DLAMMPS_DIR={package}")
    assert result.returncode != 0
    assert "CMake package of a PyPI lammps wheel" in " ".join(result.stderr.split())


def frames(dump: Path) -> list[np.ndarray]:
    """Every frame of a dump (columns of the deck's dump: id x y z vx vy vz omegax omegay omegaz radius mass),
    sorted by id."""
    result = []
    for block in dump.read_text().split("ITEM: TIMESTEP\n")[1:]:
        rows = block.split("ITEM: ATOMS")[1].split("\n", 1)[1].split()
        table = np.array(rows, dtype=float).reshape(-1, 12)
        result.append(table[np.argsort(table[:, 0])])
    return result


@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    """A rendered standalone deck (ringlmp render) and the wheel's run of it with the pip-built plugin."""
    folder = tmp_path_factory.mktemp("site_deck")
    (folder / "patch.toml").write_text(DECK_CONFIG)
    rendered = subprocess.run([sys.executable, "-m", "ringlmp.cli", "render", str(folder / "patch.toml"), "-o",
                               str(folder / "deck")], capture_output=True, text=True)
    assert rendered.returncode == 0, rendered.stderr
    wheel_run = folder / "wheel"
    shutil.copytree(folder / "deck", wheel_run)
    ran = subprocess.run([str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"],
                         cwd=wheel_run, env=subprocess_environment(), capture_output=True, text=True, timeout=600)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    return folder


def run_with_site_lammps(deck: Path, site, name: str, ranks: int) -> Path:
    """The deck run by the site's lmp: one rank loads the plugin with `plugin load` before `include in.lmp`, two
    ranks autoload it from LAMMPS_PLUGIN_PATH (the two ways docs/guide/install.md gives)."""
    run = deck / name
    shutil.copytree(deck / "deck", run)
    env = {key: value for key, value in os.environ.items() if key != "LAMMPS_PLUGIN_PATH"}
    env["OMP_NUM_THREADS"] = "1"
    plugin = site["RINGLMP_SITE_LAMMPS_PLUGIN"]
    if ranks == 1:
        (run / "site.lmp").write_text(f'plugin load "{plugin}"\ninclude in.lmp\n')
        command = [str(site["RINGLMP_SITE_LMP"]), "-in", "site.lmp"]
    else:
        env["LAMMPS_PLUGIN_PATH"] = str(plugin.parent)
        command = [str(site["RINGLMP_SITE_MPIEXEC"]), "-n", str(ranks), str(site["RINGLMP_SITE_LMP"]), "-in", "in.lmp"]
    ran = subprocess.run(command + ["-log", "log.lammps", "-screen", "none"], cwd=run, env=env,
                         capture_output=True, text=True, timeout=600)
    assert ran.returncode == 0, ran.stdout + ran.stderr + (run / "log.lammps").read_text()
    return run


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_site_lammps_runs_the_deck_as_the_wheel(deck, site, ranks):
    run = run_with_site_lammps(deck, site, f"site{ranks}", ranks)
    log = (run / "log.lammps").read_text()
    site_version = version_text(built_for(site["RINGLMP_SITE_LAMMPS_PLUGIN"]))
    assert f"LAMMPS ({site_version}" in log  # the LAMMPS the plugin was built for ran it
    # the deck's plugin styles ran (an unknown style is an error), and LAMMPS found the plugin of its own version
    assert "pair_style      hybrid/overlay ring/contact" in log and "Total wall time" in log
    assert "compiled for LAMMPS version" not in log  # LAMMPS's warning for a plugin of another version
    ours, reference = frames(run / "dump.lammpstrj"), frames(deck / "wheel" / "dump.lammpstrj")
    assert len(ours) == len(reference) >= 5
    for site_frame, wheel_frame in zip(ours, reference):
        np.testing.assert_array_equal(site_frame[:, 0], wheel_frame[:, 0])
        # the two builds differ in compiler and LAMMPS version only: round-off, grown by the collisions
        np.testing.assert_allclose(site_frame[:, 1:4], wheel_frame[:, 1:4], rtol=0, atol=1e-6)  # m
        np.testing.assert_allclose(site_frame[:, 4:7], wheel_frame[:, 4:7], rtol=0, atol=1e-8)  # m/s
        np.testing.assert_allclose(site_frame[:, 7:10], wheel_frame[:, 7:10], rtol=0, atol=1e-8)  # rad/s
    first, last = reference[0], reference[-1]
    assert np.abs(first[:, 7:10]).max() == 0.0  # the spins start at rest (in the LAMMPS frame, as in the Hill frame)
    spun = np.count_nonzero(np.abs(last[:, 7:10]).max(axis=1) > 1e-6)
    assert spun >= 10, f"only {spun} particles collided: the deck does not test the contact kernel"
    assert np.abs(last[:, 1:4] - first[:, 1:4]).max() > 1.0  # m: the particles moved


def test_the_wheel_refuses_a_plugin_built_for_the_site_lammps(site):
    """LAMMPS only warns about a plugin of another version; ringlmp refuses it before loading it."""
    # (importing lammps put the pip-built plugin's folder on this process's LAMMPS_PLUGIN_PATH: not the child's)
    env = {key: value for key, value in os.environ.items() if key != "LAMMPS_PLUGIN_PATH"}
    env["RINGLMP_PLUGIN"] = str(site["RINGLMP_SITE_LAMMPS_PLUGIN"])
    probe = ("from ringlmp.engine.runtime import LammpsUnavailable, new_lammps\n"
             "from ringlmp.engine.plugin import plugin_directory\n"
             "assert plugin_directory() == ''  # not autoloaded by the wheel\n"
             "try:\n    new_lammps(['-log', 'none', '-screen', 'none'])\n"
             "except LammpsUnavailable as error:\n    print(error)\n")
    result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    site_version = version_text(built_for(site["RINGLMP_SITE_LAMMPS_PLUGIN"]))
    if site_version == version_text(wheel_lammps_version()):
        missing(f"the site build is of the wheel's LAMMPS version, {site_version}")
    assert f"built for LAMMPS {site_version}, this LAMMPS is {version_text(wheel_lammps_version())}" in result.stdout
