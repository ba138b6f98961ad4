//! The "divide" step: cut a projected demonstration into skills of equal arc length.
//!
//! Boundary rule (see `docs/maze.md`): walk the demonstration accumulating the goal-space
//! distance between consecutive states; a skill ends at the first state where the accumulated
//! length reaches ε_dist (within a relative 1e-5, so that ten steps of 0.1 make 1.0 whatever
//! the rounding). The next skill starts at that state. What is left at the end becomes a last
//! skill ending at the final state, unless it is shorter than the success radius: then it is
//! merged into the previous skill (a goal inside the previous goal's success disk would be
//! reached at once).
//!
//! Skill i = (start state s_i, goal g_i = p_G(end state), budget T_i) with
//! `T_i = max(1, floor(β · k_i / samples_per_step))`, k_i the number of demonstration steps
//! in the piece. With `samples_per_step = 1` (the default) this is the reference code's
//! `int(1.25·k)` counting demonstration samples; with 2 it counts env steps of the maze (two
//! substeps each), the paper's "length of the sub-trajectory in time steps".

use dcil_core::{GoalSpace, Skill, SkillTable};

use crate::demo::Demo;

/// One extracted skill.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoSkill<const S: usize, const G: usize> {
    /// Where training resets for this skill (a demonstration state, heading included).
    pub start: [f32; S],
    /// The skill-goal.
    pub goal: [f32; G],
    /// Success radius.
    pub eps: f32,
    /// Budget in env steps.
    pub budget: u32,
    /// Demonstration indices `[first, last]` of the piece.
    pub demo_range: (usize, usize),
}

/// Parameters of the cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkillCut {
    /// Arc length of a skill, ε_dist.
    pub eps_dist: f32,
    /// Budget slack β.
    pub beta: f32,
    /// Demonstration samples per env step (1: the reference code; 2: the paper in the maze).
    pub samples_per_step: f32,
    /// Success radius of each goal.
    pub eps_success: f32,
}

impl Default for SkillCut {
    fn default() -> Self {
        Self {
            eps_dist: 1.0,
            beta: 1.25,
            samples_per_step: 1.0,
            eps_success: 0.1,
        }
    }
}

/// Why no skills could be cut.
#[derive(Debug, Clone, PartialEq)]
pub enum CutError {
    /// ε_dist, β or the success radius is not finite and positive.
    BadParameter(&'static str),
    /// The demonstration does not move in goal space.
    NoMotion,
    /// More skills than a policy blob holds.
    TooManySkills(usize),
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
        }
    }
}

impl std::error::Error for CutError {}

/// Cuts `demo` into skills.
pub fn extract<const S: usize, const G: usize>(
    demo: &Demo<S>,
    space: &GoalSpace<S, G>,
    cut: &SkillCut,
) -> Result<Vec<DemoSkill<S, G>>, CutError> {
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
    let goals: Vec<[f32; G]> = demo.states.iter().map(|s| space.project(s)).collect();
    let budget = |k: usize| ((cut.beta * k as f32 / cut.samples_per_step).floor() as u32).max(1);
    let mut skills: Vec<DemoSkill<S, G>> = Vec::new();
    let (mut first, mut acc) = (0usize, 0.0f32);
    let threshold = cut.eps_dist * (1.0 - 1e-5);
    for j in 1..goals.len() {
        acc += space.distance(&goals[j - 1], &goals[j]);
        if acc >= threshold {
            skills.push(DemoSkill {
                start: demo.states[first],
                goal: goals[j],
                eps: cut.eps_success,
                budget: budget(j - first),
                demo_range: (first, j),
            });
            first = j;
            acc = 0.0;
        }
    }
    let last = goals.len() - 1;
    if first < last {
        if acc < cut.eps_success && !skills.is_empty() {
            if let Some(prev) = skills.last_mut() {
                prev.goal = goals[last];
                prev.budget = budget(last - prev.demo_range.0);
                prev.demo_range.1 = last;
            }
        } else if acc > 0.0 {
            skills.push(DemoSkill {
                start: demo.states[first],
                goal: goals[last],
                eps: cut.eps_success,
                budget: budget(last - first),
                demo_range: (first, last),
            });
        }
    }
    if skills.is_empty() {
        return Err(CutError::NoMotion);
    }
    if skills.len() > dcil_core::format::MAX_SKILLS {
        return Err(CutError::TooManySkills(skills.len()));
    }
    Ok(skills)
}

