#!/usr/bin/env bash
# Fig. 5A-D at the paper's scale (issue 27): KSI against RSI with each quadruped's recipe as
# shipped, 6 seeds for A1 and Spotmicro, 3 for B1 and Jueying Pro, 10 seeded falls per policy.
# About 11 core-hours on this machine (a little more: a seed's KSI and RSI runs go side by
# side, one core idle while the slower finishes); rerun the script to go on where it stopped.
# runs/fig5/<robot>/ holds the runs (its summary files are the last seed's only). runs/ may not
# outlive a session, so after each seed the finished runs' curve and best/ are kept for git
# in results/fig5/<robot>/ (scripts/keep-runs.sh) and summarised there with the kept runs of
# earlier sessions (`--summary-only`): commit that folder.
set -euo pipefail
cd "$(dirname "$0")/.."
getup=${GETUP:-target/release/getup}
[ -x "$getup" ] || cargo build --release -p getup-cli
run() { # robot episodes seeds...
  local robot=$1 episodes=$2; shift 2
  # Runs kept by an earlier session count as done (experiment skips a run whose curve is full).
  mkdir -p "runs/fig5/$robot"
  for kept in "results/fig5/$robot"/*/; do
    [ -d "$kept" ] && [ ! -e "runs/fig5/$robot/$(basename "$kept")" ] && cp -r "$kept" "runs/fig5/$robot/"
  done
  # One seed at a time (its KSI and RSI runs side by side), each pair kept as soon as it is done:
  # a session that stops mid-robot loses one pair at most.
  for seed in "$@"; do
    nice "$getup" experiment --robot "$robot" --inits ksi rsi --seeds "$seed" \
      --episodes "$episodes" --eval-runs 10 --jobs 2 --out "runs/fig5/$robot"
    scripts/keep-runs.sh "runs/fig5/$robot" "results/fig5/$robot" "$episodes"
  done
  nice "$getup" experiment --robot "$robot" --inits ksi rsi --seeds "$@" --episodes "$episodes" \
    --eval-runs 10 --out "results/fig5/$robot" --summary-only
}
# FIG5_ROBOTS="a1 b1" scripts/fig5.sh runs only those robots.
for robot in ${FIG5_ROBOTS:-a1 spotmicro b1 jueying_pro}; do
  case $robot in
    a1) run a1 120 0 1 2 3 4 5 ;;
    spotmicro) run spotmicro 150 0 1 2 3 4 5 ;;
    b1) run b1 150 0 1 2 ;;
    jueying_pro) run jueying_pro 200 0 1 2 ;;
    *) echo "fig5.sh: no recipe for robot '$robot' (a1, spotmicro, b1, jueying_pro)" >&2; exit 2 ;;
  esac
done
