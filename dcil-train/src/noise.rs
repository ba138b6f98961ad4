//! The noise model (`docs/robustness.md`): what the real world adds to the exact simulator, its
//! parts named. `dcil eval` measures a blob under it, every `dcil train` its exported policies,
//! and the trainer's robust stop rule ([`DcilConfig::robust_runs`]) its policy while it trains:
//! one definition, one engine ([`noisy_run`]).
//!
//! [`DcilConfig::robust_runs`]: crate::dcil::DcilConfig::robust_runs

use std::cell::RefCell;
use std::collections::VecDeque;

use dcil_core::{GoalKind, GoalSpace, SkillTable, TimeoutRule};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::chain_eval::{ChainRun, run_chain_here};
use crate::env::GoalEnv;
use crate::rng::{fill_normal, uniform_f32};

/// The noise of a chained run. Run r draws from seed + r; the actuator's draws from one stream
/// and the sensor's and the start's from another, so one part's draws do not depend on the
/// others'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Actuator error: uniform in [−amp, amp] on every action, clamped to the bounds.
    pub amp: f32,
    /// Sensor noise: Gaussian, this std on each state coordinate the goal space reads
    /// (the maze's and the quadrotor's positions).
    pub goal_sigma: f32,
    /// Sensor noise: Gaussian, this std on every other state coordinate (the maze's heading).
    pub state_sigma: f32,
    /// Sensor delay: the controller sees the reading of this many ticks before (the start
    /// state until then).
    pub delay: u32,
    /// A perturbed start: Gaussian, this std on each goal-space coordinate of the start state.
    pub start_sigma: f32,
    /// A perturbed start: the environment's own perturbation of its start, at this scale
    /// ([`GoalEnv::perturb_start`]; 0: none).
    pub start_perturb: f32,
    /// The controller predicts past the sensor's delay with the environment's own model of a
    /// tick ([`GoalEnv::model_step`], [`dcil_runtime::Predictor`]), through the actions it
    /// commanded (not the ones the actuator's error made of them).
    pub predict: bool,
    /// Runs.
    pub runs: u64,
    /// The first run's seed.
    pub seed: u64,
}

/// The longest sensor delay a [`Noise`] takes, in ticks.
pub const MAX_DELAY: u32 = 1_000;

/// The longest sensor delay [`Noise::predict`] predicts past, in ticks.
pub const MAX_PREDICTED_DELAY: usize = 16;

impl Noise {
    /// What every `dcil train` measures its exported policies under (issue 32's target): ±0.01
    /// actuator error, sensor σ 0.005 on the goal coordinates and 0.01 on the rest, 100 runs
    /// from noise seed 3,000,001 (no setting saw them).
    pub const ROBUSTNESS: Self = Self {
        amp: 0.01,
        goal_sigma: 0.005,
        state_sigma: 0.01,
        delay: 0,
        start_sigma: 0.0,
        start_perturb: 0.0,
        predict: false,
        runs: 100,
        seed: 3_000_001,
    };

    /// Refuses a part no run can use, naming its `dcil eval` flag.
    pub fn check(&self) -> Result<(), String> {
        for (flag, v) in [
            ("--action-noise", self.amp),
            ("--goal-noise", self.goal_sigma),
            ("--state-noise", self.state_sigma),
            ("--start-noise", self.start_sigma),
            ("--start-perturb", self.start_perturb),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{flag} must be finite and at least 0"));
            }
        }
        if self.delay > MAX_DELAY {
            return Err(format!("--delay is at most {MAX_DELAY} ticks"));
        }
        Ok(())
    }

    /// [`Noise::check`], and that `env` has what the noise perturbs.
    pub fn check_in<E, const S: usize, const G: usize, const A: usize>(
        &self,
        env: &E,
    ) -> Result<(), String>
    where
        E: GoalEnv<S, G, A>,
    {
        self.check()?;
        if self.predict {
            let mut s = *env.state();
            if !E::model_step(&mut s, &[0.0; A]) {
                return Err(
                    "--predict: this environment has no model of a tick to predict with".to_owned(),
                );
            }
            if self.delay as usize > MAX_PREDICTED_DELAY {
                return Err(format!(
                    "--predict: a delay of at most {MAX_PREDICTED_DELAY} ticks"
                ));
            }
        }
        if self.start_perturb > 0.0 && env.start_perturbation().is_none() {
            return Err(
                "--start-perturb: this environment has no start perturbation of its own (its state is the whole simulator state: --start-noise moves its start)".to_owned(),
            );
        }
        Ok(())
    }

    /// The noise as a phrase ("action noise ±0.01, sensor noise σ 0.005 (goal coordinates) /
    /// 0.01 (the rest)").
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        let sensed = self.goal_sigma > 0.0 || self.state_sigma > 0.0;
        // Actuator error alone, even at 0, is named as `--action-noise` always named it.
        let started = self.start_sigma > 0.0 || self.start_perturb > 0.0;
        if self.amp > 0.0 || !(sensed || self.delay > 0 || started) {
            parts.push(format!("action noise ±{}", self.amp));
        }
        if sensed {
            parts.push(format!(
                "sensor noise σ {} (goal coordinates) / {} (the rest)",
                self.goal_sigma, self.state_sigma
            ));
        }
        if self.delay > 0 {
            parts.push(format!("a sensor {} tick(s) late", self.delay));
        }
        if self.predict {
            parts.push("predicted past the delay".to_owned());
        }
        if self.start_sigma > 0.0 {
            parts.push(format!("start σ {}", self.start_sigma));
        }
        if self.start_perturb > 0.0 {
            parts.push(format!("start perturbed ×{}", self.start_perturb));
        }
        parts.join(", ")
    }
}

