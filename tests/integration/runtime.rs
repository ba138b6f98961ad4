use dcil_core::TimeoutRule;
use dcil_core::format::{self, LoadedPolicy};
use dcil_maze::MazePlant;
use dcil_maze::env::DubinsMaze;
use dcil_maze::policy::{ACTION, GOAL, INPUT, STATE};
use dcil_runtime::{
    Actuator, Controller, ControllerConfig, FaultKind, Mode, RuntimeError, Sensor, SensorLimits,
};
use dcil_tests::*;
use dcil_train::chain_eval;
use proptest::prelude::*;

type Loaded<'w> = LoadedPolicy<'w, S, G, IN, H1, H2, A, N>;
type Ctl<'t, 'w> = Controller<'t, 'w, S, G, IN, H1, H2, A, N, 16>;

fn cfg() -> ControllerConfig<S, A> {
    ControllerConfig {
        stale_budget: 2,
        ..maze_config()
    }
}

/// A sensor that plays back scripted samples (`None` = no fresh sample).
struct Script(Vec<Option<[f32; 3]>>, usize);

impl Sensor<3> for Script {
    type Error = &'static str;
    fn read(&mut self, out: &mut [f32; 3]) -> Result<bool, &'static str> {
        let s = self.0.get(self.1).copied().ok_or("end of script")?;
        self.1 += 1;
        match s {
            Some(v) => {
                *out = v;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

#[derive(Default)]
struct Recorder(Vec<[f32; 1]>);

impl Actuator<1> for Recorder {
    type Error = ();
    fn write(&mut self, a: &[f32; 1]) -> Result<(), ()> {
        self.0.push(*a);
        Ok(())
    }
}

fn loaded<'w>(params: &'w mut Params, blob: &'w [u8]) -> Loaded<'w> {
    format::load_into(blob, params).unwrap()
}

#[test]
fn non_finite_and_out_of_range_samples_fault_with_the_safe_action() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    for (bad, kind) in [
        ([f32::NAN, 1.0, 0.0], FaultKind::NonFinite { index: 0 }),
        ([1.0, f32::INFINITY, 0.0], FaultKind::NonFinite { index: 1 }),
        ([1.0, 1.0, 9.0], FaultKind::OutOfRange { index: 2 }),
    ] {
        let mut c = Ctl::new(&l, cfg()).unwrap();
        let mut s = Script(
            vec![Some([0.6, 0.5, 0.0]), Some(bad), Some([0.6, 0.5, 0.0])],
            0,
        );
        let mut a = Recorder::default();
        assert!(c.tick(0, &mut s, &mut a).is_ok());
        assert_eq!(
            c.tick(1, &mut s, &mut a).unwrap_err(),
            RuntimeError::Fault(kind)
        );
        assert_eq!(c.mode(), Mode::Fault(kind));
        // Faults latch: a good sample does not clear them.
        assert_eq!(
            c.tick(2, &mut s, &mut a).unwrap_err(),
            RuntimeError::Fault(kind)
        );
        assert_eq!(&a.0[1..], &[[0.0], [0.0]]);
        assert_eq!(c.trace().iter().last().unwrap().fault, Some(kind));
        c.reset();
        assert_eq!(c.mode(), Mode::Ready);
    }
}

#[test]
fn stale_budget_then_fault() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut s = Script(vec![Some([0.6, 0.5, 0.0]), None, None, None], 0);
    let mut a = Recorder::default();
    c.tick(0, &mut s, &mut a).unwrap();
    assert!(c.tick(1, &mut s, &mut a).unwrap().stale);
    assert!(c.tick(2, &mut s, &mut a).unwrap().stale);
    assert_eq!(
        c.tick(3, &mut s, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::Stale { ticks: 3 })
    );
    // Sensor errors count against the same budget and are reported.
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut empty = Script(vec![], 0);
    assert_eq!(
        c.tick(0, &mut empty, &mut a).unwrap_err(),
        RuntimeError::Sensor("end of script")
    );
    c.tick(1, &mut empty, &mut a).unwrap_err();
    assert_eq!(
        c.tick(2, &mut empty, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::SensorError)
    );
}

struct FakeClock(Vec<Result<u64, ()>>);

impl dcil_runtime::Clock for FakeClock {
    type Error = ();
    fn now_us(&mut self) -> Result<u64, ()> {
        if self.0.is_empty() {
            Err(())
        } else {
            self.0.remove(0)
        }
    }
}

#[test]
fn a_failing_clock_is_a_fault() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut s = Script(vec![Some([0.6, 0.5, 0.0]); 3], 0);
    let mut a = Recorder::default();
    let mut clock = FakeClock(vec![Ok(0), Ok(200), Err(())]);
    assert!(c.tick_with_clock(&mut clock, &mut s, &mut a).is_ok());
    assert!(c.tick_with_clock(&mut clock, &mut s, &mut a).is_ok());
    assert_eq!(
        c.tick_with_clock(&mut clock, &mut s, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::ClockWentBack)
    );
    assert_eq!(a.0.last(), Some(&[0.0]));
}

