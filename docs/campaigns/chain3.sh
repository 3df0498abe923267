#!/usr/bin/env bash
# Session 14: after softening_2ranks.toml, continue 2.05 Pa s = 4 to 5 orbits, then the bracket runs; all on 2 ranks.
cd "$(dirname "$0")"
while pgrep -f "sweep run softening_2ranks.toml" >/dev/null; do sleep 60; done
venv/bin/ringlmp sweep run softening_205_5orbits.toml --max-cores 2 >> executor-soft205.log 2>&1 < /dev/null
venv/bin/ringlmp sweep run bracket_2ranks.toml --max-cores 2 >> executor-bracket.log 2>&1 < /dev/null
