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
        }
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
        let (next, event) = self.transition(input);
        self.reached = match (input, event) {
            (Input::Reset, _) | (_, Some(ChainEvent::Started { .. })) => 0,
            (_, Some(ChainEvent::SkillReached { .. })) => self.reached.saturating_add(1),
            (_, Some(ChainEvent::ChainDone { reached })) => reached,
            _ => self.reached,
        };
        self.state = next;
        event
    }

    /// The transition table of the module docs, as a function of (state, input). A tick that
    /// leaves the chain running also counts the action it asks for (`ticks + 1`).
    fn transition(&self, input: Input<'_, G>) -> (ChainState, Option<ChainEvent>) {
        use ChainState::{Done, Failed, Idle, Running};
        let running = |skill: usize, ticks: u32| Running { skill, ticks };
        match (self.state, input) {
            (_, Input::Start(skill)) => (running(skill, 0), Some(ChainEvent::Started { skill })),
            (_, Input::Reset) => (Idle, None),
            (Idle | Done | Failed { .. }, Input::Tick(_)) => (self.state, None),
            (Running { skill, ticks }, Input::Tick(achieved)) => {
                // Indices come from the table, so `None` cannot happen; it fails closed.
                let Some(current) = self.table.get(skill) else {
                    return (Failed { skill }, Some(ChainEvent::ChainFailed { skill }));
                };
                let last = skill + 1 >= self.table.len();
                if self.space.reached(achieved, &current.goal, current.eps) {
                    if last {
                        let reached = self.reached + 1;
                        (Done, Some(ChainEvent::ChainDone { reached }))
                    } else {
                        let event = ChainEvent::SkillReached { skill, ticks };
                        (running(skill + 1, 1), Some(event))
                    }
                } else if ticks >= current.budget {
                    if last || self.rule == TimeoutRule::Stop {
                        (Failed { skill }, Some(ChainEvent::ChainFailed { skill }))
                    } else {
                        let event = ChainEvent::SkillTimedOut { skill };
                        (running(skill + 1, 1), Some(event))
                    }
                } else {
                    (running(skill, ticks.saturating_add(1)), None)
                }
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
}
