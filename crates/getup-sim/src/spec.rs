//! The robot spec: a TOML file beside the MJCF model that holds everything robot-specific.

use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod reward;
pub use reward::{IndicatorTerm, RbfTerm, RewardFile, RewardSpec, TermFile};

/// A robot spec as written in `robots/<name>/robot.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// MJCF file, relative to the spec file.
    pub model: PathBuf,
    /// Reference total mass (kg) that the model's mass is checked against.
    pub reference_mass: f64,
    pub base: BaseSpec,
    pub bodies: BodiesSpec,
    pub joints: Vec<JointSpec>,
    pub reward: RewardSpec,
    pub postures: Vec<KeyPosture>,
    #[serde(default)]
    pub initial_states: InitialStatesSpec,
    /// Beyond the paper, off unless given: a balance reflex in the PD loop.
    #[serde(default)]
    pub balance: Option<BalanceSpec>,
}

/// A balance reflex in the PD loop (beyond the paper): while the feet are the only bodies on the
/// ground, chosen joints' PD targets are moved in proportion to how far the centre of mass is
/// ahead of / left of the feet's midpoint and how fast it moves, as an IMU-and-kinematics ankle
/// strategy on a real robot would. The policy's targets are unchanged elsewhere.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceSpec {
    /// Largest change the reflex makes to any one target (rad).
    pub max_correction: f64,
    pub joints: Vec<BalanceJoint>,
}

/// One joint of the balance reflex; gains in rad per m (offset) and rad per m/s (its rate), with
/// "forward" and "left" in the feet's heading frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceJoint {
    pub name: String,
    #[serde(default)]
    pub forward: f64,
    #[serde(default)]
    pub forward_rate: f64,
    #[serde(default)]
    pub left: f64,
    #[serde(default)]
    pub left_rate: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// The floating base body (has the free joint).
    pub body: String,
    /// Base height when standing (m): the target of the base height reward.
    pub nominal_height: f64,
    /// Base height above which a stand counts as a success (m), paper IV.E.
    pub success_height: f64,
    /// The key posture that is the robot's stand: the stance test's reference.
    #[serde(default = "default_standing_posture")]
    pub standing_posture: String,
}

/// The name of the robot's stand unless `[base] standing_posture` gives another.
pub const STANDING_POSTURE: &str = "standing";

