//! Chained evaluation: the skills run one after the other through dcil-core's
//! [`SkillChain`], as the exported blob runs them on the device. The trainer evaluates its
//! deterministic policy this way, and the tools and tests run a loaded blob the same way.

use dcil_core::{ChainEvent, ChainState, GoalSpace, SkillChain, SkillTable, TimeoutRule};

use crate::codec::InputCodec;
use crate::env::GoalEnv;
use crate::norm::RunningNorm;
use crate::sac::Sac;

/// One chained run of the skills.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRun<const S: usize> {
    /// Every state read by the controller, in order (the initial state first).
    pub states: Vec<[f32; S]>,
    /// The chain's events.
    pub events: Vec<ChainEvent>,
    /// Skills whose goal was reached.
    pub skills_reached: usize,
    /// Whether the last skill's goal was reached.
    pub chain_success: bool,
    /// Whether the chain reached the last goal and the environment's task is done at the end
    /// ([`GoalEnv::task_done_at_end`]): what training calls a full chain.
    pub task_done: bool,
    /// Highest zone of any state (0 when the task has no zones).
    pub max_zone: u8,
}

impl<const S: usize> ChainRun<S> {
    /// A strict full chain: the task done with every goal reached in order, none after a
    /// timeout. (With [`TimeoutRule::Continue`] a chain goes on after a timeout and can still
    /// reach the last goal: a full chain, but not a strict one. Without a timeout the two rules
    /// run the same ticks.)
    pub fn strict(&self) -> bool {
        self.task_done
            && !self
                .events
                .iter()
                .any(|e| matches!(e, ChainEvent::SkillTimedOut { .. }))
    }
}

/// Chains the skills of `table` from its initial state: one tick reads the state, steps the
/// chain, and applies `policy(state, goal)` scaled to the action bounds.
pub fn run_chain<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    rule: TimeoutRule,
    policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    run_chain_observed(
        env,
        table,
        space,
        rule,
        table.initial_state(),
        |s| *s,
        policy,
    )
}

/// [`run_chain`] as a controller with a sensor runs it: from `start`, each tick the chain and
/// `policy` see `observe(state)` (sensor noise, a delay), not the state. The run records the
/// true states, and the task is judged on the true last state.
pub fn run_chain_observed<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    rule: TimeoutRule,
    start: &[f32; S],
    observe: impl FnMut(&[f32; S]) -> [f32; S],
    policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    env.reset_to(start);
    run_chain_here(env, table, space, rule, observe, policy)
}

/// [`run_chain_observed`] from where `env` is now (a start it was reset to and moved from).
pub fn run_chain_here<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    space: &GoalSpace<S, G>,
    rule: TimeoutRule,
    mut observe: impl FnMut(&[f32; S]) -> [f32; S],
    mut policy: impl FnMut(&[f32; S], &[f32; G]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let mut chain = SkillChain::new(table, space, rule);
    let mut run = ChainRun {
        states: Vec::new(),
        events: vec![chain.start()],
        skills_reached: 0,
        chain_success: false,
        task_done: false,
        max_zone: 0,
    };
    loop {
        let s = *env.state();
        run.states.push(s);
        run.max_zone = run.max_zone.max(env.zone(&s).unwrap_or(0));
        let seen = observe(&s);
        let step = chain.step(&space.project(&seen));
        run.events.extend(step.event);
        let Some((_, skill)) = step.active else { break };
        let a = policy(&seen, &skill.goal);
        env.step(&a);
    }
    run.skills_reached = chain.reached_count();
    run.chain_success = chain.state() == ChainState::Done;
    // The environment is where the last recorded state left it.
    run.task_done = run.chain_success && env.task_done_at_end();
    run
}

/// Chains a loaded blob's skills in `env` with its own policy (dcil-core's inference): the
/// "trainer's evaluation of a blob" the runtime and the firmware are compared with.
pub fn run_loaded<
    E,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    env: &mut E,
    loaded: &dcil_core::format::LoadedPolicy<'_, S, G, IN, H1, H2, A, N>,
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    run_chain(
        env,
        &loaded.skills,
        &loaded.goal_space,
        TimeoutRule::Continue,
        |s, g| {
            let mut a = [0.0; A];
            loaded.policy.act_into(s, g, &mut scratch, &mut a);
            a
        },
    )
}

/// The chained run of the trainer's deterministic policy (bit for bit the exported one).
pub fn evaluate<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    rule: TimeoutRule,
    sac: &mut Sac,
    norm: &RunningNorm,
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    evaluate_seen(env, table, codec, rule, sac, norm, |_, _| {})
}

