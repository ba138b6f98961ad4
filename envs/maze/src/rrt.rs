//! Demonstrations of the maze made by a seeded kinodynamic RRT over the car's substep
//! dynamics: state-only, one state per substep (0.1 apart at speed 0.5, as the reference's
//! demos), from the maze's start to its last zone.

use std::fmt;

use dcil_train::demo::Demo;
use dcil_train::rng::{below, uniform_f32};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::dynamics as maze;

/// Settings of the kinodynamic RRT.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConfig {
    /// Give up after this many tree nodes.
    pub max_nodes: usize,
    /// Probability of sampling inside the goal zone.
    pub goal_bias: f32,
    /// Substeps per tree edge (one constant steering each).
    pub edge_substeps: usize,
    /// Steering values tried for every extension.
    pub steering: Vec<f32>,
    /// Least distance from every state to every wall. Demonstrations that hug a wall put skill
    /// goals where the car easily touches it, and a car that touches a wall stays stuck.
    pub clearance: f32,
}

impl Default for RrtConfig {
    fn default() -> Self {
        Self {
            max_nodes: 200_000,
            goal_bias: 0.05,
            edge_substeps: 4,
            steering: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            clearance: 0.2,
        }
    }
}

/// The RRT found no path within its node budget.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RrtFailed {
    /// Nodes grown.
    pub nodes: usize,
}

impl fmt::Display for RrtFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "RRT found no path to the last zone within {} nodes",
            self.nodes
        )
    }
}

impl std::error::Error for RrtFailed {}

struct Node {
    state: [f32; 3],
    parent: usize,
}

/// A uniform grid over the maze for nearest-node queries.
struct Grid {
    cells: Vec<Vec<usize>>,
}

const GRID: usize = 25;

impl Grid {
    fn cell(x: f32, y: f32) -> (usize, usize) {
        let c =
            |v: f32| ((v / maze::SIZE * GRID as f32) as isize).clamp(0, GRID as isize - 1) as usize;
        (c(x), c(y))
    }
    fn insert(&mut self, i: usize, s: &[f32; 3]) {
        let (cx, cy) = Self::cell(s[0], s[1]);
        self.cells[cy * GRID + cx].push(i);
    }
    fn nearest(&self, nodes: &[Node], p: [f32; 2]) -> usize {
        let (cx, cy) = Self::cell(p[0], p[1]);
        let cell_w = maze::SIZE / GRID as f32;
        let mut best = (f32::INFINITY, 0usize);
        for r in 0..GRID as isize {
            // Every node outside ring r is at least (r − 1)·cell_w away.
            if best.0.is_finite() && (r as f32 - 1.0) * cell_w > best.0.sqrt() {
                break;
            }
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let (x, y) = (cx as isize + dx, cy as isize + dy);
                    if x < 0 || y < 0 || x >= GRID as isize || y >= GRID as isize {
                        continue;
                    }
                    for &i in &self.cells[y as usize * GRID + x as usize] {
                        let s = &nodes[i].state;
                        let d = (s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2);
                        if d < best.0 || (d == best.0 && i < best.1) {
                            best = (d, i);
                        }
                    }
                }
            }
        }
        best.1
    }
}

