#!/usr/bin/env bash
# Run campaigns of this folder one after another, one run at a time on both cores; each `sweep` takes its parked
# states back first (parked/NAME/). Usage: bash chain.sh RINGLMP CAMPAIGNS_DIR NAME [NAME ...]
# (NAME.toml beside this script, run folders in CAMPAIGNS_DIR/NAME, outside the work tree). Issue 30's order:
#   bash chain.sh RINGLMP /work/campaigns screens candidates candidates_nocohesion paper_stiffness attribution2
set -u
ringlmp=$1
runs=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
for name in "$@"; do
  "$ringlmp" sweep "$here/$name.toml" --dir "$runs/$name" --max-cores 2
done
