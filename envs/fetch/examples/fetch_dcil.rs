//! DCIL on the expert's Fetch demonstrations (the paper's Figure 7), one run per demonstration,
//! each with its own directory of records: resumable from its last checkpoint, skipped once its
//! summary exists.
//!
//! `source target/mujoco/env.sh && cargo run --release -p dcil-fetch --features train --example
//! fetch_dcil -- --demos 1..5 --seed 1 --out results/fetch [--max-steps N] [--checkpoint-every N]`
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::io::Write;
use std::path::{Path, PathBuf};

use dcil_core::ChainEvent;
use dcil_fetch::env::{FetchDemo, FetchEnv, box_placed, expert_demo, train_config};
use dcil_fetch::layout;
use dcil_fetch::policy::SKILLS;
use dcil_fetch::sim::{FetchSim, assets_dir};
use dcil_train::dcil::{Flow, Stop, Trainer};
use dcil_train::env::GoalEnv;
use dcil_train::{export, skills};

fn write_atomic(path: &Path, bytes: &[u8]) {
    let tmp = path.with_extension("partial");
    let mut f = std::fs::File::create(&tmp).unwrap();
    f.write_all(bytes).unwrap();
    f.sync_all().unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

fn range(s: &str) -> Vec<u64> {
    match s.split_once("..") {
        Some((a, b)) => (a.parse().unwrap()..=b.parse().unwrap()).collect(),
        None => s.split(',').map(|v| v.parse().unwrap()).collect(),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut demos, mut seed, mut out) = (vec![1], 1u64, PathBuf::from("results/fetch"));
    let mut c = train_config();
    let mut every = 20_000u64;
    while let Some(a) = args.next() {
        let v = args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--demos" => demos = range(&v),
            "--seed" => seed = v.parse().unwrap(),
            "--out" => out = PathBuf::from(v),
            "--max-steps" => c.dcil.max_steps = v.parse().unwrap(),
            "--eval-every" => c.dcil.eval_every = v.parse().unwrap(),
            "--learning-starts" => c.sac.learning_starts = v.parse().unwrap(),
            "--checkpoint-every" => every = v.parse().unwrap(),
            "--batch-size" => c.sac.batch_size = v.parse().unwrap(),
            "--critic-hidden" => {
                c.sac.critic_hidden = v.split(',').map(|w| w.parse().unwrap()).collect()
            }
            "--gradient-steps" => c.sac.gradient_steps = v.parse().unwrap(),
            other => panic!("unknown flag {other}"),
        }
    }
    c.seed = seed;
    let assets = assets_dir().unwrap();
    for d in demos {
        let dir = out.join(format!("demo-{d}-seed-{seed}"));
        std::fs::create_dir_all(&dir).unwrap();
        let summary_path = dir.join("summary.json");
        if summary_path.exists() {
            println!("{}", std::fs::read_to_string(&summary_path).unwrap().trim());
            continue;
        }
        let mut sim = FetchSim::load(&assets).unwrap();
        let demo_path = dir.join("demo.json");
        let demo = if demo_path.exists() {
            FetchDemo::load(&demo_path, &mut sim).unwrap_or_else(|e| panic!("{e}"))
        } else {
            let demo = expert_demo(d).unwrap();
            write_atomic(&demo_path, demo.to_json().as_bytes());
            demo
        };
        let mut cc = c.clone();
        cc.env.demo_seed = d;
        let c = cc;
        let cut = skills::extract(&demo.demo(), &layout::goal_space(), &c.skills).unwrap();
        let table = cut.table::<SKILLS>().unwrap();
        let n = table.len();
        eprintln!(
            "demo {d}: {} states, {n} skills, budgets {:?}",
            demo.states.len(),
            table.skills().iter().map(|s| s.budget).collect::<Vec<_>>()
        );
        let mut env = FetchEnv::new(FetchSim::load(&assets).unwrap(), &demo).unwrap();
        let ckpt = dir.join("checkpoint.bin");
        let mut trainer = if ckpt.exists() {
            Trainer::resume(&std::fs::read(&ckpt).unwrap(), &c, n).unwrap()
        } else {
            Trainer::new(&mut env, &table, &c)
        };
        // The metrics of the evaluations the checkpoint holds (a killed run's later lines go).
        let mut metrics = String::from(
            "env_steps,wall_seconds,skills_reached,chain_success,train_success_rate,critic_loss\n",
        );
        let line = |p: &dcil_train::dcil::EvalPoint| {
            format!(
                "{},{:.3},{},{},{:.4},{:.5}\n",
                p.env_steps,
                p.wall_seconds,
                p.skills_reached,
                p.chain_success,
                p.train_success_rate,
                p.last_update.critic_loss
            )
        };
        for p in trainer.evals() {
            metrics.push_str(&line(p));
        }
        write_atomic(&dir.join("metrics.csv"), metrics.as_bytes());
        let mut next = trainer.env_steps() + every;
        loop {
            let stop = trainer.run(&mut env, &table, &c, |p| {
                metrics.push_str(&line(p));
                eprintln!("demo {d} step {:>7} {:>6.0}s skills {}/{n} chain {} train-success {:.2} critic {:.4}",
                    p.env_steps, p.wall_seconds, p.skills_reached, p.chain_success, p.train_success_rate, p.last_update.critic_loss);
                write_atomic(&dir.join("metrics.csv"), metrics.as_bytes());
                if p.env_steps >= next { Flow::Pause } else { Flow::Continue }
            });
            if stop == Stop::Finished {
                break;
            }
            write_atomic(&ckpt, &trainer.checkpoint(&c));
            next = trainer.env_steps() + every;
        }
        let run = trainer.finish(&mut env, &table, &c);
        let blob = export::policy_blob(
            &run.sac,
            &run.norm,
            &table,
            env.goal_space(),
            env.action_bounds(),
            c.dcil.goal_encoding,
            c.seed,
            c.hash(),
        )
        .unwrap();
        write_atomic(&dir.join("policy.dcil"), &blob);
        let first_wall = run
            .first_chain
            .and_then(|s| run.evals.iter().find(|e| e.env_steps == s))
            .map(|e| e.wall_seconds);
        let timed_out = run
            .final_run
            .events
            .iter()
            .any(|e| matches!(e, ChainEvent::SkillTimedOut { .. }));
        let placed = run.final_run.states.last().is_some_and(box_placed);
        let summary = serde_json::json!({
            "demo": d, "seed": seed, "skills_total": n,
            "skills_reached": run.final_run.skills_reached,
            "chain_success": run.final_run.chain_success,
            "chain_strict": run.final_run.chain_success && !timed_out,
            "box_placed": placed,
            "env_steps": run.env_steps,
            "env_steps_to_first_chain": run.first_chain,
            "wall_seconds_to_first_chain": first_wall,
            "wall_seconds": run.wall_seconds,
            "env_steps_per_second": run.env_steps as f64 / run.wall_seconds.max(1e-9),
            "divergences": run.divergences, "diverged": run.diverged,
            "reset_misses": env.misses(),
            "blob_bytes": blob.len(),
        });
        write_atomic(&summary_path, summary.to_string().as_bytes());
        println!("{summary}");
    }
}
