#!/usr/bin/env bash
# The committed look-up tables of the bundled vehicle files, in every format (schedule.csv with
# its sidecar schedule.meta.json, schedule.h, schedule.json, schedule_cal.h/.c, schedule.dcm,
# schedule.cdfx, schedule.a2l, schedule.mat; no plots), for configs/clever.yaml, the paper preset
# configs/clever-paper.yaml and every configs/variants/*.yaml.
#
#   scripts/tables.sh           check them: `tiltgain check` on each, byte for byte (exit 1 on
#                               any difference or a stale table)
#   scripts/tables.sh update    regenerate them all (after a deliberate change of the model,
#                               a vehicle file or a table format), then review `git diff tables/`
#
# Regeneration runs `tiltgain sweep --format csv,h,json,c,dcm,cdfx,a2l,mat --no-plots` (each file's
# C prefix from its name) and removes the tables of vehicle files that are gone. The tiltgain
# used is .venv/bin/tiltgain, or $TILTGAIN.
set -euo pipefail
shopt -s nullglob
cd "$(dirname "$0")/.."
tiltgain=${TILTGAIN:-.venv/bin/tiltgain}
mode=${1:-check}
formats=csv,h,json,c,dcm,cdfx,a2l,mat
configs=(configs/clever.yaml configs/clever-paper.yaml configs/variants/*.yaml)
case "$mode" in
  update)
    keep=()
    for config in "${configs[@]}"; do
      name=$(basename "$config" .yaml)
      keep+=("$name")
      "$tiltgain" sweep "$config" --out "tables/$name" --format "$formats" --no-plots -q
      echo "tables/$name: regenerated from $config"
    done
    for dir in tables/*/; do
      name=$(basename "$dir")
      if [[ ! " ${keep[*]} " == *" $name "* ]]; then
        rm -r -- "$dir" && echo "tables/$name: removed (no vehicle file $name.yaml)"
      fi
    done
    ;;
  check)
    status=0
    for config in "${configs[@]}"; do
      name=$(basename "$config" .yaml)
      code=0
      "$tiltgain" check "$config" --against "tables/$name" -q || code=$?
      if (( code > status )); then status=$code; fi
      if (( code == 0 )); then echo "tables/$name: ok"; fi
    done
    exit "$status"
    ;;
  *)
    echo "usage: scripts/tables.sh [check|update]" >&2
    exit 2
    ;;
esac
