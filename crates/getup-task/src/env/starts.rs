//! How an episode starts: a key posture placed and settled, a random fall (RSI), a point on an
//! edge of the graph (`reset_on_edge`), or a start the policy failed from before (the replay pool).

use super::*;

/// How many failed-from starts each environment keeps for a replay (oldest out first) ...
pub const FAILED_START_POOL: usize = 32;
/// ... and how often one start is replayed at most while it keeps failing.
pub const FAILED_START_TRIES: usize = 3;
/// RSI gives up looking for a pose free of self-collision after this many draws.
pub const RSI_MAX_TRIES: usize = 1000;

/// A fresh start of a training episode (the replay pool aside), drawn by
/// [`FallRecovery::draw_start`] from the episode's initial states (`InitMode`).
pub(super) enum Start {
    /// RSI: a random fall.
    RandomFall,
    /// KSI: the key posture of this index, jittered.
    Posture(usize),
}

impl FallRecovery {
    /// The next start the initial states give: RSI a random fall, KSI (and its ablations) one
    /// of its key postures uniformly, KSI+RSI either with even odds. The draws' order is part of
    /// every seeded run.
    pub(super) fn draw_start(&self, rng: &mut ChaCha8Rng) -> Start {
        let random_fall = match &self.init {
            InitMode::Rsi => true,
            InitMode::KsiRsi => rng.random_bool(0.5),
            _ => false,
        };
        if random_fall {
            return Start::RandomFall;
        }
        let postures = self.init.postures(&self.world.robot.spec);
        let pick = &postures[rng.random_range(0..postures.len())];
        Start::Posture(
            self.posture_index(&pick.name)
                .expect("a posture of the spec"),
        )
    }

    /// Failed-from starts waiting for a replay (`TaskConfig::failed_start_replay`).
    pub fn failed_starts_kept(&self) -> usize {
        self.failed_starts.len()
    }

    /// The failed-from starts waiting for a replay, oldest first (for a checkpoint).
    pub fn kept_starts(&self) -> Vec<KeptStart> {
        self.failed_starts.iter().cloned().collect()
    }

    /// Puts back starts [`Self::kept_starts`] returned (resuming a run), within the pool's size.
    pub fn set_kept_starts(&mut self, starts: Vec<KeptStart>) {
        self.failed_starts = starts.into();
        while self.failed_starts.len() > FAILED_START_POOL {
            self.failed_starts.pop_front();
        }
    }

    /// How often this episode's start had been begun from before (0: a fresh start).
    pub fn start_replays(&self) -> usize {
        self.episode_start.as_ref().map_or(0, |s| s.replays)
    }

    /// Keeps the start of an episode that ended without success for a replay, unless it has
    /// had its replays; forgets it otherwise.
    pub(super) fn end_episode(&mut self, stood: bool) {
        let Some(start) = self.episode_start.take() else {
            return;
        };
        if !stood && start.replays < FAILED_START_TRIES {
            self.failed_starts.push_back(start);
            while self.failed_starts.len() > FAILED_START_POOL {
                self.failed_starts.pop_front();
            }
        }
    }

    /// Begins the episode from a kept start drawn with `rng`; false if there is none.
    pub(super) fn replay_failed_start(&mut self, rng: &mut ChaCha8Rng) -> bool {
        if self.failed_starts.is_empty() {
            return false;
        }
        let i = rng.random_range(0..self.failed_starts.len());
        let mut start = self.failed_starts.remove(i).expect("index in range");
        if self.world.restore_integration_state(&start.state).is_err() {
            return false;
        }
        self.targets.clone_from(&start.targets);
        self.start_posture.clone_from(&start.posture);
        start.replays += 1;
        self.episode_start = Some(start);
        true
    }

    /// Puts the robot in a key posture on the ground and lets it settle under PD.
    /// Returns false if the simulation went unstable while settling.
    pub(super) fn place_posture(
        &mut self,
        posture_index: usize,
        rng: Option<&mut ChaCha8Rng>,
    ) -> bool {
        let p = &self.world.robot.spec.postures[posture_index];
        let (roll, pitch, joints, name) = (p.roll, p.pitch, p.joints.clone(), p.name.clone());
        self.place(roll, pitch, joints, name, rng)
    }

    /// A start on the graph's edge `from -> to`, a share `t` of the way (see
    /// `TaskConfig::ksi_edge_blend`).
    pub(super) fn place_on_edge(
        &mut self,
        from: usize,
        to: usize,
        t: f64,
        rng: &mut ChaCha8Rng,
    ) -> bool {
        let postures = &self.world.robot.spec.postures;
        let (a, b) = (&postures[from], &postures[to]);
        let mix = |x: f64, y: f64| x + t * (y - x);
        let joints = a
            .joints
            .iter()
            .zip(&b.joints)
            .map(|(&x, &y)| mix(x, y))
            .collect();
        let (roll, pitch) = (mix(a.roll, b.roll), mix(a.pitch, b.pitch));
        let name = format!("{}~{}", a.name, b.name);
        self.place(roll, pitch, joints, name, Some(rng))
    }

