//! One DCIL run on the maze: `cargo run --release --example maze_run -- DEMO SEED MAX_STEPS`.
#![allow(clippy::unwrap_used, missing_docs)]
use dcil_train::dcil::{self, DcilConfig};
use dcil_train::env::{DubinsMaze, GoalEnv};
use dcil_train::skills::{self, SkillCut};

fn main() {
    let a: Vec<u64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (demo_seed, seed, max) = (
        a.first().copied().unwrap_or(1),
        a.get(1).copied().unwrap_or(1),
        a.get(2).copied().unwrap_or(100_000),
    );
    let demo = dcil_train::demo::rrt_maze_demo(demo_seed, &Default::default()).unwrap();
    let mut env = DubinsMaze::new();
    let sk = skills::extract(&demo, env.goal_space(), &SkillCut::default()).unwrap();
    let table = skills::table::<3, 2, 32>(&demo, &sk).unwrap();
    println!(
        "demo {demo_seed}: {} states, {} skills, budgets {:?}",
        demo.states.len(),
        sk.len(),
        sk.iter().map(|s| s.budget).collect::<Vec<_>>()
    );
    let mut cfg = DcilConfig {
        seed,
        max_steps: max,
        eval_every: 500,
        ..DcilConfig::default()
    };
    let var = |k: &str| std::env::var(k).ok();
    if let Some(a) = var("ALPHA") {
        cfg.sac.entropy = dcil_train::sac::EntropyCoef::Fixed(a.parse().unwrap());
    }
    if let Some(a) = var("AUTO_INIT") {
        cfg.sac.entropy = dcil_train::sac::EntropyCoef::Auto {
            init: a.parse().unwrap(),
            target: None,
        };
    }
    if let Some(a) = var("ENT_TARGET") {
        cfg.sac.entropy_in_target = a == "1";
    }
    if let Some(a) = var("BONUS") {
        cfg.bonus = match a.as_str() {
            "off" => dcil::Bonus::Off,
            "bounded" => dcil::Bonus::Bounded,
            _ => dcil::Bonus::Paper,
        };
    }
    if let Some(a) = var("UNIFORM") {
        if a == "1" {
            cfg.selection = dcil::Selection::Uniform;
        }
    }
    if let Some(a) = var("HER") {
        cfg.her.relabel_fraction = a.parse().unwrap();
    }
    if let Some(a) = var("LR") {
        let lr: f32 = a.parse().unwrap();
        cfg.sac.actor_lr = lr;
        cfg.sac.critic_lr = lr;
    }
    if let Some(a) = var("GAMMA") {
        cfg.sac.gamma = a.parse().unwrap();
    }
    println!("{cfg:?}");
    let run = dcil::train(&mut env, &sk, &table, &cfg, |p| {
        if p.env_steps % 2500 == 0 || p.chain_success {
            println!(
                "{:>6} steps {:>5.1} s: chain {:>2}/{} zone {:>2} train-success {:.2}",
                p.env_steps,
                p.wall_seconds,
                p.skills_reached,
                sk.len(),
                p.max_zone,
                p.train_success_rate
            );
        }
    });
    // Per-skill deterministic success from the demonstrated start.
    let mut sac = run.sac.clone();
    let mut ok = Vec::new();
    for (i, k) in sk.iter().enumerate() {
        env.reset_to(&k.start);
        let mut reached = false;
        for _ in 0..k.budget {
            let s = *env.state();
            let mut x = [s[0], s[1], s[2], k.goal[0], k.goal[1]];
            let raw = x;
            run.norm.normalize(&raw, &mut x);
            let mut a = [0.0];
            sac.act_deterministic(&x, &mut a);
            env.step(&a);
            let g = env.achieved();
            if ((g[0] - k.goal[0]).powi(2) + (g[1] - k.goal[1]).powi(2)).sqrt() <= 0.1 {
                reached = true;
                break;
            }
        }
        ok.push(if reached {
            i.to_string()
        } else {
            format!("[{i}]")
        });
    }
    println!("skills reached alone: {}", ok.join(" "));
    println!("final chain events: {:?}", run.final_run.events);
    println!(
        "first chain: {:?}, {} steps in {:.1} s ({:.0} steps/s)",
        run.first_chain,
        run.env_steps,
        run.wall_seconds,
        run.env_steps as f64 / run.wall_seconds
    );
}
