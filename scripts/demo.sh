#!/usr/bin/env bash
# The main job on a fresh machine: fetch MuJoCo, build getup, run the A1 fall-recovery task.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-mujoco.sh
cargo build --release -p getup-cli
target/release/getup robots
target/release/getup rollout --robot a1 --init ksi --seed 0 --episodes 6
