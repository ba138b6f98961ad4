//! The Fetch task's vectors, named once: what a state holds, what an action drives, what a goal
//! is.
//!
//! State (`STATE` values): for each of the [`BODIES`] its world position (3) and orientation
//! quaternion (4); then the generalised velocities (`NV`: the robot's, the doors' and latches'
//! and the box's); then three contact flags (left finger–box, right finger–box, box–table) and
//! the "object grasped" flag (both fingers touch the box and the box is off the table), each 0
//! or 1.
//!
//! Goal: the gripper's position and the grasped flag, reached within 0.05 m with an equal flag
//! (the paper's). The option [`FetchGoal::Fingers`] reads both fingers' positions instead of the
//! gripper's, so a goal also says which way the gripper is turned and how far it is open.

use dcil_core::{GoalDim, GoalSpace};

/// The bodies whose pose the state holds, in order.
pub const BODIES: [&str; 15] = [
    "robot0:shoulder_pan_link",
    "robot0:shoulder_lift_link",
    "robot0:upperarm_roll_link",
    "robot0:elbow_flex_link",
    "robot0:forearm_roll_link",
    "robot0:wrist_flex_link",
    "robot0:wrist_roll_link",
    "robot0:gripper_link",
    "robot0:r_gripper_finger_link",
    "robot0:l_gripper_finger_link",
    "door1",
    "latch1",
    "door",
    "latch",
    "obj0",
];

/// Values per body: position (3) and quaternion (4).
pub const POSE: usize = 7;
/// Generalised velocities of the scene (checked when the model loads).
pub const NV: usize = 25;
/// Contact flags, then the grasped flag.
pub const FLAGS: usize = 4;
/// The state's length.
pub const STATE: usize = BODIES.len() * POSE + NV + FLAGS;
/// The goal: gripper xyz and the grasped flag.
pub const GOAL: usize = 4;
/// The fingers' goal ([`fingers_goal_space`]): each finger's xyz and the grasped flag.
pub const FINGERS_GOAL: usize = 7;
/// 7 arm torques and 2 finger positions, each in [−1, 1] mapped onto its actuator's range.
pub const ACTION: usize = 9;
/// Success radius in goal space (m).
pub const SUCCESS_RADIUS: f32 = 0.05;
/// MuJoCo steps per action.
pub const SUBSTEPS: usize = 20;
/// The MuJoCo time step (s); an action lasts `SUBSTEPS × TIMESTEP` = 0.04 s.
pub const TIMESTEP: f64 = 0.002;
/// The controller's tick period in microseconds: one action, `SUBSTEPS × TIMESTEP`.
pub const PERIOD_US: u64 = 40_000;
const _: () = assert!(PERIOD_US as f64 == SUBSTEPS as f64 * TIMESTEP * 1e6);

/// The arm's joints, in actuator order.
pub const ARM_JOINTS: [&str; 7] = [
    "robot0:shoulder_pan_joint",
    "robot0:shoulder_lift_joint",
    "robot0:upperarm_roll_joint",
    "robot0:elbow_flex_joint",
    "robot0:forearm_roll_joint",
    "robot0:wrist_flex_joint",
    "robot0:wrist_roll_joint",
];

/// The arm's start posture (rad): the gripper 0.3 m above the table at (0.65, 0, 0.8),
/// pointing down, its fingers across the box's short side. The robot model's zero posture
/// (the arm stretched out level) would need a 1.7 rad wrist roll to grasp the box, and the
/// wrist rolls at 0.15 rad/s at most (7.36 N·m against a damping of 50 N·m·s/rad).
pub const START_ARM: [f64; 7] = [0.1406, -0.8144, -1.8638, 1.5744, 0.7342, 1.7677, 0.323];

/// Index of body `i`'s position in the state.
pub const fn body_pos(i: usize) -> usize {
    i * POSE
}

/// Index of the gripper's position.
pub const GRIPPER_POS: usize = body_pos(7);
/// Index of the right finger's position.
pub const RIGHT_FINGER_POS: usize = body_pos(8);
/// Index of the left finger's position.
pub const LEFT_FINGER_POS: usize = body_pos(9);
/// Index of the box's position.
pub const OBJECT_POS: usize = body_pos(14);
/// Index of the first contact flag (left finger–box, right finger–box, box–table).
pub const CONTACTS: usize = BODIES.len() * POSE + NV;
/// Index of the grasped flag.
pub const GRASPED: usize = CONTACTS + 3;

/// p_G: the gripper's position (continuous) and the grasped flag.
pub fn goal_space() -> GoalSpace<STATE, GOAL> {
    let i = |k: usize| k as u16;
    GoalSpace::new([
        GoalDim::position(i(GRIPPER_POS)),
        GoalDim::position(i(GRIPPER_POS + 1)),
        GoalDim::position(i(GRIPPER_POS + 2)),
        GoalDim::flag(i(GRASPED)),
    ])
    .unwrap_or_else(|_| unreachable!("every index is below STATE"))
}