    pub(super) fn place(
        &mut self,
        roll: f64,
        pitch: f64,
        mut joints: Vec<f64>,
        name: String,
        rng: Option<&mut ChaCha8Rng>,
    ) -> bool {
        // No draw at all without jitter, so seeded runs stay as they were.
        let jitter = self.cfg.ksi_joint_jitter;
        if let Some(rng) = rng
            && jitter > 0.0
        {
            for (q, j) in joints.iter_mut().zip(&self.world.robot.joints) {
                *q = (*q + rng.random_range(-jitter..=jitter))
                    .clamp(j.action_range[0], j.action_range[1]);
            }
        }
        self.world
            .set_pose([0.0, 0.0, 1.0], quat_from_rpy(roll, pitch, 0.0), &joints);
        self.world.lift_to_clearance(self.cfg.ksi_drop_height);
        self.start_posture = Some(name);
        self.settle(joints, self.cfg.ksi_settle_seconds)
    }

    /// Random base roll/pitch and joint angles without self-collision, dropped from above.
    pub(super) fn place_random(&mut self, rng: &mut ChaCha8Rng) -> bool {
        let robot = self.world.robot.clone();
        let max_roll = robot.spec.initial_states.rsi_max_roll;
        let mut joints = vec![0.0; robot.dof()];
        for _ in 0..RSI_MAX_TRIES {
            let roll = rng.random_range(-max_roll..=max_roll);
            let pitch = rng.random_range(-self.cfg.rsi_max_pitch..=self.cfg.rsi_max_pitch);
            for (q, j) in joints.iter_mut().zip(&robot.joints) {
                *q = rng.random_range(j.action_range[0]..=j.action_range[1]);
            }
            self.world
                .set_pose([0.0, 0.0, 2.0], quat_from_rpy(roll, pitch, 0.0), &joints);
            if !self.world.self_collides() {
                break;
            }
        }
        self.world.lift_to_clearance(self.cfg.rsi_drop_height);
        self.start_posture = None;
        self.settle(joints, self.cfg.rsi_settle_seconds)
    }

    /// Holds `joints` under PD for `seconds`; they stay the PD targets when the episode starts.
    pub(super) fn settle(&mut self, joints: Vec<f64>, seconds: f64) -> bool {
        let n = (seconds * self.cfg.pd_hz).round() as usize;
        for _ in 0..n {
            if self.world.pd_step(&joints) == StepHealth::Unstable {
                return false;
            }
        }
        self.world.refresh_contacts();
        self.targets = joints;
        true
    }

    /// Starts the filters at rest: the state filter at the current state, the action filter at
    /// the targets the start posture was held with (so a "hold" policy keeps it).
    pub(super) fn start_episode(&mut self, obs: &mut [f32]) {
        self.commanded.copy_from_slice(&self.targets);
        self.previous_commanded.copy_from_slice(&self.targets);
        self.delayed_targets.clear();
        self.delayed_targets.push_back(self.targets.clone());
        self.action_filter.reset(&self.targets);
        self.observe_raw();
        self.state_filter.reset(&self.raw);
        self.filtered.copy_from_slice(&self.raw);
        self.steps = 0;
        self.stance_streak = 0;
        self.success_streak = 0;
        self.speed_ratios.iter_mut().for_each(|r| *r = 0.0);
        self.last_reward = RewardTerms::default();
        self.write_observation(obs);
    }

    /// Where the key posture `name` stands in the spec's list.
    pub(super) fn posture_index(&self, name: &str) -> Result<usize, String> {
        self.world
            .robot
            .spec
            .postures
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                format!(
                    "robot `{}` has no posture `{name}`",
                    self.world.robot.name()
                )
            })
    }

    /// Starts an episode from the given key posture (used by tests, the test rollout, eval).
    pub fn reset_to_posture(&mut self, name: &str, obs: &mut [f32]) -> Result<(), String> {
        let i = self.posture_index(name)?;
        self.episode_start = None;
        self.start_failed = false;
        // The test rollout and key-posture probes run on the nominal robot.
        self.apply_draw(None);
        if !self.place_posture(i, None) {
            // Whoever steps on regardless gets an unstable episode, never the broken state.
            self.start_failed = true;
            obs.iter_mut().for_each(|o| *o = 0.0);
            return Err(format!("posture `{name}` is unstable in simulation"));
        }
        self.start_episode(obs);
        Ok(())
    }

    /// Starts an episode a share `t` of the way from posture `from` to posture `to` (as
    /// `ksi_edge_blend` draws them, joints jittered by `ksi_joint_jitter` from `seed`): how far
    /// along an edge of the graph a policy stands up from.
    pub fn reset_on_edge(
        &mut self,
        from: &str,
        to: &str,
        t: f64,
        seed: u64,
        obs: &mut [f32],
    ) -> Result<(), String> {
        let (i, j) = (self.posture_index(from)?, self.posture_index(to)?);
        if !(0.0..=1.0).contains(&t) {
            return Err(format!("edge share {t} must lie in [0, 1]"));
        }
        self.episode_start = None;
        self.start_failed = false;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        if !self.place_on_edge(i, j, t, &mut rng) {
            return Err(format!("{from}~{to} at {t} is unstable in simulation"));
        }
        self.start_episode(obs);
        Ok(())
    }
}
