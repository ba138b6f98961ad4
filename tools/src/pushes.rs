//! `dcil eval POLICY --pushes K`: the maze policy in simulation in the loop (dcil-runtime's
//! controller driving the simulated car, as on the MCU) with the car pushed K times per run — a
//! random displacement and heading change at random ticks — with the paper's forward-only chain
//! and with chain recovery ([`dcil_core::Recovery`]), on the same pushes.

use dcil_core::{Recovery, TimeoutRule};
use dcil_maze::MazePlant;
use dcil_maze::dynamics;
use dcil_maze::policy::{self, Params};
use dcil_runtime::{ControllerConfig, Mode};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use dcil_train::rng::{below, uniform_f32};

/// The pushes of an experiment.
#[derive(Debug, Clone, Copy)]
pub struct PushPlan {
    /// Runs.
    pub runs: u64,
    /// Pushes per run.
    pub pushes: u32,
    /// Seed of run r's pushes: `seed + r`.
    pub seed: u64,
    /// Largest displacement (uniform in the disc of this radius).
    pub radius: f32,
    /// Largest heading change (uniform in ±this, radians).
    pub turn: f32,
}

/// One variant's tally.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Runs whose chain reached its last goal.
    pub done: u64,
    /// Runs whose car was in the last zone (23) at the end.
    pub at_end: u64,
    /// Re-entries over all runs.
    pub reentries: u64,
    /// Runs that ended with the car against a wall (it has not moved in its last 10 ticks:
    /// the maze refuses every motion into a wall, so such a car stays there).
    pub stuck: u64,
    /// Pushes applied (a push that would put the car in a wall or through one is drawn again,
    /// up to 16 times, else left out).
    pub pushes: u64,
    /// Runs a push left with no escape ([`escapable`]): no steering keeps the car off the walls
    /// for the next [`ESCAPE_TICKS`] ticks, so no policy and no chain rule brings such a run
    /// home. The runs without are the physical limit of what reaches the end.
    pub doomed: u64,
}

/// The ticks a pushed car must be able to stay off the walls for to count as escapable (2 m
/// of travel at 0.2 a tick; the car's turning radius is 0.5 and a corridor 0.8 wide).
pub const ESCAPE_TICKS: u32 = 10;

/// The steerings [`escapable`] tries each tick, straight first.
const ESCAPE_STEERS: [f32; 5] = [0.0, 1.0, -1.0, 0.5, -0.5];

/// Whether some steering, one of [`ESCAPE_STEERS`] each tick, keeps the car off every wall for
/// `ticks` ticks from `state` (a tick with a rejected substep is a wall). A depth-first search
/// that stops at the first such path.
pub fn escapable(state: [f32; 3], ticks: u32) -> bool {
    if ticks == 0 {
        return true;
    }
    ESCAPE_STEERS.iter().any(|&a| {
        let mut s = state;
        dynamics::step(&mut s, a) == dynamics::SUBSTEPS && escapable(s, ticks - 1)
    })
}

/// Ticks at most per run (the unpushed chain takes about 100).
const MAX_TICKS: u32 = 2_000;

/// One run: the pushes of `rng` at ticks drawn in [5, 90), the controller until the chain ends.
fn run(
    loaded: &policy::Loaded<'_>,
    recovery: Option<Recovery>,
    plan: &PushPlan,
    seed: u64,
    tally: &mut Tally,
) -> Result<(), String> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut at: Vec<u32> = (0..plan.pushes)
        .map(|_| 5 + below(&mut rng, 85) as u32)
        .collect();
    at.sort_unstable();
    let cfg = ControllerConfig {
        limits: policy::sensor_limits(),
        stale_budget: 0,
        safe_action: [0.0],
        timeout_rule: TimeoutRule::Continue,
        recovery,
    };
    let mut ctl = policy::Controller::<'_, '_, 8>::new(loaded, cfg).map_err(|e| e.to_string())?;
    let mut plant = MazePlant::new(*loaded.skills.initial_state());
    let (mut still, mut last) = (0u32, plant.state);
    let (mut pushes, mut reentries, mut doomed) = (0u64, 0u64, false);
    let (_, mode) = dcil_maze::plant::closed_loop(
        &mut ctl,
        &mut plant,
        MAX_TICKS,
        |n, plant| {
            for _ in at.iter().filter(|t| **t == n) {
                pushes += u64::from(push(&mut plant.state, plan, &mut rng));
                doomed |= !escapable(plant.state, ESCAPE_TICKS);
            }
        },
        |r, plant| {
            let again =
                r.is_some_and(|r| matches!(r.event, Some(dcil_core::ChainEvent::ReEntered { .. })));
            reentries += u64::from(again);
            still = if plant.state[..2] == last[..2] {
                still + 1
            } else {
                0
            };
            last = plant.state;
        },
    );
    tally.pushes += pushes;
    tally.reentries += reentries;
    tally.doomed += u64::from(doomed);
    tally.stuck += u64::from(still >= 10);
    tally.done += u64::from(mode == Mode::Done);
    tally.at_end += u64::from(dynamics::zone(plant.state[0], plant.state[1]) == 23);
    Ok(())
}

/// Displaces the car by at most `radius` and turns it by at most `turn`; a place in or
/// through a wall is drawn again. Whether a push was applied.
fn push(state: &mut [f32; 3], plan: &PushPlan, rng: &mut Xoshiro256PlusPlus) -> bool {
    for _ in 0..16 {
        let r = plan.radius * libm::sqrtf(uniform_f32(rng));
        let a = std::f32::consts::TAU * uniform_f32(rng);
        let to = [state[0] + r * libm::cosf(a), state[1] + r * libm::sinf(a)];
        let th = state[2] + plan.turn * (2.0 * uniform_f32(rng) - 1.0);
        if dynamics::motion_is_valid([state[0], state[1]], to)
            && dynamics::wall_distance(to[0], to[1]) > 0.05
            && th.abs() <= std::f32::consts::TAU
        {
            *state = [to[0], to[1], th];
            return true;
        }
    }
    false
}

/// The tallies of the forward-only chain and of the chain with `recovery`, on the same pushes.
pub fn compare(
    bytes: &[u8],
    plan: &PushPlan,
    recovery: Recovery,
) -> Result<(Tally, Tally), String> {
    if !recovery.is_valid() {
        return Err("--track-radius must be finite and positive and --hold at least 1".to_string());
    }
    let mut params = Params::ZERO;
    let loaded = policy::load_into(bytes, &mut params).map_err(|e| e.to_string())?;
    let (mut plain, mut with) = (Tally::default(), Tally::default());
    for r in 0..plan.runs {
        let seed = plan.seed.wrapping_add(r);
        run(&loaded, None, plan, seed, &mut plain)?;
        run(&loaded, Some(recovery), plan, seed, &mut with)?;
    }
    Ok((plain, with))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_car_facing_a_wall_it_cannot_turn_away_from_has_no_escape() {
        // The demonstrations' start, heading along the first corridor.
        assert!(escapable([0.6, 0.5, 0.0], ESCAPE_TICKS));
        // 0.15 from the outer wall's centre line, heading straight at it: the first move hits.
        assert!(!escapable([0.15, 2.5, std::f32::consts::PI], ESCAPE_TICKS));
        // 0.45 from it: a half turn of radius 0.5 does not fit either.
        assert!(!escapable([0.45, 2.5, std::f32::consts::PI], ESCAPE_TICKS));
        // Zero ticks ask nothing.
        assert!(escapable([0.15, 2.5, std::f32::consts::PI], 0));
    }
}