#[test]
fn a_frozen_clock_is_a_fault() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut s = Script(vec![Some([0.6, 0.5, 0.0]); 3], 0);
    let mut a = Recorder::default();
    c.tick(10, &mut s, &mut a).unwrap();
    assert_eq!(
        c.tick(10, &mut s, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::ClockStalled)
    );
    assert_eq!(a.0.last(), Some(&[0.0]), "the safe action");
}

#[test]
fn settings_that_switch_a_check_off_are_refused() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let mut nan = cfg();
    nan.limits.high[1] = f32::NAN;
    assert_eq!(
        Ctl::new(&l, nan).unwrap_err(),
        dcil_runtime::ConfigError::SensorLimits { index: 1 }
    );
    let mut crossed = cfg();
    crossed.limits.low[0] = 9.0;
    assert!(Ctl::new(&l, crossed).is_err());
    let forever = ControllerConfig {
        stale_budget: u32::MAX,
        ..cfg()
    };
    assert_eq!(
        Ctl::new(&l, forever).unwrap_err(),
        dcil_runtime::ConfigError::StaleBudget { found: u32::MAX }
    );
    let mut unsafe_action = cfg();
    unsafe_action.safe_action = [f32::INFINITY];
    assert!(Ctl::new(&l, unsafe_action).is_err());
    // A state of 1e30 is out of range with the maze's limits, and a fault.
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut s = Script(vec![Some([1e30, 0.5, 0.0])], 0);
    let mut a = Recorder::default();
    assert_eq!(
        c.tick(0, &mut s, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::OutOfRange { index: 0 })
    );
}

#[test]
fn time_going_backwards_is_a_fault() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let mut c = Ctl::new(&l, cfg()).unwrap();
    let mut s = Script(vec![Some([0.6, 0.5, 0.0]); 3], 0);
    let mut a = Recorder::default();
    c.tick(10, &mut s, &mut a).unwrap();
    assert_eq!(
        c.tick(5, &mut s, &mut a).unwrap_err(),
        RuntimeError::Fault(FaultKind::ClockWentBack)
    );
}

proptest! {
    #[test]
    fn arbitrary_samples_never_give_a_non_finite_action(
        samples in prop::collection::vec(prop::array::uniform3(any::<f32>()), 1..60),
        stale in prop::collection::vec(any::<bool>(), 60),
    ) {
        let blob = sample_blob();
        let mut p = Params::ZERO;
        let l = loaded(&mut p, &blob);
        let unbounded = ControllerConfig { limits: SensorLimits::unbounded(), ..cfg() };
        for config in [cfg(), unbounded] {
            let mut c = Ctl::new(&l, config).unwrap();
            let script: Vec<Option<[f32; 3]>> =
                samples.iter().zip(&stale).map(|(s, st)| if *st { None } else { Some(*s) }).collect();
            let n = script.len();
            let mut s = Script(script, 0);
            let mut a = Recorder::default();
            for t in 0..n {
                let _ = c.tick(t as u64, &mut s, &mut a);
            }
            for act in &a.0 {
                prop_assert!(act[0].is_finite() && act[0].abs() <= 1.0, "{:?}", act);
            }
        }
    }
}

#[test]
fn controller_drives_the_simulated_car_as_the_trainer_evaluates() {
    let blob = sample_blob();
    let mut p = Params::ZERO;
    let l = loaded(&mut p, &blob);
    let (states, reports, _) = sil_run(&l);
    let events = events(&reports);
    // The trainer's evaluation of the same blob: dcil-train's chain runner with the policy.
    let eval = chain_eval::run_loaded(&mut DubinsMaze::new(), &l);
    assert_eq!(events, eval.events);
    let bits = |v: &[[f32; 3]]| v.iter().map(|s| s.map(f32::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&states), bits(&eval.states));
}

