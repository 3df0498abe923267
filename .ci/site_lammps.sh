#!/usr/bin/env bash
# A second LAMMPS for CI besides the pinned wheel: the oldest the plugin supports, LAMMPS 2 Aug 2023 (stable, update 3),
# from its PyPI wheel in a venv of its own with the MPICH closest to the one its liblammps is linked with (the wheel
# bundles MPICH 3.0.4; PyPI's oldest is 3.4.3, the same ABI) as "the site's MPI", laid out as an installed LAMMPS
# (<prefix>/lib/cmake/LAMMPS), and ringlmp's plugin built against it with plain CMake, as a site would.
#   .ci/site_lammps.sh OUT_DIR [LAMMPS_WHEEL_VERSION MPICH_VERSION]
# -> OUT_DIR/env exports RINGLMP_SITE_LAMMPS_PLUGIN, RINGLMP_SITE_LMP and RINGLMP_SITE_MPIEXEC, read by
# tests/plugins/test_site_lammps.py. Needs python3, cmake and a C++17 compiler; downloads from PyPI only.
# 29 Aug 2024 passes too: .ci/site_lammps.sh OUT_DIR 2024.8.29.1.0 4.2.3 (it bundles MPICH 4.2.2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$1"
out=$(cd "$1" && pwd)

python3 -m venv "$out/venv"
"$out/venv/bin/python" -m pip install -q "lammps==${2:-2023.8.2.3.1}" "mpich==${3:-3.4.3}"
wheel=$("$out/venv/bin/python" -c 'import importlib.util, pathlib
print(pathlib.Path(importlib.util.find_spec("lammps").origin).parent)')

# The wheel's CMake package takes its prefix as three folders above LAMMPS_Targets.cmake (as in an install's
# <prefix>/lib/cmake/LAMMPS) and finds ./lmp, ./liblammps.so.0, ./phana and include/lammps there: give it that prefix.
prefix="$out/prefix"
rm -rf "$prefix"
mkdir -p "$prefix/lib/cmake/LAMMPS"
cp "$wheel"/cmake/LAMMPS/*.cmake "$prefix/lib/cmake/LAMMPS/"
ln -s "$wheel/include" "$prefix/include"
for file in lmp liblammps.so.0 phana; do ln -s "$wheel/$file" "$prefix/$file"; done

started=$(date +%s)
rm -rf "$out/build" "$out/install"
nice cmake -S "$root" -B "$out/build" -DLAMMPS_DIR="$prefix/lib/cmake/LAMMPS" \
  -DMPI_CXX_COMPILER="$out/venv/bin/mpicxx" >"$out/build.log"
nice cmake --build "$out/build" -j2 >>"$out/build.log"
cmake --install "$out/build" --prefix "$out/install" >>"$out/build.log"
plugin="$out/install/lib/ringlmp/ringlmpplugin.so"
test -f "$plugin"
grep "ringlmp plugin for LAMMPS" "$out/build.log"
echo "site LAMMPS: $plugin built with plain CMake in $(($(date +%s) - started)) s"

cat >"$out/env" <<EOF
export RINGLMP_SITE_LAMMPS_PLUGIN="$plugin"
export RINGLMP_SITE_LMP="$wheel/lmp"
export RINGLMP_SITE_MPIEXEC="$out/venv/bin/mpiexec"
EOF
