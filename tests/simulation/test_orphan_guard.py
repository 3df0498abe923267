"""The orphan guard of an MPI rank (operations.OrphanGuard), each case in a process of its own (the guard ends
its process): rank 0's record of the parent's death is the last word in status.json, and the other ranks wait
for it before they exit (the first rank to exit makes the MPI launcher kill the rest)."""

import json
import subprocess
import sys
import textwrap
import time

from ringlmp.lifecycle.operations import ORPHAN_EXIT_CODE


def _dead_pid():
    """The pid of a process that has ended and been reaped."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _guarded(run, rank, main_loop):
    """A process whose rank-`rank` guard watches a dead parent while its main thread runs `main_loop`."""
    script = textwrap.dedent(f"""
        import time
        from pathlib import Path
        from ringlmp.lifecycle.operations import OrphanGuard
        from ringlmp.lifecycle.run_folder import RunFolder
        folder = RunFolder(Path({str(run)!r}))
        OrphanGuard({_dead_pid()}, {rank}, folder.path).start()
        print("watching", flush=True)
    """) + textwrap.dedent(main_loop)
    return subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_rank0_record_is_not_replaced_by_the_main_threads_status_writes(tmp_path):
    run = tmp_path / "r"
    run.mkdir()
    for _ in range(5):  # the main thread writes "running" without pause: a race it must lose every time
        process = _guarded(run, 0, """
            step = 0
            while True:
                step += 1
                folder.write_status({"state": "running", "step": step})
        """)
        _, stderr = process.communicate(timeout=60)
        status = json.loads((run / "status.json").read_text())
        assert process.returncode == ORPHAN_EXIT_CODE, stderr
        assert status["state"] == "failed" and "is gone" in status["error"], status
        assert f"stopped after step {status.get('step', 0)};" in status["error"]  # the record is of the last step written


def test_other_ranks_exit_only_once_rank0_has_recorded_why(tmp_path):
    run = tmp_path / "r"
    run.mkdir()
    (run / "status.json").write_text(json.dumps({"state": "running", "step": 7}))
    process = _guarded(run, 1, "time.sleep(600)")
    assert process.stdout.readline() == "watching\n"
    time.sleep(3.0)  # well past the guard's first look at its dead parent (at once, then every 0.5 s)
    assert process.poll() is None, "a rank exited before rank 0 recorded why (the launcher would kill rank 0)"
    (run / "status.json").write_text(json.dumps({"state": "failed", "step": 7, "error": "the parent is gone"}))
    process.communicate(timeout=10)
    assert process.returncode == ORPHAN_EXIT_CODE
    assert json.loads((run / "status.json").read_text())["error"] == "the parent is gone"  # rank 1 never writes
