//! A replay buffer that knows episode boundaries, with HER 'future' relabelling.
//!
//! Transitions are stored raw (unnormalised states); rewards and terminal flags are recomputed
//! at sampling time from the goal space, so a relabelled goal gets exactly the reward the
//! environment would have given.

use dcil_core::GoalSpace;
use rand_core::Rng;

use crate::rng::below;

/// One stored transition.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transition<const S: usize, const G: usize, const A: usize> {
    /// State before the action.
    #[serde(with = "serde_big_array::BigArray")]
    pub state: [f32; S],
    /// Action in the policy's tanh space [−1, 1].
    #[serde(with = "serde_big_array::BigArray")]
    pub action: [f32; A],
    /// State after the action.
    #[serde(with = "serde_big_array::BigArray")]
    pub next_state: [f32; S],
    /// The goal the policy was conditioned on.
    #[serde(with = "serde_big_array::BigArray")]
    pub goal: [f32; G],
    /// Success radius of that goal.
    pub eps: f32,
    /// The episode ended here by its time limit (not by success).
    pub timeout: bool,
    /// A tag carried to the batch (DCIL: the skill index).
    pub tag: u16,
}

pub use crate::config::her::HerConfig;

/// A sampled batch, before normalisation and reward transforms.
#[derive(Debug, Clone, Default)]
pub struct RawBatch<const S: usize, const G: usize, const A: usize> {
    /// States.
    pub state: Vec<[f32; S]>,
    /// Actions.
    pub action: Vec<[f32; A]>,
    /// Next states.
    pub next_state: Vec<[f32; S]>,
    /// Goals (relabelled or real).
    pub goal: Vec<[f32; G]>,
    /// Recomputed rewards.
    pub reward: Vec<f32>,
    /// Terminal flags (success, or a timeout with `terminal_timeouts`).
    pub done: Vec<bool>,
    /// Whether the goal was relabelled.
    pub relabelled: Vec<bool>,
    /// Whether the recomputed reward is a success.
    pub success: Vec<bool>,
    /// The transitions' tags.
    pub tag: Vec<u16>,
}

impl<const S: usize, const G: usize, const A: usize> RawBatch<S, G, A> {
    fn clear(&mut self) {
        self.state.clear();
        self.action.clear();
        self.next_state.clear();
        self.goal.clear();
        self.reward.clear();
        self.done.clear();
        self.relabelled.clear();
        self.success.clear();
        self.tag.clear();
    }
    /// Rows.
    pub fn len(&self) -> usize {
        self.state.len()
    }
    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }
}

/// A ring buffer of transitions; every transition knows the last transition of its episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ReplayBuffer<const S: usize, const G: usize, const A: usize> {
    cap: usize,
    data: Vec<Transition<S, G, A>>,
    /// Absolute sequence number of each slot's episode end (`u64::MAX` while open).
    ep_end: Vec<u64>,
    /// Sequence number of the next transition.
    next: u64,
    /// Sequence number of the open episode's first transition.
    open_start: u64,
}

impl<const S: usize, const G: usize, const A: usize> ReplayBuffer<S, G, A> {
    /// A buffer of `cap` transitions (allocated up front).
    pub fn new(cap: usize) -> Self {
        assert!(cap > 0, "replay capacity must be positive");
        Self {
            cap,
            data: Vec::with_capacity(cap),
            ep_end: Vec::with_capacity(cap),
            next: 0,
            open_start: 0,
        }
    }

    /// Stored transitions.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// Nothing stored.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Up to `k` stored transitions, evenly spread over the buffer (every one if it holds at
    /// most `k`), in storage order.
    pub fn spread(&self, k: usize) -> impl Iterator<Item = &Transition<S, G, A>> {
        let n = self.data.len();
        let take = n.min(k);
        (0..take).filter_map(move |i| self.data.get(i * n / take))
    }

    /// Appends a transition to the open episode.
    pub fn push(&mut self, t: Transition<S, G, A>) {
        let slot = (self.next % self.cap as u64) as usize;
        if self.data.len() < self.cap {
            self.data.push(t);
            self.ep_end.push(u64::MAX);
        } else {
            self.data[slot] = t;
            self.ep_end[slot] = u64::MAX;
        }
        self.next += 1;
    }

    /// Closes the open episode (after a success, a timeout, or a reset). Empty episodes are
    /// fine.
    pub fn end_episode(&mut self) {
        let oldest = self.next.saturating_sub(self.cap as u64);
        let last = self.next.wrapping_sub(1);
        for seq in self.open_start.max(oldest)..self.next {
            self.ep_end[(seq % self.cap as u64) as usize] = last;
        }
        self.open_start = self.next;
    }

