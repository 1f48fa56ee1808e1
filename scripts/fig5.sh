#!/usr/bin/env bash
# Fig. 5A-D at the paper's scale (issue 27): KSI against RSI with each quadruped's recipe as
# shipped, 6 seeds for A1 and Spotmicro, 3 for B1 and Jueying Pro, 10 seeded falls per policy.
# About 11 core-hours on this machine; every line resumes where it stopped (rerun the script),
# and `--jobs 2` keeps both cores busy. Outputs: runs/fig5/<robot>/{curves.png, summary.csv,
# success.csv, comparison.md}; copy them to results/fig5/<robot>/. Where runs/ may not outlive a
# session, `scripts/keep-runs.sh runs/fig5/<robot> results/fig5/<robot> <episodes>` keeps each
# finished run's curve and best/ for git, and `getup experiment ... --summary-only --out
# results/fig5/<robot>` summarises the kept runs of every session.
set -euo pipefail
cd "$(dirname "$0")/.."
getup=${GETUP:-target/release/getup}
[ -x "$getup" ] || cargo build --release -p getup-cli
run() { # robot episodes seeds...
  local robot=$1 episodes=$2; shift 2
  nice "$getup" experiment --robot "$robot" --inits ksi rsi --seeds "$@" --episodes "$episodes" \
    --eval-runs 10 --jobs 2 --out "runs/fig5/$robot"
}
run a1 120 0 1 2 3 4 5
run spotmicro 150 0 1 2 3 4 5
run b1 150 0 1 2
run jueying_pro 200 0 1 2
