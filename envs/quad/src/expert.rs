//! The scripted pilot: seeded slalom flights, the quadrotor's demonstrations.
//!
//! A cascade flown at the policy's own rate (one command per 0.1 s control step, so every
//! demonstrated step is one the policy can take): waypoints before and after each gate at a
//! height inside its opening, a velocity towards the next waypoint, the tilt and thrust that
//! accelerate to it, and a tilt loop that commands the rotor difference. The seed moves each
//! gate's crossing height within the opening and sets the cruise speed.

use dcil_train::demo::Demo;
use rand_core::SeedableRng;

use crate::dynamics::{self, DRAG, G, GATES, TORQUE};
use crate::policy::STATE;

/// How far before and after a gate the pilot lines up (m).
const LINE_UP: f32 = 0.3;
/// Within this of a waypoint the pilot takes the next one (m).
const PASS_RADIUS: f32 = 0.2;
/// The most steps a flight may take.
const MAX_STEPS: usize = 600;

/// Why the pilot found no flight.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ExpertError {
    /// The flight bumped into a wall at this step.
    Bumped(usize),
    /// It did not settle at the finish within the step limit.
    NotFinished,
}

impl std::fmt::Display for ExpertError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Bumped(n) => write!(f, "the scripted pilot bumped into a wall at step {n}"),
            Self::NotFinished => {
                write!(f, "the scripted pilot did not finish in {MAX_STEPS} steps")
            }
        }
    }
}

impl std::error::Error for ExpertError {}

/// The pilot's waypoints and cruise speed for `seed`.
fn plan(seed: u64) -> (Vec<[f32; 2]>, f32) {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x9A4D_0000_0000_0000);
    let mut waypoints = Vec::new();
    for g in &GATES {
        // Anywhere in the middle 40 % of the opening.
        let z = g.centre()
            + 0.2 * (g.high - g.low) * (2.0 * dcil_train::rng::uniform_f32(&mut rng) - 1.0);
        waypoints.push([g.x - LINE_UP, z]);
        waypoints.push([g.x + LINE_UP, z]);
    }
    waypoints.push(dynamics::FINISH);
    let speed = 0.8 + 0.4 * dcil_train::rng::uniform_f32(&mut rng);
    (waypoints, speed)
}

/// The pilot's command in `s` flying towards `target` at `speed` (slowing to stop at the
/// finish when `last`).
fn command(s: &[f32; STATE], target: [f32; 2], speed: f32, last: bool) -> [f32; 2] {
    let [x, z, th, vx, vz, om] = *s;
    let (dx, dz) = (target[0] - x, target[1] - z);
    let d = libm::hypotf(dx, dz).max(1e-6);
    let v = if last { (1.5 * d).min(speed) } else { speed };
    let (wx, wz) = (v * dx / d, v * dz / d);
    // The acceleration towards that velocity, and the thrust vector that gives it.
    let (ax, az) = (2.5 * (wx - vx) + DRAG * vx, 2.5 * (wz - vz) + DRAG * vz + G);
    let tilt = libm::atan2f(ax, az.max(0.1)).clamp(-0.6, 0.6);
    let thrust = (az / libm::cosf(tilt)).clamp(0.0, 2.0 * G);
    // The tilt loop: the rotor difference whose tilt acceleration closes on `tilt`.
    let alpha = 12.0 * (tilt - th) - 5.0 * om + dynamics::ANGULAR_DRAG * om;
    let diff = alpha / TORQUE;
    let t1 = 0.5 * (thrust + diff);
    let t2 = 0.5 * (thrust - diff);
    [t1, t2].map(|t| (2.0 * t / G - 1.0).clamp(-1.0, 1.0))
}

/// The demonstration of `seed`: the states of one slalom flight from
/// [`dynamics::START`], one per control step, ending settled at [`dynamics::FINISH`].
pub fn demo(seed: u64) -> Result<Demo<STATE>, ExpertError> {
    let (waypoints, speed) = plan(seed);
    let mut s = dynamics::START;
    let mut states = vec![s];
    let mut next = 0;
    for n in 0..MAX_STEPS {
        let last = next + 1 == waypoints.len();
        let target = waypoints[next];
        let d = libm::hypotf(target[0] - s[0], target[1] - s[1]);
        if last && d < 0.05 && libm::hypotf(s[3], s[4]) < 0.1 {
            return Ok(Demo { states });
        }
        if !last && d < PASS_RADIUS {
            next += 1;
            continue;
        }
        let u = command(&s, target, speed, last);
        if dynamics::step(&mut s, u) > 0 {
            return Err(ExpertError::Bumped(n));
        }
        states.push(s);
    }
    Err(ExpertError::NotFinished)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pilot_flies_every_seed_through_every_gate_to_the_finish() {
        for seed in 1..=20 {
            let d = demo(seed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            crate::env::check_demo(&d).unwrap();
            let last = d.states.last().unwrap();
            assert_eq!(dynamics::zone(last[0]), dynamics::LAST_ZONE);
            assert!(libm::hypotf(last[0] - 5.5, last[1] - 1.0) < 0.05);
            // It really went through the openings: at each gate's x, z was inside it.
            for g in &GATES {
                let at = d
                    .states
                    .windows(2)
                    .find(|w| w[0][0] <= g.x && w[1][0] > g.x)
                    .unwrap();
                assert!(at[0][1] > g.low && at[0][1] < g.high, "seed {seed}");
            }
            assert!(
                d.states.len() > 40 && d.states.len() < 300,
                "{}",
                d.states.len()
            );
        }
        assert_eq!(demo(3), demo(3));
        assert_ne!(demo(3), demo(4));
    }
}
