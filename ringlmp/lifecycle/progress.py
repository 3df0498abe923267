"""Progress of a long run on stderr: orbits done, rate (orbits per hour) and ETA."""

from __future__ import annotations

import sys

from tqdm import tqdm


TICKS_PER_ORBIT = 1_000_000  # the bar counts whole micro-orbits: exact sums, never past its total


def duration_text(hours: float) -> str:
    """A wall time for a person: "2.6 h", or "46 min" below an hour."""
    return f"{hours:.2g} h" if hours >= 1 else f"{60 * hours:.2g} min"


class _OrbitBar(tqdm):
    """tqdm counting ticks, shown in orbits (n, total, the start and the rate scaled alike; tqdm's own numeric
    unit_scale leaves the start unscaled and gives a negative rate for a resumed run)."""

    @property
    def format_dict(self):
        values = super().format_dict
        for key in ("n", "total", "initial"):
            if values.get(key) is not None:
                values[key] = values[key] / TICKS_PER_ORBIT
        if values.get("rate"):
            values["rate"] = values["rate"] / TICKS_PER_ORBIT
        return values


class Progress:
    """A progress bar over orbits; `update(orbits_done)` moves it, `close()` ends it. Disabled: does nothing."""

    def __init__(self, total_orbits: float, start_orbits: float = 0.0, enabled: bool = True):
        self._total = round(total_orbits * TICKS_PER_ORBIT)
        self._bar = _OrbitBar(total=self._total, initial=min(round(start_orbits * TICKS_PER_ORBIT), self._total),
                              unit="orbit", disable=not enabled, file=sys.stderr, dynamic_ncols=True,
                              bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} orbits [{elapsed}<{remaining}, "
                                         "{rate_fmt}]")

    def update(self, orbits_done: float) -> None:
        ticks = min(round(orbits_done * TICKS_PER_ORBIT), self._total)
        self._bar.update(ticks - self._bar.n)

    def close(self) -> None:
        self._bar.close()
