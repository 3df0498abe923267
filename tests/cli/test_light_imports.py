"""`ringlmp sweep status` and `--help` stay light: they import neither MDAnalysis nor matplotlib nor LAMMPS."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import sys
from ringlmp.cli import main
code = main(sys.argv[1:])
heavy = sorted(name for name in ("MDAnalysis", "matplotlib", "lammps") if name in sys.modules)
print("HEAVY=" + ",".join(heavy))
"""


def test_sweep_status_imports_no_heavy_module(tmp_path):
    (tmp_path / "c.toml").write_text('[base.patch]\nsize_m = [30.0, 30.0]\n[base.gravity]\nenabled = false\n'
                                     '[sweep]\n"patch.seed" = [1, 2]\n')
    result = subprocess.run([sys.executable, "-c", PROBE, "sweep", "status", str(tmp_path / "c.toml")],
                            capture_output=True, text=True)
    assert "pending" in result.stdout, result.stderr
    assert "HEAVY=\n" in result.stdout or result.stdout.rstrip().endswith("HEAVY=")
