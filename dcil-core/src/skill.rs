//! The skill table extracted from one demonstration (the "divide" step's output).

/// One skill: reach `goal` within `eps`, in at most `budget` control steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skill<const G: usize> {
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
    /// A goal or the initial state holds NaN or an infinity.
    NonFinite {
        /// The skill index, or `None` for the initial state.
        skill: Option<usize>,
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
}

/// Up to `N` skills over `G`-dimensional goals, plus the demonstration's initial state (`S`).
#[derive(Debug, Clone, PartialEq)]
pub struct SkillTable<const S: usize, const G: usize, const N: usize> {
    initial_state: [f32; S],
    skills: heapless::Vec<Skill<G>, N>,
}

impl<const S: usize, const G: usize, const N: usize> SkillTable<S, G, N> {
    /// A validated table: at least one skill, finite values, `eps > 0`, budgets >= 1.
    pub fn new(initial_state: [f32; S], skills: &[Skill<G>]) -> Result<Self, SkillError> {
        if skills.is_empty() {
            return Err(SkillError::Empty);
        }
        if !initial_state.iter().all(|v| v.is_finite()) {
            return Err(SkillError::NonFinite { skill: None });
        }
        let mut table = heapless::Vec::new();
        for (i, s) in skills.iter().enumerate() {
            if !s.goal.iter().all(|v| v.is_finite()) {
                return Err(SkillError::NonFinite { skill: Some(i) });
            }
            if !(s.eps.is_finite() && s.eps > 0.0) {
                return Err(SkillError::BadTolerance { skill: i });
            }
            if s.budget == 0 {
                return Err(SkillError::ZeroBudget { skill: i });
            }
            table
                .push(*s)
                .map_err(|_| SkillError::TooMany { capacity: N })?;
        }
        Ok(Self {
            initial_state,
            skills: table,
        })
    }

    /// The demonstration's first state, where a chained run starts.
    pub fn initial_state(&self) -> &[f32; S] {
        &self.initial_state
    }

    /// The skills, in chain order (never empty).
    pub fn skills(&self) -> &[Skill<G>] {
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
    pub fn get(&self, i: usize) -> Option<&Skill<G>> {
        self.skills.get(i)
    }

    /// Σ T_i, the longest a chain can run (saturating).
    pub fn total_budget(&self) -> u64 {
        self.skills.iter().map(|s| u64::from(s.budget)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sk(x: f32, budget: u32) -> Skill<2> {
        Skill {
            goal: [x, 0.0],
            eps: 0.1,
            budget,
        }
    }

    #[test]
    fn validates() {
        assert_eq!(
            SkillTable::<3, 2, 4>::new([0.0; 3], &[]).unwrap_err(),
            SkillError::Empty
        );
        let five = [sk(1.0, 3); 5];
        assert_eq!(
            SkillTable::<3, 2, 4>::new([0.0; 3], &five).unwrap_err(),
            SkillError::TooMany { capacity: 4 }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new([0.0; 3], &[sk(1.0, 0)]).unwrap_err(),
            SkillError::ZeroBudget { skill: 0 }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new([0.0; 3], &[sk(1.0, 1), sk(f32::NAN, 1)]).unwrap_err(),
            SkillError::NonFinite { skill: Some(1) }
        );
        assert_eq!(
            SkillTable::<3, 2, 4>::new([f32::INFINITY, 0.0, 0.0], &[sk(1.0, 1)]).unwrap_err(),
            SkillError::NonFinite { skill: None }
        );
        let mut bad = sk(1.0, 1);
        bad.eps = 0.0;
        assert_eq!(
            SkillTable::<3, 2, 4>::new([0.0; 3], &[bad]).unwrap_err(),
            SkillError::BadTolerance { skill: 0 }
        );
        let t = SkillTable::<3, 2, 4>::new([0.5; 3], &[sk(1.0, 3), sk(2.0, 4)]).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.total_budget(), 7);
        assert_eq!(t.initial_state(), &[0.5; 3]);
    }
}
