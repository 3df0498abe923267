"""A run's lifecycle: the Simulation (LAMMPS started, stepped and stopped), the operations its loop composes
(frames, checkpoints, guards, equilibrium stop, progress), the run folder that owns every file of a run, and the
parked resume state that carries a run across machines."""
