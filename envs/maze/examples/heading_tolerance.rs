//! How far the heading a chain enters a skill with may be off the demonstration's before the
//! skill's goal is out of reach within its budget, for each cut of RRT demonstrations 1–10:
//! the physical limit behind the paper's cut (ε_dist 1.0) on this car.
//!
//! For every skill but the first (the chain enters the first at the demonstration's start),
//! the start is the demonstration's state with its heading turned by δ, and the goal is
//! reachable if some steering enters its success disk within the skill's budget:
//! - in the maze: the maze's own dynamics, walls included, steered in three pieces, each at
//!   one of five rates (−1, −½, 0, ½, 1) for any number of env steps (turn, straight, turn:
//!   the shape of the shortest paths);
//! - without walls: a Dubins path of the car (turning radius 0.5 = speed 0.5 over the largest
//!   steering rate 1, 0.2 of travel per env step) of two opposite full-rate turns (each on a
//!   0.05 rad grid) and a straight, an upper bound.
//!
//! The tolerance of a skill is the widest interval of δ around 0 (steps of 0.04 rad) all
//! reachable; its half-width is the nearer of its two ends.
//! `LINKS=D` also prints demonstration D's links one by one; `DEMOS=A..B` (default 1..10) and
//! `CLEARANCE=C` (default 0.2) choose the RRT demonstrations (the held-out ones: 11..30 at 0.1
//! or 0.15); `BETA=B` (default 1.25) gives every cut the budget slack β = B.
//! `cargo run --release -p dcil-maze --features train --example heading_tolerance`
#![allow(clippy::unwrap_used, missing_docs)]
use dcil_train::skills::{self, ArcEnd, SkillCut};

const R: f64 = 0.5;
const TRAVEL_PER_STEP: f64 = 0.2;
const GRID: f64 = 0.05;
const DELTA: f64 = 0.04;

/// The pose after turning by `t` radians (`dir` +1 left, −1 right) on the car's circle.
fn arc([x, y, h]: [f64; 3], dir: f64, t: f64) -> [f64; 3] {
    let h2 = h + dir * t;
    [
        x + dir * R * (h2.sin() - h.sin()),
        y - dir * R * (h2.cos() - h.cos()),
        h2,
    ]
}

/// Whether a turn–turn–straight path of at most `len` from `start` enters the disk of radius
/// `eps` around `goal`.
fn reachable(start: [f64; 3], goal: [f64; 2], eps: f64, len: f64) -> bool {
    let tau = std::f64::consts::TAU;
    for dir in [1.0, -1.0] {
        let mut t1 = 0.0;
        while R * t1 <= len && t1 <= tau {
            let p1 = arc(start, dir, t1);
            let mut t2 = 0.0;
            while R * (t1 + t2) <= len && t2 <= tau {
                let [x, y, h] = arc(p1, -dir, t2);
                let used = R * (t1 + t2);
                let (dx, dy) = (goal[0] - x, goal[1] - y);
                let d2 = dx * dx + dy * dy;
                if d2 <= eps * eps {
                    return true;
                }
                let along = dx * h.cos() + dy * h.sin();
                let perp2 = d2 - along * along;
                if along > 0.0
                    && perp2 <= eps * eps
                    && used + along - (eps * eps - perp2).sqrt() <= len
                {
                    return true;
                }
                t2 += GRID;
            }
            t1 += GRID;
        }
    }
    false
}

