#!/usr/bin/env bash
# Usage: then_seeds.sh PID... -- as each of the given (older) executors of softening.toml ends, start a new one
# on its core: the new ones see the campaign's added runs (the second seed), the old ones only the runs they loaded.
cd "$(dirname "$0")"
waiting=("$@")
started=0
while [ "${#waiting[@]}" -gt 0 ]; do
  alive=()
  for pid in "${waiting[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then alive+=("$pid"); else
      started=$((started + 1))
      venv/bin/ringlmp sweep run softening.toml --max-cores 1 > "executor-new-$started.log" 2>&1 &
    fi
  done
  waiting=("${alive[@]}")
  sleep 20
done
wait
