use serde::{Deserialize, Serialize};

use crate::goal::GoalSpace;
use crate::skill::{Skill, SkillTable};

/// What the chain does when a skill's budget runs out without reaching its goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeoutRule {
    /// Go on with the next skill from wherever the robot is (the paper's evaluation).
    #[default]
    Continue,
    /// Stop the chain as failed.
    Stop,
}

/// Where the chain is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainState {
    /// Not started.
    Idle,
    /// Running skill `skill`, with `ticks` actions already taken for it.
    Running {
        /// Skill index.
        skill: usize,
        /// Actions taken for this skill.
        ticks: u32,
    },
    /// The last skill's goal was reached.
    Done,
    /// The chain ended without reaching the last goal.
    Failed {
        /// The skill that timed out.
        skill: usize,
    },
}

/// An edge of the state machine, reported by [`SkillChain::step`] or the start calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainEvent {
    /// The chain started at `skill`.
    Started {
        /// First skill.
        skill: usize,
    },
    /// A non-final skill's goal was reached after `ticks` actions.
    SkillReached {
        /// Skill index.
        skill: usize,
        /// Actions it took.
        ticks: u32,
    },
    /// A non-final skill timed out and the chain goes on (rule `Continue`).
    SkillTimedOut {
        /// Skill index.
        skill: usize,
    },
    /// The last skill's goal was reached; `reached` skills succeeded in this run.
    ChainDone {
        /// Number of skills reached (the final one included).
        reached: usize,
    },
    /// The chain ended without reaching the last goal.
    ChainFailed {
        /// The skill that timed out.
        skill: usize,
    },
    /// With [`Recovery`]: the state left skill `from`'s path and the chain re-entered at skill
    /// `to`, the skill whose path is nearest, with its whole budget.
    ReEntered {
        /// The skill that was running.
        from: usize,
        /// The skill now running.
        to: usize,
    },
}

impl ChainEvent {
    /// The event's name in traces (`event tick T NAME INDEX`): `started`, `reached`,
    /// `timed-out`, `chain-done`, `chain-failed`, `re-entered`.
    pub const fn name(&self) -> &'static str {
        match self {
            Self::Started { .. } => "started",
            Self::SkillReached { .. } => "reached",
            Self::SkillTimedOut { .. } => "timed-out",
            Self::ChainDone { .. } => "chain-done",
            Self::ChainFailed { .. } => "chain-failed",
            Self::ReEntered { .. } => "re-entered",
        }
    }

    /// The number a trace prints beside the name: the skill (for `re-entered` the skill now
    /// running; for `chain-done` the skills reached).
    pub const fn index(&self) -> usize {
        match *self {
            Self::Started { skill }
            | Self::SkillReached { skill, .. }
            | Self::SkillTimedOut { skill }
            | Self::ChainFailed { skill } => skill,
            Self::ChainDone { reached } => reached,
            Self::ReEntered { to, .. } => to,
        }
    }
}

/// Chain recovery, a rule beyond the paper (whose chain only moves forward): when the achieved
/// goal has stayed farther than `track_radius` from the running skill's path — the segment from
/// the projection of its start to its goal, in goal space — for `hold` ticks in a row, and is
/// within `track_radius` of another skill's path, the chain re-enters at the skill whose path
/// is nearest (ties: the later skill), with that skill's whole budget, at most `max_reentries`
/// times per start. If the nearest path is the running skill's own, or the achieved goal is on
/// no skill's path, nothing changes (its budget runs on) and the count starts again. With
/// `anywhere`, the rule re-enters at the nearest path wherever the achieved goal is (the rule
/// until 2026-12-21; on a policy whose own path bends away from a skill's straight segment it
/// re-enters on runs no push disturbed, and loses them: `docs/robustness.md`).
/// Flags count as in the goal distance: a path is out of reach unless the achieved flags
/// equal its start's or its goal's.
///
/// With `max_step` > 0 the rule also waits until the running skill's goal is out of reach in
/// what is left of its budget (farther than `eps + max_step · (budget − ticks + 1)`, with
/// `max_step` the farthest the achieved goal moves in one tick): a re-entry then only ever
/// happens where the forward-only chain would time out on that skill, so a run the forward
/// chain takes through every goal without a timeout is the same run, tick for tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    /// How far from its path the state may be and still be on the running skill.
    pub track_radius: f32,
    /// Ticks in a row off the path before a re-entry (hysteresis: a brief excursion is not
    /// one). At least 1.
    pub hold: u32,
    /// Re-entries at most, per start of the chain (so a chain still ends within a bounded
    /// number of ticks).
    pub max_reentries: u16,
    /// The farthest the achieved goal can move in one tick (goal-space units; the maze's car:
    /// 0.2). 0: unknown, and the rule does not wait for the goal to be out of reach.
    #[serde(default)]
    pub max_step: f32,
    /// Re-enter at the nearest path even where the achieved goal is on no skill's path.
    #[serde(default)]
    pub anywhere: bool,
}

