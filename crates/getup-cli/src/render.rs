//! `getup render`: a rollout rendered off-screen to a GIF (always) or MP4 (through ffmpeg when
//! installed), plus an optional strip of snapshots as one PNG (like Fig. 6 A1 / 7 A1).

use crate::load_robot;
use crate::video::{mark_status, overlay_text, which, write_gif, write_mp4, write_strip};
use anyhow::{Result, bail};
use getup_rl::{Env, Policy};
use getup_sim::render::{Camera, Frame};
use getup_task::analysis::{Phase, orientation_error};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Policy folder; without it the start posture is held still (needs --robot).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    #[arg(long)]
    pub robot: Option<String>,
    /// Start: posture:<name>, ksi, rsi (a random fall, settled), ...
    #[arg(long, default_value = "posture:supine")]
    pub init: InitMode,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value_t = 10.0, value_parser = crate::numbers::positive)]
    pub seconds: f64,
    #[arg(long, default_value_t = 12.5, value_parser = crate::numbers::positive)]
    pub fps: f64,
    #[arg(long, default_value_t = 480)]
    pub width: usize,
    #[arg(long, default_value_t = 360)]
    pub height: usize,
    /// Output video: .gif, or .mp4 (needs ffmpeg).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write snapshots side by side into this PNG (how many: --strip-frames).
    #[arg(long)]
    pub strip: Option<PathBuf>,
    #[arg(long, default_value_t = 6)]
    pub strip_frames: usize,
    /// Ground friction for every contact.
    #[arg(long, value_parser = crate::numbers::positive)]
    pub friction: Option<f64>,
    /// Leave out the time / phase / success text.
    #[arg(long)]
    pub no_overlay: bool,
    /// Uneven ground: ruggedness h/l of 0.1 m wide slopes (terrain seeded by --seed).
    #[arg(long, value_parser = crate::numbers::non_negative)]
    pub ruggedness: Option<f64>,
    /// A sideways push 5 s in, 0.2 s long, of this impulse per mass (N s/kg).
    #[arg(long, value_parser = crate::numbers::non_negative)]
    pub push: Option<f64>,
}

