use dcil_core::SkillTable;
use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{self, Params, SKILLS};
use dcil_train::chain_eval::{self, ChainRun};
use dcil_train::config::TrainConfig;
use dcil_train::dcil;
use dcil_train::demo::Demo;
use dcil_train::env::GoalEnv;
use dcil_train::export;
use dcil_train::skills::{self, SkillCut, Skills};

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

/// A table's skills without the demonstration's practice states: these tests' runs predate
/// practice resets (`dcil::tests::new_runs_take_their_practice_states_from_the_skills` checks that a cut's reach the trainer).
fn bare<const S: usize, const G: usize, const N: usize>(
    table: &SkillTable<S, G, N>,
) -> Skills<S, G, N> {
    Skills::without_demo(table.clone())
}

/// The blob of a run, as `dcil train` exports it (seed and config hash from `cfg`).
fn blob_of(
    run: &dcil::DcilRun<3>,
    table: &SkillTable<3, 2, SKILLS>,
    cfg: &TrainConfig,
) -> Result<Vec<u8>, export::ExportError> {
    let env = DubinsMaze::new();
    export::policy_blob(&export::BlobSource {
        sac: &run.sac,
        norm: &run.norm,
        table,
        space: env.goal_space(),
        bounds: env.action_bounds(),
        encoding: cfg.dcil.goal_encoding,
        seed: cfg.seed,
        config_hash: cfg.hash(),
    })
}

/// The int8 blob of a run, as `dcil train` exports it (calibrated on the run's replay states),
/// and its int8 network.
fn int8_blob_of(
    run: &dcil::DcilRun<3>,
    table: &SkillTable<3, 2, SKILLS>,
    cfg: &TrainConfig,
) -> (Vec<u8>, dcil_train::quant::Int8Actor) {
    let env = DubinsMaze::new();
    let codec = dcil_train::codec::InputCodec {
        space: *env.goal_space(),
        encoding: cfg.dcil.goal_encoding,
    };
    let q = export::quantize::<3, 2, 1>(&run.sac, &run.norm, &codec, &run.calibration).unwrap();
    let src = export::BlobSource {
        sac: &run.sac,
        norm: &run.norm,
        table,
        space: env.goal_space(),
        bounds: env.action_bounds(),
        encoding: cfg.dcil.goal_encoding,
        seed: cfg.seed,
        config_hash: cfg.hash(),
    };
    (export::int8_policy_blob(&src, &q).unwrap(), q)
}

/// The default configuration with this seed, step budget and evaluation period, without the
/// training for robustness (these tests are of the engine beneath it, and the first chain ends
/// their runs; `the_robust_stop_rule_…` turns it on).
fn config(seed: u64, max_steps: u64, eval_every: u64, early_stop: bool) -> TrainConfig {
    let mut c = TrainConfig {
        seed,
        ..TrainConfig::default()
    };
    (c.dcil.max_steps, c.dcil.eval_every, c.dcil.early_stop) = (max_steps, eval_every, early_stop);
    c.without_robust_training()
}

#[test]
fn a_cut_carries_its_practice_states() {
    let demo = short_demo(21);
    let cut = SkillCut {
        eps_dist: 1.0,
        ..SkillCut::default()
    };
    let c = skills::extract(&demo, &policy::goal_space(), &cut).unwrap();
    let with = c.skills::<SKILLS>(&demo.states).unwrap();
    assert_eq!(with.practice, c.inner_states(&demo.states));
    assert!(with.practice.iter().any(|p| !p.is_empty()));
    // Without practice resets the states are never used: the same run as a bare table's.
    let run = |s: &Skills<3, 2, SKILLS>| {
        let mut cfg = config(1, 1500, 500, false);
        cfg.dcil.practice_resets = 0.0;
        let r = dcil::train(&mut DubinsMaze::new(), s, &cfg, |_| {});
        blob_of(&r, &s.table, &cfg).unwrap()
    };
    assert!(run(&with) == run(&bare(&with.table)));
}

