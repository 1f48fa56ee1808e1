#!/usr/bin/env bash
# Fetches the MuJoCo 3.17.0 shared library from the PyPI wheel and unpacks it into third_party/mujoco.
# Idempotent: does nothing when the library is already there.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/third_party/mujoco"
version="3.17.0"
if [ -f "$dest/lib/libmujoco.so.$version" ] && [ -L "$dest/lib/libmujoco.so" ]; then
  echo "MuJoCo $version already in $dest/lib"
  exit 0
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps --only-binary=:all: "mujoco==$version" -d "$tmp"
wheel="$(ls "$tmp"/mujoco-"$version"-*.whl | head -n 1)"
mkdir -p "$dest/lib"
python3 - "$wheel" "$dest" "$version" <<'PY'
import sys, zipfile, os
wheel, dest, version = sys.argv[1:]
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name == f"mujoco/libmujoco.so.{version}":
            with open(os.path.join(dest, "lib", os.path.basename(name)), "wb") as f:
                f.write(z.read(name))
        elif name.startswith("mujoco/include/") and not name.endswith("/"):
            out = os.path.join(dest, name[len("mujoco/"):])
            os.makedirs(os.path.dirname(out), exist_ok=True)
            with open(out, "wb") as f:
                f.write(z.read(name))
PY
ln -sf "libmujoco.so.$version" "$dest/lib/libmujoco.so"
echo "MuJoCo $version unpacked into $dest/lib"