/// Which state coordinates the goal space reads.
pub fn goal_coordinates<const S: usize, const G: usize>(space: &GoalSpace<S, G>) -> [bool; S] {
    coordinates_where(space, |_| true)
}

/// Which state coordinates the goal space reads as dimensions `keep` accepts.
fn coordinates_where<const S: usize, const G: usize>(
    space: &GoalSpace<S, G>,
    keep: impl Fn(GoalKind) -> bool,
) -> [bool; S] {
    let mut read = [false; S];
    for d in space.dims().iter().filter(|d| keep(d.kind)) {
        if let Some(g) = read.get_mut(usize::from(d.index)) {
            *g = true;
        }
    }
    read
}

/// Which state coordinates are the goal space's flags (read exactly: a sensor's contact is not
/// a noisy position).
pub fn flag_coordinates<const S: usize, const G: usize>(space: &GoalSpace<S, G>) -> [bool; S] {
    coordinates_where(space, |k| k == GoalKind::Flag)
}

/// Run `r` of `noise` (its seed `noise.seed + r`): the skills of `table` chained in `env` from
/// their initial state (perturbed) under `rule`, `policy(seen, goal)` acting in env units on
/// what the sensor reads, its action then disturbed and clamped to `env`'s bounds. Whether a
/// run is strict does not depend on `rule` (without a timeout the rules run the same ticks);
/// [`TimeoutRule::Stop`] ends a run that is not at its first timeout.
pub fn noisy_run<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    noise: &Noise,
    r: u64,
    rule: TimeoutRule,
    mut policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let in_goal = goal_coordinates(space);
    let flags = flag_coordinates(space);
    let sigma: [f32; S] = std::array::from_fn(|i| {
        if flags[i] || env.exact_coordinate(i) {
            0.0
        } else if in_goal[i] {
            noise.goal_sigma
        } else {
            noise.state_sigma
        }
    });
    let sensed = sigma.iter().any(|&s| s > 0.0) || noise.delay > 0;
    let bounds = *env.action_bounds();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(noise.seed.wrapping_add(r));
    // The sensor's and the start's draws: a stream of their own.
    let mut world =
        Xoshiro256PlusPlus::seed_from_u64(noise.seed.wrapping_add(r) ^ 0x5E45_0000_0000_0000);
    let mut start = *table.initial_state();
    if noise.start_sigma > 0.0 {
        let mut z = [0.0f32; S];
        fill_normal(&mut world, &mut z);
        for ((s, z), g) in start.iter_mut().zip(z).zip(in_goal) {
            if g {
                *s += noise.start_sigma * z;
            }
        }
    }
    env.reset_to(&start);
    if noise.start_perturb > 0.0 {
        // Refused before any run where the environment has none (`Noise::check_in`).
        let _ = env.perturb_start(noise.start_perturb, &mut world);
    }
    let mut late = VecDeque::with_capacity(noise.delay as usize + 1);
    // The controller's commanded actions, which its predictor rolls a late reading through
    // (refused where the delay is above its capacity: `Noise::check_in`).
    let predictor = RefCell::new(
        dcil_runtime::Predictor::<S, A, MAX_PREDICTED_DELAY>::new(noise.delay as usize)
            .filter(|_| noise.predict),
    );
    run_chain_here(
        env,
        table,
        space,
        rule,
        |s| {
            if !sensed {
                return *s;
            }
            let mut seen = *s;
            let mut z = [0.0f32; S];
            fill_normal(&mut world, &mut z);
            for ((v, z), sd) in seen.iter_mut().zip(z).zip(sigma) {
                *v += sd * z;
            }
            late.push_back(seen);
            if late.len() > noise.delay as usize + 1 {
                late.pop_front();
            }
            let reading = late.front().copied().unwrap_or(seen);
            match &*predictor.borrow() {
                Some(p) => p.predict(&reading, |s, a| {
                    E::model_step(s, a);
                }),
                None => reading,
            }
        },
        |s, g| {
            let mut a = policy(s, g);
            if let Some(p) = predictor.borrow_mut().as_mut() {
                let mut commanded = a;
                for ((c, lo), hi) in commanded.iter_mut().zip(bounds.low()).zip(bounds.high()) {
                    *c = c.clamp(*lo, *hi);
                }
                p.record(&commanded);
            }
            for ((a, lo), hi) in a.iter_mut().zip(bounds.low()).zip(bounds.high()) {
                let u = 2.0 * uniform_f32(&mut rng) - 1.0;
                *a = (*a + noise.amp * u).clamp(*lo, *hi);
            }
            a
        },
    )
}

