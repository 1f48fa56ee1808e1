//! What the task's tests share: the bundled robots, loaded once per test binary.

use getup_sim::Robot;
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// The bundled A1, loaded once.
pub fn a1() -> Arc<Robot> {
    static A1: OnceLock<Arc<Robot>> = OnceLock::new();
    A1.get_or_init(|| {
        Arc::new(
            Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1")).unwrap(),
        )
    })
    .clone()
}
