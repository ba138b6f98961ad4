//! The skill-chain state machine: runs the skills of a [`SkillTable`](crate::SkillTable) one
//! after the other, the paper's "retrieving the expert behaviour".
//!
//! One [`SkillChain::step`] per control tick, given the achieved goal p_G(s) of the state read
//! at that tick. It emits at most one [`ChainEvent`] and tells which skill the action of this
//! tick is for. `ticks` counts the actions already taken for the running skill.
//!
//! | state | input | next state | event |
//! |---|---|---|---|
//! | `Idle` | `start()` / `start_at(i)` | `Running{i, 0}` | `Started{skill: i}` |
//! | `Idle` | `step` | `Idle` | none (no action) |
//! | `Running{i, t}` | goal i reached, i < last | `Running{i+1, 0}` | `SkillReached{i, t}` |
//! | `Running{i, t}` | goal i reached, i = last | `Done` | `ChainDone{reached}` |
//! | `Running{i, t}` | not reached, with [`Recovery`]: off skill i's path for `hold` ticks, skill k ≠ i's path nearest | `Running{k, 0}` | `ReEntered{i, k}` |
//! | `Running{i, t}` | not reached, t ≥ T_i, rule `Continue`, i < last | `Running{i+1, 0}` | `SkillTimedOut{i}` |
//! | `Running{i, t}` | not reached, t ≥ T_i, rule `Continue`, i = last | `Failed{i}` | `ChainFailed{i}` |
//! | `Running{i, t}` | not reached, t ≥ T_i, rule `Stop` | `Failed{i}` | `ChainFailed{i}` |
//! | `Running{i, t}` | not reached, t < T_i | `Running{i, t}` | none |
//! | `Done`, `Failed` | `step` | unchanged | none (no action) |
//!
//! After the transition, if the chain is running, the tick's action is for the (new) current
//! skill and its `ticks` grows by one. Reaching is tested before the budget, so a goal reached
//! on the last allowed step counts. Hence every skill gets at most T_i actions, skills run in
//! order without skipping, and a chain started at skill 0 ends after at most Σ T_i + 1 steps.
//! With a [`Recovery`] rule (off by default) a re-entry restarts a skill's budget, so a chain
//! ends after at most (max_reentries + 1) · (Σ T_i + 1) steps.
//! `docs/chaining.md` has the diagram.

mod machine;

pub use machine::{ChainEvent, ChainState, NoSuchSkill, Recovery, SkillChain, Step, TimeoutRule};