/// The controller settings of the firmware (`firmware/src/bin/dcil-firmware.rs`): maze limits, no stale
/// samples tolerated, straight ahead as the safe action.
fn maze_config() -> ControllerConfig<STATE, ACTION> {
    ControllerConfig {
        limits: dcil_maze::policy::sensor_limits(),
        stale_budget: 0,
        safe_action: [0.0],
        timeout_rule: TimeoutRule::Continue,
        recovery: None,
    }
}

/// Runs the controller on the simulated car until the chain ends; returns the states read,
/// the tick reports and the skills reached.
fn sil_run<const HH1: usize, const HH2: usize, const NN: usize>(
    l: &LoadedPolicy<'_, STATE, GOAL, INPUT, HH1, HH2, ACTION, NN>,
) -> (
    Vec<[f32; STATE]>,
    Vec<dcil_runtime::TickReport<ACTION>>,
    usize,
) {
    let mut c =
        Controller::<'_, '_, STATE, GOAL, INPUT, HH1, HH2, ACTION, NN, 8>::new(l, maze_config())
            .unwrap();
    let mut plant = MazePlant::new(*l.skills.initial_state());
    let (mut states, mut reports) = (Vec::new(), Vec::new());
    dcil_runtime::closed_loop(
        &mut c,
        &mut plant,
        dcil_maze::policy::PERIOD_US,
        100_000,
        |_, p| states.push(p.state),
        |r, _| reports.push(*r.expect("the committed policy's ticks never fail")),
    );
    (states, reports, c.skills_reached())
}

fn events(reports: &[dcil_runtime::TickReport<ACTION>]) -> Vec<dcil_core::ChainEvent> {
    reports.iter().filter_map(|r| r.event).collect()
}

/// The lines the firmware prints for the committed policy (see `firmware/src/bin/`), made on
/// the host from the same controller, plant and hash: `ci.sh qemu` checks that the emulated
/// Cortex-M4F prints exactly these.
fn host_trace(blob: &[u8]) -> String {
    use std::fmt::Write as _;
    let mut p = dcil_maze::policy::Params::ZERO;
    let l = dcil_maze::policy::load_into(blob, &mut p).unwrap();
    let (_, reports, reached) = sil_run(&l);
    let mut out = dcil_tests::firmware_lines(&reports, reached);
    // The pushed episode: the same car pushed once (`dcil_maze::DEMO_PUSH`), chain recovery on.
    let pushed = demo_push_run(&l, Some(dcil_runtime::DEFAULT_RECOVERY));
    let mut hash = dcil_runtime::ActionHash::new();
    for r in &pushed {
        hash.add(&r.action);
        if let Some(dcil_core::ChainEvent::ReEntered { from, to }) = r.event {
            writeln!(out, "pushed event tick {} re-entered {from} {to}", r.tick).unwrap();
        }
    }
    if let Some(last) = pushed.last() {
        writeln!(out, "pushed ticks {} mode {:?}", pushed.len(), last.mode).unwrap();
    }
    writeln!(out, "pushed trace hash 0x{:016x}", hash.value()).unwrap();
    out
}

/// The firmware's pushed episode on the host: the car pushed by `dcil_maze::DEMO_PUSH`, the
/// chain with `recovery`, until it ends (at most 2,000 ticks); every tick's report.
fn demo_push_run(
    l: &dcil_maze::policy::Loaded<'_>,
    recovery: Option<dcil_core::Recovery>,
) -> Vec<dcil_runtime::TickReport<ACTION>> {
    let cfg = ControllerConfig {
        recovery,
        ..maze_config()
    };
    let mut c = dcil_maze::policy::Controller::<'_, '_, 8>::new(l, cfg).unwrap();
    let mut plant = MazePlant::new(*l.skills.initial_state());
    let mut reports = Vec::new();
    dcil_maze::plant::closed_loop(
        &mut c,
        &mut plant,
        2_000,
        |n, plant| {
            if n == dcil_maze::DEMO_PUSH.tick {
                plant.push(dcil_maze::DEMO_PUSH.delta);
            }
        },
        |r, _| reports.push(*r.expect("the committed policy's ticks never fail")),
    );
    reports
}