/// Strict chains of `noise.runs` runs ([`noisy_run`]) in `env`, each ended at its first
/// timeout.
pub fn strict_chains<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    noise: &Noise,
    mut policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> u64
where
    E: GoalEnv<S, G, A>,
{
    (0..noise.runs)
        .map(|r| {
            u64::from(
                noisy_run(env, table, space, noise, r, TimeoutRule::Stop, &mut policy).strict(),
            )
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use dcil_core::{ActionBounds, GoalDim, Skill};
    use rand_core::Rng;

    use super::*;

    /// A point on a line with a contact flag (state: position, flag, a sensor it reads exactly;
    /// goal: position and flag), and a start perturbation of its own.
    struct Flagged {
        state: [f32; 3],
        space: GoalSpace<3, 2>,
        bounds: ActionBounds<1>,
    }

    impl Flagged {
        fn new() -> Self {
            Self {
                state: [0.0; 3],
                space: GoalSpace::new([GoalDim::position(0), GoalDim::flag(1)]).unwrap(),
                bounds: ActionBounds::UNIT,
            }
        }
    }

    impl GoalEnv<3, 2, 1> for Flagged {
        const POLICY_HIDDEN: [usize; 2] = [8, 8];
        fn goal_space(&self) -> &GoalSpace<3, 2> {
            &self.space
        }
        fn action_bounds(&self) -> &ActionBounds<1> {
            &self.bounds
        }
        fn reset_to(&mut self, state: &[f32; 3]) {
            self.state = *state;
        }
        fn step(&mut self, action: &[f32; 1]) {
            self.state[0] += 0.1 * action[0];
        }
        fn state(&self) -> &[f32; 3] {
            &self.state
        }
        fn start_perturbation(&self) -> Option<&'static str> {
            Some("the point ±0.5")
        }
        fn perturb_start(&mut self, scale: f32, rng: &mut impl Rng) -> bool {
            self.state[0] += scale * (uniform_f32(rng) - 0.5);
            true
        }
        fn exact_coordinate(&self, i: usize) -> bool {
            i == 2
        }
    }

    fn table() -> SkillTable<3, 2, 1> {
        SkillTable::new(&[Skill {
            start: [0.0, 1.0, 7.0],
            goal: [1.0, 1.0],
            eps: 0.05,
            budget: 20,
        }])
        .unwrap()
    }

    fn none() -> Noise {
        Noise {
            amp: 0.0,
            goal_sigma: 0.0,
            state_sigma: 0.0,
            ..Noise::ROBUSTNESS
        }
    }

    #[test]
    fn sensor_noise_leaves_flags_and_exact_coordinates_alone() {
        let (mut env, t) = (Flagged::new(), table());
        let space = env.space;
        let noise = Noise {
            goal_sigma: 0.1,
            state_sigma: 0.1,
            ..none()
        };
        let mut seen = Vec::new();
        let run = noisy_run(
            &mut env,
            &t,
            &space,
            &noise,
            0,
            TimeoutRule::Continue,
            |s, _| {
                seen.push(*s);
                [1.0]
            },
        );
        assert_eq!(run.states.len(), seen.len() + 1);
        assert!(seen.iter().all(|s| s[1] == 1.0 && s[2] == 7.0), "{seen:?}");
        // The position is read with noise.
        assert!(seen.iter().zip(&run.states).any(|(s, t)| s[0] != t[0]));
    }

    #[test]
    fn a_start_perturbation_is_the_environments_and_refused_where_it_has_none() {
        let (mut env, t) = (Flagged::new(), table());
        let space = env.space;
        let noise = Noise {
            start_perturb: 1.0,
            ..none()
        };
        assert_eq!(noise.check_in(&env), Ok(()));
        let starts: Vec<f32> = (0..4)
            .map(|r| {
                noisy_run(
                    &mut env,
                    &t,
                    &space,
                    &noise,
                    r,
                    TimeoutRule::Continue,
                    |_, _| [0.0],
                )
                .states[0][0]
            })
            .collect();
        assert!(
            starts.iter().all(|x| x.abs() <= 0.5 && *x != 0.0),
            "{starts:?}"
        );
        assert_ne!(starts[0], starts[1]);
        // The same seed, the same start; scale 0 is the start itself.
        let again = noisy_run(
            &mut env,
            &t,
            &space,
            &noise,
            0,
            TimeoutRule::Continue,
            |_, _| [0.0],
        );
        assert_eq!(again.states[0][0], starts[0]);
        let exact = noisy_run(
            &mut env,
            &t,
            &space,
            &none(),
            0,
            TimeoutRule::Continue,
            |_, _| [0.0],
        );
        assert_eq!(exact.states[0], [0.0, 1.0, 7.0]);
        let e = noise.check_in(&crate::env::PointMass::new()).unwrap_err();
        assert!(e.contains("--start-perturb"), "{e}");
        assert!(
            Noise {
                start_perturb: f32::NAN,
                ..none()
            }
            .check()
            .is_err()
        );
    }
}
