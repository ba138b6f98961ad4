use dcil_maze::env::{DubinsMaze, demo_actions};
use dcil_train::baselines::{self, DemoPairs, Method};
use dcil_train::config::TrainConfig;

fn demo(seed: u64) -> Vec<[f32; 3]> {
    dcil_maze::rrt::demo(seed, &Default::default())
        .unwrap()
        .states
}

fn config(max_steps: u64, eval_every: u64) -> TrainConfig {
    let mut c = TrainConfig::default();
    (c.dcil.max_steps, c.dcil.eval_every) = (max_steps, eval_every);
    c.sac.learning_starts = 200;
    c
}

#[test]
fn the_steering_of_a_state_only_demonstration_is_the_rrts_own() {
    let s = demo(1);
    let a = demo_actions(&s);
    assert_eq!(a.len() + 1, s.len());
    // The RRT steers with one of five values; the headings give them back.
    for (i, [v]) in a.iter().enumerate() {
        let nearest = [-1.0f32, -0.5, 0.0, 0.5, 1.0]
            .into_iter()
            .map(|k| (k - v).abs())
            .fold(f32::INFINITY, f32::min);
        assert!(nearest < 1e-4, "state {i}: {v}");
    }
    // Stepping the car with them substep by substep retraces the demonstration.
    let mut x = s[0];
    for (i, [v]) in a.iter().enumerate().take(200) {
        dcil_maze::dynamics::substep(&mut x, *v);
        let d = ((x[0] - s[i + 1][0]).powi(2) + (x[1] - s[i + 1][1]).powi(2)).sqrt();
        assert!(d < 1e-3, "state {}: {d}", i + 1);
    }
}

#[test]
fn behavioural_cloning_fits_the_demonstration_and_drives_into_the_maze() {
    let s = demo(1);
    let a = demo_actions(&s);
    let pairs = DemoPairs {
        states: &s,
        actions: &a,
    };
    let c = config(1, 1);
    let run = baselines::bc::train(&mut DubinsMaze::new(), &pairs, &c, |_| true);
    assert_eq!((run.env_steps, run.evals.len()), (0, 1));
    assert!(!run.diverged);
    let fit = run.evals[0].last_update.critic_loss;
    assert!(fit < 0.05, "mean squared error {fit}");
    assert!(run.final_zone() >= 5, "zone {}", run.final_zone());
    // Deterministic.
    let again = baselines::bc::train(&mut DubinsMaze::new(), &pairs, &c, |_| true);
    assert_eq!(again.evals[0].max_zone, run.evals[0].max_zone);
    assert_eq!(
        fit.to_bits(),
        again.evals[0].last_update.critic_loss.to_bits()
    );
}

#[test]
fn backplay_moves_its_start_back_as_it_succeeds() {
    // The first 41 states: 4.0 of arc along the bottom corridor.
    let s: Vec<[f32; 3]> = demo(1).into_iter().take(41).collect();
    let mut c = config(3_000, 250);
    c.baselines.backplay.step_states = 10;
    let mut seen = Vec::new();
    let run = baselines::backplay::train(&mut DubinsMaze::new(), &s, &c, |p| {
        seen.push(*p);
        true
    });
    assert!(!run.diverged);
    assert_eq!(
        (seen.len(), run.evals.len(), run.window_starts.len()),
        (12, 12, 12)
    );
    // From the last 10 states back, never forward, and back at least once.
    let w = &run.window_starts;
    assert!(w.windows(2).all(|p| p[1] <= p[0]), "{w:?}");
    assert!(*w.last().unwrap() < w[0], "the window never moved: {w:?}");
    eprintln!("backplay's window starts: {w:?}");
    // Its progress: the zones gained from the window's first state.
    assert!(
        run.best_zone() >= 1,
        "{:?}",
        run.evals.iter().map(|e| e.max_zone).collect::<Vec<_>>()
    );
    // A stop request is obeyed at the next evaluation.
    let stopped = baselines::backplay::train(&mut DubinsMaze::new(), &s, &c, |_| false);
    assert_eq!(stopped.env_steps, 250);
}

