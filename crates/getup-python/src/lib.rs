//! `getup._getup`: the Rust side of the Python package (python/getup). Environments step in Rust
//! (a vector of them in Rust threads); the Gymnasium classes around them are in Python.

use getup_rl::{Env as _, Policy as RlPolicy};
use getup_sim::Robot;
use getup_task::{FallRecovery, InitMode, TaskConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// What `step` returns to Python: Gymnasium's (observation, reward, terminated, truncated, info).
type StepTuple<'py> = (Vec<f32>, f32, bool, bool, Bound<'py, PyDict>);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A robot by bundled name or folder, checked as every getup command checks it.
fn load_robot(name: &str) -> PyResult<Arc<Robot>> {
    let path = getup_sim::find_robot(name).map_err(value_error)?;
    let robot = Arc::new(Robot::load(&path).map_err(value_error)?);
    getup_task::check_postures_settle(&robot, &TaskConfig::default()).map_err(value_error)?;
    Ok(robot)
}

/// `[task]` settings as JSON (absent fields keep their defaults).
fn task_config(task_json: Option<&str>) -> PyResult<TaskConfig> {
    let cfg: TaskConfig = match task_json {
        None => TaskConfig::default(),
        Some(text) => serde_json::from_str(text).map_err(|e| value_error(format!("task: {e}")))?,
    };
    cfg.check().map_err(|e| value_error(format!("task: {e}")))?;
    Ok(cfg)
}

fn make_env(robot: &str, init: &str, task_json: Option<&str>) -> PyResult<FallRecovery> {
    let robot = load_robot(robot)?;
    let init: InitMode = init.parse().map_err(value_error)?;
    FallRecovery::new(robot, task_config(task_json)?, init).map_err(value_error)
}

/// Reward terms, success and instability of the last step.
fn info<'py>(
    py: Python<'py>,
    env: &FallRecovery,
    s: &getup_rl::Step,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", s.success)?;
    d.set_item("unstable", s.unstable)?;
    let terms: HashMap<&str, f64> = env.metrics().into_iter().collect();
    d.set_item("reward_terms", terms)?;
    Ok(d)
}

fn check_action(action: &[f32], act_dim: usize) -> PyResult<()> {
    if action.len() != act_dim {
        return Err(value_error(format!(
            "action has {} values, the robot {act_dim} joints",
            action.len()
        )));
    }
    if action.iter().any(|a| !a.is_finite()) {
        return Err(value_error("action has a value that is not finite"));
    }
    Ok(())
}

/// One fall-recovery environment.
#[pyclass(module = "getup._getup")]
struct Env {
    // Boxed, as `Policy`'s contents: nothing over-aligned sits inside the Python object.
    env: Box<FallRecovery>,
    obs: Vec<f32>,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (robot, init = "ksi", task_json = None))]
    fn new(robot: &str, init: &str, task_json: Option<&str>) -> PyResult<Env> {
        let env = Box::new(make_env(robot, init, task_json)?);
        let obs = vec![0.0; env.obs_dim()];
        Ok(Env { env, obs })
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    #[getter]
    fn act_dim(&self) -> usize {
        self.env.act_dim()
    }

    #[getter]
    fn robot(&self) -> String {
        self.env.robot().name().to_string()
    }

    #[getter]
    fn episode_steps(&self) -> usize {
        self.env.config().episode_steps()
    }

    /// The start drawn from `seed`; returns the observation.
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.env.reset(seed, &mut self.obs);
        self.obs.clone()
    }

    /// (observation, reward, terminated, truncated, info)
    fn step<'py>(&mut self, py: Python<'py>, action: Vec<f32>) -> PyResult<StepTuple<'py>> {
        check_action(&action, self.env.act_dim())?;
        let s = self.env.step(&action, &mut self.obs);
        let i = info(py, &self.env, &s)?;
        Ok((
            self.obs.clone(),
            s.reward,
            s.terminated || s.unstable,
            s.truncated,
            i,
        ))
    }
}