fn default_standing_posture() -> String {
    STANDING_POSTURE.into()
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodiesSpec {
    /// Sites at the limb extremities (feet, hands); base-frame positions are observed.
    pub extremity_sites: Vec<String>,
    /// Bodies allowed to touch the ground in a successful stand.
    pub feet: Vec<String>,
    /// Bodies whose ground contact zeroes the body-ground contact reward.
    pub upper_body: Vec<String>,
    /// Humanoids: the torso body (torso pose reward).
    #[serde(default)]
    pub torso: Option<String>,
    /// Humanoids: the head body (head height reward).
    #[serde(default)]
    pub head: Option<String>,
    /// Humanoids: nominal head height when standing (m).
    #[serde(default)]
    pub head_nominal_height: Option<f64>,
    /// Humanoids: left and right foot bodies for the foot placement rewards.
    #[serde(default)]
    pub left_foot: Option<String>,
    #[serde(default)]
    pub right_foot: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub name: String,
    /// Proportional gain (N m / rad).
    pub kp: f64,
    /// Derivative gain (N m s / rad).
    pub kd: f64,
    /// Peak torque of the joint's actuator (N m): PD torques never exceed it.
    pub torque_limit: f64,
    /// No-load speed of the actuator (rad/s): its torque-speed line reaches zero here, so no
    /// policy drives the joint faster (see `motor`); the limit of the feasibility analysis.
    pub velocity_limit: f64,
    /// Speed (rad/s) up to which the full torque is available, before the line falls to zero
    /// at `velocity_limit`. 0 (default): a plain DC motor's line from the stall torque at rest.
    #[serde(default)]
    pub full_torque_speed: f64,
    /// Target-angle range the action (-1, 1) maps onto; the model's joint range if absent.
    #[serde(default)]
    pub action_range: Option<[f64; 2]>,
    /// How the actuator's driver reaches its torque-speed line: "current" (default; a
    /// torque-controlled actuator) or "voltage" (a servo whose PWM follows the position error:
    /// its back-EMF damps the joint at every speed; see `motor::Drive`).
    #[serde(default, skip_serializing_if = "is_current")]
    pub drive: crate::motor::Drive,
}

fn is_current(d: &crate::motor::Drive) -> bool {
    *d == crate::motor::Drive::Current
}

impl JointSpec {
    /// The actuator's limits, for the PD loop's motor model.
    pub fn motor(&self) -> crate::motor::MotorLimits {
        crate::motor::MotorLimits {
            torque: self.torque_limit,
            full_torque_speed: self.full_torque_speed,
            no_load_speed: self.velocity_limit,
            drive: self.drive,
        }
    }
}

/// A key posture of the contact transitional graph.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyPosture {
    pub name: String,
    /// Base roll and pitch (rad); yaw is 0.
    pub roll: f64,
    pub pitch: f64,
    /// Joint angles (rad) in the spec's joint order.
    pub joints: Vec<f64>,
    /// Postures this one leads to during a recovery (edges of the graph).
    #[serde(default)]
    pub transitions: Vec<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialStatesSpec {
    /// The postures of the KSI-A ablation (standing and kneeling/sitting); KSI-B is the rest.
    #[serde(default)]
    pub ksi_a: Vec<String>,
    /// RSI roll ~ U(-r, r) (IV.B): pi for quadrupeds, pi/2 for humanoids.
    #[serde(default = "default_rsi_max_roll")]
    pub rsi_max_roll: f64,
    /// The fixed start of the deterministic test rollout after each training episode (Fig. 5).
    #[serde(default = "default_test_posture")]
    pub test_posture: String,
}

fn default_rsi_max_roll() -> f64 {
    std::f64::consts::PI
}

fn default_test_posture() -> String {
    "supine".into()
}

impl Default for InitialStatesSpec {
    fn default() -> Self {
        InitialStatesSpec {
            ksi_a: Vec::new(),
            rsi_max_roll: default_rsi_max_roll(),
            test_posture: default_test_posture(),
        }
    }
}

impl RobotSpec {
    /// Each joint's velocity limit (rad/s), in joint order.
    pub fn velocity_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.velocity_limit).collect()
    }

    /// Reads and checks a spec file on its own (the model is checked by [`crate::Robot::load`]).
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses spec text; `path` names the file in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self> {
        let spec: RobotSpec = toml::from_str(text).map_err(|e| SimError::Parse {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        spec.validate(path)?;
        Ok(spec)
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn posture(&self, name: &str) -> Option<&KeyPosture> {
        self.postures.iter().find(|p| p.name == name)
    }

    /// The standing key posture (`base.standing_posture`; `check` requires it).
    pub fn standing(&self) -> Option<&KeyPosture> {
        self.posture(&self.base.standing_posture)
    }

    /// Checks that need only the spec itself.
    fn validate(&self, file: &Path) -> Result<()> {
        let err = |field: String, msg: String| Err(SimError::field(file, field, msg));
        if self.joints.is_empty() {
            return err("joints".into(), "at least one joint is needed".into());
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.reference_mass) {
            return err(
                "reference_mass".into(),
                format!("must be > 0, got {}", self.reference_mass),
            );
        }
        if !positive(self.base.nominal_height) {
            return err(
                "base.nominal_height".into(),
                format!("must be > 0, got {}", self.base.nominal_height),
            );
        }
        if !positive(self.base.success_height) {
            return err(
                "base.success_height".into(),
                format!("must be > 0, got {}", self.base.success_height),
            );
        }
        for (i, j) in self.joints.iter().enumerate() {
            let f = |name: &str| format!("joints[{i}].{name} ({})", j.name);
            // A joint without stiffness cannot hold a posture: every start would collapse.
            if !positive(j.kp) {
                return err(f("kp"), format!("must be > 0 (N m/rad), got {}", j.kp));
            }
            if !(j.kd.is_finite() && j.kd >= 0.0) {
                return err(f("kd"), format!("must be >= 0, got {}", j.kd));
            }
            if !positive(j.torque_limit) {
                return err(
                    f("torque_limit"),
                    format!("must be > 0, got {}", j.torque_limit),
                );
            }
            if !positive(j.velocity_limit) {
                return err(
                    f("velocity_limit"),
                    format!("must be > 0, got {}", j.velocity_limit),
                );
            }
            if j.drive == crate::motor::Drive::Voltage && j.full_torque_speed != 0.0 {
                return err(
                    f("full_torque_speed"),
                    format!(
                        "must be 0 for drive = \"voltage\" (a servo's line falls from the stall \
                         torque at rest), got {}",
                        j.full_torque_speed
                    ),
                );
            }
            if !(j.full_torque_speed >= 0.0 && j.full_torque_speed < j.velocity_limit) {
                return err(
                    f("full_torque_speed"),
                    format!(
                        "must lie in [0, velocity_limit = {}), got {}",
                        j.velocity_limit, j.full_torque_speed
                    ),
                );
            }
            if let Some([lo, hi]) = j.action_range
                && !(lo.is_finite() && hi.is_finite() && lo < hi)
            {
                return err(
                    f("action_range"),
                    format!("needs lower < upper, got [{lo}, {hi}]"),
                );
            }
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                return err(f("name"), "joint listed twice".into());
            }
        }
        if self.bodies.extremity_sites.is_empty() {
            return err(
                "bodies.extremity_sites".into(),
                "at least one site is needed".into(),
            );
        }
        if self.bodies.feet.is_empty() {
            return err(
                "bodies.feet".into(),
                "at least one foot body is needed".into(),
            );
        }
        if let Some(foot) = self
            .bodies
            .feet
            .iter()
            .find(|f| self.bodies.upper_body.contains(f))
        {
            // A foot there would end the body-contact reward whenever the robot stands.
            return err(
                "bodies.upper_body".into(),
                format!("`{foot}` is a foot (bodies.feet): a foot may touch the ground"),
            );
        }
        for (name, t) in self.reward.rbf_terms() {
            if !(t.weight.is_finite() && t.weight >= 0.0) {
                return err(
                    format!("reward.{name}.weight"),
                    format!("must be >= 0, got {}", t.weight),
                );
            }
            if !(t.width.is_finite() && t.width <= 0.0) {
                return err(
                    format!("reward.{name}.width"),
                    format!("must be <= 0 so the RBF is bounded by 1, got {}", t.width),
                );
            }
        }
        if let Some(t) = self.reward.body_contact
            && !(t.weight.is_finite() && t.weight >= 0.0)
        {
            return err(
                "reward.body_contact.weight".into(),
                format!("must be >= 0, got {}", t.weight),
            );
        }
        if self.reward.total_weight() <= 0.0 {
            return err(
                "reward".into(),
                "no reward term has a positive weight".into(),
            );
        }
        let needs = [
            (
                "torso_pose",
                self.reward.torso_pose.is_some(),
                self.bodies.torso.is_some(),
                "bodies.torso",
            ),
            (
                "head_height",
                self.reward.head_height.is_some(),
                self.bodies.head.is_some() && self.bodies.head_nominal_height.is_some(),
                "bodies.head and bodies.head_nominal_height",
            ),
            (
                "left_foot_placement",
                self.reward.left_foot_placement.is_some(),
                self.bodies.left_foot.is_some(),
                "bodies.left_foot",
            ),
            (
                "right_foot_placement",
                self.reward.right_foot_placement.is_some(),
                self.bodies.right_foot.is_some(),
                "bodies.right_foot",
            ),
        ];
        for (term, on, have, what) in needs {
            if on && !have {
                return err(format!("reward.{term}"), format!("this term needs {what}"));
            }
        }
        if self.postures.is_empty() {
            return err(
                "postures".into(),
                "at least one key posture is needed".into(),
            );
        }
        for (i, p) in self.postures.iter().enumerate() {
            let f = |name: &str| format!("postures[{i}].{name} ({})", p.name);
            if p.joints.len() != self.joints.len() {
                return err(
                    f("joints"),
                    format!(
                        "has {} angles but the robot has {} joints",
                        p.joints.len(),
                        self.joints.len()
                    ),
                );
            }
            if !(p.roll.is_finite()
                && p.pitch.is_finite()
                && p.joints.iter().all(|q| q.is_finite()))
            {
                return err(f("joints"), "angles must be finite".into());
            }
            // Radians: a roll past pi or a pitch past pi/2 is another orientation written
            // twice, or degrees (3.1416 for pi passes).
            use std::f64::consts::{FRAC_PI_2, PI};
            for (name, angle, limit) in [("roll", p.roll, PI), ("pitch", p.pitch, FRAC_PI_2)] {
                if angle.abs() > limit + 1e-3 {
                    return err(
                        f(name),
                        format!("{angle} is outside [-{limit:.4}, {limit:.4}] (radians)"),
                    );
                }
            }
            if self.postures[..i].iter().any(|o| o.name == p.name) {
                return err(f("name"), "posture listed twice".into());
            }
            for t in &p.transitions {
                if self.posture(t).is_none() {
                    return err(f("transitions"), format!("no posture named `{t}`"));
                }
            }
        }
        if self.standing().is_none() {
            let names: Vec<&str> = self.postures.iter().map(|p| p.name.as_str()).collect();
            return err(
                "base.standing_posture".into(),
                format!(
                    "no posture named `{}` (the postures: {}); name the stand with \
                     `standing_posture = \"...\"` under [base]",
                    self.base.standing_posture,
                    names.join(", ")
                ),
            );
        }
        if self.posture(&self.initial_states.test_posture).is_none() {
            return err(
                "initial_states.test_posture".into(),
                format!("no posture named `{}`", self.initial_states.test_posture),
            );
        }
        if let Some(b) = &self.balance {
            if !(b.max_correction.is_finite() && b.max_correction >= 0.0) {
                return err(
                    "balance.max_correction".into(),
                    format!("must be >= 0, got {}", b.max_correction),
                );
            }
            for (i, j) in b.joints.iter().enumerate() {
                if !self.joints.iter().any(|s| s.name == j.name) {
                    return err(
                        format!("balance.joints[{i}].name"),
                        format!("`{}` is not one of the spec's joints", j.name),
                    );
                }
                if ![j.forward, j.forward_rate, j.left, j.left_rate]
                    .iter()
                    .all(|g| g.is_finite())
                {
                    return err(
                        format!("balance.joints[{i}]"),
                        "gains must be finite".into(),
                    );
                }
            }
        }
        for (i, name) in self.initial_states.ksi_a.iter().enumerate() {
            if self.posture(name).is_none() {
                return err(
                    format!("initial_states.ksi_a[{i}]"),
                    format!("no posture named `{name}`"),
                );
            }
        }
        Ok(())
    }
}
