"""The LAMMPS side: the deck rendered from templates/, the LAMMPS Python module and its MPI, the plugin's location
and version, the launcher of MPI ranks, the per-rank worker and the memory estimate of a LAMMPS process."""
