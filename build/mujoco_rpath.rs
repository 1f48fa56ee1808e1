//! Shared build script of every crate whose binaries or tests link MuJoCo: it checks that
//! `scripts/fetch-mujoco.sh` has run and bakes the library folder into the rpath, so that no
//! LD_LIBRARY_PATH is needed. (A link arg here, not in RUSTFLAGS: a user's RUSTFLAGS would drop it.)
//! mujoco-rs links through `build/mujoco-link`, whose linker script always exists, so its own build
//! script passes and this one gets to say what is missing.
use std::path::PathBuf;

const LIBRARY: &str = "libmujoco.so.3.17.0";

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../third_party/mujoco/lib");
    println!("cargo::rerun-if-changed={}", dir.join(LIBRARY).display());
    if !dir.join(LIBRARY).is_file() {
        panic!(
            "\n\nMuJoCo 3.17 is missing: {} does not exist.\nRun `scripts/fetch-mujoco.sh` in the repository root first.\n\n",
            dir.join(LIBRARY).display()
        );
    }
    let abs = dir.canonicalize().unwrap_or(dir);
    // $ORIGIN-relative first (target/<profile>/ and target/<profile>/deps/), then absolute.
    println!(
        "cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/../../third_party/mujoco/lib:$ORIGIN/../../../third_party/mujoco/lib:{}",
        abs.display()
    );
}
