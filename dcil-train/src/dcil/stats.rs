//! Per-skill statistics of training: windowed success ratios (for the inverse-success
//! selection and the exploration of unsolved skills) and the links between consecutive skills.

use std::collections::VecDeque;

use rand_core::Rng;

use super::DcilConfig;
use crate::rng::uniform_f32;

/// A skill at or below this windowed success ratio gets the selection's top weight and the
/// extra exploration.
const UNSOLVED_RATIO: f32 = 0.1;

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct SkillStats {
    window: usize,
    results: Vec<VecDeque<bool>>,
    /// Attempts in a row that ended with the skill unsolved.
    unsolved_run: Vec<u32>,
    /// Per skill i: the outcomes of skill i + 1 entered by overshoot from skill i's success.
    links: Vec<VecDeque<bool>>,
    /// Entries in a row after which skill i's link was broken.
    broken_run: Vec<u32>,
}

fn push_window(r: &mut VecDeque<bool>, window: usize, ok: bool) {
    if r.len() == window {
        r.pop_front();
    }
    r.push_back(ok);
}

/// The share of successes in `r` (`None` when empty).
fn share(r: &VecDeque<bool>) -> Option<f32> {
    (!r.is_empty()).then(|| r.iter().filter(|x| **x).count() as f32 / r.len() as f32)
}

/// A run of outcomes in a row that met a condition: one longer, or over.
fn extend_run(run: &mut u32, still: bool) {
    *run = if still { run.saturating_add(1) } else { 0 };
}

impl SkillStats {
    /// Number of skills.
    pub(super) fn len(&self) -> usize {
        self.results.len()
    }

    pub(super) fn new(n: usize, window: usize) -> Self {
        Self {
            window,
            results: vec![Default::default(); n],
            unsolved_run: vec![0; n],
            links: vec![Default::default(); n],
            broken_run: vec![0; n],
        }
    }

    pub(super) fn record(&mut self, skill: usize, ok: bool) {
        push_window(&mut self.results[skill], self.window, ok);
        let still = self.unsolved(skill);
        extend_run(&mut self.unsolved_run[skill], still);
    }

    /// Records the outcome of an attempt at `skill + 1` entered by overshoot from `skill`.
    pub(super) fn record_link(&mut self, skill: usize, ok: bool) {
        push_window(&mut self.links[skill], self.window, ok);
        let still = self.link_broken(skill);
        extend_run(&mut self.broken_run[skill], still);
    }

    /// Whether `skill`'s successes fail to lead on: a full window of overshoot entries into
    /// the next skill at most [`UNSOLVED_RATIO`] successful while the next skill is solved.
    pub(super) fn link_broken(&self, skill: usize) -> bool {
        let l = &self.links[skill];
        l.len() == self.window
            && share(l).is_some_and(|r| r <= UNSOLVED_RATIO)
            && skill + 1 < self.results.len()
            && !self.unsolved(skill + 1)
    }

    /// `skill`'s success ratio over its window (`None` before its first attempt).
    fn ratio(&self, skill: usize) -> Option<f32> {
        share(&self.results[skill])
    }

    /// Whether `skill`'s windowed success ratio is at most [`UNSOLVED_RATIO`] (no attempt yet
    /// counts).
    pub(super) fn unsolved(&self, skill: usize) -> bool {
        self.ratio(skill).is_none_or(|r| r <= UNSOLVED_RATIO)
    }

    /// Whether `skill` is unsolved after at least `attempts` attempts in a row (never for 0).
    pub(super) fn stuck(&self, skill: usize, attempts: u32) -> bool {
        attempts > 0
            && self.unsolved(skill)
            && self.unsolved_run.get(skill).is_some_and(|&r| r >= attempts)
    }

    /// The std multiplier of a training rollout of `skill` (`DcilConfig::explore_unsolved`,
    /// doubled after `explore_double_after` unsolved attempts in a row).
    pub(super) fn explore_scale(&self, skill: usize, cfg: &DcilConfig) -> f32 {
        // A factor of 1 is "the policy's own noise", doubled or not.
        if cfg.explore_unsolved == 1.0 {
            return 1.0;
        }
        let run = if self.unsolved(skill) {
            self.unsolved_run[skill]
        } else if cfg.explore_links && self.link_broken(skill) {
            self.broken_run[skill]
        } else {
            return 1.0;
        };
        let stuck = cfg.explore_double_after > 0 && run >= cfg.explore_double_after;
        cfg.explore_unsolved * if stuck { 2.0 } else { 1.0 }
    }

