//! The "divide" step: cut a projected demonstration into skills of equal arc length.
//!
//! Boundary rule (see `docs/maze.md`): walk the demonstration accumulating the distance
//! between consecutive states over the goal's *position* coordinates; a skill ends at the
//! first state where the accumulated length reaches ε_dist (within a relative 1e-5, so that
//! ten steps of 0.1 make 1.0 whatever the rounding), or where the goal's flags change and
//! then hold. The next skill starts at that state. What is left at the end becomes a last
//! skill ending at the final state, unless it is shorter than the success radius: then it is
//! merged into the previous skill (a goal inside the previous goal's success disk would be
//! reached at once).
//!
//! Flags (Fetch's grasp): a flag event is a state whose flags differ from the last settled
//! ones and hold for `flag_hold` states (default 1: every change is an event); a state whose
//! flags do not hold is no goal at all. A hold above 1 keeps goals off a blip — in every expert
//! demonstration the box leaves the table for 2–3 control periods as the fingers squeeze it,
//! then rests again — at the price of the skills around it (`docs/fetch.md` has the
//! measurement).
//!
//! With `arc_end = one-past` a piece ends instead one state past the first state whose
//! accumulated arc exceeds ε_dist, as the reference code's loop does (its subgoals are 1.1–1.2
//! apart at ε_dist 1.0 on 0.1-spaced demonstrations).
//!
//! A turn cut (`eps_turn`, off by default) also ends a piece where the demonstrated heading
//! has turned by `eps_turn` since the piece's start (signed turns summed, so noise on a
//! straight stretch does not add up): a hairpin is cut into pieces whose goals fix the line
//! through it, where one position goal past it leaves the arrival heading free.
//!
//! Skill i = (start state s_i, goal g_i = p_G(end state), budget T_i) with
//! `T_i = max(1, floor(β · k_i / samples_per_step))`, k_i the number of demonstration steps
//! in the piece. With `samples_per_step = 1` (the default) this is the reference code's
//! `int(1.25·k)` counting demonstration samples; with 2 it counts env steps of the maze (two
//! substeps each), the paper's "length of the sub-trajectory in time steps".

use dcil_core::{GoalKind, GoalSpace, Skill, SkillTable};

use crate::demo::Demo;

/// The skills cut from a demonstration, with the demonstration indices `[first, last]` each
/// covers (for figures and diagnostics; the skill itself is dcil-core's [`Skill`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Cut<const S: usize, const G: usize> {
    /// The skills, in chain order (never empty).
    pub skills: Vec<Skill<S, G>>,
    /// `ranges[i]`: the demonstration indices of skill i's piece.
    pub ranges: Vec<(usize, usize)>,
}

impl<const S: usize, const G: usize> Cut<S, G> {
    /// Per skill, the demonstration's states strictly inside its piece (after its start,
    /// before the state its goal projects): where [`DcilConfig::practice_resets`] starts a
    /// rollout. `states` is the demonstration the cut was made from; ranges beyond it give
    /// fewer states, never a panic.
    ///
    /// [`DcilConfig::practice_resets`]: crate::dcil::DcilConfig::practice_resets
    pub fn inner_states(&self, states: &[[f32; S]]) -> Vec<Vec<[f32; S]>> {
        self.ranges
            .iter()
            .map(|&(first, last)| {
                states
                    .get(first + 1..last.min(states.len()))
                    .unwrap_or_default()
                    .to_vec()
            })
            .collect()
    }

    /// The same pieces, starts, radii and budgets, with each goal the projection by `space` of
    /// the demonstration state its piece ends at: a goal space that sees more than the one the
    /// cut was made in, on the same skills. `states` is the demonstration the cut was made from;
    /// a piece ending beyond it is an error, never a panic.
    pub fn in_goal_space<const H: usize>(
        &self,
        space: &GoalSpace<S, H>,
        states: &[[f32; S]],
    ) -> Result<Cut<S, H>, CutError> {
        let skills = self
            .skills
            .iter()
            .zip(&self.ranges)
            .enumerate()
            .map(|(skill, (s, &(_, last)))| {
                let end = states.get(last).ok_or(CutError::PieceBeyondDemo {
                    skill,
                    states: states.len(),
                })?;
                Ok(Skill {
                    start: s.start,
                    goal: space.project(end),
                    eps: s.eps,
                    budget: s.budget,
                })
            })
            .collect::<Result<Vec<_>, CutError>>()?;
        Ok(Cut {
            skills,
            ranges: self.ranges.clone(),
        })
    }

