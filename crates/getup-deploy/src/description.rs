//! `policy.yaml`: everything a robot programmer needs to run an exported policy, and what
//! [`crate::Controller`] reads. Written by `getup export` beside `policy.onnx`.

use serde::{Deserialize, Serialize};

/// The file format's version, raised on any change a reader must know of. Format 2 added the
/// links' masses and the balance reflex; format 3 the observed PD targets (`pd_targets`);
/// format 4 a joint's `drive`; an older file still reads (it has none of them).
pub const FORMAT: u32 = 4;

/// The optional observation component of the PD targets, and the format it came in.
pub const PD_TARGETS: &str = "pd_targets";
pub const PD_TARGETS_FORMAT: u32 = 3;

/// The one `drive` a joint names (absent: a torque-controlled actuator), and the format that
/// announces it to older readers (getup wrote it into format-2 and -3 files before, which still
/// read: the controller does not use it).
pub const VOLTAGE_DRIVE: &str = "voltage";
pub const DRIVE_FORMAT: u32 = 4;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Description {
    pub format: u32,
    pub robot: String,
    pub getup_version: String,
    /// The ONNX file and its interface.
    pub network: Network,
    /// The policy runs at `policy_hz`; the filters and the PD loop at `pd_hz`.
    pub policy_hz: f64,
    pub pd_hz: f64,
    /// Joints in action order = observation order.
    pub joints: Vec<Joint>,
    /// The observation vector, component by component, in order.
    pub observation: Vec<Component>,
    /// Low-pass filter on every observation component, at the PD rate, before the policy sees it.
    pub state_filter: Filter,
    /// Low-pass filter on the joint targets, at the PD rate, between the policy and the PD loop.
    pub action_filter: Filter,
    /// How each joint's action in [-1, 1] becomes its target angle.
    pub action_map: String,
    /// The PD law and the motor limits it runs under.
    pub pd_law: String,
    pub motor_model: String,
    /// The robot's kinematic tree from the base, for the extremity positions (and, with a
    /// balance reflex, the centre of mass).
    pub kinematics: Kinematics,
    /// A balance reflex the policy was trained over, added to its targets in the PD loop;
    /// absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub balance: Option<Balance>,
    /// What the policy was trained with that a robot must match (or knows it does not).
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    pub file: String,
    /// Input: float32 [batch, size], the raw (unnormalised) observation.
    pub input: String,
    /// Output: float32 [batch, joints], the deterministic action tanh(mean) in (-1, 1).
    pub output: String,
    /// How the observation is standardised inside the graph.
    pub normalisation: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    pub name: String,
    /// PD gains: N m/rad and N m s/rad.
    pub kp: f64,
    pub kd: f64,
    /// The motor's peak torque (N m) and no-load speed (rad/s).
    pub torque_limit: f64,
    pub velocity_limit: f64,
    /// Speed up to which the full torque is available (rad/s): the torque-speed line's knee.
    pub full_torque_speed: f64,
    /// Action -1, 0 and +1 map onto these target angles (rad).
    pub target_at_minus_one: f64,
    pub target_at_zero: f64,
    pub target_at_plus_one: f64,
    /// rad per action unit at 0 when the map is cubic on each side; absent: linear on each side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_slope: Option<f64>,
    /// "voltage" for a servo trained as voltage-driven: the PD law's torque / torque_limit is
    /// its PWM duty and the back-EMF damps the joint (getup-sim's `motor::Drive`); absent: a
    /// torque-controlled actuator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    /// Where it starts in the observation vector, and how many numbers it has.
    pub start: usize,
    pub size: usize,
    pub frame: String,
    pub units: String,
    pub meaning: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filter {
    /// "butterworth low-pass" (bilinear transform with pre-warping: -3 dB exactly at the cut-off).
    pub kind: String,
    pub order: u32,
    pub cutoff_hz: f64,
    pub rate_hz: f64,
    /// How it starts: at rest at its first input (output = input).
    pub start: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kinematics {
    /// Parents before children; `parent` is None for a link fixed to the base.
    pub links: Vec<Link>,
    pub extremities: Vec<Extremity>,
    /// The base's own mass (kg) and centre of mass in its frame (m); 0 in format 1.
    #[serde(default)]
    pub base_mass: f64,
    #[serde(default)]
    pub base_center_of_mass: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    pub name: String,
    /// Index of the parent link in `links`; None: the base.
    pub parent: Option<usize>,
    /// The link frame in its parent's frame at zero joint angles: position (m) and unit
    /// quaternion (w, x, y, z).
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    /// Hinge joints that move this link relative to its parent, applied in order.
    pub joints: Vec<Hinge>,
    /// Mass (kg) and centre of mass in the link's frame (m); 0 in format 1.
    #[serde(default)]
    pub mass: f64,
    #[serde(default)]
    pub center_of_mass: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hinge {
    /// Index into `joints` (action order).
    pub joint: usize,
    /// Unit axis and a point on it, in the link's frame.
    pub axis: [f64; 3],
    pub anchor: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extremity {
    pub name: String,
    pub link: usize,
    /// The point in the link's frame (m).
    pub position: [f64; 3],
}

/// getup-sim's balance reflex (`[balance]` of a robot spec): while one or more feet touch the
/// ground and no other link does, each listed joint's target moves by
/// `forward * x + forward_rate * vx + left * y + left_rate * vy`, limited to
/// +/-`max_correction`, where (x, y) is the centre of mass's offset from the feet links' mean
/// origin and (vx, vy) its velocity, both horizontal and in the feet's mean heading (their
/// links' x axes projected on the ground), forward and left.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Balance {
    /// rad.
    pub max_correction: f64,
    /// The feet: indices into `kinematics.links`.
    pub feet: Vec<usize>,
    pub joints: Vec<BalanceJoint>,
    /// When it acts, and with which inputs' timing.
    pub meaning: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceJoint {
    /// Index into `joints` (action order).
    pub joint: usize,
    /// rad per m and rad per m/s.
    pub forward: f64,
    pub forward_rate: f64,
    pub left: f64,
    pub left_rate: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

impl Description {
    /// Reads and checks `policy.yaml`.
    pub fn load(path: &std::path::Path) -> Result<Description, DescriptionError> {
        let invalid = |message: String| DescriptionError::Invalid {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| invalid(e.to_string()))?;
        let d: Description = serde_norway::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        d.check().map_err(invalid)?;
        Ok(d)
    }

    pub fn to_yaml(&self) -> String {
        serde_norway::to_string(self).expect("plain data serialises")
    }

    pub fn observation_size(&self) -> usize {
        self.observation.iter().map(|c| c.size).sum()
    }

    /// The component named `name` (its start), if present.
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.observation.iter().find(|c| c.name == name)
    }

    /// PD steps per policy step.
    pub fn substeps(&self) -> usize {
        (self.pd_hz / self.policy_hz).round() as usize
    }

    /// Every field a controller relies on, checked: the message names the field.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=FORMAT).contains(&self.format) {
            return Err(format!(
                "format: {} (this getup-deploy reads formats 1 to {FORMAT})",
                self.format
            ));
        }
        let sub = self.pd_hz / self.policy_hz;
        if !(sub >= 1.0 && (sub - sub.round()).abs() < 1e-9) {
            return Err(format!(
                "pd_hz ({}) must be a whole multiple of policy_hz ({})",
                self.pd_hz, self.policy_hz
            ));
        }
        for (name, f) in [
            ("state_filter", &self.state_filter),
            ("action_filter", &self.action_filter),
        ] {
            // Both run once per PD period (Butterworth of order 1 or 2).
            if !matches!(f.order, 1 | 2) {
                return Err(format!("{name}.order: {} (1 or 2)", f.order));
            }
            if f.rate_hz != self.pd_hz {
                return Err(format!(
                    "{name}.rate_hz: {} (the filters run at the PD rate, pd_hz = {})",
                    f.rate_hz, self.pd_hz
                ));
            }
            if !(f.cutoff_hz > 0.0 && f.cutoff_hz < f.rate_hz / 2.0) {
                return Err(format!(
                    "{name}.cutoff_hz: {} (must lie in (0, {}), below half the rate)",
                    f.cutoff_hz,
                    f.rate_hz / 2.0
                ));
            }
        }
        for (i, j) in self.joints.iter().enumerate() {
            let Some(drive) = &j.drive else { continue };
            if drive != VOLTAGE_DRIVE {
                return Err(format!(
                    "joints[{i}] ({}).drive: `{drive}` (`{VOLTAGE_DRIVE}`, or absent for a \
                     torque-controlled actuator)",
                    j.name
                ));
            }
        }
        let mut at = 0;
        for c in &self.observation {
            if c.start != at {
                return Err(format!(
                    "observation: `{}` starts at {} (expected {at})",
                    c.name, c.start
                ));
            }
            at += c.size;
        }
        let n = self.joints.len();
        let required = [
            ("gravity", 3),
            ("angular_velocity", 3),
            ("linear_velocity", 3),
            ("joint_positions", n),
            ("joint_velocities", n),
            ("extremities", 3 * self.kinematics.extremities.len()),
        ];
        for (name, size) in required {
            match self.component(name) {
                Some(c) if c.size == size => {}
                Some(c) => {
                    return Err(format!(
                        "observation: `{name}` has size {} (expected {size})",
                        c.size
                    ));
                }
                None => return Err(format!("observation: no component `{name}`")),
            }
        }
        if let Some(c) = self.component(PD_TARGETS) {
            if self.format < PD_TARGETS_FORMAT {
                return Err(format!(
                    "observation: a format-{} file has no `{PD_TARGETS}` (it came in format \
                     {PD_TARGETS_FORMAT})",
                    self.format
                ));
            }
            if c.size != n {
                return Err(format!(
                    "observation: `{PD_TARGETS}` has size {} (expected {n}, one per joint)",
                    c.size
                ));
            }
            // The controller's state filter runs over what comes before it.
            if c.start + c.size != self.observation_size() {
                return Err(format!(
                    "observation: `{PD_TARGETS}` must be the last component"
                ));
            }
        }
        let known: Vec<&str> = required
            .iter()
            .map(|(name, _)| *name)
            .chain([PD_TARGETS])
            .collect();
        if let Some(c) = self
            .observation
            .iter()
            .find(|c| !known.contains(&c.name.as_str()))
        {
            return Err(format!(
                "observation: unknown component `{}` (this getup-deploy knows {})",
                c.name,
                known.join(", ")
            ));
        }
        for (i, l) in self.kinematics.links.iter().enumerate() {
            if l.parent.is_some_and(|p| p >= i) {
                return Err(format!(
                    "kinematics.links[{i}] ({}): its parent must come before it",
                    l.name
                ));
            }
            if let Some(h) = l.joints.iter().find(|h| h.joint >= n) {
                return Err(format!(
                    "kinematics.links[{i}] ({}): joint {} of {n}",
                    l.name, h.joint
                ));
            }
        }
        if let Some(e) = self
            .kinematics
            .extremities
            .iter()
            .find(|e| e.link >= self.kinematics.links.len())
        {
            return Err(format!(
                "kinematics.extremities: `{}` names link {}",
                e.name, e.link
            ));
        }
        if let Some(b) = &self.balance {
            if self.format < 2 {
                return Err(format!(
                    "balance: a format-{} file has no balance reflex (it came in format 2)",
                    self.format
                ));
            }
            if !(b.max_correction.is_finite() && b.max_correction >= 0.0) {
                return Err(format!(
                    "balance.max_correction: must be >= 0 rad, got {}",
                    b.max_correction
                ));
            }
            if let Some(j) = b.joints.iter().find(|j| {
                ![j.forward, j.forward_rate, j.left, j.left_rate]
                    .iter()
                    .all(|g| g.is_finite())
            }) {
                return Err(format!(
                    "balance.joints: joint {}'s gains must be finite",
                    j.joint
                ));
            }
            let links = self.kinematics.links.len();
            if b.feet.is_empty() || b.feet.iter().any(|&f| f >= links) {
                return Err(format!(
                    "balance.feet: {:?} must name one or more of the {links} links",
                    b.feet
                ));
            }
            if let Some(j) = b.joints.iter().find(|j| j.joint >= n) {
                return Err(format!("balance.joints: joint {} of {n}", j.joint));
            }
            let mass = self.kinematics.mass();
            if mass.is_nan() || mass <= 0.0 {
                return Err(
                    "balance: the reflex needs the links' masses (kinematics: none given)".into(),
                );
            }
        }
        Ok(())
    }
}
