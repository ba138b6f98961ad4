//! Trains one DCIL run on the maze and prints where the chain breaks: every skill (start,
//! goal, budget), the chained run's events and arrival states, and each skill's deterministic
//! success from its demonstrated start.
//! It also prints the target critics' value of every skill start at the demonstrated heading
//! and at ±0.25, ±0.5, ±0.75, ±1 rad from it: what the chaining bonus tells the previous skill
//! about the heading to arrive with. `HER=0.2` sets the relabelled fraction, `SNAP=0` turns off
//! [`HerConfig::snap_to_real_goal`](dcil_train::replay::HerConfig), `CLEARANCE=0.1` the RRT's
//! clearance from the walls (the held-out demonstrations'), `PRACTICE=P` sets
//! [`DcilConfig::practice_resets`](dcil_train::dcil::DcilConfig::practice_resets) (0: off).
//! `cargo run --release -p dcil-maze --features train --example chain_diag -- DEMO SEED STEPS [EPS_DIST]`
#![allow(clippy::unwrap_used, missing_docs)]
use dcil_core::ChainEvent;
use dcil_maze::env::DubinsMaze;
use dcil_train::codec::InputCodec;
use dcil_train::config::TrainConfig;
use dcil_train::dcil;
use dcil_train::env::GoalEnv;
use dcil_train::skills;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (d, seed, steps) = (a[0] as u64, a[1] as u64, a[2] as u64);

    let rrt = dcil_maze::rrt::RrtConfig {
        clearance: std::env::var("CLEARANCE").map_or(0.2, |v| v.parse().unwrap()),
        ..Default::default()
    };
    let demo = dcil_maze::rrt::demo(d, &rrt).unwrap();
    let mut env = DubinsMaze::new();
    let mut cfg = TrainConfig {
        seed,
        ..TrainConfig::default()
    };
    cfg.dcil.max_steps = steps;
    cfg.skills.eps_dist = a.get(3).map_or(cfg.skills.eps_dist, |&e| e as f32);
    cfg.her.relabel_fraction = std::env::var("HER").map_or(0.5, |v| v.parse().unwrap());
    cfg.her.snap_to_real_goal = std::env::var("SNAP").map_or(true, |v| v != "0");
    let cut = skills::extract_turning(
        &demo,
        env.goal_space(),
        &cfg.skills,
        Some(dcil_maze::policy::HEADING),
    )
    .unwrap();
    let skills = cut
        .skills::<{ dcil_maze::policy::SKILLS }>(&demo.states)
        .unwrap();
    let table = &skills.table;
    if let Ok(v) = std::env::var("PRACTICE") {
        cfg.dcil.practice_resets = v.parse().unwrap();
    }
    let sk = cut.skills;
    let mut last = 0;
    let mut trainer = dcil::Trainer::new(&mut env, &skills, &cfg);
    trainer.run(&mut env, table, |p| {
        if p.env_steps >= last + 5000 {
            last = p.env_steps;
            println!(
                "{:>6} steps: {} skills, zone {}, train success {:.2}",
                p.env_steps, p.skills_reached, p.max_zone, p.train_success_rate
            );
        }
        dcil::Flow::Continue
    });
    let mut run = trainer.finish(&mut env, table);
    println!("policy from step {}", run.policy_from_step);
    for (i, s) in sk.iter().enumerate() {
        println!(
            "skill {i:>2}: start ({:.2},{:.2},{:+.2}) zone {:>2} goal ({:.2},{:.2}) T {}",
            s.start[0],
            s.start[1],
            s.start[2],
            env.zone(&s.start).unwrap_or(0),
            s.goal[0],
            s.goal[1],
            s.budget
        );
    }
    let mut tick = 0usize;
    for e in &run.final_run.events {
        match e {
            ChainEvent::SkillReached { skill, .. } | ChainEvent::SkillTimedOut { skill } => {
                let t = if let ChainEvent::SkillReached { ticks, .. } = e {
                    *ticks as usize
                } else {
                    sk[*skill].budget as usize
                };
                tick += t;
                let s = run.final_run.states[tick.min(run.final_run.states.len() - 1)];
                println!("{e:?} -> ({:.2},{:.2},{:+.2})", s[0], s[1], s[2]);
            }
            _ => println!("{e:?}"),
        }
    }
    let codec = InputCodec {
        space: *env.goal_space(),
        encoding: cfg.dcil.goal_encoding,
    };
    let bounds = *env.action_bounds();
    let mut x = vec![0.0; 5];
    let mut o = vec![0.0; 5];
    let mut line = String::new();
    for s in &sk {
        env.reset_to(&s.start);
        let mut ok = false;
        for _ in 0..s.budget {
            codec.write(env.state(), &s.goal, &mut x);
            run.norm.normalize(&x, &mut o);
            let mut a = [0.0f32; 1];
            run.sac.act_deterministic(&o, &mut a);
            env.step(&bounds.scale(&a));
            if env.goal_space().reached(&env.achieved(), &s.goal, s.eps) {
                ok = true;
                break;
            }
        }
        line.push(if ok { '+' } else { '.' });
    }
    println!("from demo starts: {line}");
    // The value of each skill's start, at the demonstrated heading and others: what the
    // chaining bonus tells the previous skill about the heading it should arrive with.
    for (i, s) in sk.iter().enumerate() {
        let mut row = format!("V skill {i:>2} (demo θ {:+.2}):", s.start[2]);
        for k in -4..=4 {
            let th = s.start[2] + 0.25 * k as f32;
            codec.write(&[s.start[0], s.start[1], th], &s.goal, &mut x);
            run.norm.normalize(&x, &mut o);
            let mut v = [0.0f32];
            run.sac.target_value(&o, 1, &mut v);
            row.push_str(&format!(" {:6.2}", v[0]));
        }
        println!("{row}");
    }
}