/// Environments stepped together in Rust threads; each resets itself when its episode ends.
#[pyclass(module = "getup._getup")]
struct VecEnv {
    envs: Vec<(FallRecovery, Vec<f32>)>,
    seeds: Vec<u64>,
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (robot, n, init = "ksi", task_json = None))]
    fn new(robot: &str, n: usize, init: &str, task_json: Option<&str>) -> PyResult<VecEnv> {
        if n == 0 {
            return Err(value_error("n must be >= 1"));
        }
        let envs = (0..n)
            .map(|_| {
                make_env(robot, init, task_json).map(|e| {
                    let d = e.obs_dim();
                    (e, vec![0.0; d])
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(VecEnv {
            envs,
            seeds: vec![0; n],
        })
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.envs[0].0.obs_dim()
    }

    #[getter]
    fn act_dim(&self) -> usize {
        self.envs[0].0.act_dim()
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Resets environment i from seed + i; returns the observations, row after row.
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        for (i, (e, o)) in self.envs.iter_mut().enumerate() {
            self.seeds[i] = seed + i as u64;
            e.reset(self.seeds[i], o);
        }
        self.envs.iter().flat_map(|(_, o)| o.clone()).collect()
    }

    /// Steps every environment (actions row after row). Returns observations, rewards,
    /// terminated, truncated, success and the final observations of the episodes that ended
    /// (those environments have started their next episode: same-step autoreset).
    #[allow(clippy::type_complexity)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: Vec<f32>,
    ) -> PyResult<(
        Vec<f32>,
        Vec<f32>,
        Vec<bool>,
        Vec<bool>,
        Vec<bool>,
        Vec<Option<Vec<f32>>>,
    )> {
        let a = self.act_dim();
        if actions.len() != a * self.envs.len() {
            return Err(value_error(format!(
                "actions have {} values, expected {} environments x {a}",
                actions.len(),
                self.envs.len()
            )));
        }
        check_action(&actions, actions.len())?;
        let n = self.envs.len() as u64;
        let seeds = &mut self.seeds;
        let results: Vec<(getup_rl::Step, Option<Vec<f32>>)> = py.detach(|| {
            self.envs
                .par_iter_mut()
                .zip(seeds.par_iter_mut())
                .zip(actions.par_chunks(a))
                .map(|(((e, o), seed), act)| {
                    let s = e.step(act, o);
                    let final_obs = if s.done() {
                        let last = o.clone();
                        // The next episode of this environment: its own stream of seeds.
                        *seed += n;
                        e.reset(*seed, o);
                        Some(last)
                    } else {
                        None
                    };
                    (s, final_obs)
                })
                .collect()
        });
        let obs = self.envs.iter().flat_map(|(_, o)| o.clone()).collect();
        let rewards = results.iter().map(|r| r.0.reward).collect();
        let terminated = results
            .iter()
            .map(|r| r.0.terminated || r.0.unstable)
            .collect();
        let truncated = results.iter().map(|r| r.0.truncated).collect();
        let success = results.iter().map(|r| r.0.success).collect();
        let finals = results.into_iter().map(|r| r.1).collect();
        Ok((obs, rewards, terminated, truncated, success, finals))
    }
}

/// A trained getup policy (a policy folder or a run's folder), for inference.
#[pyclass(module = "getup._getup")]
struct Policy {
    // Boxed: the learner's buffers are 64-byte aligned, and a Python object's memory is not
    // (pyo3 places the struct inside it; a debug build caught the misaligned access).
    policy: Box<RlPolicy>,
    robot: String,
    /// Where its robot loads from: the copy inside the policy folder if it carries one.
    robot_source: String,
    /// Set when the robot the policy names has changed since it was trained.
    robot_note: Option<String>,
    task: TaskConfig,
}

#[pymethods]
impl Policy {
    #[new]
    fn new(path: &str) -> PyResult<Policy> {
        let p = Path::new(path);
        let dir = ["", "best", "policy"]
            .iter()
            .map(|s| p.join(s))
            .find(|d| d.join("policy.json").is_file())
            .ok_or_else(|| {
                value_error(format!(
                    "{path}: no policy.json there (nor in best/, policy/)"
                ))
            })?;
        let policy = Box::new(RlPolicy::load(&dir, None).map_err(value_error)?);
        let trained = getup_task::protocol::TrainedTask::from_header(&policy.meta.task)
            .map_err(|e| value_error(format!("{}: {e}", dir.display())))?;
        let source =
            getup_task::policy_robot::robot_source(&dir, &trained.robot).map_err(value_error)?;
        Ok(Policy {
            policy,
            robot: trained.robot,
            robot_source: source.path,
            robot_note: source.note,
            task: trained.task,
        })
    }

    #[getter]
    fn robot(&self) -> String {
        self.robot.clone()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.policy.meta.obs_dim
    }

    /// The robot folder (or bundled name) the policy runs on: its own copy if it carries one.
    #[getter]
    fn robot_source(&self) -> String {
        self.robot_source.clone()
    }

    /// A note when the robot the policy names has changed since it was trained, else None.
    #[getter]
    fn robot_note(&self) -> Option<String> {
        self.robot_note.clone()
    }

    /// The task settings the policy was trained with, as JSON (for `getup.make(..., task=)`).
    #[getter]
    fn task_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.task).map_err(value_error)
    }

    /// The task as `getup eval` runs it from `init` (no training replay or randomisation, the
    /// paper's 10 s episodes, no success hold), as JSON.
    fn eval_task_json(&self, init: &str) -> PyResult<String> {
        let init: InitMode = init.parse().map_err(value_error)?;
        let task = getup_task::protocol::eval_task(&self.task, &init);
        serde_json::to_string(&task).map_err(value_error)
    }

    /// The deterministic action for one observation.
    fn act(&mut self, obs: Vec<f32>) -> PyResult<Vec<f32>> {
        if obs.len() != self.policy.meta.obs_dim {
            return Err(value_error(format!(
                "observation has {} values, the policy takes {}",
                obs.len(),
                self.policy.meta.obs_dim
            )));
        }
        Ok(self.policy.act(&obs))
    }
}

#[pymodule]
fn _getup(m: &Bound<'_, PyModule>) -> PyResult<()> {
    getup_sim::quiet_mujoco_log();
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_class::<Policy>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