#[test]
fn pwil_trains_on_its_coupling_reward_deterministically() {
    let s = demo(2);
    let a = demo_actions(&s);
    let pairs = DemoPairs {
        states: &s,
        actions: &a,
    };
    let c = config(1_500, 500);
    let run = || baselines::pwil::train(&mut DubinsMaze::new(), &pairs, &c, |_| true);
    let (x, y) = (run(), run());
    assert_eq!(x.evals.len(), 3);
    assert!(!x.diverged);
    assert!(
        x.evals
            .iter()
            .all(|e| e.max_zone >= 1 && e.last_update.critic_loss.is_finite())
    );
    // Its critic learned a reward: the demonstration's steps are worth up to α = 5 each.
    assert!(x.evals.last().unwrap().last_update.mean_q > 0.1);
    let bits = |r: &baselines::BaselineRun| {
        r.evals
            .iter()
            .map(|e| (e.max_zone, e.last_update.critic_loss.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&x), bits(&y));
}

#[test]
fn methods_parse_and_dcils_settings_do_not_name_them() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), m);
    }
    assert!("gail".parse::<Method>().is_err());
    let c = TrainConfig::default();
    let text = c.to_toml();
    assert!(
        !text.contains("method") && !text.contains("baselines"),
        "{text}"
    );
    let mut b = c.clone();
    b.method = Method::Pwil;
    b.baselines.pwil.alpha = 2.0;
    let t = b.to_toml();
    assert!(
        t.contains("method = \"pwil\"") && t.contains("[baselines.pwil]"),
        "{t}"
    );
    assert_eq!(TrainConfig::from_toml(&t).unwrap(), b);
    let mut bad = b.clone();
    bad.baselines.backplay.advance_at = 0.0;
    assert!(bad.validate().is_err());
}

#[test]
fn a_baseline_paused_checkpointed_and_resumed_is_the_run_never_stopped() {
    use dcil_train::dcil::{Flow, Stop};
    let s = demo(3);
    let a = demo_actions(&s);
    let pairs = DemoPairs {
        states: &s,
        actions: &a,
    };
    for method in [Method::Backplay, Method::Pwil] {
        let mut c = config(1_200, 200);
        c.method = method;
        c.baselines.backplay.step_states = 10;
        let bits = |r: &baselines::BaselineRun| {
            r.evals
                .iter()
                .map(|e| {
                    (
                        e.env_steps,
                        e.max_zone,
                        e.train_success_rate.to_bits(),
                        e.last_update.critic_loss.to_bits(),
                        e.last_update.actor_loss.to_bits(),
                    )
                })
                .collect::<Vec<_>>()
        };
        let mut env = DubinsMaze::new();
        let mut whole = baselines::Resumable::new(&env, &pairs, &c).unwrap();
        assert_eq!(
            whole.run(&mut env, &pairs, |_| Flow::Continue),
            Stop::Finished
        );
        let whole = whole.finish();
        // Paused at every other evaluation, each time through a checkpoint into a new
        // process's worth of state and a fresh environment.
        let mut env = DubinsMaze::new();
        let mut run = baselines::Resumable::new(&env, &pairs, &c).unwrap();
        let mut pauses = 0;
        loop {
            let stop = run.run(&mut env, &pairs, |p| {
                if p.env_steps % 400 == 0 {
                    Flow::Pause
                } else {
                    Flow::Continue
                }
            });
            if stop == Stop::Finished {
                break;
            }
            pauses += 1;
            let bytes = run.checkpoint();
            run = baselines::Resumable::<3, 1>::resume(&bytes, &c, s.len()).unwrap();
            env = DubinsMaze::new();
        }
        let resumed = run.finish();
        assert_eq!(pauses, 2, "{method:?}");
        assert_eq!(bits(&resumed), bits(&whole), "{method:?}");
        assert_eq!(resumed.window_starts, whole.window_starts, "{method:?}");
        assert_eq!(resumed.env_steps, 1_200);
        // Another method's or other settings' checkpoint is refused.
        let mut paused = baselines::Resumable::new(&env, &pairs, &c).unwrap();
        let _ = paused.run(&mut env, &pairs, |_| Flow::Pause);
        let bytes = paused.checkpoint();
        let mut other = c.clone();
        other.seed += 1;
        assert!(matches!(
            baselines::Resumable::<3, 1>::resume(&bytes, &other, s.len()),
            Err(dcil_train::checkpoint::CheckpointError::OtherSettings { .. })
        ));
        let mut damaged = bytes.clone();
        damaged[40] ^= 1;
        assert!(matches!(
            baselines::Resumable::<3, 1>::resume(&damaged, &c, s.len()),
            Err(dcil_train::checkpoint::CheckpointError::Corrupt)
        ));
    }
}
