#!/usr/bin/env bash
# The whole test suite, as CI runs it: MuJoCo from PyPI, the Python packages the tests use, the
# Rust workspace's tests, then the Python package built from python/ and its tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-mujoco.sh
python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore \
  onnxruntime numpy "gymnasium>=1.0" pytest
cargo test --workspace
# After `cargo test`: the extension builds in the same profile and reuses most of its build.
python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore ./python
python3 -m pytest -q python/tests
