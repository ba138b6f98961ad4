//! The planar quadrotor and its slalom, shared by the trainer, the host simulation-in-the-loop
//! tests and the firmware (`no_std`, libm: the same bits everywhere).
//!
//! - State (x, z, θ, ẋ, ż, θ̇): position (m), tilt (rad, positive tilts the thrust towards +x)
//!   and their rates. Action: two rotor commands u₁, u₂ in [−1, 1]; rotor i pushes
//!   `G/2 · (1 + uᵢ)` (per unit mass), so (0, 0) hovers when level and the most thrust is 2 g.
//! - Body: ẍ = F sin θ − c·ẋ, z̈ = F cos θ − g − c·ż, θ̈ = k·(T₁ − T₂) − c_θ·θ̇ with
//!   F = T₁ + T₂. One control step ([`SUBSTEPS`] semi-implicit Euler substeps of [`DT`], the
//!   same action) is 0.1 s.
//! - Limits: |θ| ≤ [`THETA_MAX`] (an attitude limiter: at the limit the tilt rate is zeroed),
//!   speeds within ±[`V_MAX`], tilt rate within ±[`OMEGA_MAX`].
//! - The world is the open box (0, [`WIDTH`]) × (0, [`HEIGHT`]) with three [`GATES`]: thin
//!   walls with one opening each, high, low, high. A substep that would end in a wall or
//!   outside the box is a bump: the position stays, the speeds are zeroed (tilt kept).

/// Width of the world (m).
pub const WIDTH: f32 = 6.0;
/// Height of the world (m).
pub const HEIGHT: f32 = 3.0;
/// Gravity (m/s²).
pub const G: f32 = 9.81;
/// Euler time step of one substep (s).
pub const DT: f32 = 0.02;
/// Substeps per control step.
pub const SUBSTEPS: usize = 5;
/// Linear drag (1/s).
pub const DRAG: f32 = 1.0;
/// Angular drag (1/s).
pub const ANGULAR_DRAG: f32 = 4.0;
/// Tilt acceleration per unit of thrust difference (rad/m).
pub const TORQUE: f32 = 1.0;
/// Attitude limit (rad).
pub const THETA_MAX: f32 = 1.0;
/// Speed limit of each of ẋ, ż (m/s).
pub const V_MAX: f32 = 3.0;
/// Tilt-rate limit (rad/s).
pub const OMEGA_MAX: f32 = 6.0;
/// Success radius of a skill-goal in (x, z).
pub const SUCCESS_RADIUS: f32 = 0.15;
/// Half the thickness of a gate's wall (m).
pub const GATE_HALF: f32 = 0.05;

/// A gate: a wall at `x` from the floor to the ceiling, open for `low < z < high`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// The wall's centre line.
    pub x: f32,
    /// The opening's lower edge.
    pub low: f32,
    /// The opening's upper edge.
    pub high: f32,
}

impl Gate {
    /// The middle of the opening.
    pub fn centre(&self) -> f32 {
        0.5 * (self.low + self.high)
    }
}

/// The slalom: high, low, high.
pub const GATES: [Gate; 3] = [
    Gate {
        x: 1.5,
        low: 1.5,
        high: 2.5,
    },
    Gate {
        x: 3.0,
        low: 0.5,
        high: 1.5,
    },
    Gate {
        x: 4.5,
        low: 1.5,
        high: 2.5,
    },
];

/// Where every flight starts: hovering, level, at rest.
pub const START: [f32; 6] = [0.5, 1.0, 0.0, 0.0, 0.0, 0.0];
/// Where the slalom ends (x, z).
pub const FINISH: [f32; 2] = [5.5, 1.0];

/// Whether (x, z) is outside the open box or in a gate's wall.
pub fn blocked(x: f32, z: f32) -> bool {
    // Written so that NaN is blocked.
    let inside = x > 0.0 && x < WIDTH && z > 0.0 && z < HEIGHT;
    !inside
        || GATES
            .iter()
            .any(|g| libm::fabsf(x - g.x) < GATE_HALF && !(z > g.low && z < g.high))
}

fn clamp(v: f32, m: f32) -> f32 {
    // NaN becomes 0: the dynamics stay finite on any input.
    if v > m {
        m
    } else if v < -m {
        -m
    } else if v.is_nan() {
        0.0
    } else {
        v
    }
}