    /// Fitness-proportionate (roulette-wheel) selection on the inverse success ratio; with
    /// `links`, on the worse of a skill's own ratio and its link's (a link without entries
    /// yet does not count).
    pub(super) fn select(&self, rng: &mut impl Rng, links: bool) -> usize {
        let n = self.results.len();
        if self.results.iter().any(|r| r.is_empty()) {
            return crate::rng::below(rng, n);
        }
        let weight = |ratio: Option<f32>| match ratio {
            Some(sr) if sr > UNSOLVED_RATIO => 1.0 / sr,
            _ => 10.0,
        };
        let w: Vec<f32> = (0..n)
            .map(|i| {
                let own = weight(self.ratio(i));
                match self.links.get(i).and_then(share) {
                    Some(l) if links => own.max(weight(Some(l))),
                    _ => own,
                }
            })
            .collect();
        let total: f32 = w.iter().sum();
        let mut pick = uniform_f32(rng) * total;
        for (i, wi) in w.iter().enumerate() {
            if pick < *wi {
                return i;
            }
            pick -= wi;
        }
        n - 1
    }
}

#[cfg(test)]
mod tests {
    use super::SkillStats;
    use crate::dcil::DcilConfig;
    use rand_core::SeedableRng;

    /// How often each skill is picked in 20,000 draws.
    fn picks(st: &SkillStats, links: bool) -> Vec<usize> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut n = vec![0; st.len()];
        for _ in 0..20_000 {
            n[st.select(&mut rng, links)] += 1;
        }
        n
    }

    #[test]
    fn link_selection_trains_the_skill_before_a_broken_link() {
        let mut st = SkillStats::new(3, 10);
        for i in 0..3 {
            for _ in 0..10 {
                st.record(i, true);
            }
        }
        // Every skill succeeds: both selections are uniform.
        let (plain, linked) = (picks(&st, false), picks(&st, true));
        assert!(
            plain.iter().all(|&k| (6_000..7_400).contains(&k)),
            "{plain:?}"
        );
        assert_eq!(plain, linked);
        // Skill 1 entered from skill 0's success fails: with links skill 0 weighs 10 of 12.
        for _ in 0..10 {
            st.record_link(0, false);
        }
        assert_eq!(picks(&st, false), plain);
        let linked = picks(&st, true);
        assert!((15_800..17_500).contains(&linked[0]), "{linked:?}");
        // A working link changes nothing.
        for _ in 0..10 {
            st.record_link(1, true);
        }
        assert_eq!(picks(&st, true)[1..], linked[1..]);
    }

    #[test]
    fn unsolved_skills_and_their_runs_of_attempts() {
        let mut st = SkillStats::new(2, 10);
        // No attempt yet counts as unsolved; a run of failures grows the count.
        assert!(st.unsolved(0));
        for _ in 0..25 {
            st.record(0, false);
        }
        assert_eq!(st.unsolved_run[0], 25);
        assert!(st.stuck(0, 25) && !st.stuck(0, 26) && !st.stuck(0, 0));
        // One success in a window of 10 is still ≤ 10 %: unsolved, the run goes on.
        st.record(0, true);
        assert!(st.unsolved(0));
        assert_eq!(st.unsolved_run[0], 26);
        // Two in the window are 20 %: solved, and the run starts again.
        st.record(0, true);
        assert!(!st.unsolved(0));
        assert_eq!(st.unsolved_run[0], 0);
        assert!(!st.stuck(0, 1));
        // The other skill is untouched.
        assert_eq!(st.unsolved_run[1], 0);
        assert!(st.unsolved(1));
    }

    #[test]
    fn a_link_is_broken_when_the_next_skill_works_but_not_from_this_ones_end() {
        let cfg = DcilConfig::default();
        let mut st = SkillStats::new(2, 10);
        // Skill 1 solved from its own start.
        for _ in 0..10 {
            st.record(1, true);
        }
        assert_eq!(st.explore_scale(0, &cfg), cfg.explore_unsolved);
        for _ in 0..10 {
            st.record(0, true);
        }
        assert_eq!(st.explore_scale(0, &cfg), 1.0);
        // Nine failed entries are not yet a full window; the tenth is.
        for k in 0..10 {
            assert!(!st.link_broken(0), "entry {k}");
            st.record_link(0, false);
        }
        assert!(st.link_broken(0));
        assert_eq!(st.explore_scale(0, &cfg), cfg.explore_unsolved);
        let off = DcilConfig {
            explore_links: false,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &off), 1.0);
        // A factor of 1 stays the policy's own noise, even once stuck.
        let one = DcilConfig {
            explore_unsolved: 1.0,
            explore_double_after: 1,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &one), 1.0);
        let stuck = DcilConfig {
            explore_double_after: 1,
            ..cfg.clone()
        };
        assert_eq!(st.explore_scale(0, &stuck), 2.0 * cfg.explore_unsolved);
        // The link does not count while the next skill is unsolved on its own.
        for _ in 0..10 {
            st.record(1, false);
        }
        assert!(!st.link_broken(0));
        // Two successes in the window mend it.
        for _ in 0..10 {
            st.record(1, true);
        }
        st.record_link(0, true);
        assert!(st.link_broken(0));
        st.record_link(0, true);
        assert!(!st.link_broken(0));
        assert_eq!(st.broken_run[0], 0);
    }
}
