//! Trained policies: loading `policy.safetensors` + `policy.json` and acting with them.
//!
//! The files are written by `m2acd-train` (`python/m2acd/export.py`); the format is:
//!
//! * `policy.json`: `format = "m2acd-policy"`, `version = 1`, the `algorithm`, the `robot` name
//!   and the SHA-256 of its URDF text, the observation layout (`names`, `dim`, optional affine
//!   `normalization` `{mean, std}`), the action box, one entry per network (`actor1`, `actor2`,
//!   `critic1`, `critic2`, ...) listing its dense layers in order, the `acting` rule, the env
//!   config the policy was trained with and its training record.
//! * `policy.safetensors`: the f32 weights, in PyTorch `nn.Linear` layout (`[out, in]`, row
//!   major), named as `policy.json` says.
//!
//! A layer computes `y = act(W·x + b)`. Actors take the (normalised) observation; critics take
//! `concat(normalised observation, action)`.
//!
//! Acting (no exploration noise at planning time):
//! * `m2acd-eq8` — the paper's Eq. 8: `a_i = μ_i(s)`, score `Q1(s, a_i) + Q2(s, a_i)`; take `a_1`
//!   when its score is at least `a_2`'s, else `a_2`;
//! * `darc` — Lyu et al.: `a_1` if `Q1(s, a_1) ≥ Q2(s, a_2)` else `a_2`;
//! * `actor` — `μ(s)` of the single actor `actor1` (DDPG, TD3).
//!
//! [`Policy::act`] allocates nothing: every intermediate activation lives in buffers sized at
//! load time.

mod acting;
mod format;
mod mlp;

use std::cell::RefCell;
use std::path::Path;

use safetensors::SafeTensors;

pub use acting::ActingRule;
use acting::Scratch;
pub use format::urdf_sha256;
use format::{load_mlp, read_file, PolicyJson};
pub use mlp::{Activation, Mlp};

