"""Physical facts are kept once: the plugin's header carries Python's values, and no module re-types them."""

from __future__ import annotations

import math
import re
from pathlib import Path

import ringlmp
from ringlmp import from_dict
from ringlmp.analysis.tremaine import orbital_radius_from_omega
from ringlmp.physics import constants

ROOT = Path(ringlmp.__file__).resolve().parent
PLUGIN_HEADER = ROOT.parent / "plugins" / "ringlmp_physics.h"


def test_plugin_header_carries_the_shear_rate_of_physics_constants():
    text = PLUGIN_HEADER.read_text()
    value = float(re.search(r"constexpr double SHEAR_RATE = ([0-9.eE+-]+);", text).group(1))
    assert value == constants.SHEAR_RATE
    fix_hill = (ROOT.parent / "plugins" / "fix_hill.cpp").read_text()
    assert "1.5 *" not in fix_hill and "* 1.5" not in fix_hill


def test_no_module_retypes_a_constant():
    literals = {"6.674": "G", "3.793": "SATURN_GM", "8.98755": "COULOMB_QQR2E_SI"}
    offenders = []
    for path in ROOT.rglob("*.py"):
        if path.name == "constants.py":
            continue
        for literal, name in literals.items():
            if literal in path.read_text():
                offenders.append(f"{path.relative_to(ROOT)} re-types {name}")
    for path in ROOT.rglob("*.py"):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#")[0]
            if re.search(r"(?<![\w.])1\.5 \* (omega|self\.omega|config\.omega|Omega)", code):
                offenders.append(f"{path.relative_to(ROOT)}:{number} types the shear rate")
    assert offenders == []


def test_the_analysis_infers_the_orbit_the_config_has():
    # the pipeline infers the orbit radius from Omega; with one GM it gets the config's radius back exactly
    config = from_dict({"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False}})
    assert math.isclose(orbital_radius_from_omega(config.physics.omega_orbit), config.physics.planet.orbit_radius, rel_tol=1e-12)
