use dcil_core::format::{self, LoadedPolicy};
use dcil_core::{GoalSpace, MlpParams, SkillTable};
use dcil_train::dcil::{self, DcilConfig};
use dcil_train::demo::{Demo, rrt_maze_demo};
use dcil_train::env::{DubinsMaze, GoalEnv};
use dcil_train::export;
use dcil_train::skills::{self, DemoSkill, SkillCut};

/// The first `n` states of demonstration 1: the maze's bottom corridor.
fn short_demo(n: usize) -> Demo<3> {
    let mut d = rrt_maze_demo(1, &Default::default()).unwrap();
    d.states.truncate(n);
    d
}

/// The skills (the paper's cut) of [`short_demo`]`(n)`, and their dcil-core table.
fn short_skills(n: usize) -> (Vec<DemoSkill<3, 2>>, SkillTable<3, 2, 32>) {
    let demo = short_demo(n);
    let sk = skills::extract(&demo, &GoalSpace::prefix(), &SkillCut::default()).unwrap();
    let table = skills::table(&demo, &sk).unwrap();
    (sk, table)
}

#[test]
fn dcil_chains_a_short_maze_and_the_blob_replays_it_bit_for_bit() {
    let mut env = DubinsMaze::new();
    let (sk, table) = short_skills(31);
    assert_eq!(sk.len(), 3);
    let cfg = DcilConfig {
        seed: 1,
        max_steps: 30_000,
        eval_every: 250,
        ..DcilConfig::default()
    };
    let run = dcil::train(&mut env, &sk, &table, &cfg, |_| {});
    eprintln!(
        "short maze: first chain at {:?} env steps, {:.1} s",
        run.first_chain, run.wall_seconds
    );
    assert!(
        run.first_chain.is_some(),
        "no full chain in {} steps",
        run.env_steps
    );
    assert!(run.final_run.chain_success);

    let blob = export::policy_blob(
        &run.sac,
        &run.norm,
        &table,
        env.goal_space(),
        env.action_bounds(),
        cfg.goal_encoding,
        1,
        0,
    )
    .unwrap();
    let mut params = MlpParams::<5, 64, 64, 1>::ZERO;
    let loaded: LoadedPolicy<'_, 3, 2, 5, 64, 64, 1, 32> =
        format::load_into(&blob, &mut params).unwrap();
    let replay = dcil::run_loaded(&mut env, &loaded);
    assert_eq!(replay.events, run.final_run.events);
    let bits = |r: &dcil::ChainRun<3>| -> Vec<[u32; 3]> {
        r.states.iter().map(|s| s.map(f32::to_bits)).collect()
    };
    assert_eq!(
        bits(&replay),
        bits(&run.final_run),
        "blob replay differs from the trainer's evaluation"
    );
}

#[test]
fn same_seed_same_blob() {
    let env = DubinsMaze::new();
    let (sk, table) = short_skills(21);
    let cfg = DcilConfig {
        seed: 5,
        max_steps: 1500,
        eval_every: 500,
        stop_at_first_chain: false,
        ..DcilConfig::default()
    };
    let blob = || {
        let run = dcil::train(&mut DubinsMaze::new(), &sk, &table, &cfg, |_| {});
        export::policy_blob(
            &run.sac,
            &run.norm,
            &table,
            env.goal_space(),
            env.action_bounds(),
            cfg.goal_encoding,
            5,
            7,
        )
        .unwrap()
    };
    assert_eq!(blob(), blob());
}

#[test]
fn the_averaged_actor_is_the_one_evaluated_and_returned() {
    use rand_core::SeedableRng;
    let (sk, table) = short_skills(21);
    let cfg = |ema| DcilConfig {
        seed: 3,
        max_steps: 1500,
        eval_every: 500,
        stop_at_first_chain: false,
        actor_ema: ema,
        ..DcilConfig::default()
    };
    let train = |c: &DcilConfig| dcil::train(&mut DubinsMaze::new(), &sk, &table, c, |_| {});
    let (latest, full_rate) = (train(&cfg(None)), train(&cfg(Some(1.0))));
    // Rate 1 averages nothing away: the latest actor, bit for bit.
    assert_eq!(latest.sac.actor().params(), full_rate.sac.actor().params());
    assert_eq!(latest.final_run, full_rate.final_run);
    // Rate 0 never moves: the actor the trainer was initialised with (its first random draws).
    let frozen = train(&cfg(Some(0.0)));
    let c = cfg(None);
    let init = dcil_train::sac::Sac::new(
        c.sac.clone(),
        5,
        1,
        c.batch_size,
        &mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(c.seed),
    );
    assert_eq!(frozen.sac.actor().params(), init.actor().params());
    assert_ne!(latest.sac.actor().params(), init.actor().params());
}
