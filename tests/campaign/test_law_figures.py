"""docs/results/make_law_figures.py draws, as the new law, the runs it names: pkdgrav's law and start in the
2 x 2 lambda_c box at the cohesion and softening it gives each (checked against the campaign files that define the
runs)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / "results" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_new_law_runs_are_the_runs_it_names():
    figures = _script("make_law_figures")
    configs = figures.make_runs.configs()
    for run_id, (cohesion, softening) in figures.NEW_RUNS.items():
        physics = configs[run_id].physics
        lx, ly = physics.patch_size
        assert (physics.contact.law, physics.patch.velocity_distribution) == ("pkdgrav", "uniform"), run_id
        assert (physics.cohesion.strength, physics.contact.softening) == (cohesion, softening), run_id
        assert (round(lx / physics.toomre_wavelength, 6), round(ly / physics.toomre_wavelength, 6)) == (2.0, 2.0)
        assert physics.gravity.enabled and physics.contact.restitution_n == 0.8 and not physics.contact.pkdgrav_parts
