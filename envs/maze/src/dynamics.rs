//! The Dubins maze of the DCIL paper, exactly as the authors' code defines it (geometry,
//! dynamics, collision rule, zones), shared by the trainer, the host simulation-in-the-loop
//! tests and the firmware. See `docs/maze.md`.
//!
//! - State (x, y, θ); action: one steering rate in [−1, 1] rad/s; constant speed 0.5.
//! - One control step = two explicit-Euler substeps of dt = 0.2 with the same action; the
//!   position moves with the *old* heading.
//! - A substep whose motion segment leaves the open box (0, 5)² or touches a wall is rejected
//!   whole (x, y and θ unchanged): a car against a wall stays there.
//! - θ' = θ + a·dt is accepted only within [−2π, 2π] (otherwise θ is kept); it is never wrapped.

/// Constant forward speed.
pub const SPEED: f32 = 0.5;
/// Euler time step of one substep.
pub const DT: f32 = 0.2;
/// Substeps per control step (the reference's `frame_skip`).
pub const SUBSTEPS: usize = 2;
/// Bound on |θ|.
pub const THETA_MAX: f32 = 2.0 * core::f32::consts::PI;
/// Half-thickness of a wall.
pub const WALL_HALF: f32 = 0.1;
/// Side of the square maze.
pub const SIZE: f32 = 5.0;
/// Success radius of a skill-goal in (x, y).
pub const SUCCESS_RADIUS: f32 = 0.1;
/// Where every demonstration starts.
pub const START_XY: [f32; 2] = [0.6, 0.5];
/// Steering bound.
pub const MAX_STEER: f32 = 1.0;

/// A wall centre-line of unit length: vertical at `x = c` for `y ∈ [a, a+1]`, or horizontal
/// at `y = c` for `x ∈ [a, a+1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wall {
    vertical: bool,
    c: f32,
    a: f32,
}

const fn v(c: f32, a: f32) -> Wall {
    Wall {
        vertical: true,
        c,
        a,
    }
}
const fn h(c: f32, a: f32) -> Wall {
    Wall {
        vertical: false,
        c,
        a,
    }
}

/// The 36 unit walls of `Maze(5, 5, seed=0)` in the reference: the outer box, then the
/// interior walls (reference §1.1).
const WALLS: [Wall; 36] = [
    // outer box
    v(0.0, 0.0),
    v(0.0, 1.0),
    v(0.0, 2.0),
    v(0.0, 3.0),
    v(0.0, 4.0),
    v(5.0, 0.0),
    v(5.0, 1.0),
    v(5.0, 2.0),
    v(5.0, 3.0),
    v(5.0, 4.0),
    h(0.0, 0.0),
    h(0.0, 1.0),
    h(0.0, 2.0),
    h(0.0, 3.0),
    h(0.0, 4.0),
    h(5.0, 0.0),
    h(5.0, 1.0),
    h(5.0, 2.0),
    h(5.0, 3.0),
    h(5.0, 4.0),
    // interior vertical: x=1 y∈[3,4]; x=2 y∈[1,2]; x=2 y∈[4,5]; x=3 y∈[2,4]; x=4 y∈[3,5]
    v(1.0, 3.0),
    v(2.0, 1.0),
    v(2.0, 4.0),
    v(3.0, 2.0),
    v(3.0, 3.0),
    v(4.0, 3.0),
    v(4.0, 4.0),
    // interior horizontal: y=1 x∈[0,4]; y=2 x∈[1,2]; y=2 x∈[3,5]; y=3 x∈[1,3]
    h(1.0, 0.0),
    h(1.0, 1.0),
    h(1.0, 2.0),
    h(1.0, 3.0),
    h(2.0, 1.0),
    h(2.0, 3.0),
    h(2.0, 4.0),
    h(3.0, 1.0),
    h(3.0, 2.0),
];

/// An axis-aligned wall rectangle `[x0, x1] × [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f32,
    /// Bottom.
    pub y0: f32,
    /// Right.
    pub x1: f32,
    /// Top.
    pub y1: f32,
}

