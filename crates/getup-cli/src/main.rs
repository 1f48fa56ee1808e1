//! `getup`: learn, watch and measure fall recovery for legged robots.

use anyhow::{Context, Result};
use args::{Cli, Command};
use clap::Parser;
use getup_task::TaskConfig;

// See the workspace Cargo.toml: mimalloc, measured faster than glibc malloc here.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod analysis_charts;
mod analyze;
mod args;
mod bench;
mod eval;
mod experiment;
mod export;
mod import;
mod numbers;
mod plot;
#[cfg(feature = "render")]
mod render;
mod robot_commands;
mod robustness;
mod rollout;
mod run_config;
mod run_folder;
mod run_plots;
mod settings;
mod signals;
mod slurm;
mod soak;
mod throughput;
mod train;
mod train_report;
#[cfg(feature = "render")]
mod video;
#[cfg(feature = "viewer")]
mod view;

use robot_commands::{check, robots};
pub(crate) use robot_commands::{load_robot, print_checks};
use rollout::rollout;
pub(crate) use settings::{config_over, default_train_config};
use settings::{read_randomize, read_task_config, train_config};

fn main() -> std::process::ExitCode {
    // A closed pipe (`getup robots | head -1`) ends the process quietly, as for any Unix tool.
    // SAFETY: restoring a default signal disposition before any thread exists.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    // User errors print as one message whatever RUST_BACKTRACE says; GETUP_BACKTRACE=1 adds the
    // backtrace of where the error arose.
    let debug = std::env::var_os("GETUP_BACKTRACE").is_some_and(|v| v != "0");
    // SAFETY: single-threaded here; anyhow reads the variable when an error is made.
    unsafe { std::env::set_var("RUST_LIB_BACKTRACE", if debug { "1" } else { "0" }) };
    getup_sim::quiet_mujoco_log();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            if let Some(stopped) = e.downcast_ref::<signals::Stopped>() {
                eprintln!("{stopped}");
                return std::process::ExitCode::from((128 + stopped.signal) as u8);
            }
            if debug {
                eprintln!("error: {e:?}");
            } else {
                eprintln!("error: {e:#}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Robots => robots(),
        Command::Rollout {
            start,
            episodes,
            hold,
            noise,
            task,
            trace,
        } => {
            let task = match task {
                None => TaskConfig::default(),
                Some(path) => read_task_config(&path)?,
            };
            rollout(
                &start,
                &task,
                episodes,
                hold.as_deref(),
                noise,
                trace.as_deref(),
            )
        }
        #[cfg(feature = "render")]
        Command::Render(args) => {
            let n = render::render(&args)?;
            println!(
                "wrote {} ({n} frames){}",
                args.out.display(),
                args.strip
                    .as_ref()
                    .map_or(String::new(), |s| format!(" and {}", s.display()))
            );
            Ok(())
        }
        #[cfg(feature = "render")]
        Command::Check { robot, postures } => check(&robot, postures.as_deref()),
        Command::Import {
            urdf,
            out,
            name,
            stand,
        } => import::import(&urdf, &out, name, &stand),
        Command::Postures {
            robot,
            out,
            width,
            height,
        } => {
            let n = render::postures(&robot, &out, width, height)?;
            println!("wrote {} ({n} postures)", out.display());
            Ok(())
        }
        Command::Plot {
            curves,
            labels,
            x,
            y,
            smooth,
            out,
            title,
        } => run_plots::plot_runs(&curves, &labels, &x, &y, smooth, &out, &title),
        Command::Bench {
            robots,
            seconds,
            end_to_end,
            repeats,
        } => {
            bench::bench(&robots, seconds)?;
            end_to_end.map_or(Ok(()), |m| bench::end_to_end(&robots, m, repeats as usize))
        }
        #[cfg(feature = "viewer")]
        Command::View {
            policy,
            init,
            push,
            seconds,
        } => view::view(&policy, &init, push, seconds),
        Command::Analyze {
            policy,
            runs,
            init,
            out,
        } => {
            let out = out.unwrap_or_else(|| analyze::default_out(&policy));
            analyze::analyze(&policy, &init, runs.max(1), &out)
        }
        Command::Robustness {
            policy,
            sweep,
            values,
            runs,
            init,
            out,
        } => {
            let values = if values.is_empty() {
                sweep.default_values()
            } else {
                values
            };
            let points = robustness::sweep(&policy, runs, &init, sweep, &values, &out)?;
            for p in &points {
                println!(
                    "{} {sweep:?} {:>5}: success {:5.1} %{}",
                    p.robot,
                    p.value,
                    100.0 * p.success_rate,
                    p.fall_rate.map_or(String::new(), |f| format!(
                        ", fell after the push {:5.1} %",
                        100.0 * f
                    ))
                );
            }
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Eval {
            policy,
            runs,
            init,
            friction,
            ruggedness,
            push,
            json,
            randomize,
        } => {
            let setup = eval::EvalSetup {
                init,
                conditions: eval::Conditions {
                    friction,
                    ruggedness,
                    push_impulse_per_kg: push,
                },
                randomize: randomize.as_deref().map(read_randomize).transpose()?,
            };
            let summary = eval::evaluate_policies(&policy, runs, &setup)?;
            for r in &summary.results {
                println!(
                    "{:<40} start {:>10} {:<12} {} first success {}",
                    r.policy,
                    r.start_seed,
                    r.start,
                    match (r.success, r.on_all_feet, r.unstable) {
                        (_, _, true) => "UNSTABLE",
                        (true, true, _) => "STANDS ",
                        (true, false, _) => "stands*",
                        _ => "fails  ",
                    },
                    r.first_success_s
                        .map_or("-".into(), |t| format!("{t:.2} s"))
                );
            }
            println!(
                "{}: success rate {}/{} = {:.1} % ({} starts); mean time to first success {}",
                summary.robot,
                summary.successes,
                summary.runs,
                100.0 * summary.success_rate,
                summary.init,
                summary
                    .mean_first_success_s
                    .map_or("-".into(), |t| format!("{t:.2} s"))
            );
            println!(
                "{}: on all feet {}/{} = {:.1} % (stance test: every foot down, joints within \
                 {:.2} rad of standing, base still, over the last {} s)",
                summary.robot,
                summary.on_all_feet,
                summary.runs,
                100.0 * summary.on_all_feet as f64 / summary.runs.max(1) as f64,
                getup_task::stance::STANCE_JOINT_TOLERANCE,
                getup_task::stance::STANCE_SECONDS,
            );
            println!(
                "{}: within its motors' velocity limits {}/{} (no joint past its limit at any PD \
                 step); on all feet and within them {}/{}",
                summary.robot,
                summary.within_limits,
                summary.runs,
                summary.on_all_feet_within_limits,
                summary.runs,
            );
            let m = &summary.stance_misses;
            if m.runs > 0 {
                println!(
                    "{}: of the {} stands off the stance test, at the end {} had a foot up, {} a \
                     joint beyond {:.2} rad, {} the base moving, {} were in the stance but had \
                     left it within the last {} s{}",
                    summary.robot,
                    m.runs,
                    m.foot_up,
                    m.joint_off,
                    getup_task::stance::STANCE_JOINT_TOLERANCE,
                    m.moving,
                    m.broke_earlier,
                    getup_task::stance::STANCE_SECONDS,
                    m.worst_joint
                        .as_ref()
                        .map_or(String::new(), |(j, n, d)| format!(
                            "; furthest from standing: {j} in {n} ({d:.2} rad on average)"
                        ))
                );
                println!(
                    "{}: in those {} stands, on average {:.1} joints beyond {:.2} rad{}; rms \
                     offset from standing of the joints {:.2} rad, of their PD targets {:.2} rad",
                    summary.robot,
                    m.runs,
                    m.joints_beyond,
                    getup_task::stance::STANCE_JOINT_TOLERANCE,
                    if m.most_often_beyond.is_empty() {
                        String::new()
                    } else {
                        let joints: Vec<String> = m
                            .most_often_beyond
                            .iter()
                            .map(|(j, n)| format!("{j} {n}"))
                            .collect();
                        format!(" (most often: {})", joints.join(", "))
                    },
                    m.joint_rms,
                    m.target_rms
                );
            }
            if summary.unstable > 0 {
                let seeds: Vec<String> = summary
                    .results
                    .iter()
                    .filter(|r| r.unstable)
                    .map(|r| format!("{} start {}", r.policy, r.start_seed))
                    .collect();
                println!(
                    "{}: {} of {} runs went unstable in simulation (ended there, counted as \
                     failures): {}",
                    summary.robot,
                    summary.unstable,
                    summary.runs,
                    seeds.join(", ")
                );
            }
            let starts = eval::by_start(&summary.results);
            if starts.len() > 1 {
                let cells: Vec<String> = starts
                    .iter()
                    .map(|(start, stood, runs)| format!("{start} {stood}/{runs}"))
                    .collect();
                println!("by start: {}", cells.join(", "));
            }
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            Ok(())
        }
        Command::Experiment(args) => experiment::experiment(&args),
        Command::Export { policy, out } => {
            export::export(&policy, &out)?;
            println!(
                "wrote {} and {}",
                out.join(export::ONNX_FILE).display(),
                out.join(export::YAML_FILE).display()
            );
            Ok(())
        }
        Command::Soak(args) => {
            let started = std::time::Instant::now();
            let r = soak::soak(&args)?;
            println!(
                "soak: {} episodes in {:.1} min, {} unstable episodes detected and ended, {} \
                 panics, {} non-finite values escaped",
                r.episodes,
                started.elapsed().as_secs_f64() / 60.0,
                r.unstable,
                r.panics,
                r.nans_escaped
            );
            if r.panics > 0 || r.nans_escaped > 0 {
                anyhow::bail!("the soak found faults");
            }
            Ok(())
        }
        Command::Train(args) => {
            let cfg = train_config(&args)?;
            let budget = match (args.episodes, args.minutes) {
                (Some(n), _) => getup_rl::Budget::Episodes(n),
                (None, Some(m)) => getup_rl::Budget::Minutes(m),
                (None, None) => getup_rl::Budget::Minutes(30.0),
            };
            let changes = args.config.as_deref().filter(|_| args.resume);
            let given = args.start.given();
            if args.resume && args.out.join("config.toml").is_file() && !given.is_empty() {
                eprintln!(
                    "warning: {} not used: a resumed run keeps the robot, init and seed of its \
                     config.toml (a new init goes in --config)",
                    given.join(", ")
                );
            }
            train::train(
                cfg,
                &args.out,
                budget,
                args.resume,
                changes,
                train::StopWhen {
                    stands: args.until_stands,
                    success: args.until_success,
                },
                args.restart,
            )
        }
    }
}