#[test]
fn the_committed_policy_gives_the_expected_trace_on_the_host() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let blob = &dcil_maze::committed::BLOB.0;
    let got = host_trace(blob);
    let want =
        std::fs::read_to_string(format!("{dir}/expected/qemu/maze.trace")).unwrap_or_default();
    assert_eq!(got, want, "tests/expected/qemu/maze.trace must be:\n{got}");
    // The controller and the trainer's chain runner agree on the committed policy too.
    let mut p = dcil_maze::policy::Params::ZERO;
    let l = dcil_maze::policy::load_into(blob, &mut p).unwrap();
    let (states, reports, _) = sil_run(&l);
    let events = events(&reports);
    let eval = chain_eval::run_loaded(&mut DubinsMaze::new(), &l);
    assert_eq!(events, eval.events);
    assert_eq!(states, eval.states);
    // The committed policy (`dcil train` at the defaults: demo 1, seed 1) drives the car
    // through the whole maze: zone 23, all 10 skills reached.
    let last_zone = states
        .iter()
        .map(|s| dcil_maze::dynamics::zone(s[0], s[1]))
        .max();
    assert_eq!(last_zone, Some(dcil_maze::dynamics::LAST_ZONE));
    assert_eq!(eval.skills_reached, 10);
    assert!(eval.chain_success);
}

#[test]
fn the_committed_int8_policy_gives_its_expected_trace_on_the_host() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let blob = &dcil_maze::committed::BLOB_INT8.0;
    let got = host_trace(blob);
    let want =
        std::fs::read_to_string(format!("{dir}/expected/qemu/maze-int8.trace")).unwrap_or_default();
    assert_eq!(
        got, want,
        "tests/expected/qemu/maze-int8.trace must be:\n{got}"
    );
    // The controller runs what the trainer's chain runner runs, with the int8 network.
    let mut p = dcil_maze::policy::Params::ZERO;
    let l = dcil_maze::policy::load_into(blob, &mut p).unwrap();
    assert!(matches!(l.policy.actor(), dcil_core::Actor::Int8(_)));
    let (states, reports, _) = sil_run(&l);
    let eval = chain_eval::run_loaded(&mut DubinsMaze::new(), &l);
    assert_eq!(events(&reports), eval.events);
    assert_eq!(states, eval.states);
}

#[test]
fn the_committed_policy_was_made_with_its_committed_settings() {
    let mut p = dcil_maze::policy::Params::ZERO;
    let l = dcil_maze::policy::load_into(&dcil_maze::committed::BLOB.0, &mut p).unwrap();
    let settings =
        dcil_train::config::TrainConfig::from_toml(dcil_maze::committed::SETTINGS).unwrap();
    assert_eq!(l.provenance.config_hash, settings.hash());
    assert_eq!(l.provenance.seed, settings.seed);
}

/// `dcil_maze::DEMO_PUSH`, the firmware's pushed episode: the committed policy's car, pushed
/// 0.3 in −x, reaches the end with chain recovery (one re-entry, onto the path the push put it
/// on), f32 and int8, and not with the paper's forward-only chain.
#[test]
fn the_demo_push_is_recovered_by_recovery_alone() {
    let mut p = dcil_maze::policy::Params::ZERO;
    let l = dcil_maze::policy::load_into(&dcil_maze::committed::BLOB.0, &mut p).unwrap();
    let with = demo_push_run(&l, Some(dcil_runtime::DEFAULT_RECOVERY));
    let reentries = with
        .iter()
        .filter(|r| matches!(r.event, Some(dcil_core::ChainEvent::ReEntered { .. })))
        .count();
    assert_eq!(
        (with.last().map(|r| r.mode), reentries),
        (Some(Mode::Done), 1)
    );
    assert_ne!(
        demo_push_run(&l, None).last().map(|r| r.mode),
        Some(Mode::Done)
    );
    let mut p8 = dcil_maze::policy::Params::ZERO;
    let l8 = dcil_maze::policy::load_into(&dcil_maze::committed::BLOB_INT8.0, &mut p8).unwrap();
    let with8 = demo_push_run(&l8, Some(dcil_runtime::DEFAULT_RECOVERY));
    assert_eq!(with8.last().map(|r| r.mode), Some(Mode::Done));
    assert_ne!(
        demo_push_run(&l8, None).last().map(|r| r.mode),
        Some(Mode::Done)
    );
}