const RATES: [f32; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// Whether the maze's car from `start` enters the disk of radius `eps` around `goal` within
/// `budget` env steps, steered at one rate for k1 steps, one for k2, one for the rest (some
/// k1, k2).
fn reachable_in_maze(start: [f32; 3], goal: [f32; 2], eps: f32, budget: u32) -> bool {
    // Steps `s` on at rate `a` from `left` steps left; calls `next` at every state reached
    // (with the steps left) until it returns true (reached) or the car is stuck.
    fn piece(
        s: [f32; 3],
        a: f32,
        left: u32,
        goal: [f32; 2],
        eps: f32,
        next: &mut dyn FnMut([f32; 3], u32) -> bool,
    ) -> bool {
        let mut s = s;
        for k in 0..=left {
            if k > 0 {
                if dcil_maze::dynamics::step(&mut s, a) < dcil_maze::dynamics::SUBSTEPS {
                    return false; // against a wall: stuck from here on
                }
                if (s[0] - goal[0]).hypot(s[1] - goal[1]) <= eps {
                    return true;
                }
            }
            if next(s, left - k) {
                return true;
            }
        }
        false
    }
    RATES.iter().any(|&a1| {
        piece(start, a1, budget, goal, eps, &mut |s1, left1| {
            RATES.iter().any(|&a2| {
                piece(s1, a2, left1, goal, eps, &mut |s2, left2| {
                    left2 > 0
                        && RATES
                            .iter()
                            .any(|&a3| piece(s2, a3, left2, goal, eps, &mut |_, _| false))
                })
            })
        })
    })
}

/// The half-width of the interval of start-heading offsets around 0 from which `at(δ)` holds
/// (0 when it does not hold even at the demonstrated heading).
fn tolerance(at: impl Fn(f64) -> bool) -> f64 {
    if !at(0.0) {
        return 0.0;
    }
    let side = |sign: f64| {
        let mut d = 0.0;
        while d < std::f64::consts::PI && at(sign * (d + DELTA)) {
            d += DELTA;
        }
        d
    };
    side(1.0).min(side(-1.0))
}

fn main() {
    let cuts = [
        ("eps_dist 1.0, at length (the paper)", 1.0, ArcEnd::AtLength),
        (
            "eps_dist 1.0, one past (the reference code)",
            1.0,
            ArcEnd::OnePast,
        ),
        ("eps_dist 1.5, at length", 1.5, ArcEnd::AtLength),
        (
            "eps_dist 2.0, at length (the default)",
            2.0,
            ArcEnd::AtLength,
        ),
    ];
    println!(
        "| cut | skills (links) | budget, env steps (median) | in the maze: median | 10th percentile | links under ±0.3 rad | unreachable at δ = 0 | without walls: median | least |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut tight_links = Vec::new();
    let show: Option<u64> = std::env::var("LINKS").ok().and_then(|v| v.parse().ok());
    let demos = std::env::var("DEMOS").map_or(1..=10, |v| {
        let (a, b) = v.split_once("..").unwrap();
        a.parse().unwrap()..=b.parse().unwrap()
    });
    let rrt = dcil_maze::rrt::RrtConfig {
        clearance: std::env::var("CLEARANCE").map_or(0.2, |v| v.parse().unwrap()),
        ..Default::default()
    };
    let beta = std::env::var("BETA").map_or(SkillCut::default().beta, |v| v.parse().unwrap());
    for (name, eps_dist, arc_end) in cuts {
        let cut = SkillCut {
            eps_dist,
            arc_end,
            beta,
            ..SkillCut::default()
        };
        let (mut maze, mut open, mut budgets, mut skills) = (Vec::new(), Vec::new(), Vec::new(), 0);
        let mut per_demo = Vec::new();
        for seed in demos.clone() {
            let before = maze.len();
            let demo = dcil_maze::rrt::demo(seed, &rrt).unwrap();
            let c = skills::extract(&demo, &dcil_maze::policy::goal_space(), &cut).unwrap();
            skills += c.skills.len();
            for k in c.skills.iter().skip(1) {
                let s = k.start.map(f64::from);
                let g = [f64::from(k.goal[0]), f64::from(k.goal[1])];
                let len = TRAVEL_PER_STEP * f64::from(k.budget);
                open.push(tolerance(|d| {
                    reachable([s[0], s[1], s[2] + d], g, f64::from(k.eps), len)
                }));
                maze.push(tolerance(|d| {
                    let start = [k.start[0], k.start[1], k.start[2] + d as f32];
                    reachable_in_maze(start, k.goal, k.eps, k.budget)
                }));
                if show == Some(seed) {
                    eprintln!(
                        "{name}, demo {seed}, skill {}: start ({:.2}, {:.2}, {:.2}) zone {}, budget {}, tolerance ±{:.2}",
                        maze.len() - before,
                        k.start[0],
                        k.start[1],
                        k.start[2],
                        dcil_maze::dynamics::zone(k.start[0], k.start[1]),
                        k.budget,
                        maze[maze.len() - 1]
                    );
                }
                budgets.push(k.budget);
            }
            let tight = maze[before..].iter().filter(|t| **t < 0.3).count();
            per_demo.push(format!("{seed}: {tight}/{}", c.skills.len() - 1));
        }
        tight_links.push((name, per_demo));
        for v in [&mut maze, &mut open] {
            v.sort_by(f64::total_cmp);
        }
        budgets.sort_unstable();
        let q = |v: &[f64], p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        println!(
            "| {name} | {skills} ({}) | {} | ±{:.2} | ±{:.2} | {} | {} | ±{:.2} | ±{:.2} |",
            maze.len(),
            budgets[budgets.len() / 2],
            q(&maze, 0.5),
            q(&maze, 0.1),
            maze.iter().filter(|t| **t < 0.3).count(),
            maze.iter().filter(|t| **t == 0.0).count(),
            q(&open, 0.5),
            open[0]
        );
    }
    println!("\nLinks under ±0.3 rad in the maze, per demonstration (demo: links under / links):");
    for (name, per_demo) in tight_links {
        println!("- {name}: {}", per_demo.join(", "));
    }
}
