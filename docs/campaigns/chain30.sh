#!/usr/bin/env bash
# Issue 30, session of 2026-12-23: the attribution runs (attribution.toml), then the screens on (screens.toml),
# one run at a time on both cores. Usage: bash chain30.sh RINGLMP CAMPAIGNS_DIR (run folders outside the work tree).
set -u
ringlmp=${1:-ringlmp}
runs=${2:-/work/campaigns}
here=$(cd "$(dirname "$0")" && pwd)
for name in attribution screens; do
  "$ringlmp" sweep "$here/$name.toml" --dir "$runs/$name" --max-cores 2
done
