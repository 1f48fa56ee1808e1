//! Shared build script of every crate whose binaries or tests link MuJoCo: it checks that
//! `scripts/fetch-mujoco.sh` has run and bakes the library folder into the rpath, so that no
//! LD_LIBRARY_PATH is needed. (A link arg here, not in RUSTFLAGS: a user's RUSTFLAGS would drop it.)
use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let dir = std::env::var("MUJOCO_DYNAMIC_LINK_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../third_party/mujoco/lib")
        });
    if !dir.join("libmujoco.so").exists() {
        panic!(
            "\n\nMuJoCo 3.17 is missing from {}.\nRun `scripts/fetch-mujoco.sh` in the repository root first.\n\n",
            dir.display()
        );
    }
    println!(
        "cargo::rerun-if-changed={}",
        dir.join("libmujoco.so").display()
    );
    let abs = dir.canonicalize().unwrap_or(dir);
    // $ORIGIN-relative first (target/<profile>/ and target/<profile>/deps/), then absolute.
    println!(
        "cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/../../third_party/mujoco/lib:$ORIGIN/../../../third_party/mujoco/lib:{}",
        abs.display()
    );
}
