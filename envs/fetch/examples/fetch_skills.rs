//! Each skill of a Fetch run alone, from its own start, with the run's deterministic policy:
//! which skills the policy has learnt (a diagnostic of a running or stopped `fetch_dcil` run).
//!
//! `fetch_skills RUN_DIR`: a `dcil train --env fetch` run directory, finished or in progress
//! (`.NAME.partial-PID`, with config.toml and checkpoint.dcilck; the demonstration is its
//! demo.json, or the expert's again), or a `fetch_dcil` one (checkpoint.bin, demo.json, the
//! current `train_config()`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use dcil_fetch::env::{FetchDemo, FetchEnv, train_config};
use dcil_fetch::layout;
use dcil_fetch::policy::SKILLS;
use dcil_fetch::sim::{FetchSim, assets_dir};
use dcil_train::codec::InputCodec;
use dcil_train::dcil::Trainer;
use dcil_train::env::GoalEnv;
use dcil_train::skills;

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).expect("RUN_DIR"));
    let assets = assets_dir().unwrap();
    let c = match std::fs::read_to_string(dir.join("config.toml")) {
        Ok(text) => dcil_train::config::TrainConfig::from_toml(&text).unwrap(),
        Err(_) => {
            // `fetch_dcil`'s settings, with the seeds from the directory's name.
            let mut c = train_config();
            let name = dir.file_name().unwrap().to_string_lossy().to_string();
            let mut parts = name.split('-');
            c.env.demo_seed = parts.nth(1).unwrap().parse().unwrap();
            c.seed = parts.nth(1).unwrap().parse().unwrap();
            c
        }
    };
    let path = dir.join("demo.json");
    let demo = if path.exists() {
        FetchDemo::load(&path, &mut FetchSim::load(&assets).unwrap())
            .unwrap_or_else(|e| panic!("{e}"))
    } else {
        dcil_fetch::env::expert_demo(c.env.demo_seed).unwrap()
    };
    let cut = skills::extract(&demo.demo(), &layout::goal_space(), &c.skills).unwrap();
    let table = cut.table::<SKILLS>().unwrap();
    let bytes = std::fs::read(dir.join("checkpoint.dcilck"))
        .or_else(|_| std::fs::read(dir.join("checkpoint.bin")))
        .unwrap();
    let mut env = FetchEnv::new(FetchSim::load(&assets).unwrap(), &demo).unwrap();
    let t = Trainer::<{ layout::STATE }, { layout::GOAL }, { layout::ACTION }>::resume(
        &bytes,
        &c,
        table.len(),
    )
    .unwrap();
    eprintln!("checkpoint at {} env steps", t.env_steps());
    let mut run = t.finish(&mut env, &table);
    let codec = InputCodec {
        space: *env.goal_space(),
        encoding: c.dcil.goal_encoding,
    };
    let alone =
        dcil_train::chain_eval::each_skill_alone(&mut env, &table, &codec, &mut run.sac, &run.norm);
    let chain = dcil_train::chain_eval::evaluate(
        &mut env,
        &table,
        &codec,
        dcil_core::TimeoutRule::Stop,
        &mut run.sac,
        &run.norm,
    );
    let space = layout::goal_space();
    println!(
        "chain: {} skills reached; events {:?}",
        chain.skills_reached, chain.events
    );
    if let Some(k) = table.skills().get(chain.skills_reached) {
        // The failing skill: its goal against the gripper, flag and box over its ticks.
        let from = chain.states.len().saturating_sub(k.budget as usize + 1);
        // Where the chain entered the skill against the demonstrated start: what the goal
        // leaves free (the gripper's orientation, the fingers' gap).
        let pose = |s: &[f32; layout::STATE]| {
            let b = |i: usize| &s[layout::body_pos(i)..layout::body_pos(i) + layout::POSE];
            let (r, l) = (b(8), b(9));
            let gap =
                ((r[0] - l[0]).powi(2) + (r[1] - l[1]).powi(2) + (r[2] - l[2]).powi(2)).sqrt();
            format!(
                "gripper quaternion {:.3?}, finger gap {gap:.4} m",
                &b(7)[3..7]
            )
        };
        if let Some(entry) = chain.states.get(from) {
            println!("  entered: {}", pose(entry));
            println!("  demo:    {}", pose(&k.start));
        }
        for (t, s) in chain.states.iter().enumerate().skip(from) {
            let g = space.project(s);
            let o = &s[layout::OBJECT_POS..layout::OBJECT_POS + 3];
            println!(
                "  tick {t:3}: gripper [{:.3} {:.3} {:.3} | {}] {:.3} m from goal {}, box [{:.3} {:.3} {:.3}] contacts {:?}",
                g[0],
                g[1],
                g[2],
                g[3],
                space.distance(&g, &k.goal).min(9.0),
                chain.skills_reached,
                o[0],
                o[1],
                o[2],
                &s[layout::CONTACTS..layout::CONTACTS + 4]
            );
        }
    }
    for (i, (sk, a)) in table.skills().iter().zip(alone).enumerate() {
        println!(
            "skill {i:2}: budget {:3} reached {} after {} ticks, end {:.3} m from the goal, flags {}",
            sk.budget,
            a.reached,
            a.ticks,
            a.distance,
            if a.flags_match { "right" } else { "wrong" }
        );
    }
}
