#!/usr/bin/env bash
# One `sweep run --max-cores 1` executor per core, each walking the campaigns in turn (docs/campaign.md "Executors").
cores=${1:-2}
cd "$(dirname "$0")"
for i in $(seq 1 "$cores"); do
  ( for c in softening.toml transition.toml; do venv/bin/ringlmp sweep run "$c" --max-cores 1; done ) > "executor-$i.log" 2>&1 &
  sleep 30
done
wait