/// A demonstration through the maze by a kinodynamic RRT over the car's substep dynamics:
/// from (0.6, 0.5) with a seeded heading in [−0.19, 0.17] (the reference demos' range) to the
/// first node in the last zone, every substep collision-free, recorded one state per substep.
pub fn demo(seed: u64, cfg: &RrtConfig) -> Result<Demo<3>, RrtFailed> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xD1C1_0000_0000_0000);
    let th0 = -0.19 + 0.36 * uniform_f32(&mut rng);
    let start = [maze::START_XY[0], maze::START_XY[1], th0];
    // Each node stores the state at the end of its edge; edges are re-simulated to record.
    let mut nodes = vec![Node {
        state: start,
        parent: usize::MAX,
    }];
    let mut steer_of = vec![0.0f32];
    let mut grid = Grid {
        cells: vec![Vec::new(); GRID * GRID],
    };
    grid.insert(0, &start);
    while nodes.len() < cfg.max_nodes {
        let p = if uniform_f32(&mut rng) < cfg.goal_bias {
            [4.0 + uniform_f32(&mut rng), 4.0 + uniform_f32(&mut rng)]
        } else {
            [
                maze::SIZE * uniform_f32(&mut rng),
                maze::SIZE * uniform_f32(&mut rng),
            ]
        };
        let near = grid.nearest(&nodes, p);
        // Try the steering values in a seeded order; keep the collision-free end nearest p.
        let k0 = below(&mut rng, cfg.steering.len());
        let mut best: Option<(f32, [f32; 3], f32)> = None;
        for j in 0..cfg.steering.len() {
            let a = cfg.steering[(k0 + j) % cfg.steering.len()];
            let mut s = nodes[near].state;
            let clear = |s: &[f32; 3]| maze::wall_distance(s[0], s[1]) >= cfg.clearance;
            if (0..cfg.edge_substeps).all(|_| maze::substep(&mut s, a) && clear(&s)) {
                let d = (s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, s, a));
                }
            }
        }
        let Some((_, s, a)) = best else { continue };
        let i = nodes.len();
        nodes.push(Node {
            state: s,
            parent: near,
        });
        steer_of.push(a);
        grid.insert(i, &s);
        if maze::zone(s[0], s[1]) == maze::LAST_ZONE {
            let mut chain = vec![i];
            while let Some(&last) = chain.last() {
                if nodes[last].parent == usize::MAX {
                    break;
                }
                chain.push(nodes[last].parent);
            }
            chain.reverse();
            let mut states = vec![start];
            for w in chain.windows(2) {
                let mut s = nodes[w[0]].state;
                for _ in 0..cfg.edge_substeps {
                    maze::substep(&mut s, steer_of[w[1]]);
                    states.push(s);
                }
            }
            return Ok(Demo { states });
        }
    }
    Err(RrtFailed { nodes: nodes.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rrt_reaches_the_last_zone_collision_free_and_is_seeded() {
        let d = demo(1, &RrtConfig::default()).unwrap();
        let last = d.states.last().unwrap();
        assert_eq!(maze::zone(last[0], last[1]), maze::LAST_ZONE);
        assert_eq!(d.states[0][..2], maze::START_XY);
        for w in d.states.windows(2) {
            let step = libm::hypotf(w[1][0] - w[0][0], w[1][1] - w[0][1]);
            assert!((step - 0.1).abs() < 1e-5, "states are one substep apart");
            let mut s = w[0];
            // Some steering reproduces the next state: the demo follows the dynamics.
            let ok = [-1.0, -0.5, 0.0, 0.5, 1.0].iter().any(|a| {
                s = w[0];
                maze::substep(&mut s, *a) && s == w[1]
            });
            assert!(ok, "{:?} -> {:?}", w[0], w[1]);
        }
        assert_eq!(demo(1, &RrtConfig::default()).unwrap(), d);
        assert_ne!(demo(2, &RrtConfig::default()).unwrap(), d);
    }

    #[test]
    fn the_committed_npy_file_is_rrt_demo_1() {
        // Written by NumPy: np.save("rrt1.npy", np.loadtxt(dcil demo --seed 1)), float64.
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/demos/rrt1.npy");
        let d = dcil_train::demo::load::<3>(&p, &crate::policy::STATE_NAMES).unwrap();
        assert_eq!(d, demo(1, &RrtConfig::default()).unwrap());
    }

    #[test]
    fn rrt_demos_give_about_twenty_skills_at_the_papers_cut() {
        let cut = dcil_train::skills::SkillCut {
            eps_dist: 1.0,
            ..Default::default()
        };
        for seed in 1..=3 {
            let d = demo(seed, &RrtConfig::default()).unwrap();
            let c = dcil_train::skills::extract(&d, &crate::policy::goal_space(), &cut).unwrap();
            assert!(
                (15..=24).contains(&c.skills.len()),
                "seed {seed}: {} skills",
                c.skills.len()
            );
            let t = c.table::<{ crate::policy::SKILLS }>().unwrap();
            assert_eq!(t.len(), c.skills.len());
            assert_eq!(t.initial_state(), &d.states[0]);
        }
    }

    #[test]
    fn a_tighter_clearance_gives_a_demonstration_closer_to_the_walls() {
        let near = |clearance: f32| {
            let c = RrtConfig {
                clearance,
                ..Default::default()
            };
            demo(4, &c)
                .unwrap()
                .states
                .iter()
                .map(|s| maze::wall_distance(s[0], s[1]))
                .fold(f32::INFINITY, f32::min)
        };
        let (wide, tight) = (near(0.2), near(0.1));
        assert!(wide >= 0.2 && (0.1..0.2).contains(&tight), "{wide} {tight}");
    }
}