/// Why a policy could not be loaded or used.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// A policy file could not be read.
    #[error("cannot read policy file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// `policy.json` is not valid JSON of the expected shape.
    #[error("policy.json is invalid: {0}")]
    Json(String),
    /// `policy.safetensors` is not a valid safetensors file.
    #[error("policy.safetensors is invalid: {0}")]
    Safetensors(String),
    /// The files are of a format or version this build does not read.
    #[error("unsupported policy format {format:?} version {version} (expected \"m2acd-policy\" version 1)")]
    UnsupportedFormat {
        /// The `format` field found.
        format: String,
        /// The `version` field found.
        version: u32,
    },
    /// A tensor named by `policy.json` is missing, of the wrong type or of the wrong shape.
    #[error("tensor {name}: {problem}")]
    Tensor {
        /// The tensor's name.
        name: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The policy's networks do not fit together or do not fit the acting rule.
    #[error("policy networks are inconsistent: {0}")]
    Structure(String),
    /// The policy was trained for another robot.
    #[error("policy was trained for robot {found:?} (URDF sha256 {found_hash}), not {expected:?} (URDF sha256 {expected_hash})")]
    RobotMismatch {
        /// The robot we plan for.
        expected: String,
        /// Its URDF hash.
        expected_hash: String,
        /// The robot named by the policy.
        found: String,
        /// The URDF hash recorded in the policy.
        found_hash: String,
    },
    /// The policy expects another observation layout.
    #[error("policy observation layout differs from the simulator's: {0}")]
    ObservationMismatch(String),
    /// An observation of the wrong length or with non-finite values was given.
    #[error("observation has {got} values (expected {expected}) or is not finite")]
    BadObservation {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// The buffer given for the action has the wrong length.
    #[error("action buffer has {got} values (expected {expected})")]
    BadActionBuffer {
        /// Expected length (the action dimension).
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// A loaded policy, ready to act.
#[derive(Debug)]
pub struct Policy {
    algorithm: String,
    robot: String,
    urdf_sha256: String,
    observation_names: Vec<String>,
    normalization: Option<(Vec<f32>, Vec<f32>)>,
    action_low: f32,
    action_high: f32,
    rule: ActingRule,
    actor1: Mlp,
    actor2: Option<Mlp>,
    critic1: Option<Mlp>,
    critic2: Option<Mlp>,
    env: serde_json::Value,
    training: serde_json::Value,
    scratch: RefCell<Scratch>,
}

impl Policy {
    /// Loads `policy.json` and `policy.safetensors` from a directory.
    pub fn load_dir(dir: impl AsRef<Path>) -> Result<Self, PolicyError> {
        let dir = dir.as_ref();
        let json = read_file(&dir.join("policy.json"))?;
        let weights = read_file(&dir.join("policy.safetensors"))?;
        Self::from_bytes(&json, &weights)
    }

    /// Parses a policy from the contents of `policy.json` and `policy.safetensors`.
    pub fn from_bytes(json: &[u8], safetensors: &[u8]) -> Result<Self, PolicyError> {
        let meta: PolicyJson =
            serde_json::from_slice(json).map_err(|e| PolicyError::Json(e.to_string()))?;
        if meta.format != "m2acd-policy" || meta.version != 1 {
            return Err(PolicyError::UnsupportedFormat {
                format: meta.format,
                version: meta.version,
            });
        }
        let tensors = SafeTensors::deserialize(safetensors)
            .map_err(|e| PolicyError::Safetensors(e.to_string()))?;
        let rule = match meta.acting.as_str() {
            "m2acd-eq8" => ActingRule::M2acdEq8,
            "darc" => ActingRule::Darc,
            "actor" => ActingRule::Actor,
            other => {
                return Err(PolicyError::Structure(format!(
                    "unknown acting rule {other:?}"
                )))
            }
        };
        let net = |name: &str| -> Result<Option<Mlp>, PolicyError> {
            meta.networks
                .get(name)
                .map(|n| load_mlp(name, n, &tensors))
                .transpose()
        };
        let actor1 = net("actor1")?
            .ok_or_else(|| PolicyError::Structure("network actor1 is missing".to_string()))?;
        let (actor2, critic1, critic2) = (net("actor2")?, net("critic1")?, net("critic2")?);
        let obs_dim = meta.observation.dim;
        let act_dim = meta.action.dim;
        if meta.observation.names.len() != obs_dim {
            return Err(PolicyError::ObservationMismatch(format!(
                "{} names for dim {obs_dim}",
                meta.observation.names.len()
            )));
        }
        let normalization = match meta.observation.normalization {
            Some(n) => {
                if n.mean.len() != obs_dim
                    || n.std.len() != obs_dim
                    || n.std.iter().any(|s| !(s.is_finite() && *s > 0.0))
                    || n.mean.iter().any(|m| !m.is_finite())
                {
                    return Err(PolicyError::Structure(
                        "observation normalization must have dim finite means and positive stds"
                            .to_string(),
                    ));
                }
                Some((n.mean, n.std))
            }
            None => None,
        };
        let check = |name: &str, mlp: &Mlp, inputs: usize, outputs: usize| {
            if mlp.input_dim() != inputs || mlp.output_dim() != outputs {
                Err(PolicyError::Structure(format!(
                    "network {name} maps {} -> {}, expected {inputs} -> {outputs}",
                    mlp.input_dim(),
                    mlp.output_dim()
                )))
            } else {
                Ok(())
            }
        };
        check("actor1", &actor1, obs_dim, act_dim)?;
        let (low, high) = (meta.action.low, meta.action.high);
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(PolicyError::Structure(format!(
                "action bounds must be finite with low < high, got low {low}, high {high}"
            )));
        }
        if rule != ActingRule::Actor {
            for (name, n, inputs, outputs) in [
                ("actor2", &actor2, obs_dim, act_dim),
                ("critic1", &critic1, obs_dim + act_dim, 1),
                ("critic2", &critic2, obs_dim + act_dim, 1),
            ] {
                let n = n.as_ref().ok_or_else(|| {
                    PolicyError::Structure(format!("acting rule {:?} needs {name}", meta.acting))
                })?;
                check(name, n, inputs, outputs)?;
            }
        }
        let width = [
            Some(&actor1),
            actor2.as_ref(),
            critic1.as_ref(),
            critic2.as_ref(),
        ]
        .iter()
        .filter_map(|n| n.map(Mlp::max_width))
        .max()
        .unwrap_or(0)
        .max(obs_dim + act_dim);
        let scratch = Scratch {
            obs: vec![0.0; obs_dim],
            critic_in: vec![0.0; obs_dim + act_dim],
            a: vec![0.0; width],
            b: vec![0.0; width],
            action1: vec![0.0; act_dim],
            action2: vec![0.0; act_dim],
        };
        Ok(Self {
            algorithm: meta.algorithm,
            robot: meta.robot,
            urdf_sha256: meta.urdf_sha256,
            observation_names: meta.observation.names,
            normalization,
            action_low: meta.action.low,
            action_high: meta.action.high,
            rule,
            actor1,
            actor2,
            critic1,
            critic2,
            env: meta.env,
            training: meta.training,
            scratch: RefCell::new(scratch),
        })
    }

    /// Refuses the policy unless it was trained for this robot (name and URDF hash) and this
    /// observation layout (the same names in the same order).
    pub fn check_compatible(
        &self,
        robot_name: &str,
        urdf_xml: &str,
        observation_names: &[&str],
    ) -> Result<(), PolicyError> {
        let hash = urdf_sha256(urdf_xml);
        if self.robot != robot_name || self.urdf_sha256 != hash {
            return Err(PolicyError::RobotMismatch {
                expected: robot_name.to_string(),
                expected_hash: hash,
                found: self.robot.clone(),
                found_hash: self.urdf_sha256.clone(),
            });
        }
        if self.observation_names.len() != observation_names.len()
            || self
                .observation_names
                .iter()
                .zip(observation_names)
                .any(|(a, b)| a != b)
        {
            return Err(PolicyError::ObservationMismatch(format!(
                "policy expects {:?}, simulator gives {:?}",
                self.observation_names, observation_names
            )));
        }
        Ok(())
    }

    /// The training algorithm (`m2acd`, `td3`, `ddpg`, `darc`).
    pub fn algorithm(&self) -> &str {
        &self.algorithm
    }

    /// The acting rule.
    pub fn acting_rule(&self) -> ActingRule {
        self.rule
    }

    /// The env section of `policy.json` (`id`, `kwargs`, `task_config`).
    pub fn env(&self) -> &serde_json::Value {
        &self.env
    }

    /// The training record of `policy.json` (command, seed, commit, steps, eval success).
    pub fn training(&self) -> &serde_json::Value {
        &self.training
    }

    /// Observation length.
    pub fn observation_dim(&self) -> usize {
        self.observation_names.len()
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.actor1.output_dim()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use safetensors::tensor::TensorView;
    use safetensors::Dtype;

    /// A policy with obs dim 2, action dim 1 and one-layer networks whose outputs are easy to
    /// compute by hand: actor1 = tanh(x0), actor2 = tanh(-x0), critic_k = c_k · (x1 + a).
    fn files(acting: &str, c1: f32, c2: f32) -> (Vec<u8>, Vec<u8>) {
        let tensors: Vec<(String, Vec<f32>, Vec<usize>)> = vec![
            ("actor1.0.weight".into(), vec![1.0, 0.0], vec![1, 2]),
            ("actor1.0.bias".into(), vec![0.0], vec![1]),
            ("actor2.0.weight".into(), vec![-1.0, 0.0], vec![1, 2]),
            ("actor2.0.bias".into(), vec![0.0], vec![1]),
            ("critic1.0.weight".into(), vec![0.0, c1, c1], vec![1, 3]),
            ("critic1.0.bias".into(), vec![0.0], vec![1]),
            ("critic2.0.weight".into(), vec![0.0, c2, c2], vec![1, 3]),
            ("critic2.0.bias".into(), vec![0.0], vec![1]),
        ];
        let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = tensors
            .into_iter()
            .map(|(n, v, s)| (n, v.iter().flat_map(|x| x.to_le_bytes()).collect(), s))
            .collect();
        let views: Vec<(String, TensorView<'_>)> = bytes
            .iter()
            .map(|(n, b, s)| {
                (
                    n.clone(),
                    TensorView::new(Dtype::F32, s.clone(), b).unwrap(),
                )
            })
            .collect();
        let st = safetensors::serialize(views, None).unwrap();
        let layer = |net: &str, act: &str| serde_json::json!({"layers": [{"weight": format!("{net}.0.weight"), "bias": format!("{net}.0.bias"), "activation": act}]});
        let json = serde_json::json!({
            "format": "m2acd-policy", "version": 1, "algorithm": "m2acd", "robot": "toy",
            "urdf_sha256": urdf_sha256("<robot name=\"toy\"/>"),
            "observation": {"names": ["x0", "x1"], "dim": 2, "normalization": null},
            "action": {"dim": 1, "low": -1.0, "high": 1.0},
            "networks": {"actor1": layer("actor1", "tanh"), "actor2": layer("actor2", "tanh"),
                         "critic1": layer("critic1", "identity"), "critic2": layer("critic2", "identity")},
            "acting": acting,
        });
        (serde_json::to_vec(&json).unwrap(), st)
    }

    fn act(policy: &Policy, obs: [f32; 2]) -> f32 {
        let mut a = [0.0f32];
        policy.act(&obs, &mut a).unwrap();
        a[0]
    }

    #[test]
    fn eq8_takes_the_action_with_the_higher_critic_sum() {
        // a1 = tanh(0.5) > 0 > a2 = -tanh(0.5); both critics increase with a, so a1 wins.
        let (j, w) = files("m2acd-eq8", 1.0, 2.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        assert_eq!(act(&p, [0.5, 0.0]), 0.5f32.tanh());
        // Both critics decrease with a: a2 wins.
        let (j, w) = files("m2acd-eq8", -1.0, -2.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        assert_eq!(act(&p, [0.5, 0.0]), -(0.5f32.tanh()));
    }

    #[test]
    fn darc_compares_q1_of_a1_with_q2_of_a2() {
        // Q1(s, a1) = 1·(x1 + a1), Q2(s, a2) = 3·(x1 + a2) with x1 = 1, a1 = t, a2 = -t, t = tanh(0.5):
        // 1 + t ≈ 1.46 < 3(1 − t) ≈ 1.61, so DARC takes a2 although Eq. 8 (sum of both critics,
        // increasing in a) takes a1.
        let (j, w) = files("darc", 1.0, 3.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        let t = 0.5f32.tanh();
        assert_eq!(act(&p, [0.5, 1.0]), -t);
        let (j, w) = files("m2acd-eq8", 1.0, 3.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        assert_eq!(act(&p, [0.5, 1.0]), t);
    }

    #[test]
    fn actor_rule_uses_actor1_only() {
        let (j, w) = files("actor", -5.0, -5.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        assert_eq!(act(&p, [-0.25, 3.0]), (-0.25f32).tanh());
    }

    #[test]
    fn incompatible_robot_or_layout_is_refused() {
        let (j, w) = files("actor", 1.0, 1.0);
        let p = Policy::from_bytes(&j, &w).unwrap();
        assert!(p
            .check_compatible("toy", "<robot name=\"toy\"/>", &["x0", "x1"])
            .is_ok());
        assert!(matches!(
            p.check_compatible("toy", "<robot name=\"toy\"> </robot>", &["x0", "x1"]),
            Err(PolicyError::RobotMismatch { .. })
        ));
        assert!(matches!(
            p.check_compatible("toy", "<robot name=\"toy\"/>", &["x1", "x0"]),
            Err(PolicyError::ObservationMismatch(_))
        ));
    }

    #[test]
    fn corrupt_files_are_clear_errors() {
        let (j, w) = files("m2acd-eq8", 1.0, 1.0);
        assert!(matches!(
            Policy::from_bytes(b"{", &w),
            Err(PolicyError::Json(_))
        ));
        assert!(matches!(
            Policy::from_bytes(&j, b"garbage"),
            Err(PolicyError::Safetensors(_))
        ));
        let bad = String::from_utf8(j.clone())
            .unwrap()
            .replace("critic2.0.bias", "nope");
        assert!(matches!(
            Policy::from_bytes(bad.as_bytes(), &w),
            Err(PolicyError::Tensor { .. })
        ));
        let bad = String::from_utf8(j)
            .unwrap()
            .replace("\"version\":1", "\"version\":7");
        assert!(matches!(
            Policy::from_bytes(bad.as_bytes(), &w),
            Err(PolicyError::UnsupportedFormat { .. })
        ));
        let p = Policy::from_bytes(&files("actor", 1.0, 1.0).0, &w).unwrap();
        let mut a = [0.0f32];
        assert!(p.act(&[f32::NAN, 0.0], &mut a).is_err());
        assert!(p.act(&[0.0], &mut a).is_err());
        // A wrong action buffer is named as such (it was reported as a bad observation of the
        // right length).
        match p.act(&[0.0, 0.0], &mut [0.0f32; 3]) {
            Err(
                e @ PolicyError::BadActionBuffer {
                    expected: 1,
                    got: 3,
                },
            ) => {
                assert_eq!(e.to_string(), "action buffer has 3 values (expected 1)")
            }
            other => panic!("{other:?}"),
        }
    }
}
