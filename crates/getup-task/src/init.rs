//! Initial states (III.B, IV.B): key postures of the contact transitional graph (KSI and its
//! ablations KSI-A / KSI-B), or random orientations and joint angles (RSI).

use getup_sim::spec::{KeyPosture, RobotSpec};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Key-posture starts in evaluation (`getup eval`, the edge probe): every joint off its posture by
/// up to this much (rad), seeded per run, so that ten runs from a posture are ten starts, not one
/// start ten times.
pub const POSTURE_JITTER: f64 = 0.05;

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitMode {
    /// A key posture drawn uniformly from the whole graph.
    Ksi,
    /// Only the postures listed in `initial_states.ksi_a` (standing, kneeling/sitting).
    KsiA,
    /// Every posture except those of KSI-A.
    KsiB,
    /// Random base roll/pitch and joint angles, dropped from above the ground.
    Rsi,
    /// Beyond the paper: each episode a random fall or a key posture, with even odds. KSI learns
    /// to stand from the graph's postures; evaluation starts from random falls, which reach
    /// configurations between them (B1 lay stuck on its side with its legs spread).
    KsiRsi,
    /// Always the named key posture.
    Posture(String),
}

impl InitMode {
    /// The key postures this mode draws from (empty for RSI).
    pub fn postures<'a>(&self, spec: &'a RobotSpec) -> Vec<&'a KeyPosture> {
        let in_a = |p: &&KeyPosture| spec.initial_states.ksi_a.contains(&p.name);
        match self {
            InitMode::Ksi | InitMode::KsiRsi => spec.postures.iter().collect(),
            InitMode::KsiA => spec.postures.iter().filter(in_a).collect(),
            InitMode::KsiB => spec.postures.iter().filter(|p| !in_a(p)).collect(),
            InitMode::Rsi => Vec::new(),
            InitMode::Posture(name) => spec.posture(name).into_iter().collect(),
        }
    }

    /// Checks the mode against a robot: a named posture must exist, a set must be non-empty.
    pub fn check(&self, spec: &RobotSpec) -> Result<(), String> {
        if *self != InitMode::Rsi && self.postures(spec).is_empty() {
            return Err(match self {
                InitMode::Posture(n) => format!(
                    "robot `{}` has no posture `{n}` (has: {})",
                    spec.name,
                    spec.postures
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                m => format!(
                    "robot `{}` has no postures for {m} (see initial_states.ksi_a)",
                    spec.name
                ),
            });
        }
        Ok(())
    }
}

impl fmt::Display for InitMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitMode::Ksi => write!(f, "ksi"),
            InitMode::KsiA => write!(f, "ksi-a"),
            InitMode::KsiB => write!(f, "ksi-b"),
            InitMode::Rsi => write!(f, "rsi"),
            InitMode::KsiRsi => write!(f, "ksi+rsi"),
            InitMode::Posture(n) => write!(f, "posture:{n}"),
        }
    }
}

impl FromStr for InitMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "ksi" => InitMode::Ksi,
            "ksi-a" => InitMode::KsiA,
            "ksi-b" => InitMode::KsiB,
            "rsi" => InitMode::Rsi,
            "ksi+rsi" => InitMode::KsiRsi,
            other => match other.strip_prefix("posture:") {
                Some(name) if !name.is_empty() => InitMode::Posture(name.to_string()),
                _ => {
                    return Err(format!(
                        "unknown init `{s}`: use ksi, ksi-a, ksi-b, rsi, ksi+rsi or posture:<name>"
                    ));
                }
            },
        })
    }
}