/// The two rotors' thrusts (per unit mass) of an action; non-finite commands are 0 (hover).
pub fn thrusts(action: [f32; 2]) -> [f32; 2] {
    action.map(|u| 0.5 * G * (1.0 + clamp(u, 1.0)))
}

/// One substep; true if it bumped.
pub fn substep(s: &mut [f32; 6], t: [f32; 2]) -> bool {
    let [x, z, th, vx, vz, om] = *s;
    let f = t[0] + t[1];
    let (sin, cos) = libm::sincosf(th);
    let vx = clamp(vx + (f * sin - DRAG * vx) * DT, V_MAX);
    let vz = clamp(vz + (f * cos - G - DRAG * vz) * DT, V_MAX);
    let mut om = clamp(
        om + (TORQUE * (t[0] - t[1]) - ANGULAR_DRAG * om) * DT,
        OMEGA_MAX,
    );
    let mut th = th + om * DT;
    if !(-THETA_MAX..=THETA_MAX).contains(&th) {
        th = clamp(th, THETA_MAX);
        om = 0.0;
    }
    let (nx, nz) = (x + vx * DT, z + vz * DT);
    if blocked(nx, nz) {
        *s = [x, z, th, 0.0, 0.0, om];
        true
    } else {
        *s = [nx, nz, th, vx, vz, om];
        false
    }
}

/// One control step of `action`; the substeps that bumped.
pub fn step(s: &mut [f32; 6], action: [f32; 2]) -> usize {
    let t = thrusts(action);
    (0..SUBSTEPS).filter(|_| substep(s, t)).count()
}

/// Progress along the slalom: 1 before the first gate, one more past each gate.
pub fn zone(x: f32) -> u8 {
    1 + GATES.iter().filter(|g| x > g.x).count() as u8
}

/// The last zone: past every gate.
pub const LAST_ZONE: u8 = 1 + GATES.len() as u8;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hovering_level_stays_put_and_full_thrust_climbs() {
        let mut s = START;
        for _ in 0..50 {
            step(&mut s, [0.0, 0.0]);
        }
        assert_eq!(s, START, "hover is an exact equilibrium");
        step(&mut s, [1.0, 1.0]);
        assert!(s[1] > START[1] && s[4] > 0.0 && s[0] == START[0]);
    }

    #[test]
    fn a_thrust_difference_tilts_and_the_tilt_moves_sideways() {
        let mut s = START;
        step(&mut s, [0.2, -0.2]);
        assert!(s[2] > 0.0 && s[5] > 0.0);
        for _ in 0..5 {
            step(&mut s, [0.0, 0.0]);
        }
        assert!(s[0] > START[0], "{s:?}");
    }

    #[test]
    fn walls_floor_and_limits_hold_on_any_input() {
        // Into the first gate's lower wall: the body stops at it.
        let mut s = [1.3, 1.0, 0.0, V_MAX, 0.0, 0.0];
        for _ in 0..20 {
            step(&mut s, [0.0, 0.0]);
            assert!(!blocked(s[0], s[1]), "{s:?}");
        }
        assert!(s[0] < GATES[0].x - GATE_HALF);
        // Falling onto the floor.
        let mut s = START;
        for _ in 0..40 {
            step(&mut s, [-1.0, -1.0]);
        }
        assert!(s[1] > 0.0 && s[1] < 0.1 && s[4] == 0.0, "{s:?}");
        // Non-finite commands hover; the limits bound every rate.
        let mut s = START;
        step(&mut s, [f32::NAN, f32::INFINITY]);
        assert!(s.iter().all(|v| v.is_finite()));
        let mut s = START;
        for _ in 0..30 {
            step(&mut s, [1.0, -1.0]);
            assert!(s[2].abs() <= THETA_MAX && s[3].abs() <= V_MAX && s[5].abs() <= OMEGA_MAX);
        }
    }

    #[test]
    fn zones_count_the_gates_passed() {
        assert_eq!(zone(START[0]), 1);
        assert_eq!(zone(2.0), 2);
        assert_eq!(zone(FINISH[0]), LAST_ZONE);
    }
}
