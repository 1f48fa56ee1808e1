//! `getup bench`: the speeds that decide whether a user can train on their own CPU.

use crate::load_robot;
use crate::throughput::{Stepping, independent_task_rate, physics_rate, task_rate};
use anyhow::Result;
use getup_rl::{Batch, Sac, SacConfig, floor};
use getup_task::TaskConfig;
use std::time::Instant;

/// A learner for the update timings.
fn bench_learner(obs: usize, act: usize, batch: usize) -> Sac {
    let cfg = SacConfig {
        batch_size: batch,
        ..SacConfig::default()
    };
    Sac::new(cfg, obs, act, 0)
}

/// One deterministic action of the deployed actor (the kernels' forward pass, batch 1), in us.
fn inference_latency_us(obs: usize, act: usize) -> f64 {
    let mut actor = Sac::new(SacConfig::default(), obs, act, 0).deployed_sampler();
    let x = vec![0.1f32; obs];
    for _ in 0..100 {
        actor.act(&x, 1, true);
    }
    let n = 2000;
    let start = Instant::now();
    for _ in 0..n {
        actor.act(&x, 1, true);
    }
    start.elapsed().as_secs_f64() * 1e6 / n as f64
}

pub fn bench(robots: &[String], seconds: f64) -> Result<()> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("getup bench: {cores} cores, {seconds} s per measurement");
    // As many environments per core as training's default (8 on 2 cores).
    const ENVS_PER_CORE: usize = 4;
    let batched = ENVS_PER_CORE * cores;
    let round = getup_rl::LearnerConfig::default().round_steps;
    println!(
        "{:<12} {:>13} {:>12} {:>14} {:>9} {:>9} {:>9} {:>10} {:>12} {:>9}",
        "robot",
        "physics st/s",
        "task st/s 1",
        &format!("task st/s {batched}"),
        "scaling",
        "lockstep",
        "machine",
        &format!("machine {batched}"),
        "non-physics",
        "vs bench"
    );
    for name in robots {
        let robot = load_robot(name)?;
        let physics = physics_rate(&robot, seconds);
        // This machine's speed wanders with its neighbours' load: the rates are measured
        // in turn, in short slices, and each reported as its median, so the ratios compare
        // like with like.
        let slices = 5;
        let slice = seconds / slices as f64;
        let mut rates = [vec![], vec![], vec![], vec![], vec![], vec![], vec![]];
        for _ in 0..slices {
            let (one, outside) = task_rate(&robot, 1, Stepping::Lockstep, slice);
            rates[0].push(one);
            rates[1].push(outside);
            rates[2].push(task_rate(&robot, batched, Stepping::Rounds(round), slice).0);
            rates[3].push(task_rate(&robot, batched, Stepping::Lockstep, slice).0);
            rates[4].push(independent_task_rate(&robot, 1, 1, slice));
            rates[5].push(independent_task_rate(&robot, cores, 1, slice));
            rates[6].push(independent_task_rate(&robot, cores, ENVS_PER_CORE, slice));
        }
        let [one, outside, all, lockstep, alone, together, together_8] = rates.map(floor::median);
        // machine: the same, for one unsynchronised environment per core (the ceiling);
        // machine 8: as many environments per core as the batched run steps.
        let (machine, machine_8) = (together / alone, together_8 / alone);
        let ideal = physics / TaskConfig::default().substeps() as f64;
        // scaling: the batch in rounds of `round` steps per environment (as training collects);
        // lockstep: the batch one step at a time. non-physics: share of a task step's time
        // outside mj_step; vs bench: task steps/s against the physics-only rate / 20 (different
        // states and contacts, so only indicative).
        println!(
            "{:<12} {:>13.0} {:>12.0} {:>14.0} {:>8.2}x {:>8.2}x {:>8.2}x {:>9.2}x {:>11.1}% {:>8.1}%",
            name,
            physics,
            one,
            all,
            all / one,
            lockstep / one,
            machine,
            machine_8,
            100.0 * outside,
            100.0 * (1.0 - one / ideal),
        );
    }
    let robot = load_robot(&robots[0])?;
    let (d, a) = (getup_task::observation_size(&robot), robot.dof());
    let hidden = SacConfig::default().hidden;
    for batch in [128, 256] {
        let b = Batch::random(batch, d, a, 2);
        let mut fast = bench_learner(d, a, batch);
        #[cfg(feature = "burn-reference")]
        let mut reference = bench_learner(d, a, batch);
        let gemms = floor::sac_update_gemms(d, a, &hidden, batch);
        // Median seconds of the update, the autodiff update and both floors, measured in turn in
        // slices of about 0.1 s (the host's speed wanders within seconds), so that the ratios
        // compare like with like.
        let slices = (seconds / 0.1).ceil().max(1.0) as usize;
        let slice = seconds / slices as f64;
        let mut times: [Vec<f64>; 4] = [vec![], vec![], vec![], vec![]];
        for _ in 0..slices {
            times[0].push(floor::median_seconds(slice, || {
                fast.update(&b);
            }));
            // burn's autodiff update, the kernel's test oracle, when built in (`--features
            // burn-reference`).
            #[cfg(feature = "burn-reference")]
            times[1].push(floor::median_seconds(slice, || {
                reference.update_autodiff(&b);
            }));
            times[2].push(floor::time_gemms(
                floor::Kernel::MatrixMultiply,
                &gemms,
                slice / 2.0,
            ));
            times[3].push(floor::time_gemms(floor::Kernel::Gemm, &gemms, slice / 2.0));
        }
        let autodiff = (!times[1].is_empty()).then(|| floor::median(std::mem::take(&mut times[1])));
        let [update, _, mm, gm] = times.map(|t| if t.is_empty() { 0.0 } else { floor::median(t) });
        let rate = 1.0 / update;
        let best = mm.min(gm);
        let through_burn = match autodiff {
            Some(t) => format!(
                " (through burn's autodiff: {:.2} ms, {:.2}x)",
                1000.0 * t,
                t / best
            ),
            None => String::new(),
        };
        println!(
            "SAC update ({d} obs, {a} act, {hidden:?}), batch {batch}: {rate:.1} updates/s ({:.2} ms each, median); \
             its {} products ({:.0} M multiply-adds) on one thread take {:.2} ms with matrixmultiply, \
             {:.2} ms with gemm: the update is {:.2}x that floor{through_burn}",
            1000.0 / rate,
            gemms.len(),
            floor::total_macs(&gemms) as f64 / 1e6,
            1000.0 * mm,
            1000.0 * gm,
            1.0 / (rate * best),
        );
    }
    println!(
        "policy inference, one observation: {:.1} us",
        inference_latency_us(d, a)
    );
    // Last: rayon's workers, once woken, spin for a while and would slow what is timed after.
    for batch in [128, 256] {
        let gemms = floor::sac_update_gemms(d, a, &hidden, batch);
        let (one, two) = (
            floor::time_gemms(floor::Kernel::Gemm, &gemms, seconds / 2.0),
            floor::time_gemms(floor::Kernel::GemmTwoThreads, &gemms, seconds / 2.0),
        );
        println!(
            "the update's products at batch {batch} on 2 threads (gemm's own threading): {:.2} ms, \
             on one {:.2} ms ({:.2}x)",
            1000.0 * two,
            1000.0 * one,
            two / one
        );
    }
    let bytes = getup_rl::Replay::bytes_at_capacity(1_000_000, d, a);
    println!(
        "replay buffer at 1e6 transitions: {:.0} MB",
        bytes as f64 / 1e6
    );
    Ok(())
}