    /// Draws `n` transitions uniformly; the first `round(n·relabel_fraction)` get a goal
    /// achieved later in the same episode ('future'), the rest keep their own. Rewards and
    /// terminal flags are recomputed with `space` for every row.
    pub fn sample(
        &self,
        n: usize,
        her: &HerConfig,
        space: &GoalSpace<S, G>,
        rng: &mut impl Rng,
        out: &mut RawBatch<S, G, A>,
    ) {
        assert!(!self.is_empty(), "sampling an empty replay buffer");
        out.clear();
        let len = self.data.len() as u64;
        let oldest = self.next - len;
        let n_her = (n as f32 * her.relabel_fraction).round() as usize;
        for row in 0..n {
            let seq = oldest + below(rng, len as usize) as u64;
            let t = &self.data[(seq % self.cap as u64) as usize];
            let mut goal = t.goal;
            let mut relabel = row < n_her;
            if relabel {
                let end = match self.ep_end[(seq % self.cap as u64) as usize] {
                    u64::MAX => self.next - 1,
                    e => e,
                };
                let future = seq + below(rng, (end - seq + 1) as usize) as u64;
                let f = &self.data[(future % self.cap as u64) as usize];
                goal = space.project(&f.next_state);
                if her.snap_to_real_goal && space.reached(&goal, &t.goal, t.eps) {
                    (goal, relabel) = (t.goal, false);
                }
            }
            let achieved = space.project(&t.next_state);
            let success = space.reached(&achieved, &goal, t.eps);
            out.state.push(t.state);
            out.action.push(t.action);
            out.next_state.push(t.next_state);
            out.goal.push(goal);
            out.reward
                .push(if success { her.success_reward } else { 0.0 });
            out.done
                .push(success || (her.terminal_timeouts && t.timeout && !relabel));
            out.relabelled.push(relabel);
            out.success.push(success);
            out.tag.push(t.tag);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn tr(x: f32, goal: f32) -> Transition<2, 2, 1> {
        Transition {
            state: [x, 0.0],
            action: [0.0],
            next_state: [x + 1.0, 0.0],
            goal: [goal, 0.0],
            eps: 0.1,
            timeout: false,
            tag: x as u16,
        }
    }

    #[test]
    fn future_goals_come_from_the_same_episode_and_later() {
        let mut b = ReplayBuffer::<2, 2, 1>::new(100);
        // Episode A: x = 0..5, episode B: x = 10..15.
        for x in 0..5 {
            b.push(tr(x as f32, 99.0));
        }
        b.end_episode();
        for x in 10..15 {
            b.push(tr(x as f32, 99.0));
        }
        b.end_episode();
        let gs = GoalSpace::prefix();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut out = RawBatch::default();
        let her = HerConfig {
            relabel_fraction: 1.0,
            ..HerConfig::default()
        };
        b.sample(2000, &her, &gs, &mut rng, &mut out);
        for i in 0..out.len() {
            let (x, g) = (out.state[i][0], out.goal[i][0]);
            assert!(g >= x + 1.0, "goal {g} before transition {x}");
            assert_eq!(x < 10.0, g <= 5.0, "goal {g} from another episode than {x}");
            assert_eq!(out.success[i], g == x + 1.0);
            assert_eq!(out.reward[i], if out.success[i] { 1.0 } else { 0.0 });
            assert!(out.relabelled[i]);
        }
        assert!(out.success.iter().filter(|s| **s).count() > 300);
    }

    #[test]
    fn future_goals_at_the_real_goal_snap_to_it() {
        // One successful episode x = 0..4 aiming at 5 (reached by the last transition, whose
        // next state is 5) with radius 1.5: future goals 4 and 5 lie within it.
        let mut b = ReplayBuffer::<2, 2, 1>::new(100);
        for x in 0..5 {
            let mut t = tr(x as f32, 5.0);
            t.eps = 1.5;
            b.push(t);
        }
        b.end_episode();
        let gs = GoalSpace::prefix();
        let mut out = RawBatch::default();
        for snap in [false, true] {
            let her = HerConfig {
                relabel_fraction: 1.0,
                snap_to_real_goal: snap,
                ..HerConfig::default()
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
            b.sample(1000, &her, &gs, &mut rng, &mut out);
            let mut snapped = 0;
            for i in 0..out.len() {
                let g = out.goal[i][0];
                if snap && g >= 3.5 {
                    assert_eq!(g, 5.0, "a goal within the radius of the real one kept");
                    assert!(!out.relabelled[i]);
                    snapped += 1;
                } else {
                    assert!(out.relabelled[i], "goal {g} not relabelled");
                }
                let reached = (out.next_state[i][0] - g).abs() <= 1.5;
                assert_eq!(out.success[i], reached);
            }
            assert_eq!(snapped > 300, snap, "{snapped} goals snapped");
        }
    }

    #[test]
    fn real_goals_keep_their_reward_and_timeouts_follow_the_switch() {
        let mut b = ReplayBuffer::<2, 2, 1>::new(10);
        let mut t = tr(0.0, 1.0);
        b.push(t);
        t = tr(5.0, 0.0);
        t.timeout = true;
        b.push(t);
        b.end_episode();
        let gs = GoalSpace::prefix();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut out = RawBatch::default();
        for terminal in [false, true] {
            let her = HerConfig {
                relabel_fraction: 0.0,
                terminal_timeouts: terminal,
                ..HerConfig::default()
            };
            b.sample(50, &her, &gs, &mut rng, &mut out);
            for i in 0..out.len() {
                if out.state[i][0] == 0.0 {
                    assert!(out.success[i] && out.done[i]);
                } else {
                    assert!(!out.success[i]);
                    assert_eq!(out.done[i], terminal);
                }
            }
        }
    }

    #[test]
    fn ring_overwrites_oldest_and_keeps_episode_ends_valid() {
        let mut b = ReplayBuffer::<2, 2, 1>::new(7);
        for e in 0..10 {
            for k in 0..3 {
                b.push(tr((e * 3 + k) as f32, 0.0));
            }
            b.end_episode();
        }
        assert_eq!(b.len(), 7);
        let gs = GoalSpace::prefix();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut out = RawBatch::default();
        let her = HerConfig {
            relabel_fraction: 1.0,
            ..HerConfig::default()
        };
        b.sample(500, &her, &gs, &mut rng, &mut out);
        for i in 0..out.len() {
            let x = out.state[i][0];
            assert!(x >= 23.0, "overwritten transition {x} sampled");
            let ep = (x as usize) / 3;
            let g = out.goal[i][0] - 1.0;
            assert_eq!((g as usize) / 3, ep);
        }
    }
}