impl Recovery {
    /// A usable rule: a finite, positive radius and a hold of at least one tick.
    pub fn is_valid(&self) -> bool {
        self.track_radius.is_finite()
            && self.track_radius > 0.0
            && self.hold >= 1
            && self.max_step.is_finite()
            && self.max_step >= 0.0
    }
}

/// What one step asks of the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<'t, const S: usize, const G: usize> {
    /// The transition taken on this step, if any.
    pub event: Option<ChainEvent>,
    /// The skill to act for on this tick (index and skill), or `None` when not running.
    pub active: Option<(usize, &'t Skill<S, G>)>,
}

/// A start index beyond the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoSuchSkill {
    /// The index asked for.
    pub skill: usize,
    /// The number of skills.
    pub len: usize,
}

/// What the machine reacts to: the rows of the transition table.
#[derive(Debug, Clone, Copy)]
enum Input<'a, const G: usize> {
    /// `start()` / `start_at(i)`, `i` already checked against the table.
    Start(usize),
    /// `reset()`.
    Reset,
    /// One control tick with the achieved goal of the state read at it.
    Tick(&'a [f32; G]),
}

/// The skill-chain state machine over a borrowed table and goal space.
#[derive(Debug, Clone)]
pub struct SkillChain<'t, const S: usize, const G: usize, const N: usize> {
    table: &'t SkillTable<S, G, N>,
    space: &'t GoalSpace<S, G>,
    rule: TimeoutRule,
    state: ChainState,
    reached: usize,
    recovery: Option<Recovery>,
    /// Ticks in a row the state has been off the running skill's path (with `recovery`).
    off: u32,
    /// Re-entries since the last start.
    reentries: u16,
}

impl<'t, const S: usize, const G: usize, const N: usize> SkillChain<'t, S, G, N> {
    /// An idle chain.
    pub fn new(
        table: &'t SkillTable<S, G, N>,
        space: &'t GoalSpace<S, G>,
        rule: TimeoutRule,
    ) -> Self {
        Self {
            table,
            space,
            rule,
            state: ChainState::Idle,
            reached: 0,
            recovery: None,
            off: 0,
            reentries: 0,
        }
    }

    /// The same chain with a [`Recovery`] rule (`None`, or an invalid rule: none, the paper's
    /// forward-only chain).
    #[must_use]
    pub fn with_recovery(mut self, recovery: Option<Recovery>) -> Self {
        self.recovery = recovery.filter(Recovery::is_valid);
        self
    }

    /// Re-entries since the last start.
    pub fn reentries(&self) -> u16 {
        self.reentries
    }

    /// The current state.
    pub fn state(&self) -> ChainState {
        self.state
    }

    /// Skills reached since the last start.
    pub fn reached_count(&self) -> usize {
        self.reached
    }

    /// The timeout rule.
    pub fn rule(&self) -> TimeoutRule {
        self.rule
    }