    /// The skills as the table a chain runs and a blob stores.
    pub fn table<const N: usize>(
        &self,
    ) -> Result<SkillTable<S, G, N>, dcil_core::skill::SkillError> {
        SkillTable::new(&self.skills)
    }

    /// What training needs of the cut: the table, and the states of `states` (the
    /// demonstration the cut was made from) inside each piece, for practice resets.
    pub fn skills<const N: usize>(
        &self,
        states: &[[f32; S]],
    ) -> Result<Skills<S, G, N>, dcil_core::skill::SkillError> {
        Ok(Skills {
            table: self.table()?,
            practice: self.inner_states(states),
        })
    }
}

/// What training needs of a cut demonstration, in one value so that every entry point
/// ([`crate::dcil::train`], [`crate::dcil::Trainer::new`]) trains with the settings' practice
/// resets: the skill table and, per skill, the demonstration's states inside its piece.
#[derive(Debug, Clone, PartialEq)]
pub struct Skills<const S: usize, const G: usize, const N: usize> {
    /// The skills, as a chain runs them and a blob stores them.
    pub table: SkillTable<S, G, N>,
    /// Per skill, the demonstration's states inside its piece ([`Cut::inner_states`]):
    /// where [`DcilConfig::practice_resets`](crate::dcil::DcilConfig::practice_resets) starts a
    /// rollout. A skill without any starts every rollout at its start.
    pub practice: Vec<Vec<[f32; S]>>,
}

impl<const S: usize, const G: usize, const N: usize> Skills<S, G, N> {
    /// Skills with no demonstration behind them (a table made by hand): no practice starts, so
    /// practice resets never start a rollout inside a piece.
    pub fn without_demo(table: SkillTable<S, G, N>) -> Self {
        Self {
            table,
            practice: Vec::new(),
        }
    }
}

pub use crate::config::skills::{ArcEnd, DEFAULT_FLAG_HOLD, SkillCut};

/// Why no skills could be cut.
#[derive(Debug, Clone, PartialEq)]
pub enum CutError {
    /// ε_dist, β or the success radius is not finite and positive.
    BadParameter(&'static str),
    /// The demonstration does not move in goal space.
    NoMotion,
    /// More skills than a policy blob holds.
    TooManySkills(usize),
    /// A turn cut (`eps_turn`) on a state without a heading coordinate.
    NoHeading,
    /// A skill's piece ends past the demonstration it is seen in ([`Cut::in_goal_space`]).
    PieceBeyondDemo {
        /// The skill.
        skill: usize,
        /// The demonstration's states.
        states: usize,
    },
}

impl std::fmt::Display for CutError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadParameter(p) => write!(f, "skill cut: {p} must be finite and positive"),
            Self::NoMotion => write!(f, "the demonstration does not move in goal space"),
            Self::TooManySkills(n) => write!(
                f,
                "{n} skills: more than the {} a policy blob holds (raise eps_dist)",
                dcil_core::format::MAX_SKILLS
            ),
            Self::NoHeading => write!(
                f,
                "skill cut: eps_turn needs a heading in the state, which this environment has not"
            ),
            Self::PieceBeyondDemo { skill, states } => write!(
                f,
                "skill {skill}'s piece ends past the demonstration's {states} states"
            ),
        }
    }
}

impl std::error::Error for CutError {}

/// Cuts `demo` into skills (states without a heading: `eps_turn` must be infinite).
pub fn extract<const S: usize, const G: usize>(
    demo: &Demo<S>,
    space: &GoalSpace<S, G>,
    cut: &SkillCut,
) -> Result<Cut<S, G>, CutError> {
    extract_turning(demo, space, cut, None)
}

