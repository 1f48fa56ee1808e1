//! SAC updates on random data and nothing else, for profilers:
//! `cargo run --release -p getup-rl --example sac_updates -- [updates] [batch] [obs] [act]`
//! (defaults 2000, 128, 45, 12: A1's sizes), e.g. under `perf record`.

use getup_rl::{Batch, Sac, SacConfig};
use std::time::Instant;

fn main() {
    let arg = |i: usize, default: usize| {
        std::env::args()
            .nth(i)
            .map_or(default, |a| a.parse().expect("a whole number"))
    };
    let (updates, batch, obs, act) = (arg(1, 2000), arg(2, 128), arg(3, 45), arg(4, 12));
    let cfg = SacConfig {
        batch_size: batch,
        ..SacConfig::default()
    };
    let mut sac = Sac::new(cfg, obs, act, 0);
    let b = Batch::random(batch, obs, act, 0);
    let start = Instant::now();
    for _ in 0..updates {
        sac.update(&b);
    }
    let ms = 1e3 * start.elapsed().as_secs_f64() / updates as f64;
    println!("{updates} updates at batch {batch} ({obs} obs, {act} act): {ms:.2} ms each");
}