/// The raw `[state, goal]` input of every tick of the deterministic policy's chained run (a
/// skill that runs out of its budget hands over to the next): what an int8 form calibrated on
/// the chain ([`Int8Calibration::Chain`](crate::dcil::Int8Calibration)) sees.
pub fn chain_rows<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    sac: &mut Sac,
    norm: &RunningNorm,
) -> Vec<f32>
where
    E: GoalEnv<S, G, A>,
{
    let mut rows = Vec::new();
    evaluate_seen(
        env,
        table,
        codec,
        TimeoutRule::Continue,
        sac,
        norm,
        |s, g| {
            rows.extend_from_slice(s);
            rows.extend_from_slice(g);
        },
    );
    rows
}

/// [`evaluate`], with `seen` given each tick's raw state and goal.
fn evaluate_seen<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    rule: TimeoutRule,
    sac: &mut Sac,
    norm: &RunningNorm,
    seen: impl FnMut(&[f32; S], &[f32; G]),
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let bounds = *env.action_bounds();
    run_normalised(env, table, codec, rule, norm, seen, |obs| {
        let mut a = [0.0f32; A];
        sac.act_deterministic(obs, &mut a);
        bounds.scale(&a)
    })
}

/// [`run_chain`] with `act` given the normalised, encoded input of each tick (and `seen` its
/// raw state and goal).
fn run_normalised<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    rule: TimeoutRule,
    norm: &RunningNorm,
    mut seen: impl FnMut(&[f32; S], &[f32; G]),
    mut act: impl FnMut(&[f32]) -> [f32; A],
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let mut x = vec![0.0f32; S + G];
    let mut obs = vec![0.0f32; S + G];
    run_chain(env, table, &codec.space, rule, |s, g| {
        seen(s, g);
        codec.write(s, g, &mut x);
        norm.normalize(&x, &mut obs);
        act(&obs)
    })
}

/// The chained run of an int8 actor (bit for bit its int8 blob's).
pub fn evaluate_int8<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    rule: TimeoutRule,
    q: &crate::quant::Int8Actor,
    norm: &RunningNorm,
) -> ChainRun<S>
where
    E: GoalEnv<S, G, A>,
{
    let bounds = *env.action_bounds();
    run_normalised(
        env,
        table,
        codec,
        rule,
        norm,
        |_, _| {},
        |obs| {
            let mut pre = [0.0f32; A];
            q.forward(obs, &mut pre);
            let mut a = [0.0f32; A];
            bounds.squash(&pre, &mut a);
            a
        },
    )
}

/// One skill run alone from its own start with the deterministic policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkillAlone {
    /// Its goal was reached within its budget.
    pub reached: bool,
    /// Control steps taken.
    pub ticks: usize,
    /// Euclidean distance of the last state's continuous goal coordinates to the goal's.
    pub distance: f32,
    /// The last state's flags equal the goal's.
    pub flags_match: bool,
}

/// Each skill of `table` alone, from its start, with the trainer's deterministic policy: which
/// skills the policy has learnt, whether or not the chain gets to them.
pub fn each_skill_alone<E, const S: usize, const G: usize, const A: usize, const N: usize>(
    env: &mut E,
    table: &SkillTable<S, G, N>,
    codec: &InputCodec<S, G>,
    sac: &mut Sac,
    norm: &RunningNorm,
) -> Vec<SkillAlone>
where
    E: GoalEnv<S, G, A>,
{
    let space = codec.space;
    table
        .skills()
        .iter()
        .map(|sk| {
            let Ok(one) = SkillTable::<S, G, 1>::new(core::slice::from_ref(sk)) else {
                // A skill of a valid table is a valid one-skill table.
                return SkillAlone {
                    reached: false,
                    ticks: 0,
                    distance: f32::INFINITY,
                    flags_match: false,
                };
            };
            let run = evaluate(env, &one, codec, TimeoutRule::Stop, sac, norm);
            let end = run.states.last().map_or(sk.start, |s| *s);
            let g = space.project(&end);
            let (mut sq, mut flags_match) = (0.0f32, true);
            for (k, d) in space.dims().iter().enumerate() {
                match d.kind {
                    dcil_core::GoalKind::Position => sq += (g[k] - sk.goal[k]).powi(2),
                    dcil_core::GoalKind::Flag => flags_match &= g[k] == sk.goal[k],
                }
            }
            SkillAlone {
                reached: run.chain_success,
                ticks: run.states.len().saturating_sub(1),
                distance: sq.sqrt(),
                flags_match,
            }
        })
        .collect()
}