/// What a user waits for, per robot, from a fresh start with `getup train`'s defaults (the
/// robot's recipe, seed 0): the wall-clock, samples and updates to the first successful test
/// rollout and to a policy that stands from 90 % of the run's fixed seeded validation falls, as
/// `getup train --robot R --until-success 0.9 --minutes <budget>` measures them, in scratch
/// folders removed afterwards; then the run's last policy's success over 60 evaluation falls
/// (the episode after: it trained while the 90 % episode was measured; `getup eval
/// --runs 60`). `repeats` trains each robot that many times (the same seed: the same episodes,
/// only the wall-clock differs) and reports the median minutes, with the machine's load.
pub fn end_to_end(robots: &[String], budget_minutes: f64, repeats: usize) -> Result<()> {
    for robot in robots {
        let mut minutes = Vec::new();
        for repeat in 1..=repeats {
            let load = load_average();
            let run = end_to_end_once(robot, budget_minutes)?;
            println!(
                "end to end ({robot}, {}, seed 0, {budget_minutes} min budget, run {repeat} of \
                 {repeats}, load {load} -> {}): first stand: {}; 90 % of {} fixed falls: {}; \
                 the last policy: {}",
                run.init,
                load_average(),
                run.first.as_ref().map_or("none".into(), Reached::describe),
                run.falls,
                run.ninety
                    .as_ref()
                    .map_or("not reached".into(), Reached::describe),
                run.eval60.map_or("-".into(), |(episode, ok, feet)| format!(
                    "episode {episode}, {ok}/60 random falls ({feet}/60 on all feet)"
                )),
            );
            minutes.push((run.first.map(|r| r.minutes), run.ninety.map(|r| r.minutes)));
        }
        if repeats > 1 {
            let median = |v: Vec<Option<f64>>| -> String {
                let mut got: Vec<f64> = v.iter().flatten().copied().collect();
                if got.len() < v.len() {
                    return "not reached in every run".into();
                }
                got.sort_by(f64::total_cmp);
                let n = got.len();
                let m = if n % 2 == 1 {
                    got[n / 2]
                } else {
                    (got[n / 2 - 1] + got[n / 2]) / 2.0
                };
                format!("{m:.1} min")
            };
            println!(
                "end to end ({robot}), median of {repeats}: first stand {}, 90 % {}",
                median(minutes.iter().map(|m| m.0).collect()),
                median(minutes.iter().map(|m| m.1).collect()),
            );
        }
    }
    Ok(())
}