#[test]
fn dcil_chains_a_short_maze_and_the_blob_replays_it_bit_for_bit() {
    let mut env = DubinsMaze::new();
    let table = short_skills(31);
    assert_eq!(table.len(), 3);
    let cfg = config(1, 30_000, 250, true);
    let run = dcil::train(&mut env, &bare(&table), &cfg, |_| {});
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

    let blob = blob_of(&run, &table, &cfg).unwrap();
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

    // The int8 policy, calibrated on the run's replay states: its blob replays the trainer's
    // int8 evaluation bit for bit too.
    let codec = dcil_train::codec::InputCodec {
        space: *env.goal_space(),
        encoding: cfg.dcil.goal_encoding,
    };
    assert_eq!(
        run.calibration.len(),
        5 * (run.env_steps as usize).min(dcil::CALIBRATION_STATES),
        "calibrated on replay rows (every one, or 4096 spread over the buffer)"
    );
    let (int8, q) = int8_blob_of(&run, &table, &cfg);
    assert!(int8.len() * 3 < blob.len());
    let loaded = policy::load_into(&int8, &mut params).unwrap();
    assert!(matches!(loaded.policy.actor(), dcil_core::Actor::Int8(_)));
    let replay = chain_eval::run_loaded(&mut env, &loaded);
    let trainer = chain_eval::evaluate_int8(
        &mut env,
        &table,
        &codec,
        dcil_core::TimeoutRule::Continue,
        &q,
        &run.norm,
    );
    assert_eq!(replay.events, trainer.events);
    assert_eq!(bits(&replay), bits(&trainer), "int8 blob replay differs");
}

