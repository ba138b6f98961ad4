//! SAC + HER learns a goal-reaching task: a point mass sent to random goals.
#![allow(clippy::unwrap_used)]

use dcil_train::env::PointMass;
use dcil_train::her_train::{self, HerTrainConfig};
use dcil_train::sac::{EntropyCoef, SacConfig};

fn config(seed: u64, total_steps: u64) -> HerTrainConfig {
    HerTrainConfig {
        sac: SacConfig {
            batch_size: 128,
            learning_starts: 500,
            buffer_size: 100_000,
            critic_hidden: vec![64, 64],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            alpha_lr: 1e-3,
            gamma: 0.95,
            entropy: EntropyCoef::Auto {
                init: 0.1,
                target: None,
            },
            ..SacConfig::sb3()
        },
        total_steps,
        eval_every: 1000,
        eval_episodes: 200,
        seed,
        ..HerTrainConfig::default()
    }
}

#[test]
fn learns_to_reach_random_goals() {
    let (_, _, report) = her_train::train(&mut PointMass::new(), &config(1, 6000));
    eprintln!(
        "point mass curve: {:?} in {:.1} s",
        report.curve, report.wall_seconds
    );
    let best = report.curve.iter().map(|c| c.1).fold(0.0, f32::max);
    let last = report.curve.last().unwrap().1;
    assert!(last >= 0.95, "final success {last} (best {best})");
}

#[test]
fn same_seed_same_weights() {
    let (a, na, ra) = her_train::train(&mut PointMass::new(), &config(7, 1200));
    let (b, nb, rb) = her_train::train(&mut PointMass::new(), &config(7, 1200));
    assert_eq!(a.actor().params(), b.actor().params());
    assert_eq!(a.critic(0).params(), b.critic(0).params());
    assert_eq!(na, nb);
    assert_eq!(ra.curve, rb.curve);
    let (c, _, _) = her_train::train(&mut PointMass::new(), &config(8, 1200));
    assert_ne!(a.actor().params(), c.actor().params());
}
