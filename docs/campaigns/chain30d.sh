#!/usr/bin/env bash
# Issue 30 from session 17 on: the screens to their end, the candidates one at a time, the no-cohesion reference, the
# paper-stiffness runs, then the rest of the attribution; one run at a time on both cores, each sweep unparking its
# runs first. Usage: bash chain30d.sh RINGLMP CAMPAIGNS_DIR [PID to wait for first]
set -u
ringlmp=${1:-ringlmp}
runs=${2:-/work/campaigns}
here=$(cd "$(dirname "$0")" && pwd)
if [ -n "${3:-}" ]; then while kill -0 "$3" 2>/dev/null; do sleep 10; done; fi
for name in screens candidates candidates_nocohesion paper_stiffness attribution2; do
  "$ringlmp" sweep "$here/$name.toml" --dir "$runs/$name" --max-cores 2
done