#[test]
fn same_seed_same_blob() {
    let env = DubinsMaze::new();
    let table = short_skills(21);
    let cfg = config(5, 1500, 500, false);
    let blob = || {
        blob_of(
            &dcil::train(&mut env.clone(), &bare(&table), &cfg, |_| {}),
            &table,
            &cfg,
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
    let train = |c: &TrainConfig| dcil::train(&mut DubinsMaze::new(), &bare(&table), c, |_| {});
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

/// A run of `cfg` paused at its third evaluation (750 env steps with evaluations every 250,
/// after learning started), its checkpoint saved and the trainer dropped, then resumed from
/// the checkpoint as a new process would (a fresh environment, the same settings) and run to
/// the end: the checkpoint and the resumed run.
fn paused_at_the_third_evaluation_and_resumed(
    table: &SkillTable<3, 2, SKILLS>,
    cfg: &TrainConfig,
) -> (Vec<u8>, dcil::DcilRun<3>) {
    use dcil_train::dcil::{Flow, Stop, Trainer};
    let mut env = DubinsMaze::new();
    let mut t = Trainer::new(&mut env, &bare(table), cfg);
    let mut evals = 0;
    let stop = t.run(&mut env, table, |_| {
        evals += 1;
        if evals == 3 {
            Flow::Pause
        } else {
            Flow::Continue
        }
    });
    assert_eq!((stop, t.env_steps()), (Stop::Paused, 750));
    let bytes = t.checkpoint();
    drop(t);
    let mut env = DubinsMaze::new();
    let mut t = Trainer::<3, 2, 1>::resume(&bytes, cfg, table.len()).unwrap();
    assert_eq!(t.run(&mut env, table, |_| Flow::Continue), Stop::Finished);
    (bytes, t.finish(&mut env, table))
}

#[test]
fn a_run_paused_checkpointed_and_resumed_gives_the_same_blob() {
    use dcil_train::dcil::Trainer;
    let table = short_skills(21);
    let cfg = config(4, 2000, 250, false);
    let export = |run: &dcil::DcilRun<3>| blob_of(run, &table, &cfg).unwrap();
    let whole = export(&dcil::train(
        &mut DubinsMaze::new(),
        &bare(&table),
        &cfg,
        |_| {},
    ));
    let (bytes, resumed) = paused_at_the_third_evaluation_and_resumed(&table, &cfg);
    assert_eq!(resumed.env_steps, 2000);
    assert_eq!(resumed.evals.len(), 8);
    assert_eq!(
        export(&resumed),
        whole,
        "resumed run differs from the uninterrupted one"
    );
    // Other settings, a damaged file and other skills are refused.
    let other = config(5, 2000, 250, false);
    assert!(matches!(
        Trainer::<3, 2, 1>::resume(&bytes, &other, table.len()).unwrap_err(),
        dcil_train::dcil::CheckpointError::OtherSettings { .. }
    ));
    // The same settings on another demonstration (its digest) are refused too; the digest is
    // no setting, so the settings hash does not see it.
    let elsewhere = TrainConfig {
        input_digest: cfg.input_digest ^ 1,
        ..cfg.clone()
    };
    assert_eq!(elsewhere.hash(), cfg.hash());
    assert_eq!(
        Trainer::<3, 2, 1>::resume(&bytes, &elsewhere, table.len()).unwrap_err(),
        dcil_train::dcil::CheckpointError::OtherInput {
            expected: cfg.input_digest ^ 1,
            found: cfg.input_digest
        }
    );
    let mut bad = bytes.clone();
    bad[bytes.len() / 2] ^= 1;
    assert_eq!(
        Trainer::<3, 2, 1>::resume(&bad, &cfg, table.len()).unwrap_err(),
        dcil_train::dcil::CheckpointError::Corrupt
    );
    assert!(Trainer::<3, 2, 1>::resume(&bytes, &cfg, table.len() + 1).is_err());
    assert!(Trainer::<3, 2, 1>::resume(&bytes[..10], &cfg, table.len()).is_err());
}

#[test]
fn overlapped_updates_are_deterministic_and_a_paused_run_goes_on_as_the_unstopped_one() {
    let table = short_skills(21);
    let mut cfg = config(4, 2000, 250, false);
    cfg.dcil.overlap_updates = true;
    let export = |run: &dcil::DcilRun<3>| blob_of(run, &table, &cfg).unwrap();
    let train = |c: &TrainConfig| dcil::train(&mut DubinsMaze::new(), &bare(&table), c, |_| {});
    let whole = train(&cfg);
    assert_eq!((whole.env_steps, whole.evals.len()), (2000, 8));
    // It learnt: the critic's value moved from its first 0.
    assert!(
        whole.evals.last().unwrap().last_update.mean_q > 0.0,
        "{:?}",
        whole.evals.last()
    );
    let blob = export(&whole);
    assert_eq!(export(&train(&cfg)), blob, "the same seed, another run");
    // In turn is another run (the rounds see one transition fewer and draw their own stream).
    let mut serial = cfg.clone();
    serial.dcil.overlap_updates = false;
    assert_ne!(export(&train(&serial)), blob);
    let (_, resumed) = paused_at_the_third_evaluation_and_resumed(&table, &cfg);
    assert_eq!(export(&resumed), blob, "resumed run differs");
    // A blow-up on the update thread is rolled back and counted, as in turn.
    let mut wild = cfg.clone();
    (
        wild.sac.critic_lr,
        wild.sac.actor_lr,
        wild.sac.gamma,
        wild.dcil.max_steps,
    ) = (0.9, 0.9, 0.999, 3000);
    let run = train(&wild);
    assert!(
        run.divergences > 0 && run.sac.is_finite(),
        "{} divergences",
        run.divergences
    );
}

#[test]
fn a_critic_that_blows_up_is_rolled_back_and_reported() {
    let table = short_skills(21);
    let mut cfg = config(2, 3000, 250, false);
    cfg.sac.critic_lr = 0.9;
    cfg.sac.actor_lr = 0.9;
    cfg.sac.gamma = 0.999;
    let run = dcil::train(&mut DubinsMaze::new(), &bare(&table), &cfg, |_| {});
    eprintln!(
        "lr 0.9: {} divergences, diverged {}, {} env steps",
        run.divergences, run.diverged, run.env_steps
    );
    assert!(run.divergences > 0, "the blow-up was not detected");
    assert!(run.sac.is_finite(), "the returned networks are finite");
    assert!(
        blob_of(&run, &table, &cfg).is_ok(),
        "a finite policy exports"
    );
    // The default settings never roll back.
    let calm = dcil::train(
        &mut DubinsMaze::new(),
        &bare(&table),
        &config(2, 3000, 250, false),
        |_| {},
    );
    assert_eq!((calm.divergences, calm.diverged), (0, false));
}

/// The maze, counting the rollouts that start from a snapshot that is not a skill's start.
#[derive(Clone)]
struct CountingMaze {
    maze: DubinsMaze,
    starts: Vec<[f32; 3]>,
    from_arrivals: u32,
}

impl GoalEnv<3, 2, 1> for CountingMaze {
    const POLICY_HIDDEN: [usize; 2] = policy::HIDDEN;
    fn goal_space(&self) -> &dcil_core::GoalSpace<3, 2> {
        self.maze.goal_space()
    }
    fn action_bounds(&self) -> &dcil_core::ActionBounds<1> {
        self.maze.action_bounds()
    }
    fn reset_to(&mut self, state: &[f32; 3]) {
        self.maze.reset_to(state);
    }
    fn step(&mut self, action: &[f32; 1]) {
        self.maze.step(action);
    }
    fn state(&self) -> &[f32; 3] {
        self.maze.state()
    }
    fn restore(&mut self, snapshot: &[f64]) -> bool {
        let ok = self.maze.restore(snapshot);
        let s = self.maze.state().map(f32::to_bits);
        if !self.starts.iter().any(|t| t.map(f32::to_bits) == s) {
            self.from_arrivals += 1;
        }
        ok
    }
}

#[test]
fn arrival_resets_start_rollouts_where_the_chain_entered_and_resume_the_same() {
    use dcil_train::dcil::{Flow, Stop, Trainer};
    let table = short_skills(21);
    let env = CountingMaze {
        maze: DubinsMaze::new(),
        starts: table.skills().iter().map(|s| s.start).collect(),
        from_arrivals: 0,
    };
    let cfg = |p| {
        let mut c = config(4, 2000, 250, false);
        c.dcil.arrival_resets = p;
        if p > 0.0 {
            c.dcil.arrival_pool = 3;
        }
        c
    };
    let (off, on) = (cfg(0.0), cfg(1.0));
    // Off, the option is not in the settings: the hash of settings written before it existed.
    assert_eq!(off.hash(), config(4, 2000, 250, false).hash());
    assert!(!off.to_toml().contains("arrival"));
    assert_ne!(on.hash(), off.hash());
    let run = |c: &TrainConfig| {
        let mut e = env.clone();
        let r = dcil::train(&mut e, &bare(&table), c, |_| {});
        (blob_of(&r, &table, c).unwrap(), e.from_arrivals)
    };
    let ((b_off, n_off), (b_on, n_on)) = (run(&off), run(&on));
    // The first rollout of a run starts from the state it was paused in: a skill start here.
    assert_eq!(n_off, 0);
    assert!(n_on > 10, "{n_on} rollouts from real entries");
    assert_ne!(b_on, b_off);
    // The pools are part of the checkpoint: paused, resumed, the same run.
    let mut e = env.clone();
    let mut t = Trainer::new(&mut e, &bare(&table), &on);
    let mut evals = 0;
    let stop = t.run(&mut e, &table, |_| {
        evals += 1;
        if evals == 3 {
            Flow::Pause
        } else {
            Flow::Continue
        }
    });
    assert_eq!(stop, Stop::Paused);
    let bytes = t.checkpoint();
    let mut e = env.clone();
    let mut t = Trainer::<3, 2, 1>::resume(&bytes, &on, table.len()).unwrap();
    assert_eq!(t.run(&mut e, &table, |_| Flow::Continue), Stop::Finished);
    assert_eq!(
        blob_of(&t.finish(&mut e, &table), &table, &on).unwrap(),
        b_on
    );
}

/// A chain that reaches its last goal only after a timeout: skill 0's goal is out of reach of
/// its one-step budget, skill 1's wide goal contains every place two steps can reach.
#[test]
fn strict_stop_goes_on_past_a_chain_that_timed_out() {
    use dcil_core::Skill;
    use dcil_train::env::PointMass;
    let skill = |goal, eps, budget| Skill {
        start: [0.0; 2],
        goal,
        eps,
        budget,
    };
    let table: SkillTable<2, 2, 2> =
        SkillTable::new(&[skill([0.9, 0.9], 0.05, 1), skill([0.0, 0.0], 0.5, 5)]).unwrap();
    let cfg = |strict| {
        let mut c = config(2, 1200, 200, true);
        c.dcil.strict_stop = strict;
        c
    };
    let train = |c: &TrainConfig| dcil::train(&mut PointMass::new(), &bare(&table), c, |_| {});
    // Off, the option is not in the settings (nor in the hash).
    assert!(!cfg(false).to_toml().contains("strict"));
    assert_eq!(cfg(false).hash(), config(2, 1200, 200, true).hash());
    let loose = train(&cfg(false));
    assert_eq!(
        (loose.first_chain, loose.first_strict_chain),
        (Some(200), None)
    );
    assert_eq!(loose.env_steps, 200, "stops at the first (loose) chain");
    assert!(loose.evals[0].chain_success && !loose.evals[0].chain_strict);
    assert!(!loose.final_run.strict());
    let strict = train(&cfg(true));
    assert_eq!(
        (strict.first_chain, strict.first_strict_chain),
        (Some(200), None)
    );
    assert_eq!(strict.env_steps, 1200, "no strict chain: the whole budget");
    assert_eq!(strict.evals.len(), 6);
}

/// `dcil.robust_runs` chains of `blob` under the robust stop rule's noise, as the trainer ran
/// them.
fn robust_chains(blob: &[u8], runs: u32) -> u64 {
    let mut params = Params::ZERO;
    let l = policy::load_into(blob, &mut params).unwrap();
    let noise = dcil_train::noise::Noise {
        runs: u64::from(runs),
        seed: dcil::ROBUST_SEED,
        ..dcil_train::noise::Noise::ROBUSTNESS
    };
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    dcil_train::noise::strict_chains(
        &mut DubinsMaze::new(),
        &l.skills,
        &l.goal_space,
        &noise,
        |s, g| {
            let mut a = [0.0f32; 1];
            l.policy.act_into(s, g, &mut scratch, &mut a);
            a
        },
    )
}

/// [`config`] (seed 1, an evaluation every 250 env steps, early stop) with the robust stop rule
/// on 10 noisy runs, at least 500 env steps apart, every run to be kept.
fn robust_config(max_steps: u64) -> TrainConfig {
    let mut cfg = config(1, max_steps, 250, true);
    (
        cfg.dcil.robust_runs,
        cfg.dcil.robust_every,
        cfg.dcil.robust_target,
    ) = (10, 500, 1.0);
    cfg
}

#[test]
fn the_robust_stop_rule_exports_the_most_robust_policy_it_measured() {
    let table = short_skills(31);
    let mut cfg = robust_config(12_000);
    (cfg.dcil.start_noise, cfg.dcil.start_noise_rest) = (0.02, 0.05);
    let run = dcil::train(&mut DubinsMaze::new(), &bare(&table), &cfg, |_| {});
    let first = run.first_strict_chain.expect("a strict chain");
    assert!(!run.robust.is_empty());
    // Measured at strict chains only, at least `robust_every` apart, from the first one on.
    assert_eq!(run.robust[0].env_steps, first);
    for w in run.robust.windows(2) {
        assert!(w[1].env_steps >= w[0].env_steps + 500, "{w:?}");
    }
    for r in &run.robust {
        let e = run
            .evals
            .iter()
            .find(|e| e.env_steps == r.env_steps)
            .unwrap();
        assert!(e.chain_strict && r.runs == 10 && r.int8_strict.is_some());
    }
    // The run goes on past its first chain until a measurement meets the target, or the budget.
    let met = run.robust.iter().position(|r| r.meets(1.0));
    match met {
        Some(i) => assert_eq!(run.env_steps, run.robust[i].env_steps),
        None => assert_eq!(run.env_steps, 12_000),
    }
    // The policy exported is the best measured (the latest on ties), and its blobs keep what
    // the trainer measured, f32 and int8, bit for bit the same runs.
    let best = run.robust.iter().max_by_key(|r| r.score()).unwrap();
    let best = run
        .robust
        .iter()
        .rev()
        .find(|r| r.score() == best.score())
        .unwrap();
    assert_eq!(run.robust_policy, Some(*best));
    assert_eq!(run.policy_from_step, best.env_steps);
    let blob = blob_of(&run, &table, &cfg).unwrap();
    assert_eq!(robust_chains(&blob, 10), u64::from(best.f32_strict));
    let (int8, _) = int8_blob_of(&run, &table, &cfg);
    assert_eq!(
        Some(u32::try_from(robust_chains(&int8, 10)).unwrap()),
        best.int8_strict
    );
}

#[test]
fn the_maze_trains_for_robustness_by_default_and_settings_without_the_keys_do_not() {
    let c = TrainConfig::default();
    let text = c.to_toml();
    for key in [
        "smooth_weight = 1.0",
        "start_noise = 0.1",
        "start_noise_rest = 0.3",
        "robust_runs = 50",
    ] {
        assert!(text.contains(key), "{key} not in the default settings text");
    }
    // Training noise, the normaliser's floor and the goal margin stay off, out of the text.
    for key in [
        "train_action_noise",
        "train_goal_noise",
        "train_state_noise",
    ] {
        assert!(!text.contains(key), "{key} in the default settings text");
    }
    assert!(!text.contains("norm_std_floor") && !text.contains("train_eps_scale"));
    // Without it: none of its keys in the text, as every settings text before issue 32 was;
    // such a text reads back as off.
    let off = c.clone().without_robust_training();
    let t = off.to_toml();
    assert!(!t.contains("robust") && !t.contains("smooth") && !t.contains("start_noise"));
    assert_eq!(TrainConfig::from_toml(&t).unwrap(), off);
    assert_ne!(off.hash(), c.hash());
    // The quadrotor trains for it too (results/quad-robust).
    assert_eq!(dcil_quad::env::train_config().dcil.robust_runs, 50);
}

#[test]
fn perturbed_starts_stay_out_of_the_walls() {
    use dcil_train::env::GoalEnv;
    let env = DubinsMaze::new();
    let from = [0.6, 0.5, 0.0];
    assert!(env.start_allowed(&from, &[0.7, 0.55, 0.1]));
    // Into the outer wall (y < 0), within 0.05 of it, across the inner wall, a wild heading.
    assert!(!env.start_allowed(&from, &[0.6, -0.1, 0.0]));
    assert!(!env.start_allowed(&from, &[0.6, 0.03, 0.0]));
    assert!(!env.start_allowed(&from, &[0.6, 1.5, 0.0]));
    assert!(!env.start_allowed(&from, &[0.6, 0.5, 7.0]));
}

#[test]
fn a_robust_run_killed_after_its_first_measurement_resumes_to_the_same_blob() {
    use dcil_train::dcil::{Flow, Stop, Trainer};
    let table = short_skills(31);
    let mut cfg = robust_config(8_000);
    (
        cfg.dcil.start_noise,
        cfg.dcil.start_noise_rest,
        cfg.dcil.smooth_weight,
    ) = (0.1, 0.3, 1.0);
    let whole = dcil::train(&mut DubinsMaze::new(), &bare(&table), &cfg, |_| {});
    let first = whole
        .robust
        .first()
        .expect("a robust measurement")
        .env_steps;
    // Paused at the evaluation after the first measurement, saved, dropped, resumed.
    let mut env = DubinsMaze::new();
    let mut t = Trainer::new(&mut env, &bare(&table), &cfg);
    let stop = t.run(&mut env, &table, |p| {
        if p.env_steps == first + 250 {
            Flow::Pause
        } else {
            Flow::Continue
        }
    });
    if whole.env_steps > first + 250 {
        assert_eq!(stop, Stop::Paused);
    }
    let bytes = t.checkpoint();
    drop(t);
    let mut env = DubinsMaze::new();
    let mut t = Trainer::<3, 2, 1>::resume(&bytes, &cfg, table.len()).unwrap();
    let _ = t.run(&mut env, &table, |_| Flow::Continue);
    let resumed = t.finish(&mut env, &table);
    assert_eq!(resumed.robust, whole.robust);
    assert_eq!(resumed.robust_policy, whole.robust_policy);
    assert_eq!(resumed.calibration, whole.calibration);
    assert_eq!(
        blob_of(&resumed, &table, &cfg).unwrap(),
        blob_of(&whole, &table, &cfg).unwrap()
    );
}