    /// The table this chain runs.
    pub fn table(&self) -> &'t SkillTable<S, G, N> {
        self.table
    }

    /// Whether the chain has ended (`Done` or `Failed`).
    pub fn is_finished(&self) -> bool {
        matches!(self.state, ChainState::Done | ChainState::Failed { .. })
    }

    /// Starts (or restarts) the chain at skill 0.
    pub fn start(&mut self) -> ChainEvent {
        self.apply(Input::Start(0))
            .unwrap_or(ChainEvent::Started { skill: 0 })
    }

    /// Starts (or restarts) the chain at `skill`, as training does when it resets to a skill's
    /// start state.
    pub fn start_at(&mut self, skill: usize) -> Result<ChainEvent, NoSuchSkill> {
        if skill >= self.table.len() {
            return Err(NoSuchSkill {
                skill,
                len: self.table.len(),
            });
        }
        Ok(self
            .apply(Input::Start(skill))
            .unwrap_or(ChainEvent::Started { skill }))
    }

    /// Back to `Idle`.
    pub fn reset(&mut self) {
        self.apply(Input::Reset);
    }

    /// One control tick, given the achieved goal of the state read at this tick.
    pub fn step(&mut self, achieved: &[f32; G]) -> Step<'t, S, G> {
        let event = self.apply(Input::Tick(achieved));
        let active = match self.state {
            ChainState::Running { skill, .. } => self.table.get(skill).map(|s| (skill, s)),
            _ => None,
        };
        Step { event, active }
    }

    /// Takes the transition for `input` and counts the goals reached: the only place the
    /// state changes.
    fn apply(&mut self, input: Input<'_, G>) -> Option<ChainEvent> {
        let (next, event, off) = self.transition(input);
        self.off = off;
        self.reentries = match (input, event) {
            (Input::Reset, _) | (_, Some(ChainEvent::Started { .. })) => 0,
            (_, Some(ChainEvent::ReEntered { .. })) => self.reentries.saturating_add(1),
            _ => self.reentries,
        };
        self.reached = match (input, event) {
            (Input::Reset, _) | (_, Some(ChainEvent::Started { .. })) => 0,
            (_, Some(ChainEvent::SkillReached { .. })) => self.reached.saturating_add(1),
            (_, Some(ChainEvent::ChainDone { reached })) => reached,
            _ => self.reached,
        };
        self.state = next;
        event
    }

    /// Distance in goal space from `achieved` to skill `k`'s path (the segment from the
    /// projection of its start to its goal).
    fn path_distance(&self, k: &Skill<S, G>, achieved: &[f32; G]) -> f32 {
        self.space
            .distance_to_segment(achieved, &self.space.project(&k.start), &k.goal)
    }

    /// With recovery, on a tick of skill `skill` that did not reach its goal: the off-path
    /// count after this tick, and the skill to re-enter at, if it is time to.
    fn track(
        &self,
        skill: &Skill<S, G>,
        index: usize,
        ticks: u32,
        achieved: &[f32; G],
    ) -> (u32, Option<usize>) {
        let Some(r) = self.recovery else {
            return (0, None);
        };
        // NaN counts as off the path.
        let on = self.path_distance(skill, achieved) <= r.track_radius;
        let off = if on { 0 } else { self.off.saturating_add(1) };
        if off < r.hold || self.reentries >= r.max_reentries {
            return (off, None);
        }
        if r.max_step > 0.0 {
            let left = skill.budget.saturating_sub(ticks).saturating_add(1);
            let reach = skill.eps + r.max_step * left as f32;
            // Its goal still in reach (NaN: not provably out of it): the forward chain might
            // take it, so the rule waits, still counting.
            let out_of_reach = self.space.distance(achieved, &skill.goal) > reach;
            if !out_of_reach {
                return (off, None);
            }
        }
        let mut best: Option<(usize, f32)> = None;
        for (k, s) in self.table.skills().iter().enumerate() {
            let d = self.path_distance(s, achieved);
            // `<=`: ties go to the later skill; NaN never wins.
            if best.is_none_or(|(_, b)| d <= b) && !d.is_nan() {
                best = Some((k, d));
            }
        }
        match best {
            Some((k, d)) if k != index && (r.anywhere || d <= r.track_radius) => (0, Some(k)),
            // Its own path is the nearest, or the state is on none: it runs on, and the count
            // starts again.
            _ => (0, None),
        }
    }

    /// The transition table of the module docs, as a function of (state, input), and the
    /// off-path count after it. A tick that leaves the chain running also counts the action it
    /// asks for (`ticks + 1`).
    fn transition(&self, input: Input<'_, G>) -> (ChainState, Option<ChainEvent>, u32) {
        use ChainState::{Done, Failed, Idle, Running};
        let running = |skill: usize, ticks: u32| Running { skill, ticks };
        match (self.state, input) {
            (_, Input::Start(skill)) => (running(skill, 0), Some(ChainEvent::Started { skill }), 0),
            (_, Input::Reset) => (Idle, None, 0),
            (Idle | Done | Failed { .. }, Input::Tick(_)) => (self.state, None, 0),
            (Running { skill, ticks }, Input::Tick(achieved)) => {
                // Indices come from the table, so `None` cannot happen; it fails closed.
                let Some(current) = self.table.get(skill) else {
                    return (Failed { skill }, Some(ChainEvent::ChainFailed { skill }), 0);
                };
                let last = skill + 1 >= self.table.len();
                let reached = self.space.reached(achieved, &current.goal, current.eps);
                let (off, reenter) = if reached {
                    (0, None)
                } else {
                    self.track(current, skill, ticks, achieved)
                };
                let (next, event) = if reached {
                    if last {
                        let reached = self.reached + 1;
                        (Done, Some(ChainEvent::ChainDone { reached }))
                    } else {
                        let event = ChainEvent::SkillReached { skill, ticks };
                        (running(skill + 1, 1), Some(event))
                    }
                } else if let Some(to) = reenter {
                    (
                        running(to, 1),
                        Some(ChainEvent::ReEntered { from: skill, to }),
                    )
                } else if ticks >= current.budget {
                    if last || self.rule == TimeoutRule::Stop {
                        (Failed { skill }, Some(ChainEvent::ChainFailed { skill }))
                    } else {
                        let event = ChainEvent::SkillTimedOut { skill };
                        (running(skill + 1, 1), Some(event))
                    }
                } else {
                    (running(skill, ticks.saturating_add(1)), None)
                };
                (
                    next,
                    event,
                    if matches!(next, Running { skill: k, .. } if k == skill) {
                        off
                    } else {
                        0
                    },
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> SkillTable<3, 2, 4> {
        let s = |x: f32, budget| Skill {
            start: [x - 1.0, 0.0, 0.0],
            goal: [x, 0.0],
            eps: 0.1,
            budget,
        };
        SkillTable::new(&[s(1.0, 2), s(2.0, 3), s(3.0, 1)]).unwrap()
    }

    #[test]
    fn idle_and_finished_chains_do_nothing() {
        let t = table();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue);
        assert_eq!(
            c.step(&[1.0, 0.0]),
            Step {
                event: None,
                active: None
            }
        );
        assert_eq!(c.state(), ChainState::Idle);
    }

    #[test]
    fn reaching_every_goal_completes_the_chain() {
        let t = table();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue);
        assert_eq!(c.start(), ChainEvent::Started { skill: 0 });
        let s = c.step(&[0.0, 0.0]);
        assert_eq!((s.event, s.active.map(|a| a.0)), (None, Some(0)));
        let s = c.step(&[1.0, 0.05]);
        assert_eq!(
            s.event,
            Some(ChainEvent::SkillReached { skill: 0, ticks: 1 })
        );
        assert_eq!(s.active.map(|a| a.0), Some(1));
        let s = c.step(&[2.0, 0.0]);
        assert_eq!(
            s.event,
            Some(ChainEvent::SkillReached { skill: 1, ticks: 1 })
        );
        let s = c.step(&[3.0, 0.0]);
        assert_eq!(
            s,
            Step {
                event: Some(ChainEvent::ChainDone { reached: 3 }),
                active: None
            }
        );
        assert_eq!(c.state(), ChainState::Done);
        assert!(c.is_finished());
        assert_eq!(
            c.step(&[3.0, 0.0]),
            Step {
                event: None,
                active: None
            }
        );
    }

    #[test]
    fn timeouts_continue_or_stop() {
        let t = table();
        let gs = GoalSpace::prefix();
        let far = [9.0, 9.0];
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue);
        c.start();
        // Skill 0 has budget 2: two actions, then the timeout on the third tick.
        assert_eq!(c.step(&far).event, None);
        assert_eq!(c.step(&far).event, None);
        let s = c.step(&far);
        assert_eq!(s.event, Some(ChainEvent::SkillTimedOut { skill: 0 }));
        assert_eq!(c.state(), ChainState::Running { skill: 1, ticks: 1 });
        for _ in 0..2 {
            assert_eq!(c.step(&far).event, None);
        }
        assert_eq!(
            c.step(&far).event,
            Some(ChainEvent::SkillTimedOut { skill: 1 })
        );
        assert_eq!(
            c.step(&far).event,
            Some(ChainEvent::ChainFailed { skill: 2 })
        );
        assert_eq!(c.state(), ChainState::Failed { skill: 2 });

        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Stop);
        c.start();
        c.step(&far);
        c.step(&far);
        assert_eq!(
            c.step(&far).event,
            Some(ChainEvent::ChainFailed { skill: 0 })
        );
    }

    #[test]
    fn goal_reached_on_last_allowed_step_counts() {
        let t = table();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Stop);
        c.start();
        c.step(&[9.0, 9.0]);
        c.step(&[9.0, 9.0]);
        let s = c.step(&[1.0, 0.0]);
        assert_eq!(
            s.event,
            Some(ChainEvent::SkillReached { skill: 0, ticks: 2 })
        );
    }

    #[test]
    fn start_at_checks_the_index() {
        let t = table();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue);
        assert_eq!(c.start_at(3).unwrap_err(), NoSuchSkill { skill: 3, len: 3 });
        assert_eq!(c.start_at(2).unwrap(), ChainEvent::Started { skill: 2 });
        assert_eq!(
            c.step(&[3.0, 0.0]).event,
            Some(ChainEvent::ChainDone { reached: 1 })
        );
        c.reset();
        assert_eq!(c.state(), ChainState::Idle);
    }

    /// Three skills of budget 10 along the x axis: paths 0→1, 1→2, 2→3.
    fn line() -> SkillTable<3, 2, 4> {
        let s = |x: f32| Skill {
            start: [x - 1.0, 0.0, 0.0],
            goal: [x, 0.0],
            eps: 0.1,
            budget: 10,
        };
        SkillTable::new(&[s(1.0), s(2.0), s(3.0)]).unwrap()
    }

    const RULE: Recovery = Recovery {
        max_step: 0.0,
        track_radius: 0.3,
        hold: 2,
        max_reentries: 1,
        anywhere: false,
    };

    #[test]
    fn recovery_re_enters_only_onto_a_path_unless_anywhere() {
        let t = line();
        let gs = GoalSpace::prefix();
        let run = |rule: Recovery| {
            let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(Some(rule));
            c.start();
            // Off skill 0's path and 0.5 from skill 2's, the nearest: on no path.
            let off = [c.step(&[2.5, 0.5]).event, c.step(&[2.5, 0.5]).event];
            // Then on skill 2's path (within 0.3).
            let on = [c.step(&[2.5, 0.2]).event, c.step(&[2.5, 0.2]).event];
            (off, on)
        };
        let (off, on) = run(RULE);
        assert_eq!(off, [None, None]);
        assert_eq!(on, [None, Some(ChainEvent::ReEntered { from: 0, to: 2 })]);
        let (off, _) = run(Recovery {
            anywhere: true,
            ..RULE
        });
        assert_eq!(off, [None, Some(ChainEvent::ReEntered { from: 0, to: 2 })]);
    }

    #[test]
    fn recovery_re_enters_at_the_nearest_path_after_the_hold() {
        let t = line();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(Some(RULE));
        c.start();
        assert_eq!(c.step(&[0.2, 0.1]).event, None);
        // Pushed onto skill 2's path: one tick off is not enough (hold 2).
        assert_eq!(c.step(&[2.5, 0.0]).event, None);
        let s = c.step(&[2.5, 0.1]);
        assert_eq!(s.event, Some(ChainEvent::ReEntered { from: 0, to: 2 }));
        assert_eq!(s.active.map(|a| a.0), Some(2));
        assert_eq!(c.state(), ChainState::Running { skill: 2, ticks: 1 });
        assert_eq!(c.reentries(), 1);
        // At most one re-entry: pushed back onto skill 0's path, skill 2 runs on.
        for _ in 0..5 {
            assert_eq!(c.step(&[0.5, 0.0]).event, None);
        }
        assert_eq!(
            c.step(&[3.0, 0.0]).event,
            Some(ChainEvent::ChainDone { reached: 1 })
        );
        // A new start clears the count.
        c.start();
        assert_eq!(c.reentries(), 0);
    }

    #[test]
    fn recovery_leaves_a_chain_on_its_path_and_brief_excursions_alone() {
        let t = line();
        let gs = GoalSpace::prefix();
        let run = |recovery| {
            let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(recovery);
            let mut events = [None; 12];
            events[0] = Some(c.start());
            // On the path, with one tick 0.5 off it (shorter than the hold), then far off skill
            // 2's path where it is still the nearest one (skill 2 runs on).
            let xs = [
                [0.5, 0.0],
                [1.0, 0.0],
                [1.5, 0.5],
                [1.6, 0.0],
                [2.0, 0.0],
                [2.5, 0.9],
                [2.5, 0.9],
                [2.5, 0.9],
                [3.0, 0.0],
            ];
            for (e, x) in events[1..].iter_mut().zip(&xs) {
                *e = c.step(x).event;
            }
            (events, c.reentries())
        };
        let (plain, _) = run(None);
        let (with, reentries) = run(Some(RULE));
        assert_eq!(plain, with);
        assert_eq!(reentries, 0);
        // An invalid rule is no rule.
        let bad = Recovery {
            track_radius: f32::NAN,
            ..RULE
        };
        assert_eq!(run(Some(bad)).0, plain);
        assert!(!Recovery { hold: 0, ..RULE }.is_valid());
    }

    #[test]
    fn recovery_never_re_enters_on_nan() {
        let t = line();
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(Some(RULE));
        c.start();
        for _ in 0..10 {
            assert_eq!(c.step(&[f32::NAN, 0.0]).event, None);
        }
        assert_eq!(
            c.step(&[f32::NAN, 0.0]).event,
            Some(ChainEvent::SkillTimedOut { skill: 0 })
        );
    }
}