/// The skills as dcil-core's table (what the chain and the blob use).
pub fn table<const S: usize, const G: usize, const N: usize>(
    demo: &Demo<S>,
    skills: &[DemoSkill<S, G>],
) -> Result<SkillTable<S, G, N>, dcil_core::skill::SkillError> {
    let list: Vec<Skill<G>> = skills
        .iter()
        .map(|s| Skill {
            goal: s.goal,
            eps: s.eps,
            budget: s.budget,
        })
        .collect();
    SkillTable::new(demo.states[0], &list)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(n: usize, step: f32) -> Demo<3> {
        Demo {
            states: (0..n).map(|i| [i as f32 * step, 0.0, 0.0]).collect(),
        }
    }

    #[test]
    fn equal_arc_pieces_with_reference_budgets() {
        // 0 .. 2.5 in steps of 0.1: pieces end at 1.0, 2.0, then the 0.5 rest.
        let d = straight(26, 0.1);
        let s = extract(&d, &GoalSpace::<3, 2>::prefix(), &SkillCut::default()).unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(
            s.iter().map(|k| k.demo_range).collect::<Vec<_>>(),
            vec![(0, 10), (10, 20), (20, 25)]
        );
        assert!((s[0].goal[0] - 1.0).abs() < 1e-5 && (s[1].goal[0] - 2.0).abs() < 1e-5);
        assert_eq!(
            s.iter().map(|k| k.budget).collect::<Vec<_>>(),
            vec![12, 12, 6]
        );
        assert_eq!(s[1].start, d.states[10]);
        assert_eq!(s[0].start, d.states[0]);
    }

    #[test]
    fn paper_budgets_count_env_steps() {
        let d = straight(21, 0.1);
        let cut = SkillCut {
            samples_per_step: 2.0,
            ..SkillCut::default()
        };
        let s = extract(&d, &GoalSpace::<3, 2>::prefix(), &cut).unwrap();
        assert_eq!(s.iter().map(|k| k.budget).collect::<Vec<_>>(), vec![6, 6]);
    }

    #[test]
    fn a_tiny_rest_is_merged() {
        let d = straight(22, 0.1); // 2.1: the last 0.05 < 0.1 would sit in the previous disk
        let mut states = d.states;
        states[21][0] = 2.05;
        let d = Demo { states };
        let s = extract(&d, &GoalSpace::<3, 2>::prefix(), &SkillCut::default()).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].demo_range, (10, 21));
        assert_eq!(s[1].goal[0], 2.05);
        assert_eq!(s[1].budget, 13);
    }

    #[test]
    fn bad_input_is_refused() {
        let still = Demo {
            states: vec![[1.0, 1.0, 0.0]; 5],
        };
        assert_eq!(
            extract(&still, &GoalSpace::<3, 2>::prefix(), &SkillCut::default()).unwrap_err(),
            CutError::NoMotion
        );
        let cut = SkillCut {
            eps_dist: 0.0,
            ..SkillCut::default()
        };
        assert_eq!(
            extract(&straight(5, 0.1), &GoalSpace::<3, 2>::prefix(), &cut).unwrap_err(),
            CutError::BadParameter("eps_dist")
        );
        let cut = SkillCut {
            eps_dist: 0.05,
            ..SkillCut::default()
        };
        assert!(matches!(
            extract(&straight(100, 0.1), &GoalSpace::<3, 2>::prefix(), &cut).unwrap_err(),
            CutError::TooManySkills(_)
        ));
    }

    #[test]
    fn rrt_demos_give_about_twenty_skills() {
        for seed in 1..=3 {
            let d = crate::demo::rrt_maze_demo(seed, &Default::default()).unwrap();
            let s = extract(&d, &GoalSpace::<3, 2>::prefix(), &SkillCut::default()).unwrap();
            assert!(
                (15..=24).contains(&s.len()),
                "seed {seed}: {} skills",
                s.len()
            );
            let t = table::<3, 2, 32>(&d, &s).unwrap();
            assert_eq!(t.len(), s.len());
        }
    }
}
