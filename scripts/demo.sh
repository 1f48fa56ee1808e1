#!/usr/bin/env bash
# The main job on a fresh machine: fetch MuJoCo, build getup, train A1 until its policy stands from
# 90 % of the run's fixed validation falls (or DEMO_MINUTES, 10 by default, whichever comes first;
# train's last line says which; A1 seed 0 got there at episode 30, 1.9 min, in session 37, where
# its first successful test rollout, 1.8 min, still fell from supine), then watch it: a GIF and a
# snapshot strip of the learned policy from a supine fall, and its success over seeded random falls.
# Then the same for the committed A1 policy.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes="${DEMO_MINUTES:-10}"
bash scripts/fetch-mujoco.sh
cargo build --release -p getup-cli
getup=target/release/getup
$getup robots
out="runs/demo-$(date +%Y%m%d-%H%M%S)"
$getup train --robot a1 --seed 0 --out "$out" --minutes "$minutes" --until-success 0.9
$getup render --policy "$out/policy" --init posture:supine --out "$out/supine.gif" --strip "$out/supine.png"
$getup eval --policy "$out/policy" --runs 6 | grep -E "success rate|on all feet|stance test, at the end"
echo "learning curve: $out/curve.png, video: $out/supine.gif, snapshots: $out/supine.png"
if [ -f results/a1/policy/policy.json ]; then
  $getup render --policy results/a1/policy --init posture:supine --out "$out/committed-supine.gif" \
    --strip "$out/committed-supine.png"
  $getup eval --policy results/a1/policy --runs 6 | grep -E "success rate|on all feet|stance test, at the end"
  echo "committed policy: $out/committed-supine.gif"
fi
