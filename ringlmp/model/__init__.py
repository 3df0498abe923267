"""The model: what a run simulates and with which numbers — the contact laws (one module per law), self-gravity's
PPPM settings, the start, the run plan (timesteps, rRESPA split, output schedule) and the statepoint id.

Nothing here starts LAMMPS: these modules turn a Config into numbers and LAMMPS commands (ringlmp.engine runs them).
"""