/// The fingers' goal: the right and the left finger's positions (continuous) and the grasped
/// flag. The fingers sit on either side of the gripper, up to 6.6 cm from it, so at the 0.05 m
/// radius a goal is also a turn of the gripper about its axis (31° at the most with the
/// fingers wide open and the gripper in place) and an opening (each finger within 3.5 cm).
pub fn fingers_goal_space() -> GoalSpace<STATE, FINGERS_GOAL> {
    let i = |k: usize| k as u16;
    let (r, l) = (RIGHT_FINGER_POS, LEFT_FINGER_POS);
    GoalSpace::new([
        GoalDim::position(i(r)),
        GoalDim::position(i(r + 1)),
        GoalDim::position(i(r + 2)),
        GoalDim::position(i(l)),
        GoalDim::position(i(l + 1)),
        GoalDim::position(i(l + 2)),
        GoalDim::flag(i(GRASPED)),
    ])
    .unwrap_or_else(|_| unreachable!("every index is below STATE"))
}

/// Which goal space a Fetch run trains in (`env.goal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FetchGoal {
    /// The gripper's position and the grasped flag ([`goal_space`], the paper's).
    #[default]
    Gripper,
    /// Both fingers' positions and the grasped flag ([`fingers_goal_space`]).
    Fingers,
}

impl FetchGoal {
    /// The names `env.goal` takes, the default first.
    pub const NAMES: [&'static str; 2] = ["gripper", "fingers"];

    /// The goal space `env.goal` names (none: the default); None for another name.
    pub fn named(name: Option<&str>) -> Option<Self> {
        match name {
            None | Some("gripper") => Some(Self::Gripper),
            Some("fingers") => Some(Self::Fingers),
            Some(_) => None,
        }
    }

    /// The number of goal values.
    pub const fn dims(self) -> usize {
        match self {
            Self::Gripper => GOAL,
            Self::Fingers => FINGERS_GOAL,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_goal_reads_the_gripper_and_the_flag() {
        let g = goal_space();
        let mut s = [0.0f32; STATE];
        s[GRIPPER_POS..GRIPPER_POS + 3].copy_from_slice(&[1.0, 2.0, 3.0]);
        s[GRASPED] = 1.0;
        assert_eq!(g.project(&s), [1.0, 2.0, 3.0, 1.0]);
        assert_eq!(STATE, 15 * 7 + 25 + 4);
        // A flag mismatch is never reached, however close the gripper.
        let mut other = s;
        other[GRASPED] = 0.0;
        assert!(!g.reached(&g.project(&other), &g.project(&s), SUCCESS_RADIUS));
        assert!(g.reached(&g.project(&s), &g.project(&s), SUCCESS_RADIUS));
    }

    #[test]
    fn the_fingers_goal_sees_a_turn_of_the_gripper_the_paper_goal_does_not() {
        let g = fingers_goal_space();
        let paper = goal_space();
        // The gripper at the origin, its fingers 6.6 cm on either side along x, grasping.
        // A turn given by its cosine and sine.
        let at = |cos: f32, sin: f32| {
            let mut s = [0.0f32; STATE];
            let (c, n) = (0.066 * cos, 0.066 * sin);
            s[RIGHT_FINGER_POS..RIGHT_FINGER_POS + 3].copy_from_slice(&[c, n, 0.0]);
            s[LEFT_FINGER_POS..LEFT_FINGER_POS + 3].copy_from_slice(&[-c, -n, 0.0]);
            s[GRASPED] = 1.0;
            s
        };
        // 46°, as the approach arrives in the runs that stop at the grasp.
        let (aligned, turned) = (at(1.0, 0.0), at(0.694_658, 0.719_340));
        assert_eq!(
            g.project(&aligned),
            [0.066, 0.0, 0.0, -0.066, -0.0, 0.0, 1.0]
        );
        let reached = |space: &dyn Fn(&[f32; STATE]) -> bool| space(&turned);
        assert!(reached(&|s| paper.reached(
            &paper.project(s),
            &paper.project(&aligned),
            SUCCESS_RADIUS
        )));
        assert!(!reached(&|s| g.reached(
            &g.project(s),
            &g.project(&aligned),
            SUCCESS_RADIUS
        )));
        // 25° is within the radius.
        assert!(g.reached(
            &g.project(&at(0.906_308, 0.422_618)),
            &g.project(&aligned),
            SUCCESS_RADIUS
        ));
        assert_eq!(FetchGoal::named(None), Some(FetchGoal::Gripper));
        assert_eq!(FetchGoal::named(Some("fingers")), Some(FetchGoal::Fingers));
        assert_eq!(FetchGoal::named(Some("box")), None);
        assert_eq!(FetchGoal::Fingers.dims(), g.dims().len());
    }
}
