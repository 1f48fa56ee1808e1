//! `getup view`: the interactive MuJoCo viewer running a policy live (cargo feature `viewer`).
//! A panel offers "New fall" (also MuJoCo's Backspace reset) and "Push" (also key P); MuJoCo's
//! own mouse perturbation (double-click a body, Ctrl + right drag) pushes anywhere. Each episode
//! runs to the task's end, then the next fall starts; each new fall and push is logged on stderr.

use crate::eval::{EVAL_SEED_BASE, PolicyEnv, policy_env};
use anyhow::{Result, anyhow};
use getup_rl::{Env, run_episode};
use getup_sim::mujoco_rs::viewer::{MjViewer, egui};
use getup_task::{InitMode, Push};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub fn view(
    policy: &Path,
    init: &InitMode,
    push_impulse_per_kg: f64,
    close_after_seconds: Option<f64>,
) -> Result<()> {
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
    let status = Arc::new(Mutex::new(String::new()));
    {
        let (new_fall, push, status) = (new_fall.clone(), push.clone(), status.clone());
        let name = robot.name().to_string();
        viewer.add_ui_callback(move |ui, _state| {
            egui::Window::new("getup").show(ui.ctx(), |ui| {
                ui.label(format!("{name}: {}", policy_label()));
                ui.label(status.lock().map_or_else(|_| String::new(), |s| s.clone()));
                if ui.button("New fall").clicked() {
                    new_fall.store(true, Ordering::Relaxed);
                }
                let key_p = ui.input(|i| i.key_pressed(egui::Key::P));
                if ui
                    .button(format!("Push ({push_impulse_per_kg} N s/kg, key P)"))
                    .clicked()
                    || key_p
                {
                    push.store(true, Ordering::Relaxed);
                }
            });
        });
    }
    let mut obs = vec![0.0f32; env.obs_dim()];
    let dt = Duration::from_secs_f64(1.0 / task.policy_hz);
    let opened = Instant::now();
    let open = |viewer: &MjViewer| {
        viewer.running() && close_after_seconds.is_none_or(|s| opened.elapsed().as_secs_f64() < s)
    };
    let mut failure = None;
    // Fall after fall: each episode runs to its end (or a "New fall"), then the next seed.
    let mut seed = EVAL_SEED_BASE;
    while open(&viewer) && failure.is_none() {
        env.set_push(None);
        env.reset(seed, &mut obs);
        eprintln!("new fall (start seed {seed})");
        let mut last_time = env.world().time();
        let mut tick = Instant::now();
        run_episode(
            &mut env,
            &mut obs,
            |o| pol.act(o),
            |env, k, s| {
                if push.swap(false, Ordering::Relaxed) {
                    let now = k as f64 / task.policy_hz;
                    env.set_push(Some(Push::sideways(
                        push_impulse_per_kg,
                        robot.total_mass,
                        now,
                        crate::eval::PUSH_SECONDS,
                    )));
                    eprintln!("push of {push_impulse_per_kg} N s/kg at {now:.2} s");
                }
                if let Ok(mut line) = status.lock() {
                    *line = format!(
                        "t {:.1} s, base {:.2} m: {}",
                        k as f64 / task.policy_hz,
                        env.status().base_height,
                        if s.success { "standing" } else { "recovering" }
                    );
                }
                let data = env.world_mut().data_mut();
                viewer.sync_data(data);
                // The viewer may have moved a joint: the next step starts from this state.
                data.forward();
                if let Err(e) = viewer.render() {
                    failure = Some(anyhow!("viewer: {e:?}"));
                    return false;
                }
                if let Some(rest) = dt.checked_sub(tick.elapsed()) {
                    std::thread::sleep(rest);
                }
                tick = Instant::now();
                // Backspace in the viewer resets MuJoCo's data: time runs backwards.
                let reset =
                    new_fall.swap(false, Ordering::Relaxed) || env.world().time() < last_time;
                last_time = env.world().time();
                open(&viewer) && !reset
            },
        );
        seed += 1;
    }
    failure.map_or(Ok(()), Err)
}

fn policy_label() -> &'static str {
    "policy running live"
}