/// Renders the episode; returns the number of video frames written.
pub fn render(args: &RenderArgs) -> Result<usize> {
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext != "gif" && ext != "mp4" {
        bail!("{}: output must end in .gif or .mp4", args.out.display());
    }
    if ext == "mp4" && which("ffmpeg").is_none() {
        bail!(
            "{}: MP4 needs ffmpeg on PATH (e.g. apt-get install ffmpeg); .gif works without it",
            args.out.display()
        );
    }
    let info = args
        .policy
        .as_ref()
        .map(|p| crate::eval::policy_info(p))
        .transpose()?;
    let robot_name = match (&args.policy, &args.robot) {
        (Some(p), r) => {
            let from_policy = info.as_ref().expect("policy read").robot.clone();
            if let Some(r) = r
                && *r != from_policy
            {
                bail!(
                    "{}: policy is for robot `{from_policy}`, not `{r}`",
                    p.display()
                );
            }
            from_policy
        }
        (None, Some(r)) => r.clone(),
        (None, None) => bail!("give --policy (or --robot to render the start posture held still)"),
    };
    let mut robot = load_robot(&robot_name)?;
    if let Some(lambda) = args.ruggedness.filter(|&l| l > 0.0) {
        let terrain = getup_sim::Terrain::slopes(
            lambda,
            crate::eval::SLOPE_WIDTH,
            crate::eval::TERRAIN_HALF_EXTENT,
            args.seed,
        );
        let path = getup_sim::find_robot(&robot_name)?;
        robot = std::sync::Arc::new(getup_sim::Robot::load_on(&path, Some(&terrain))?);
    }
    // A policy acts in the task it was trained on (its action map, filters, rates).
    let trained = info
        .as_ref()
        .map_or_else(TaskConfig::default, |i| i.task.clone());
    // A key posture is shown as it is, not jittered as evaluation runs are.
    // The episode lasts the video's length.
    let task = TaskConfig {
        ksi_joint_jitter: trained.ksi_joint_jitter,
        episode_seconds: args.seconds,
        ..crate::eval::eval_task(&trained, &args.init)
    };
    let mut env = FallRecovery::new(robot.clone(), task.clone(), args.init.clone())
        .map_err(anyhow::Error::msg)?;
    env.set_push(args.push.map(|j| {
        getup_task::Push::sideways(
            j,
            robot.total_mass,
            crate::eval::PUSH_AT_SECONDS,
            crate::eval::PUSH_SECONDS,
        )
    }));
    let mut policy = match &info {
        Some(i) => Some(
            Policy::load(&i.path, Some((env.obs_dim(), env.act_dim())))
                .map_err(anyhow::Error::msg)?,
        ),
        None => None,
    };
    if let Some(mu) = args.friction {
        env.world_mut().set_friction(mu);
    }
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(args.seed, &mut obs);
    let hold = env.hold_action();
    let camera =
        Camera::new(env.world(), args.width, args.height, 0.0).map_err(anyhow::Error::msg)?;
    // Frames are taken at policy steps, so the frame rate is the policy rate over a whole number.
    let every = (task.policy_hz / args.fps).round().max(1.0) as usize;
    let actual_fps = task.policy_hz / every as f64;
    if (actual_fps - args.fps).abs() > 1e-9 {
        eprintln!(
            "--fps {}: frames come at policy steps ({} Hz), so the video has {actual_fps:.2} fps",
            args.fps, task.policy_hz
        );
    }
    let mut film = Film {
        camera,
        frames: Vec::new(),
        phase: Phase::SelfRighting,
        every,
        policy_hz: task.policy_hz,
        success_max_tilt: task.success_max_tilt,
        success_height: robot.spec.base.success_height,
        overlay: !args.no_overlay,
    };
    film.take(&mut env, 0, false)?;
    let mut failure = None;
    let act = |o: &[f32]| match policy.as_mut() {
        Some(p) => p.act(o),
        None => hold.clone(),
    };
    getup_rl::run_episode(&mut env, &mut obs, act, |env, k, s| {
        if s.unstable {
            eprintln!("simulation went unstable at step {k}; the video stops there");
            return false;
        }
        film.take(env, k, s.success)
            .map_err(|e| failure = Some(e))
            .is_ok()
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let frames = film.frames;
    if ext == "gif" {
        write_gif(&args.out, &frames, actual_fps)?;
    } else {
        write_mp4(&args.out, &frames, actual_fps)?;
    }
    if let Some(strip) = &args.strip {
        write_strip(strip, &frames, args.strip_frames)?;
    }
    Ok(frames.len())
}

/// The video being taken: a frame every `every` policy steps, with the recovery phase and
/// whether the robot stands.
struct Film {
    camera: Camera,
    frames: Vec<Frame>,
    phase: Phase,
    every: usize,
    policy_hz: f64,
    success_max_tilt: f64,
    success_height: f64,
    overlay: bool,
}

impl Film {
    /// After policy step `k` (0: the start): the phase follows every step, a frame is taken
    /// every `every`.
    fn take(&mut self, env: &mut FallRecovery, k: usize, success: bool) -> Result<()> {
        self.phase = self.phase.next(
            orientation_error(env.world().gravity_in_base()),
            env.status().base_height,
            self.success_max_tilt,
            self.success_height,
        );
        if !k.is_multiple_of(self.every) {
            return Ok(());
        }
        let mut f = self
            .camera
            .render(env.world_mut())
            .map_err(anyhow::Error::msg)?;
        mark_status(&mut f, success);
        if self.overlay {
            let t = k as f64 / self.policy_hz;
            let standing = if success { "  standing" } else { "" };
            overlay_text(
                &mut f,
                &format!("{t:4.1} s  {}{standing}", self.phase.name()),
            )?;
        }
        self.frames.push(f);
        Ok(())
    }
}

/// `getup postures`: every key posture of a robot, settled on the ground, side by side in one
/// PNG (the nodes of its contact transitional graph, in `robot.toml` order).
pub fn postures(robot: &str, out: &Path, width: usize, height: usize) -> Result<usize> {
    let robot = load_robot(robot)?;
    let mut env = FallRecovery::new(robot.clone(), TaskConfig::default(), InitMode::Ksi)
        .map_err(anyhow::Error::msg)?;
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut frames = Vec::new();
    for p in &robot.spec.postures {
        env.reset_to_posture(&p.name, &mut obs)
            .map_err(anyhow::Error::msg)?;
        let mut camera =
            Camera::new(env.world(), width, height, 0.0).map_err(anyhow::Error::msg)?;
        frames.push(camera.render(env.world_mut()).map_err(anyhow::Error::msg)?);
    }
    write_strip(out, &frames, frames.len())?;
    Ok(frames.len())
}