/// Cuts `demo` into skills, `heading` being the state coordinate of the heading (radians)
/// that `eps_turn` measures.
pub fn extract_turning<const S: usize, const G: usize>(
    demo: &Demo<S>,
    space: &GoalSpace<S, G>,
    cut: &SkillCut,
    heading: Option<usize>,
) -> Result<Cut<S, G>, CutError> {
    for (name, v) in [
        ("eps_dist", cut.eps_dist),
        ("beta", cut.beta),
        ("samples_per_step", cut.samples_per_step),
        ("eps_success", cut.eps_success),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CutError::BadParameter(name));
        }
    }
    if cut.eps_turn.is_nan() || cut.eps_turn <= 0.0 {
        return Err(CutError::BadParameter("eps_turn"));
    }
    let heading = match heading {
        Some(h) if h < S => Some(h),
        _ if cut.eps_turn.is_finite() => return Err(CutError::NoHeading),
        _ => None,
    };
    // The signed turn between consecutive states, wrapped into [−π, π].
    let turn = |a: &[f32; S], b: &[f32; S]| {
        heading.map_or(0.0, |h| {
            let d = b[h] - a[h];
            libm::atan2f(libm::sinf(d), libm::cosf(d))
        })
    };
    let goals: Vec<[f32; G]> = demo.states.iter().map(|s| space.project(s)).collect();
    let budget = |k: usize| cut.budget(k);
    let held = flags_held(space, &goals, cut.flag_hold.max(1) as usize);
    let mut skills: Vec<Skill<S, G>> = Vec::new();
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    let (mut first, mut acc, mut turned) = (0usize, 0.0f32, 0.0f32);
    // The reference's sum, in its precision.
    let mut acc64 = 0.0f64;
    let Some(&(mut settled)) = goals.first() else {
        return Err(CutError::NoMotion);
    };
    let threshold = cut.eps_dist * (1.0 - 1e-5);
    for j in 1..goals.len() {
        let step = position_distance(space, &goals[j - 1], &goals[j]);
        let past = acc64 > f64::from(cut.eps_dist);
        acc += step;
        acc64 += f64::from(step);
        turned += turn(&demo.states[j - 1], &demo.states[j]);
        let event = held[j] && !same_flags(space, &goals[j], &settled);
        if held[j] {
            settled = goals[j];
        }
        let long = match cut.arc_end {
            ArcEnd::AtLength => acc >= threshold,
            ArcEnd::OnePast => past,
        } || turned.abs() >= cut.eps_turn;
        if event || (long && held[j]) {
            skills.push(Skill {
                start: demo.states[first],
                goal: goals[j],
                eps: cut.eps_success,
                budget: budget(j - first),
            });
            ranges.push((first, j));
            first = j;
            (acc, acc64, turned) = (0.0, 0.0, 0.0);
        }
    }
    let last = goals.len() - 1;
    if first < last {
        if acc < cut.eps_success && !skills.is_empty() {
            if let (Some(prev), Some(range)) = (skills.last_mut(), ranges.last_mut()) {
                prev.goal = goals[last];
                prev.budget = budget(last - range.0);
                range.1 = last;
            }
        } else if acc > 0.0 {
            skills.push(Skill {
                start: demo.states[first],
                goal: goals[last],
                eps: cut.eps_success,
                budget: budget(last - first),
            });
            ranges.push((first, last));
        }
    }
    if skills.is_empty() {
        return Err(CutError::NoMotion);
    }
    if skills.len() > dcil_core::format::MAX_SKILLS {
        return Err(CutError::TooManySkills(skills.len()));
    }
    Ok(Cut { skills, ranges })
}

/// Euclidean distance over the position coordinates (flags left out).
fn position_distance<const S: usize, const G: usize>(
    space: &GoalSpace<S, G>,
    a: &[f32; G],
    b: &[f32; G],
) -> f32 {
    let mut sq = 0.0f32;
    for ((a, b), d) in a.iter().zip(b).zip(space.dims()) {
        if d.kind == GoalKind::Position {
            sq += (a - b) * (a - b);
        }
    }
    sq.sqrt()
}

/// Whether two goals have the same flags.
fn same_flags<const S: usize, const G: usize>(
    space: &GoalSpace<S, G>,
    a: &[f32; G],
    b: &[f32; G],
) -> bool {
    a.iter()
        .zip(b)
        .zip(space.dims())
        .all(|((a, b), d)| d.kind == GoalKind::Position || a == b)
}