const fn rect(w: Wall) -> Rect {
    if w.vertical {
        Rect {
            x0: w.c - WALL_HALF,
            y0: w.a,
            x1: w.c + WALL_HALF,
            y1: w.a + 1.0,
        }
    } else {
        Rect {
            x0: w.a,
            y0: w.c - WALL_HALF,
            x1: w.a + 1.0,
            y1: w.c + WALL_HALF,
        }
    }
}

/// The 36 wall rectangles (4 collision segments each: 144 distinct of the reference's 208
/// segment list, whose duplicates change nothing).
pub const RECTS: [Rect; 36] = {
    let mut r = [Rect {
        x0: 0.0,
        y0: 0.0,
        x1: 0.0,
        y1: 0.0,
    }; 36];
    let mut i = 0;
    while i < 36 {
        #[allow(clippy::indexing_slicing, reason = "const-evaluated: i < 36")]
        {
            r[i] = rect(WALLS[i]);
        }
        i += 1;
    }
    r
};

/// Tolerance of the side tests, as in the reference (there 1e-8 in f64; here scaled to f32).
const TOL: f32 = 1e-6;

fn orient(ax: f32, ay: f32, bx: f32, by: f32, cx: f32, cy: f32) -> f32 {
    (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
}

fn sign(v: f32) -> i8 {
    if v > TOL {
        1
    } else if v < -TOL {
        -1
    } else {
        0
    }
}

fn on_segment(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> bool {
    p[0] >= a[0].min(b[0]) - TOL
        && p[0] <= a[0].max(b[0]) + TOL
        && p[1] >= a[1].min(b[1]) - TOL
        && p[1] <= a[1].max(b[1]) + TOL
}

/// Whether segments `p1p2` and `q1q2` intersect; touching counts.
pub fn segments_intersect(p1: [f32; 2], p2: [f32; 2], q1: [f32; 2], q2: [f32; 2]) -> bool {
    let d1 = sign(orient(q1[0], q1[1], q2[0], q2[1], p1[0], p1[1]));
    let d2 = sign(orient(q1[0], q1[1], q2[0], q2[1], p2[0], p2[1]));
    let d3 = sign(orient(p1[0], p1[1], p2[0], p2[1], q1[0], q1[1]));
    let d4 = sign(orient(p1[0], p1[1], p2[0], p2[1], q2[0], q2[1]));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && on_segment(p1, q1, q2))
        || (d2 == 0 && on_segment(p2, q1, q2))
        || (d3 == 0 && on_segment(q1, p1, p2))
        || (d4 == 0 && on_segment(q2, p1, p2))
}

/// Whether the motion from `a` to `b` touches the edges of wall rectangle `r`.
fn hits(r: &Rect, a: [f32; 2], b: [f32; 2]) -> bool {
    // Bounding boxes first: a segment can only touch edges whose box it overlaps.
    if a[0].max(b[0]) < r.x0 - TOL
        || a[0].min(b[0]) > r.x1 + TOL
        || a[1].max(b[1]) < r.y0 - TOL
        || a[1].min(b[1]) > r.y1 + TOL
    {
        return false;
    }
    let c = [[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]];
    segments_intersect(a, b, c[0], c[1])
        || segments_intersect(a, b, c[1], c[2])
        || segments_intersect(a, b, c[2], c[3])
        || segments_intersect(a, b, c[3], c[0])
}

/// The reference's `valid_action`: the new position is inside the open box and the motion
/// segment touches no wall.
pub fn motion_is_valid(from: [f32; 2], to: [f32; 2]) -> bool {
    let inside = |p: [f32; 2]| p[0] > 0.0 && p[0] < SIZE && p[1] > 0.0 && p[1] < SIZE;
    inside(to) && !RECTS.iter().any(|r| hits(r, from, to))
}

/// Distance from a point to the nearest wall rectangle (0 inside one).
pub fn wall_distance(x: f32, y: f32) -> f32 {
    RECTS.iter().fold(f32::INFINITY, |best, r| {
        let dx = (r.x0 - x).max(0.0).max(x - r.x1);
        let dy = (r.y0 - y).max(0.0).max(y - r.y1);
        best.min(libm::sqrtf(dx * dx + dy * dy))
    })
}

/// One substep of the car: returns whether it was accepted (else the state is unchanged).
/// A non-finite steering or state is rejected as a whole.
pub fn substep(state: &mut [f32; 3], steer: f32) -> bool {
    let [x, y, th] = *state;
    let steer = if steer.is_nan() {
        0.0
    } else {
        steer.clamp(-MAX_STEER, MAX_STEER)
    };
    let nx = x + SPEED * libm::cosf(th) * DT;
    let ny = y + SPEED * libm::sinf(th) * DT;
    if !(nx.is_finite() && ny.is_finite() && motion_is_valid([x, y], [nx, ny])) {
        return false;
    }
    let nth = th + steer * DT;
    let nth = if (-THETA_MAX..=THETA_MAX).contains(&nth) {
        nth
    } else {
        th
    };
    *state = [nx, ny, nth];
    true
}

/// One control step (two substeps with the same steering); returns how many were accepted.
pub fn step(state: &mut [f32; 3], steer: f32) -> usize {
    (0..SUBSTEPS).filter(|_| substep(state, steer)).count()
}

/// The zone (1–23) of a position along the maze's corridor (reference §1.1, `eval_zone`).
pub fn zone(x: f32, y: f32) -> u8 {
    if y < 1.0 {
        if x < 1.0 {
            1
        } else if x < 2.0 {
            2
        } else if x < 3.0 {
            3
        } else if x < 4.0 {
            4
        } else {
            5
        }
    } else if y < 2.0 {
        if x > 4.0 {
            6
        } else if x > 3.0 {
            7
        } else if x > 2.0 {
            8
        } else {
            11
        }
    } else if y < 3.0 {
        if x < 1.0 {
            11
        } else if x < 2.0 {
            10
        } else if x < 3.0 {
            9
        } else if x < 4.0 {
            20
        } else {
            21
        }
    } else if y < 4.0 {
        if x < 1.0 {
            12
        } else if x < 2.0 {
            15
        } else if x < 3.0 {
            16
        } else if x < 4.0 {
            19
        } else {
            22
        }
    } else if x < 1.0 {
        13
    } else if x < 2.0 {
        14
    } else if x < 3.0 {
        17
    } else if x < 4.0 {
        18
    } else {
        23
    }
}

/// The last zone: the end of the maze.
pub const LAST_ZONE: u8 = 23;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_motion_follows_the_old_heading() {
        let mut s = [0.6, 0.5, 0.0];
        assert_eq!(step(&mut s, 1.0), 2);
        // x moves 2 × 0.1 (first substep at θ = 0, second at θ = 0.2), θ grows 0.4.
        let want_x = 0.6 + 0.1 + 0.1 * libm::cosf(0.2);
        assert!((s[0] - want_x).abs() < 1e-6, "{}", s[0]);
        assert!((s[1] - 0.1 * libm::sinf(0.2) - 0.5).abs() < 1e-6);
        assert!((s[2] - 0.4).abs() < 1e-6);
    }

    #[test]
    fn a_car_hitting_a_wall_stays_stuck() {
        // Heading down towards the outer wall y = 0 (its rectangle reaches y = 0.1).
        let mut s = [0.5, 0.15, -core::f32::consts::FRAC_PI_2];
        let before = s;
        assert_eq!(step(&mut s, 1.0), 0);
        assert_eq!(s, before, "a rejected substep changes nothing, θ included");
        assert_eq!(step(&mut s, -1.0), 0);
        assert_eq!(s, before);
    }

    #[test]
    fn interior_walls_block_and_corridors_do_not() {
        // The wall y = 1, x ∈ [0, 4] separates the bottom corridor from the pocket above.
        assert!(!motion_is_valid([1.5, 0.85], [1.5, 0.95]));
        assert!(motion_is_valid([1.5, 0.5], [1.5, 0.6]));
        // At x > 4 the bottom corridor turns up: no wall at y = 1 there.
        assert!(motion_is_valid([4.5, 0.95], [4.5, 1.05]));
        // Touching counts: ending exactly on a wall face is a hit.
        assert!(!motion_is_valid([0.5, 0.2], [0.5, 0.1]));
        // Leaving the open box.
        assert!(!motion_is_valid([4.95, 4.95], [5.05, 4.95]));
    }

    #[test]
    fn wall_distance_measures_to_the_nearest_rectangle() {
        assert!((wall_distance(0.5, 0.5) - 0.4).abs() < 1e-6);
        assert!((wall_distance(1.5, 0.6) - 0.3).abs() < 1e-6);
        assert_eq!(wall_distance(0.05, 2.5), 0.0);
    }

    #[test]
    fn theta_bound_keeps_theta() {
        let mut s = [2.5, 0.5, THETA_MAX - 0.1];
        assert!(substep(&mut s, 1.0));
        assert_eq!(s[2], THETA_MAX - 0.1, "θ' beyond 2π is not accepted");
    }

    #[test]
    fn non_finite_inputs_are_rejected_or_neutral() {
        let mut s = [2.5, 0.5, 0.0];
        assert!(substep(&mut s, f32::NAN));
        assert_eq!(s[2], 0.0);
        let mut bad = [f32::NAN, 0.5, 0.0];
        assert!(!substep(&mut bad, 0.0));
    }

    #[test]
    #[allow(clippy::approx_constant, reason = "reference coordinates, not π")]
    fn zones_follow_the_corridor() {
        let cases = [
            ((0.6, 0.5), 1),
            ((1.5, 0.5), 2),
            ((4.5, 0.5), 5),
            ((4.5, 1.5), 6),
            ((3.5, 1.5), 7),
            ((2.5, 1.5), 8),
            ((2.5, 2.5), 9),
            ((1.5, 2.5), 10),
            ((0.5, 2.5), 11),
            ((0.5, 1.5), 11),
            ((1.5, 1.5), 11),
            ((0.5, 3.5), 12),
            ((0.5, 4.5), 13),
            ((1.5, 4.5), 14),
            ((1.5, 3.5), 15),
            ((2.5, 3.5), 16),
            ((2.5, 4.5), 17),
            ((3.5, 4.5), 18),
            ((3.5, 3.5), 19),
            ((3.5, 2.5), 20),
            ((4.5, 2.5), 21),
            ((4.5, 3.5), 22),
            ((4.5, 4.5), 23),
        ];
        for ((x, y), z) in cases {
            assert_eq!(zone(x, y), z, "({x}, {y})");
        }
        // Borders follow the reference's strict comparisons.
        assert_eq!(zone(4.0, 1.5), 7);
        assert_eq!(zone(1.0, 0.5), 2);
        // The demo-1 subgoals' zones from the reference.
        let sub = [
            (0.6, 0.5),
            (1.76, 0.24),
            (2.93, 0.29),
            (3.99, 0.12),
            (4.78, 0.80),
            (4.36, 1.82),
            (3.17, 1.86),
            (2.15, 2.21),
            (0.96, 2.31),
            (0.21, 3.14),
            (0.79, 3.98),
            (1.88, 3.91),
            (2.67, 4.60),
            (3.73, 4.53),
            (3.53, 3.41),
            (4.18, 2.69),
            (4.89, 3.39),
            (4.86, 4.18),
        ];
        let zones = [
            1, 2, 3, 4, 5, 6, 7, 9, 11, 12, 12, 15, 17, 18, 19, 21, 22, 23,
        ];
        for ((x, y), z) in sub.iter().zip(zones) {
            assert_eq!(zone(*x, *y), z, "({x}, {y})");
        }
    }
}
