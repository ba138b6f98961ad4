use dcil_core::TimeoutRule;
use dcil_quad::QuadPlant;
use dcil_quad::env::Quad;
use dcil_quad::policy::{self, ACTION};
use dcil_runtime::{ControllerConfig, Mode, TickReport};
use dcil_train::chain_eval;

/// The controller settings of the firmware's quadrotor image (`firmware/src/bin/quad.rs`).
fn quad_config() -> ControllerConfig<{ policy::STATE }, ACTION> {
    ControllerConfig {
        limits: policy::sensor_limits(),
        stale_budget: 0,
        safe_action: [0.0, 0.0],
        timeout_rule: TimeoutRule::Stop,
        recovery: None,
    }
}

/// The firmware's flight on the host: the states read and every tick's report.
fn flight(l: &policy::Loaded<'_>) -> (Vec<[f32; policy::STATE]>, Vec<TickReport<ACTION>>, usize) {
    let mut c = policy::Controller::<'_, '_, 8>::new(l, quad_config()).unwrap();
    let mut plant = QuadPlant::new(*l.skills.initial_state());
    let (mut states, mut reports) = (Vec::new(), Vec::new());
    dcil_quad::plant::closed_loop(
        &mut c,
        &mut plant,
        10_000,
        |_, p| states.push(p.state),
        |r, _| reports.push(*r.expect("the committed policy's ticks never fail")),
    );
    (states, reports, c.skills_reached())
}

/// The lines the quadrotor image prints, made on the host from the same controller, plant and
/// hash: `ci.sh qemu` checks that every emulated board prints exactly these.
fn host_trace(blob: &[u8]) -> String {
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(blob, &mut p).unwrap();
    let (_, reports, reached) = flight(&l);
    dcil_tests::firmware_lines(&reports, reached)
}

fn check(blob: &[u8], trace: &str) {
    let dir = env!("CARGO_MANIFEST_DIR");
    let got = host_trace(blob);
    let want = std::fs::read_to_string(format!("{dir}/expected/qemu/{trace}")).unwrap_or_default();
    assert_eq!(got, want, "tests/expected/qemu/{trace} must be:\n{got}");
    // The controller flies what the trainer's chain runner flies.
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(blob, &mut p).unwrap();
    let (states, reports, _) = flight(&l);
    let eval = chain_eval::run_loaded(&mut Quad::new(), &l);
    let events: Vec<_> = reports.iter().filter_map(|r| r.event).collect();
    assert_eq!(events, eval.events);
    assert_eq!(states, eval.states);
    // Every goal in order, through every gate, and never into a wall.
    assert!(eval.chain_success && eval.strict(), "{trace}");
    assert_eq!(eval.skills_reached, l.skills.len());
    let last = states.last().unwrap();
    assert_eq!(
        dcil_quad::dynamics::zone(last[0]),
        dcil_quad::dynamics::LAST_ZONE
    );
    assert!(matches!(reports.last().unwrap().mode, Mode::Done));
}

#[test]
fn the_committed_quad_policy_flies_the_slalom_with_the_expected_trace() {
    check(&dcil_quad::committed::BLOB.0, "quad.trace");
}

#[test]
fn the_committed_int8_quad_policy_flies_it_too() {
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(&dcil_quad::committed::BLOB_INT8.0, &mut p).unwrap();
    assert!(matches!(l.policy.actor(), dcil_core::Actor::Int8(_)));
    check(&dcil_quad::committed::BLOB_INT8.0, "quad-int8.trace");
}

#[test]
fn the_committed_quad_policy_is_what_its_settings_train() {
    // The settings that made the committed blob are the quadrotor's defaults at demo 1, seed 1.
    let c = dcil_train::config::TrainConfig::from_toml(dcil_quad::committed::SETTINGS).unwrap();
    assert_eq!(c, dcil_quad::env::train_config());
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(&dcil_quad::committed::BLOB.0, &mut p).unwrap();
    assert_eq!(l.provenance.config_hash, c.hash());
    assert_eq!(l.provenance.seed, c.seed);
}

/// The committed flight with its sensor degraded ([`dcil_runtime::Degraded`]): the reports.
fn degraded_flight<const DL: usize>(sigma: [f32; policy::STATE]) -> Vec<TickReport<ACTION>> {
    use rand_core::SeedableRng;
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(&dcil_quad::committed::BLOB.0, &mut p).unwrap();
    let mut c = policy::Controller::<'_, '_, 8>::new(&l, quad_config()).unwrap();
    let mut plant = QuadPlant::new(*l.skills.initial_state());
    let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4_000_001);
    let mut sensor = dcil_runtime::Degraded::<_, _, { policy::STATE }, DL>::new(plant, rng, sigma);
    let mut reports = Vec::new();
    dcil_runtime::closed_loop_degraded(
        &mut c,
        &mut plant,
        &mut sensor,
        policy::PERIOD_US,
        2_000,
        |_, _| {},
        |r, _| reports.push(*r.expect("finite readings never fail a tick")),
    );
    reports
}

#[test]
fn the_degraded_sensor_in_the_loop_is_the_plain_one_without_noise_and_a_tick_late_breaks_the_chain()
{
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(&dcil_quad::committed::BLOB.0, &mut p).unwrap();
    let (_, plain, _) = flight(&l);
    assert_eq!(degraded_flight::<0>([0.0; policy::STATE]), plain);
    // What `dcil eval --delay 1` measures (results/noise-baseline), the controller shows too.
    let late = degraded_flight::<1>([0.0; policy::STATE]);
    assert_ne!(late.last().map(|r| r.mode), Some(Mode::Done));
    // Sensor noise of the robustness target: the controller runs, seeded.
    let sigma = [0.005, 0.005, 0.01, 0.01, 0.01, 0.01];
    assert_eq!(degraded_flight::<0>(sigma), degraded_flight::<0>(sigma));
    assert_ne!(degraded_flight::<0>(sigma), plain);
}

/// The committed flight a tick late, the controller predicting past the delay with the
/// quadrotor's dynamics ([`dcil_runtime::Predictor`]): the plain flight again, tick for tick
/// (an exact model predicts the state as it is), where without it the chain breaks.
#[test]
fn a_controller_that_predicts_past_a_tick_of_delay_flies_the_plain_flight() {
    use rand_core::SeedableRng;
    let mut p = policy::Params::ZERO;
    let l = policy::load_into(&dcil_quad::committed::BLOB.0, &mut p).unwrap();
    let (_, plain, _) = flight(&l);
    let mut c = policy::Controller::<'_, '_, 8>::new(&l, quad_config()).unwrap();
    let mut plant = QuadPlant::new(*l.skills.initial_state());
    let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4_000_001);
    let mut sensor =
        dcil_runtime::Degraded::<_, _, { policy::STATE }, 1>::new(plant, rng, [0.0; policy::STATE]);
    let predictor = core::cell::Cell::new(dcil_runtime::Predictor::<_, _, 4>::new(1).unwrap());
    let mut reports = Vec::new();
    dcil_runtime::closed_loop_predicted(
        &mut c,
        &mut plant,
        &mut sensor,
        &predictor,
        |s: &mut [f32; policy::STATE], a: &[f32; ACTION]| {
            dcil_quad::dynamics::step(s, *a);
        },
        policy::PERIOD_US,
        2_000,
        |_, _| {},
        |r, _| reports.push(*r.expect("finite readings never fail a tick")),
    );
    assert_eq!(reports, plain);
    assert_eq!(reports.last().map(|r| r.mode), Some(Mode::Done));
}
