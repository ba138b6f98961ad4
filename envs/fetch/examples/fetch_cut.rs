//! The skills the default cut makes of expert demonstrations: each skill's demonstration
//! range, budget, goal (gripper xyz, grasp flag) and the box's position at its goal.
//!
//! `fetch_cut [SEED…]` (default 1–5).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use dcil_fetch::env::{expert_demo, train_config};
use dcil_fetch::layout;
use dcil_train::skills;

fn main() {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let seeds = if seeds.is_empty() {
        vec![1, 2, 3, 4, 5]
    } else {
        seeds
    };
    let c = train_config();
    for seed in seeds {
        let demo = expert_demo(seed).unwrap();
        let d = demo.demo();
        let cut = skills::extract(&d, &layout::goal_space(), &c.skills).unwrap();
        println!(
            "demonstration {seed}: {} states, {} skills",
            d.states.len(),
            cut.skills.len()
        );
        // The grasp flag's runs: (value, first state, length).
        let mut runs: Vec<(f32, usize, usize)> = Vec::new();
        for (i, s) in d.states.iter().enumerate() {
            let f = s[layout::GRASPED];
            match runs.last_mut() {
                Some(r) if r.0 == f => r.2 += 1,
                _ => runs.push((f, i, 1)),
            }
        }
        println!("  grasp flag runs (value, first, length): {runs:?}");
        for (i, (sk, r)) in cut.skills.iter().zip(&cut.ranges).enumerate() {
            let s = &d.states[r.1];
            let o = &s[layout::OBJECT_POS..layout::OBJECT_POS + 3];
            println!(
                "  skill {i:2}: states {:3}..{:3} budget {:3} goal [{:.3} {:.3} {:.3} | {}] box [{:.3} {:.3} {:.3}]",
                r.0,
                r.1,
                sk.budget,
                sk.goal[0],
                sk.goal[1],
                sk.goal[2],
                sk.goal[3],
                o[0],
                o[1],
                o[2]
            );
        }
    }
}
