//! `getup view`: the interactive MuJoCo viewer running a policy live (cargo feature `viewer`).
//! A panel offers "New fall" (also MuJoCo's Backspace reset) and "Push"; MuJoCo's own mouse
//! perturbation (double-click a body, Ctrl + right drag) pushes anywhere.

use crate::eval::{EVAL_SEED_BASE, PolicyEnv, policy_env};
use anyhow::{Result, anyhow};
use getup_rl::Env;
use getup_sim::mujoco_rs::viewer::{MjViewer, egui};
use getup_task::{InitMode, Push};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub fn view(policy: &Path, init: &InitMode, push_impulse_per_kg: f64) -> Result<()> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        anyhow::bail!(
            "getup view needs a display (DISPLAY or WAYLAND_DISPLAY is unset); headless, use `getup render --policy {}`",
            policy.display()
        );
    }
    let PolicyEnv {
        robot,
        task,
        mut env,
        policy: mut pol,
    } = policy_env(policy, init)?;
    let mut viewer =
        MjViewer::launch_passive(&robot.model, 0).map_err(|e| anyhow!("viewer: {e:?}"))?;
    let new_fall = Arc::new(AtomicBool::new(false));
    let push = Arc::new(AtomicBool::new(false));
    {
        let (new_fall, push) = (new_fall.clone(), push.clone());
        let name = robot.name().to_string();
        viewer.add_ui_callback(move |ui, _state| {
            egui::Window::new("getup").show(ui.ctx(), |ui| {
                ui.label(format!("{name}: {}", policy_label()));
                if ui.button("New fall").clicked() {
                    new_fall.store(true, Ordering::Relaxed);
                }
                if ui
                    .button(format!("Push ({push_impulse_per_kg} N s/kg)"))
                    .clicked()
                {
                    push.store(true, Ordering::Relaxed);
                }
            });
        });
    }
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut seed = EVAL_SEED_BASE;
    env.reset(seed, &mut obs);
    let dt = Duration::from_secs_f64(1.0 / task.policy_hz);
    let mut last_time = env.world().time();
    while viewer.running() {
        let tick = Instant::now();
        // Backspace in the viewer resets MuJoCo's data: time runs backwards.
        if new_fall.swap(false, Ordering::Relaxed) || env.world().time() < last_time {
            seed += 1;
            env.set_push(None);
            env.reset(seed, &mut obs);
        }
        if push.swap(false, Ordering::Relaxed) {
            let now = env.steps() as f64 / task.policy_hz;
            env.set_push(Some(Push::sideways(
                push_impulse_per_kg,
                robot.total_mass,
                now,
                crate::eval::PUSH_SECONDS,
            )));
        }
        let a = pol.act(&obs);
        env.step(&a, &mut obs);
        last_time = env.world().time();
        viewer.sync_data(env.world_mut().data_mut());
        viewer.render().map_err(|e| anyhow!("viewer: {e:?}"))?;
        if let Some(rest) = dt.checked_sub(tick.elapsed()) {
            std::thread::sleep(rest);
        }
    }
    Ok(())
}

fn policy_label() -> &'static str {
    "policy running live"
}
