#!/usr/bin/env bash
# Keeps the finished runs of a `getup experiment` folder in git's reach: for every run folder in
# <experiment-out> whose curve.csv has <episodes> rows, copies curve.csv, config.toml,
# experiment.toml, train.log and best/ (no checkpoint, no replay buffer) into <dest>/<run>/.
# `getup experiment --summary-only --out <dest>` then summarises them with runs of other
# sessions (the summary reads only curve.csv and best/).
#   scripts/keep-runs.sh runs/fig5/a1 results/fig5/a1 120
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: $0 <experiment-out> <dest> <episodes>" >&2; exit 2; }
src=$1 dest=$2 episodes=$3
kept=0
for run in "$src"/*/; do
  run=${run%/}
  name=$(basename "$run")
  [ -f "$run/curve.csv" ] && [ -d "$run/best" ] || continue
  rows=$(($(wc -l < "$run/curve.csv") - 1))
  if [ "$rows" -lt "$episodes" ]; then
    echo "$name: $rows of $episodes episodes, not kept"
    continue
  fi
  mkdir -p "$dest/$name"
  for f in curve.csv config.toml experiment.toml train.log; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/$name/"
  done
  rm -rf "$dest/$name/best"
  cp -r "$run/best" "$dest/$name/best"
  echo "$name: kept in $dest/$name"
  kept=$((kept + 1))
done
echo "$kept runs kept"
