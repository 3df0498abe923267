"""The progress bar of a run: orbits done, a rate and an ETA that stay sane for a resumed run."""

from __future__ import annotations

import time

from ringlmp.lifecycle.progress import Progress


def test_a_resumed_bar_shows_the_rate_of_this_session_and_never_passes_its_total(capsys, recwarn):
    bar = Progress(total_orbits=0.0100003, start_orbits=0.0033)  # resumed at a third: the rate counts from there
    for i in range(1, 8):
        time.sleep(0.02)
        bar.update(0.0033 + i * 0.001)
    bar.update(0.0100003)
    bar.update(0.02)  # past the end (a last chunk's rounding): the bar stays full
    bar.close()
    last = capsys.readouterr().err.split("\r")[-1]
    assert "100%" in last and "0.010/0.010 orbits" in last
    seconds_per_orbit = float(last.split(", ")[-1].split("s/orbit")[0])
    assert 0.005 / 0.5 < 1.0 / seconds_per_orbit < 0.0067 / 0.1  # 0.0067 orbits in 0.14-0.5 s, positive
    assert not [w for w in recwarn if "clamping" in str(w.message)]
