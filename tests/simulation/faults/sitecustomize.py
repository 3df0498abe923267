"""Fault injection for tests/simulation/test_fault_injection.py, loaded by every Python process of a run (the
driver and its MPI workers) when this folder is first on PYTHONPATH.

RINGLMP_FAULT = "frame:K" kills the process with SIGKILL in the middle of its K-th frame write (the frame's
positions appended, its velocities and the rest not, nothing published); "checkpoint:K" kills it at its K-th
checkpoint, after LAMMPS wrote the complete checkpoint.<step>.restart.partial and before it is named."""
import os
import signal

_FAULT = os.environ.get("RINGLMP_FAULT")

if _FAULT:
    _where, _count = _FAULT.split(":")
    _calls = [0]

    def _die_at_count():
        _calls[0] += 1
        if _calls[0] == int(_count):
            os.kill(os.getpid(), signal.SIGKILL)

    if _where == "frame":
        from ringlmp.io.h5md import writer

        def _append_then_die(rows, index):
            """The writer's row appender, dying right after the K-th frame's positions are written."""
            for dataset, row in rows.items():
                dataset.resize(index + 1, axis=0)
                dataset[index] = row
                if dataset.name.endswith("/position/value"):
                    _die_at_count()

        writer._append = _append_then_die
    elif _where == "checkpoint":
        from ringlmp.lifecycle.run_folder import RunFolder

        _keep = RunFolder.keep_checkpoint

        def _die_then_keep(self, step, retained_every, status):
            _die_at_count()  # the run folder keeps checkpoints on rank 0 only
            _keep(self, step, retained_every, status)

        RunFolder.keep_checkpoint = _die_then_keep
