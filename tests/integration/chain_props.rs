use dcil_core::{
    ChainEvent, ChainState, GoalSpace, Recovery, Skill, SkillChain, SkillTable, TimeoutRule,
};
use proptest::prelude::*;

const CAP: usize = 8;

fn table(budgets: &[u32]) -> SkillTable<3, 2, CAP> {
    let skills: Vec<Skill<3, 2>> = budgets
        .iter()
        .enumerate()
        .map(|(i, b)| Skill {
            start: [i as f32 - 1.0, 0.0, 0.0],
            goal: [i as f32, 0.0],
            eps: 0.1,
            budget: *b,
        })
        .collect();
    SkillTable::new(&skills).unwrap()
}

/// Input on each tick: `Some(k)` puts the robot on skill k's goal, `None` far from every goal.
fn run(
    budgets: &[u32],
    inputs: &[Option<usize>],
    rule: TimeoutRule,
) -> (Vec<ChainEvent>, Vec<Option<usize>>, ChainState, usize) {
    let t = table(budgets);
    let gs = GoalSpace::prefix();
    let mut c = SkillChain::new(&t, &gs, rule);
    let mut events = vec![c.start()];
    let mut active = Vec::new();
    let mut steps = 0;
    for input in inputs.iter().cycle().take(10_000) {
        if c.is_finished() {
            break;
        }
        let achieved = match input {
            Some(k) => [*k as f32, 0.0],
            None => [-100.0, -100.0],
        };
        let s = c.step(&achieved);
        steps += 1;
        events.extend(s.event);
        active.push(s.active.map(|a| a.0));
    }
    (events, active, c.state(), steps)
}

fn inputs() -> impl Strategy<Value = Vec<Option<usize>>> {
    prop::collection::vec(prop::option::weighted(0.3, 0..CAP), 1..64)
}

proptest! {
    #[test]
    fn never_skips_a_skill(
        budgets in prop::collection::vec(1u32..12, 1..=CAP),
        inputs in inputs(),
        stop in any::<bool>(),
    ) {
        let rule = if stop { TimeoutRule::Stop } else { TimeoutRule::Continue };
        let (events, active, _, _) = run(&budgets, &inputs, rule);
        for (next, e) in events[1..].iter().enumerate() {
            let skill = match *e {
                ChainEvent::SkillReached { skill, .. } | ChainEvent::SkillTimedOut { skill } |
                ChainEvent::ChainFailed { skill } => skill,
                ChainEvent::ChainDone { .. } => budgets.len() - 1,
                ChainEvent::Started { .. } | ChainEvent::ReEntered { .. } => unreachable!(),
            };
            prop_assert_eq!(skill, next);
        }
        // The skill acted for never decreases and never jumps by more than one.
        let acted: Vec<usize> = active.iter().flatten().copied().collect();
        for w in acted.windows(2) {
            prop_assert!(w[1] == w[0] || w[1] == w[0] + 1);
        }
        // No skill gets more actions than its budget.
        for (i, b) in budgets.iter().enumerate() {
            prop_assert!(acted.iter().filter(|a| **a == i).count() <= *b as usize);
        }
    }

    #[test]
    fn ends_within_the_sum_of_the_budgets(
        budgets in prop::collection::vec(1u32..12, 1..=CAP),
        inputs in inputs(),
        stop in any::<bool>(),
    ) {
        let rule = if stop { TimeoutRule::Stop } else { TimeoutRule::Continue };
        let (_, _, state, steps) = run(&budgets, &inputs, rule);
        let finished = matches!(state, ChainState::Done | ChainState::Failed { .. });
        prop_assert!(finished, "chain still running: {:?}", state);
        prop_assert!(steps as u32 <= budgets.iter().sum::<u32>() + 1);
    }

    #[test]
    fn same_inputs_give_the_same_events(
        budgets in prop::collection::vec(1u32..12, 1..=CAP),
        inputs in inputs(),
    ) {
        let a = run(&budgets, &inputs, TimeoutRule::Continue);
        let b = run(&budgets, &inputs, TimeoutRule::Continue);
        prop_assert_eq!(a, b);
    }

    #[test]
    fn arbitrary_achieved_goals_never_panic(
        budgets in prop::collection::vec(1u32..12, 1..=CAP),
        goals in prop::collection::vec(prop::array::uniform2(any::<f32>()), 1..200),
    ) {
        let t = table(&budgets);
        let gs = GoalSpace::prefix();
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue);
        c.start();
        for g in &goals {
            let _ = c.step(g);
        }
    }
}

proptest! {
    /// With recovery, arbitrary achieved goals (pushes anywhere): at most `max_reentries`
    /// re-entries, each to another skill after `hold` ticks off the path, and the chain still
    /// ends within (max_reentries + 1) · (Σ T_i + 1) steps.
    #[test]
    fn recovery_is_bounded(
        budgets in prop::collection::vec(1u32..12, 1..=CAP),
        goals in prop::collection::vec(prop::array::uniform2(-2.0f32..10.0), 1..64),
        hold in 1u32..4,
        max_reentries in 0u16..4,
    ) {
        let t = table(&budgets);
        let gs = GoalSpace::prefix();
        let rule = Recovery { track_radius: 0.3, hold, max_reentries };
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(Some(rule));
        c.start();
        let (mut steps, mut reentries, mut quiet) = (0u32, 0u16, 0u32);
        for g in goals.iter().cycle().take(100_000) {
            if c.is_finished() {
                break;
            }
            let e = c.step(g).event;
            steps += 1;
            if let Some(ChainEvent::ReEntered { from, to }) = e {
                prop_assert_ne!(from, to);
                prop_assert!(quiet + 1 >= hold, "re-entered after {} quiet ticks", quiet);
                reentries += 1;
            }
            quiet = if e.is_none() { quiet + 1 } else { 0 };
        }
        prop_assert!(c.is_finished());
        prop_assert!(reentries <= max_reentries);
        let bound = (u32::from(max_reentries) + 1) * (budgets.iter().sum::<u32>() + 1);
        prop_assert!(steps <= bound, "{} steps, bound {}", steps, bound);
    }
}

#[test]
fn reaching_every_goal_in_turn_completes_in_one_step_each() {
    let budgets = [3, 5, 2, 7];
    let inputs: Vec<Option<usize>> = (0..4).map(Some).collect();
    let (events, _, state, steps) = run(&budgets, &inputs, TimeoutRule::Stop);
    assert_eq!(state, ChainState::Done);
    assert_eq!(steps, 4);
    assert_eq!(events.last(), Some(&ChainEvent::ChainDone { reached: 4 }));
}
