use dcil_core::SkillTable;
use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{self, Params, SKILLS};
use dcil_train::chain_eval::{self, ChainRun};
use dcil_train::config::TrainConfig;
use dcil_train::dcil;
use dcil_train::demo::Demo;
use dcil_train::env::GoalEnv;
use dcil_train::export;
use dcil_train::skills::{self, SkillCut};

/// The first `n` states of demonstration 1: the maze's bottom corridor.
fn short_demo(n: usize) -> Demo<3> {
    let mut d = dcil_maze::rrt::demo(1, &Default::default()).unwrap();
    d.states.truncate(n);
    d
}

/// The skill table of [`short_demo`]`(n)` at the paper's cut (pieces of 1.0).
fn short_skills(n: usize) -> SkillTable<3, 2, SKILLS> {
    let cut = SkillCut {
        eps_dist: 1.0,
        ..SkillCut::default()
    };
    let c = skills::extract(&short_demo(n), &policy::goal_space(), &cut).unwrap();
    c.table().unwrap()
}

/// The default configuration with this seed, step budget and evaluation period.
fn config(seed: u64, max_steps: u64, eval_every: u64, early_stop: bool) -> TrainConfig {
    let mut c = TrainConfig {
        seed,
        ..TrainConfig::default()
    };
    (c.dcil.max_steps, c.dcil.eval_every, c.dcil.early_stop) = (max_steps, eval_every, early_stop);
    c
}

#[test]
fn dcil_chains_a_short_maze_and_the_blob_replays_it_bit_for_bit() {
    let mut env = DubinsMaze::new();
    let table = short_skills(31);
    assert_eq!(table.len(), 3);
    let cfg = config(1, 30_000, 250, true);
    let run = dcil::train(&mut env, &table, &cfg, |_| {});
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
        cfg.dcil.goal_encoding,
        1,
        0,
    )
    .unwrap();
    let mut params = Params::ZERO;
    let loaded = policy::load_into(&blob, &mut params).unwrap();
    let replay = chain_eval::run_loaded(&mut env, &loaded);
    assert_eq!(replay.events, run.final_run.events);
    let bits = |r: &ChainRun<3>| -> Vec<[u32; 3]> {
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
    let table = short_skills(21);
    let cfg = config(5, 1500, 500, false);
    let blob = || {
        let run = dcil::train(&mut DubinsMaze::new(), &table, &cfg, |_| {});
        export::policy_blob(
            &run.sac,
            &run.norm,
            &table,
            env.goal_space(),
            env.action_bounds(),
            cfg.dcil.goal_encoding,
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
    let table = short_skills(21);
    let cfg = |ema| {
        let mut c = config(3, 1500, 500, false);
        c.dcil.actor_ema = ema;
        c
    };
    let train = |c: &TrainConfig| dcil::train(&mut DubinsMaze::new(), &table, c, |_| {});
    // Rate 0 is "no average": the latest actor.
    let (latest, full_rate) = (train(&cfg(0.0)), train(&cfg(1.0)));
    // Rate 1 averages nothing away: the latest actor, bit for bit.
    assert_eq!(latest.sac.actor().params(), full_rate.sac.actor().params());
    assert_eq!(latest.final_run, full_rate.final_run);
    // A tiny rate barely moves: the actor stays next to the one the trainer was initialised
    // with (its first random draws).
    let slow = train(&cfg(1e-12));
    let c = cfg(0.0);
    let init = dcil_train::sac::Sac::new(
        c.sac.clone(),
        5,
        1,
        policy::HIDDEN,
        &mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(c.seed),
    );
    let moved = |a: &[f32]| {
        a.iter()
            .zip(init.actor().params())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    assert!(moved(slow.sac.actor().params()) < 1e-6);
    assert!(moved(latest.sac.actor().params()) > 1e-3);
}
