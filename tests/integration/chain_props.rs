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
        let rule = Recovery { track_radius: 0.3, hold, max_reentries, max_step: 0.0, anywhere: true };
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

proptest! {
    /// With `max_step`, recovery never changes a run the forward-only chain takes through every
    /// goal without a timeout, whatever the path (each tick's achieved goal within `max_step`
    /// of the last, as a robot's is): the same events, tick for tick.
    #[test]
    fn recovery_with_a_reach_bound_keeps_every_run_the_forward_chain_keeps(
        budgets in prop::collection::vec(12u32..30, 1..=CAP),
        turns in prop::collection::vec(-0.6f32..0.6, 1..400),
        step in 0.05f32..0.12,
        hold in 1u32..3,
        anywhere in any::<bool>(),
    ) {
        let t = table(&budgets);
        let gs = GoalSpace::prefix();
        // A walk of steps of length `step`, heading changed by `turns`, from skill 0's start.
        let mut walk = vec![[-1.0f32, 0.0]];
        let mut heading = 0.0f32;
        for dh in &turns {
            heading += dh;
            let p = walk[walk.len() - 1];
            walk.push([p[0] + step * heading.cos(), p[1] + step * heading.sin()]);
        }
        // The events with the tick of each.
        let chain = |recovery: Option<Recovery>| {
            let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(recovery);
            let mut events = vec![(0, c.start())];
            for (tick, g) in walk.iter().enumerate() {
                if c.is_finished() {
                    break;
                }
                events.extend(c.step(g).event.map(|e| (tick + 1, e)));
            }
            (events, c.state())
        };
        let (forward, state) = chain(None);
        let rule = Recovery { track_radius: 0.2, hold, max_reentries: 4, max_step: step, anywhere };
        let (with, _) = chain(Some(rule));
        let first_timeout = forward
            .iter()
            .find(|(_, e)| matches!(e, ChainEvent::SkillTimedOut { .. }))
            .map(|(t, _)| *t);
        if state == ChainState::Done && first_timeout.is_none() {
            prop_assert_eq!(&with, &forward);
        }
        // A re-entry only once the running goal is out of reach: the two chains agree up to
        // it, and the forward chain never reaches the goal the re-entry left.
        let reentry = with.iter().find_map(|(t, e)| match e {
            ChainEvent::ReEntered { from, .. } => Some((*t, *from)),
            _ => None,
        });
        if let Some((r, from)) = reentry {
            let before = |v: &Vec<(usize, ChainEvent)>| -> Vec<(usize, ChainEvent)> {
                v.iter().filter(|(t, _)| *t < r).copied().collect()
            };
            prop_assert_eq!(before(&with), before(&forward));
            let reached_later = forward.iter().any(|(t, e)| {
                *t >= r && matches!(e, ChainEvent::SkillReached { skill, .. } if *skill == from)
                    || *t >= r && from + 1 == budgets.len() && matches!(e, ChainEvent::ChainDone { .. })
            });
            prop_assert!(!reached_later, "{:?} vs {:?}", with, forward);
        }
    }
}

#[test]
fn a_detour_the_forward_chain_survives_is_left_alone_with_a_reach_bound() {
    // Skills along the x axis; the robot swings wide past skill 0's goal, nearer skill 1's
    // path than its own, and comes back to the goal within the budget, then goes straight on
    // through the others. Every step is at most 0.11.
    let t = table(&[20, 20, 20]);
    let gs = GoalSpace::prefix();
    let mut walk: Vec<[f32; 2]> = (0..=13)
        .map(|k| [-1.0 + 0.1 * k as f32, 0.4 * k as f32 / 13.0])
        .collect();
    walk.extend((1..=5).map(|k| [0.3 - 0.06 * k as f32, 0.4 - 0.08 * k as f32]));
    walk.extend((1..=20).map(|k| [0.1 * k as f32, 0.0]));
    let run = |recovery| {
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(recovery);
        let mut events = vec![c.start()];
        for g in &walk {
            events.extend(c.step(g).event);
        }
        (events, c.state())
    };
    let (forward, state) = run(None);
    assert_eq!(state, ChainState::Done);
    let rule = Recovery {
        track_radius: 0.25,
        hold: 1,
        max_reentries: 4,
        max_step: 0.0,
        anywhere: true,
    };
    let (eager, _) = run(Some(rule));
    assert!(
        eager
            .iter()
            .any(|e| matches!(e, ChainEvent::ReEntered { .. })),
        "{eager:?}"
    );
    let (bounded, _) = run(Some(Recovery {
        max_step: 0.11,
        ..rule
    }));
    assert_eq!(bounded, forward);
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

proptest! {
    /// Without `anywhere`, a re-entry happens only where the achieved goal is within the track
    /// radius of the skill it re-enters (on that skill's path), whatever the walk.
    #[test]
    fn recovery_re_enters_only_onto_a_path(
        budgets in prop::collection::vec(4u32..30, 1..=CAP),
        goals in prop::collection::vec(prop::array::uniform2(-2.0f32..8.0), 1..200),
        hold in 1u32..3,
    ) {
        let t = table(&budgets);
        let gs = GoalSpace::prefix();
        let rule = Recovery { track_radius: 0.3, hold, max_reentries: 8, max_step: 0.0, anywhere: false };
        let mut c = SkillChain::new(&t, &gs, TimeoutRule::Continue).with_recovery(Some(rule));
        c.start();
        for g in &goals {
            if c.is_finished() {
                break;
            }
            if let Some(ChainEvent::ReEntered { to, .. }) = c.step(g).event {
                let k = &t.skills()[to];
                let d = gs.distance_to_segment(g, &gs.project(&k.start), &k.goal);
                prop_assert!(d <= 0.3, "re-entered {} at {:?}, {} from its path", to, g, d);
            }
        }
    }
}
