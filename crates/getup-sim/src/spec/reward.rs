//! The reward part of a robot spec: Table IV's terms with Table V's weights and widths, as a
//! robot.toml's `[reward]` writes them.

use serde::{Deserialize, Serialize};

/// One RBF reward term: `weight * exp(width * |x_hat - x|^2)`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfTerm {
    pub weight: f64,
    pub width: f64,
}

/// A reward term without an RBF (the body-ground contact indicator).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IndicatorTerm {
    pub weight: f64,
}

/// The reward terms of Table IV with the weights and widths of Table V. Absent terms are off.
/// Read from a robot.toml's `[reward]`, whose weights may come from a column of Table V
/// (`robots/table-v.toml`, built in): see [`RewardFile`].
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "RewardFile")]
pub struct RewardSpec {
    pub base_pose: Option<RbfTerm>,
    pub base_height: Option<RbfTerm>,
    pub base_velocity: Option<RbfTerm>,
    pub joint_torque: Option<RbfTerm>,
    pub joint_velocity: Option<RbfTerm>,
    pub body_contact: Option<IndicatorTerm>,
    pub torso_pose: Option<RbfTerm>,
    pub head_height: Option<RbfTerm>,
    pub left_foot_placement: Option<RbfTerm>,
    pub right_foot_placement: Option<RbfTerm>,
    /// The column of Table V the weights came from (`weights = "..."`): the paper's robot kind.
    #[serde(skip)]
    pub column: Option<String>,
}

/// Table V's weight columns (quadruped, humanoid), written once.
const TABLE_V: &str = include_str!("../../../../robots/table-v.toml");

/// One term as a robot.toml writes it: the width, and the weight where it is not the column's.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermFile {
    pub weight: Option<f64>,
    pub width: Option<f64>,
}

/// `[reward]` as written: `weights` names a column of Table V, each term is on when listed.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct RewardFile {
    pub weights: Option<String>,
    #[serde(flatten)]
    pub terms: std::collections::BTreeMap<String, TermFile>,
}

impl TryFrom<RewardFile> for RewardSpec {
    type Error = String;

    fn try_from(file: RewardFile) -> std::result::Result<RewardSpec, String> {
        let table: toml::Table = toml::from_str(TABLE_V).expect("robots/table-v.toml is TOML");
        let column = match &file.weights {
            None => None,
            Some(kind) => Some(table.get(kind).and_then(|c| c.as_table()).ok_or_else(|| {
                let kinds: Vec<&str> = table.keys().map(String::as_str).collect();
                format!("reward.weights: no column `{kind}` in Table V (one of {kinds:?})")
            })?),
        };
        let mut spec = RewardSpec {
            column: file.weights.clone(),
            ..RewardSpec::default()
        };
        for (name, term) in &file.terms {
            let weight = match (term.weight, column) {
                (Some(w), _) => w,
                (None, Some(c)) => c.get(name).and_then(|v| v.as_float()).ok_or_else(|| {
                    format!(
                        "reward.{name}.weight: not given, and Table V's `{}` column has none",
                        file.weights.as_deref().unwrap_or_default()
                    )
                })?,
                (None, None) => {
                    return Err(format!(
                        "reward.{name}.weight: not given (or name a column of Table V: \
                         `weights = \"quadruped\"` or `\"humanoid\"`)"
                    ));
                }
            };
            let rbf = |term: &TermFile| -> std::result::Result<Option<RbfTerm>, String> {
                let width = term
                    .width
                    .ok_or_else(|| format!("reward.{name}.width: missing"))?;
                Ok(Some(RbfTerm { weight, width }))
            };
            let slot = match name.as_str() {
                "base_pose" => &mut spec.base_pose,
                "base_height" => &mut spec.base_height,
                "base_velocity" => &mut spec.base_velocity,
                "joint_torque" => &mut spec.joint_torque,
                "joint_velocity" => &mut spec.joint_velocity,
                "torso_pose" => &mut spec.torso_pose,
                "head_height" => &mut spec.head_height,
                "left_foot_placement" => &mut spec.left_foot_placement,
                "right_foot_placement" => &mut spec.right_foot_placement,
                "body_contact" => {
                    if term.width.is_some() {
                        return Err("reward.body_contact.width: the contact term has no RBF".into());
                    }
                    spec.body_contact = Some(IndicatorTerm { weight });
                    continue;
                }
                other => return Err(format!("reward.{other}: not a reward term of Table IV")),
            };
            *slot = rbf(term)?;
        }
        Ok(spec)
    }
}

impl RewardSpec {
    /// (name, weight, width) of every RBF term that is on.
    pub fn rbf_terms(&self) -> Vec<(&'static str, RbfTerm)> {
        [
            ("base_pose", self.base_pose),
            ("base_height", self.base_height),
            ("base_velocity", self.base_velocity),
            ("joint_torque", self.joint_torque),
            ("joint_velocity", self.joint_velocity),
            ("torso_pose", self.torso_pose),
            ("head_height", self.head_height),
            ("left_foot_placement", self.left_foot_placement),
            ("right_foot_placement", self.right_foot_placement),
        ]
        .into_iter()
        .filter_map(|(n, t)| t.map(|t| (n, t)))
        .collect()
    }

    pub fn total_weight(&self) -> f64 {
        self.rbf_terms().iter().map(|(_, t)| t.weight).sum::<f64>()
            + self.body_contact.map_or(0.0, |t| t.weight)
    }
}

#[cfg(test)]
mod reward_file_tests {
    use super::*;

    fn read(text: &str) -> std::result::Result<RewardSpec, String> {
        toml::from_str::<RewardSpec>(text).map_err(|e| e.to_string())
    }

    #[test]
    fn weights_come_from_table_v_unless_a_term_gives_its_own() {
        let r = read(
            "weights = \"quadruped\"\nbase_pose = { width = -1.02 }\n\
             base_height = { weight = 0.5, width = -22.2 }\nbody_contact = {}\n",
        )
        .unwrap();
        let pose = r.base_pose.unwrap();
        assert_eq!((pose.weight, pose.width), (0.3125, -1.02));
        assert_eq!(r.base_height.unwrap().weight, 0.5);
        assert_eq!(r.body_contact.unwrap().weight, 0.0625);
        assert!(r.base_velocity.is_none(), "a term not listed is off");
        let h = read("weights = \"humanoid\"\nhead_height = { width = -0.692 }\n").unwrap();
        assert_eq!(h.head_height.unwrap().weight, 0.2352941);
        // The older form, every weight written out, still reads.
        let old = read("base_pose = { weight = 0.3, width = -1.0 }\n").unwrap();
        assert_eq!(old.base_pose.unwrap().weight, 0.3);
        for (text, says) in [
            ("base_pose = { width = -1.0 }\n", "reward.base_pose.weight"),
            (
                "weights = \"quadruped\"\nhead_height = { width = -1.0 }\n",
                "reward.head_height.weight",
            ),
            ("weights = \"bird\"\n", "no column `bird`"),
            (
                "weights = \"quadruped\"\nbase_pose = {}\n",
                "reward.base_pose.width",
            ),
            (
                "weights = \"quadruped\"\nbase_pos = { width = -1.0 }\n",
                "reward.base_pos",
            ),
        ] {
            let err = read(text).unwrap_err();
            assert!(err.contains(says), "{text}: {err}");
        }
    }
}
