//! Skills: the "divide" step's output, and what the chain and the blob carry.
//!
//! One [`Skill`] is the whole concept: where the demonstration was when the skill starts (the
//! state training resets to), the goal it must reach, the success radius and the time budget.
//! A [`SkillTable`] is the ordered, validated list a chain runs; the chain starts where skill 0
//! starts.

/// One skill: from `start`, reach `goal` within `eps` in at most `budget` control steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skill<const S: usize, const G: usize> {
    /// The demonstrated state where the skill starts (training resets here).
    pub start: [f32; S],
    /// The skill-goal g_i.
    pub goal: [f32; G],
    /// Success radius ε_success.
    pub eps: f32,
    /// Time budget T_i, in control steps (>= 1).
    pub budget: u32,
}

/// Why a skill table was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkillError {
    /// A table needs at least one skill.
    Empty,
    /// More skills than the compile-time capacity.
    TooMany {
        /// The capacity `N`.
        capacity: usize,
    },
    /// A start or a goal holds NaN or an infinity.
    NonFinite {
        /// The skill index.
        skill: usize,
    },
    /// `eps` is not finite and positive.
    BadTolerance {
        /// The skill index.
        skill: usize,
    },
    /// A budget of zero steps.
    ZeroBudget {
        /// The skill index.
        skill: usize,
    },
    /// A budget of more than [`MAX_BUDGET`] steps (a chain that would run for days).
    BudgetTooLong {
        /// The skill index.
        skill: usize,
    },
}

/// The longest budget a skill may have, in control steps: 100,000 (5.6 h at the maze's
/// 0.2 s period). Budgets come from `β · states / samples per step`; a larger one is a setting
/// gone wrong (`β = 1e30` saturates u32 at 4.29e9 steps), and its chain would never end in an
/// evaluation nor on a device.
pub const MAX_BUDGET: u32 = 100_000;

impl core::fmt::Display for SkillError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Empty => write!(f, "no skills"),
            Self::TooMany { capacity } => write!(f, "more than {capacity} skills"),
            Self::NonFinite { skill } => write!(f, "skill {skill}: NaN or infinite start or goal"),
            Self::BadTolerance { skill } => write!(f, "skill {skill}: eps must be > 0"),
            Self::ZeroBudget { skill } => write!(f, "skill {skill}: budget must be >= 1"),
            Self::BudgetTooLong { skill } => write!(
                f,
                "skill {skill}: budget over {MAX_BUDGET} control steps (check skills.beta and skills.samples_per_step)"
            ),
        }
    }
}

/// Up to `N` skills over `S`-dimensional states and `G`-dimensional goals, in chain order.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillTable<const S: usize, const G: usize, const N: usize> {
    /// Skill 0's start, kept apart so that reading it cannot fail.
    initial_state: [f32; S],
    skills: heapless::Vec<Skill<S, G>, N>,
}

impl<const S: usize, const G: usize, const N: usize> SkillTable<S, G, N> {
    /// A validated table: at least one skill, finite values, `eps > 0`, budgets in
    /// `1..=MAX_BUDGET`.
    pub fn new(skills: &[Skill<S, G>]) -> Result<Self, SkillError> {
        Self::from_skills(skills.iter().copied())
    }

    /// [`Self::new`] over skills produced one at a time, built in place (the loader's path: no
    /// list of skills besides the table).
    #[inline(always)]
    pub fn from_skills(skills: impl IntoIterator<Item = Skill<S, G>>) -> Result<Self, SkillError> {
        let mut table = heapless::Vec::new();
        for (i, s) in skills.into_iter().enumerate() {
            if !(s.start.iter().chain(&s.goal)).all(|v| v.is_finite()) {
                return Err(SkillError::NonFinite { skill: i });
            }
            if !(s.eps.is_finite() && s.eps > 0.0) {
                return Err(SkillError::BadTolerance { skill: i });
            }
            if s.budget == 0 {
                return Err(SkillError::ZeroBudget { skill: i });
            }
            if s.budget > MAX_BUDGET {
                return Err(SkillError::BudgetTooLong { skill: i });
            }
            table
                .push(s)
                .map_err(|_| SkillError::TooMany { capacity: N })?;
        }
        let first = table.first().ok_or(SkillError::Empty)?;
        Ok(Self {
            initial_state: first.start,
            skills: table,
        })
    }

    /// Where a chained run starts: skill 0's start.
    pub fn initial_state(&self) -> &[f32; S] {
        &self.initial_state
    }

    /// The skills, in chain order (never empty).
    pub fn skills(&self) -> &[Skill<S, G>] {
        &self.skills
    }

    /// Number of skills (>= 1).
    pub fn len(&self) -> usize {
        self.skills.len()
    }

    /// Always false: a table holds at least one skill.
    pub fn is_empty(&self) -> bool {
        self.skills.is_empty()
    }

    /// Skill `i`, if it exists.
    pub fn get(&self, i: usize) -> Option<&Skill<S, G>> {
        self.skills.get(i)
    }

    /// Σ T_i, the longest a chain can run.
    pub fn total_budget(&self) -> u64 {
        self.skills.iter().map(|s| u64::from(s.budget)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sk(x: f32, budget: u32) -> Skill<3, 2> {
        Skill {
            start: [x - 1.0, 0.0, 0.0],
            goal: [x, 0.0],
            eps: 0.1,
            budget,
        }
    }

    #[test]
    fn validates() {
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[]).unwrap_err(),
            SkillError::Empty
        );
        let five = [sk(1.0, 3); 5];
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&five).unwrap_err(),
            SkillError::TooMany { capacity: 4 }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[sk(1.0, 0)]).unwrap_err(),
            SkillError::ZeroBudget { skill: 0 }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[sk(1.0, MAX_BUDGET), sk(1.0, MAX_BUDGET + 1)])
                .unwrap_err(),
            SkillError::BudgetTooLong { skill: 1 }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[sk(1.0, 1), sk(f32::NAN, 1)]).unwrap_err(),
            SkillError::NonFinite { skill: 1 }
        );
        let mut bad_start = sk(1.0, 1);
        bad_start.start[2] = f32::INFINITY;
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[bad_start]).unwrap_err(),
            SkillError::NonFinite { skill: 0 }
        );
        let mut bad = sk(1.0, 1);
        bad.eps = 0.0;
        assert_eq!(
            SkillTable::<3, 2, 4>::new(&[bad]).unwrap_err(),
            SkillError::BadTolerance { skill: 0 }
        );
        let t = SkillTable::<3, 2, 4>::new(&[sk(1.0, 3), sk(2.0, 4)]).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.total_budget(), 7);
        assert_eq!(t.initial_state(), &[0.0; 3]);
        assert_eq!(t.get(1).map(|s| s.start), Some([1.0, 0.0, 0.0]));
    }
}
