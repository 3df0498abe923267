#!/usr/bin/env bash
# Issue 30, 2026-12-23 (session 16): the screens first (item 3), then attribution2.toml, one run at a
# time on both cores. Usage: bash chain30c.sh RINGLMP CAMPAIGNS_DIR [PID to wait for first]
set -u
ringlmp=${1:-ringlmp}
runs=${2:-/work/campaigns}
here=$(cd "$(dirname "$0")" && pwd)
if [ -n "${3:-}" ]; then while kill -0 "$3" 2>/dev/null; do sleep 10; done; fi
for name in screens attribution2; do
  "$ringlmp" sweep "$here/$name.toml" --dir "$runs/$name" --max-cores 2
done
