//! `getup rollout`: a robot holding its start (or a posture), with noise if asked: the quick
//! check that a robot and its key postures work.

use crate::args::StartArgs;
use crate::load_robot;
use anyhow::{Context, Result};
use getup_rl::Env;
use getup_task::{FallRecovery, TaskConfig};

pub(crate) fn rollout(
    start: &StartArgs,
    task: &TaskConfig,
    episodes: u64,
    hold_posture: Option<&str>,
    noise: f64,
    trace: Option<&std::path::Path>,
) -> Result<()> {
    let mut trace_rows = String::from("episode,time,x,y,z,roll,pitch,max_speed,success\n");
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let robot = load_robot(start.robot())?;
    let held = match hold_posture {
        None => None,
        Some(name) => Some(
            robot
                .spec
                .posture(name)
                .with_context(|| {
                    format!("--hold: robot `{}` has no posture `{name}`", start.robot())
                })?
                .joints
                .clone(),
        ),
    };
    let mut env = FallRecovery::new(
        robot.clone(),
        task.clone(),
        start.init.clone().unwrap_or(getup_task::InitMode::Ksi),
    )
    .map_err(anyhow::Error::msg)?;
    let mut obs = vec![0.0; env.obs_dim()];
    let start_seed = start.seed();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(start.seed());
    let normal = rand_distr::Normal::new(0.0, noise.max(0.0)).context("--noise")?;
    let mut unstable = Vec::new();
    for ep in 0..episodes {
        env.reset(start.seed() + ep, &mut obs);
        let start = env.start_posture().unwrap_or("random").to_string();
        let hold = match &held {
            None => env.hold_action(),
            Some(q) => (0..q.len())
                .map(|i| env.target_to_action(i, q[i]) as f32)
                .collect(),
        };
        let start_position = env.world().base_position();
        let mut moved_first_second = 0.0;
        let policy_hz = env.config().policy_hz;
        let episode = getup_rl::run_episode(
            &mut env,
            &mut obs,
            |_| {
                hold.iter()
                    .map(|&a| {
                        let u = (a as f64).clamp(-0.999, 0.999).atanh() + normal.sample(&mut rng);
                        u.tanh() as f32
                    })
                    .collect()
            },
            |env, steps, s| {
                if trace.is_some() {
                    let p = env.world().base_position();
                    let st = env.status();
                    trace_rows += &format!(
                        "{ep},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}\n",
                        steps as f64 / policy_hz,
                        p[0],
                        p[1],
                        p[2],
                        st.roll,
                        st.pitch,
                        env.world().max_speed(),
                        s.success
                    );
                }
                if steps == policy_hz.round() as usize {
                    let p = env.world().base_position();
                    moved_first_second = (0..3)
                        .map(|k| (p[k] - start_position[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                }
                true
            },
        );
        if episode.last.unstable {
            println!("  episode {ep} went UNSTABLE in simulation and was ended");
            unstable.push(start_seed + ep);
        }
        let (success, steps, ret) = (episode.succeeded(), episode.steps, episode.episode_return);
        let st = env.status();
        println!(
            "episode {ep}: start {start:<12} steps {steps} return {ret:7.2} base moved {moved_first_second:.3} m in the first second, final height {:.3} m success {success} on all feet {}",
            st.base_height,
            success && env.stance_held()
        );
    }
    if let Some(path) = trace {
        std::fs::write(path, trace_rows).with_context(|| format!("writing {}", path.display()))?;
    }
    if !unstable.is_empty() {
        let seeds: Vec<String> = unstable.iter().map(u64::to_string).collect();
        println!(
            "{} of {episodes} episodes went unstable (seeds {})",
            unstable.len(),
            seeds.join(", ")
        );
    }
    Ok(())
}
