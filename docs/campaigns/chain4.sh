#!/usr/bin/env bash
# Session 14: once 1.11 Pa s = 2 (10bc2c49cdb5) is done, 2.05 Pa s = 4 straight on to 5 orbits, then the bracket
# runs, then the rest of softening_2ranks.toml (2.05 Pa s = 2); all on 2 ranks, one run at a time.
cd "$(dirname "$0")"
until grep -q '"state": "done"' softening/runs/10bc2c49cdb5/status.json 2>/dev/null; do
  pgrep -f "sweep run softening_2ranks.toml" >/dev/null || break
  sleep 30
done
pkill -f "sweep run softening_2ranks.toml"; sleep 20
venv/bin/ringlmp sweep run softening_205_5orbits.toml --max-cores 2 >> executor-soft205.log 2>&1 < /dev/null
venv/bin/ringlmp sweep run bracket_2ranks.toml --max-cores 2 >> executor-bracket.log 2>&1 < /dev/null
venv/bin/ringlmp sweep run softening_2ranks.toml --max-cores 2 >> executor-soft2.log 2>&1 < /dev/null