/// `held[j]`: goal j's flags equal those of the next `hold − 1` goals (or of every goal to
/// the end, when fewer follow).
fn flags_held<const S: usize, const G: usize>(
    space: &GoalSpace<S, G>,
    goals: &[[f32; G]],
    hold: usize,
) -> Vec<bool> {
    (0..goals.len())
        .map(|j| {
            goals[j..goals.len().min(j + hold)]
                .iter()
                .all(|g| same_flags(space, g, &goals[j]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use dcil_core::GoalDim;

    fn straight(n: usize, step: f32) -> Demo<3> {
        Demo {
            states: (0..n).map(|i| [i as f32 * step, 0.0, 0.0]).collect(),
        }
    }

    /// The paper's cut: pieces of 1.0.
    fn paper() -> SkillCut {
        SkillCut {
            eps_dist: 1.0,
            ..SkillCut::default()
        }
    }

    #[test]
    fn a_cut_seen_in_a_wider_goal_space_keeps_its_pieces() {
        let d = Demo {
            states: (0..26)
                .map(|i| [i as f32 * 0.1, 0.0, -(i as f32)])
                .collect(),
        };
        let c = extract(&d, &GoalSpace::<3, 2>::prefix(), &paper()).unwrap();
        // The same space gives the same cut back.
        assert_eq!(
            c.in_goal_space(&GoalSpace::<3, 2>::prefix(), &d.states),
            Ok(c.clone())
        );
        let wide = GoalSpace::<3, 3>::prefix();
        let w = c.in_goal_space(&wide, &d.states).unwrap();
        assert_eq!(w.ranges, c.ranges);
        for (a, b) in w.skills.iter().zip(&c.skills) {
            assert_eq!((a.start, a.eps, a.budget), (b.start, b.eps, b.budget));
            assert_eq!(a.goal[..2], b.goal[..]);
        }
        // The third coordinate is the piece's end state's.
        assert_eq!(w.skills[0].goal[2], -10.0);
        // A demonstration shorter than the cut's pieces is refused.
        assert_eq!(
            c.in_goal_space(&wide, &d.states[..5]),
            Err(CutError::PieceBeyondDemo {
                skill: 0,
                states: 5
            })
        );
    }

    #[test]
    fn equal_arc_pieces_with_reference_budgets() {
        // 0 .. 2.5 in steps of 0.1: pieces end at 1.0, 2.0, then the 0.5 rest.
        let d = straight(26, 0.1);
        let c = extract(&d, &GoalSpace::<3, 2>::prefix(), &paper()).unwrap();
        assert_eq!(c.ranges, vec![(0, 10), (10, 20), (20, 25)]);
        let s = c.skills;
        assert_eq!(s.len(), 3);
        assert!((s[0].goal[0] - 1.0).abs() < 1e-5 && (s[1].goal[0] - 2.0).abs() < 1e-5);
        assert_eq!(
            s.iter().map(|k| k.budget).collect::<Vec<_>>(),
            vec![12, 12, 6]
        );
        assert_eq!(s[1].start, d.states[10]);
        assert_eq!(s[0].start, d.states[0]);
    }

    #[test]
    fn the_reference_loop_ends_a_piece_one_state_past_the_arc() {
        let space = GoalSpace::<3, 2>::prefix();
        let reference = SkillCut {
            arc_end: ArcEnd::OnePast,
            ..paper()
        };
        // Steps of 0.125 sum exactly: 8 of them make 1.0, which is not beyond 1.0; the 9th
        // is, and the piece takes one state more, as the reference's loop does.
        let d = straight(31, 0.125);
        let c = extract(&d, &space, &reference).unwrap();
        assert_eq!(c.ranges, vec![(0, 10), (10, 20), (20, 30)]);
        assert_eq!(
            c.skills.iter().map(|k| k.budget).collect::<Vec<_>>(),
            vec![12, 12, 12]
        );
        let at = extract(&d, &space, &paper()).unwrap();
        assert_eq!(at.ranges[..3], [(0, 8), (8, 16), (16, 24)]);
        // 0.1-spaced: 11 or 12 states a piece (1.1–1.2 of arc, budgets 13 or 15), by rounding.
        let d = straight(60, 0.1);
        let c = extract(&d, &space, &reference).unwrap();
        let (last, whole) = c.ranges.split_last().unwrap();
        assert!(whole.len() >= 4, "{:?}", c.ranges);
        for (i, &(a, b)) in whole.iter().enumerate() {
            assert!(matches!(b - a, 11 | 12), "{:?}", c.ranges);
            assert_eq!(c.skills[i].budget, if b - a == 11 { 13 } else { 15 });
        }
        assert_eq!(last.1, 59);
        // The key reads back and stays out of the TOML at its default.
        let text = toml::to_string(&reference).unwrap();
        assert!(text.contains("arc_end = \"one-past\""), "{text}");
        assert!(!toml::to_string(&paper()).unwrap().contains("arc_end"));
        assert_eq!(toml::from_str::<SkillCut>(&text).unwrap(), reference);
    }

    /// 1.0 straight along +x, a U-turn on a 0.5 radius (heading 0 → π, through the ±π
    /// wrap when `offset` shifts the headings), 1.0 straight back; steps of about 0.1.
    fn hairpin(offset: f32) -> Demo<3> {
        let wrap = |t: f32| libm::atan2f(libm::sinf(t), libm::cosf(t));
        let mut states: Vec<[f32; 3]> = (0..10)
            .map(|i| [i as f32 * 0.1, 0.0, wrap(offset)])
            .collect();
        for k in 0..=16 {
            let t = core::f32::consts::PI * k as f32 / 16.0;
            states.push([
                1.0 + 0.5 * libm::sinf(t),
                0.5 - 0.5 * libm::cosf(t),
                wrap(t + offset),
            ]);
        }
        states.extend((1..=10).map(|i| {
            [
                1.0 - i as f32 * 0.1,
                1.0,
                wrap(core::f32::consts::PI + offset),
            ]
        }));
        Demo { states }
    }

    #[test]
    fn a_turn_cut_ends_pieces_inside_a_hairpin() {
        let space = GoalSpace::<3, 2>::prefix();
        let plain = SkillCut::default();
        let d = hairpin(0.0);
        // Arc length alone: pieces of 2.0 (the U-turn is 1.57 of arc); infinite eps_turn is
        // the same cut with or without a heading.
        let by_arc = extract(&d, &space, &plain).unwrap();
        assert_eq!(
            by_arc,
            extract_turning(&d, &space, &plain, Some(2)).unwrap()
        );
        let turning = SkillCut {
            eps_turn: 1.5,
            ..plain
        };
        for offset in [0.0, 2.5, -2.0] {
            let c = extract_turning(&hairpin(offset), &space, &turning, Some(2)).unwrap();
            // The turn of π is cut at 1.5 rad and again at π: two boundaries in the U-turn.
            let inside = c.ranges.iter().filter(|r| (10..=26).contains(&r.1)).count();
            assert_eq!(inside, 2, "offset {offset}: {:?}", c.ranges);
            assert!(c.skills.len() > by_arc.skills.len());
        }
        assert_eq!(
            extract(&d, &space, &turning),
            Err(CutError::NoHeading),
            "a turn cut without a heading is an error, not a silent arc cut"
        );
        for bad in [0.0, -1.0, f32::NAN] {
            let c = SkillCut {
                eps_turn: bad,
                ..plain
            };
            assert_eq!(
                extract_turning(&d, &space, &c, Some(2)),
                Err(CutError::BadParameter("eps_turn"))
            );
        }
    }

    #[test]
    fn paper_budgets_count_env_steps() {
        let d = straight(21, 0.1);
        let cut = SkillCut {
            samples_per_step: 2.0,
            ..paper()
        };
        let s = extract(&d, &GoalSpace::<3, 2>::prefix(), &cut)
            .unwrap()
            .skills;
        assert_eq!(s.iter().map(|k| k.budget).collect::<Vec<_>>(), vec![6, 6]);
    }

    #[test]
    fn a_tiny_rest_is_merged() {
        let d = straight(22, 0.1); // 2.1: the last 0.05 < 0.1 would sit in the previous disk
        let mut states = d.states;
        states[21][0] = 2.05;
        let d = Demo { states };
        let c = extract(&d, &GoalSpace::<3, 2>::prefix(), &paper()).unwrap();
        assert_eq!(c.ranges[1], (10, 21));
        let s = c.skills;
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].goal[0], 2.05);
        assert_eq!(s[1].budget, 13);
    }

    /// x moves by 0.1 per state; the flag is 1 on `on` (a blip, then a long hold).
    fn flagged(n: usize, on: impl Fn(usize) -> bool) -> (Demo<3>, GoalSpace<3, 2>) {
        let states = (0..n)
            .map(|i| [i as f32 * 0.1, f32::from(u8::from(on(i))), 0.0])
            .collect();
        let space = GoalSpace::new([GoalDim::position(0), GoalDim::flag(1)]).unwrap();
        (Demo { states }, space)
    }

    #[test]
    fn a_flag_change_ends_a_skill_and_a_held_blip_does_not() {
        let ends = |on: &dyn Fn(usize) -> bool, cut: &SkillCut| {
            let (d, space) = flagged(31, on);
            let c = extract(&d, &space, cut).unwrap();
            let flags: Vec<f32> = c.skills.iter().map(|k| k.goal[1]).collect();
            (c.ranges, flags)
        };
        let blip = |i: usize| i == 10 || i == 11 || i >= 20;
        // Every change is an event by default: a rise at 12 ends a piece 0.2 after the arc cut,
        // and a blip makes two pieces.
        assert_eq!(
            ends(&|i| i >= 12, &paper()),
            (
                vec![(0, 10), (10, 12), (12, 22), (22, 30)],
                vec![0.0, 1.0, 1.0, 1.0]
            )
        );
        assert_eq!(
            ends(&blip, &paper()),
            (
                vec![(0, 10), (10, 12), (12, 20), (20, 30)],
                vec![1.0, 0.0, 1.0, 1.0]
            )
        );
        let hold = SkillCut {
            flag_hold: 5,
            ..paper()
        };
        // A rise at 17 that holds: a piece ends there, the arc cuts go on from it.
        assert_eq!(
            ends(&|i| i >= 17, &hold),
            (
                vec![(0, 10), (10, 17), (17, 27), (27, 30)],
                vec![0.0, 1.0, 1.0, 1.0]
            )
        );
        // 10 and 11 do not hold (the rise at 12 follows): the piece ends on the rise.
        assert_eq!(
            ends(&|i| i >= 12, &hold),
            (vec![(0, 12), (12, 22), (22, 30)], vec![1.0, 1.0, 1.0])
        );
        // A 2-state blip at 10–11 is neither an event nor a goal: the arc cut waits for 12.
        assert_eq!(
            ends(&blip, &hold),
            (vec![(0, 12), (12, 20), (20, 30)], vec![0.0, 1.0, 1.0])
        );
    }

    #[test]
    fn the_default_hold_is_left_out_of_the_settings() {
        let text = toml::to_string(&SkillCut::default()).unwrap();
        assert!(!text.contains("flag_hold"), "{text}");
        let back: SkillCut = toml::from_str(&text).unwrap();
        assert_eq!(back, SkillCut::default());
        let three = SkillCut {
            flag_hold: 5,
            ..SkillCut::default()
        };
        let text = toml::to_string(&three).unwrap();
        assert_eq!(toml::from_str::<SkillCut>(&text).unwrap(), three);
    }

    #[test]
    fn bad_input_is_refused() {
        let still = Demo {
            states: vec![[1.0, 1.0, 0.0]; 5],
        };
        assert_eq!(
            extract(&still, &GoalSpace::<3, 2>::prefix(), &paper()).unwrap_err(),
            CutError::NoMotion
        );
        let cut = SkillCut {
            eps_dist: 0.0,
            ..paper()
        };
        assert_eq!(
            extract(&straight(5, 0.1), &GoalSpace::<3, 2>::prefix(), &cut).unwrap_err(),
            CutError::BadParameter("eps_dist")
        );
        let cut = SkillCut {
            eps_dist: 0.05,
            ..paper()
        };
        assert!(matches!(
            extract(&straight(100, 0.1), &GoalSpace::<3, 2>::prefix(), &cut).unwrap_err(),
            CutError::TooManySkills(_)
        ));
    }
}