/// A point of the curve: when something was first reached.
struct Reached {
    episode: usize,
    minutes: f64,
    samples: u64,
    updates: u64,
}

impl Reached {
    fn of(r: &getup_task::curve::CurveRow) -> Reached {
        Reached {
            episode: r.episode,
            minutes: r.wall_seconds / 60.0,
            samples: r.transitions,
            updates: r.updates,
        }
    }

    fn describe(&self) -> String {
        format!(
            "episode {}, {:.1} min, {} samples, {} updates",
            self.episode, self.minutes, self.samples, self.updates
        )
    }
}

struct EndToEnd {
    init: String,
    falls: usize,
    first: Option<Reached>,
    ninety: Option<Reached>,
    /// The last policy's episode, successes and stance passes over 60 evaluation falls.
    eval60: Option<(usize, usize, usize)>,
}

fn end_to_end_once(robot: &str, budget_minutes: f64) -> Result<EndToEnd> {
    let cfg = crate::default_train_config(robot, None, 0, false)?;
    let (init, falls, confirm_falls) = (
        cfg.init.to_string(),
        cfg.validation_falls + cfg.validation_confirm_falls,
        cfg.validation_confirm_falls,
    );
    let out = std::env::temp_dir().join(format!("getup-bench-e2e-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let trained = crate::train::train(
        cfg,
        &out,
        getup_rl::Budget::Minutes(budget_minutes),
        false,
        None,
        crate::train::StopWhen {
            stands: false,
            success: Some(0.9),
        },
        false,
    );
    let result = trained.and_then(|()| {
        let rows =
            getup_task::curve::read_curve(&out.join("curve.csv")).map_err(anyhow::Error::msg)?;
        let ninety = rows
            .iter()
            .find(|r| {
                getup_task::curve::fixed_falls_share(r, confirm_falls).is_some_and(|s| s >= 0.9)
            })
            .map(Reached::of);
        // Training stops one episode after the one that reached 90 % (its measure ran beside
        // the next episode's training): the last policy is that next episode's.
        let last = rows.last().map_or(0, |r| r.episode);
        let eval60 = match &ninety {
            Some(_) => {
                let setup = crate::eval::EvalSetup {
                    init: getup_task::InitMode::Rsi,
                    conditions: Default::default(),
                    randomize: None,
                };
                let s = crate::eval::evaluate_policies(&[out.join("policy")], 60, &setup)?;
                Some((last, s.successes, s.on_all_feet))
            }
            None => None,
        };
        Ok(EndToEnd {
            init,
            falls,
            first: rows.iter().find(|r| r.test_success).map(Reached::of),
            ninety,
            eval60,
        })
    });
    std::fs::remove_dir_all(&out).ok();
    result
}

/// The machine's 1-minute load average (what else ran beside a timing).
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}
