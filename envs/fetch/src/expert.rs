//! The scripted expert that makes dcil's own Fetch demonstrations: reach above the box, descend,
//! close, lift, carry to the target compartment, lower, release, withdraw.
//!
//! It acts through the task's own interface, one 9-D action per 40 ms control period, so every
//! demonstration is a trajectory the learned policy could produce. Each waypoint (a gripper
//! position, the gripper pointing down with its fingers across the box) is turned into arm
//! joint angles by damped least squares on MuJoCo's Jacobians (nalgebra solves the 6 × 6
//! system); between waypoints the joint targets follow a minimum-jerk profile, and each
//! action's torques are a joint-space PD law plus MuJoCo's gravity and Coriolis forces
//! (`qfrc_bias`), scaled onto the motors' ranges. A seed varies the box's start pose, the place
//! point in the compartment and the phases' durations.

use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, DVector};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::layout::{ACTION, ARM_JOINTS, STATE};
use crate::sim::{FetchError, FetchSim, SimState};

/// Joint-space PD gains (N·m/rad, N·m·s/rad) of the tracking law.
const KP: [f64; 7] = [300.0, 600.0, 300.0, 300.0, 100.0, 100.0, 20.0];
const KD: [f64; 7] = [20.0, 40.0, 20.0, 20.0, 5.0, 5.0, 1.0];

/// The target compartment `inside_0` (centre, half-size; the in-box test scales it by 0.9).
pub const TARGET_CENTRE: [f64; 3] = [0.1744, 1.0141, 0.83];
/// Half-size of the target compartment.
pub const TARGET_HALF: [f64; 3] = [0.2975, 0.25, 0.27];

/// Whether a point is in the target compartment (Go-Explore's test: the half-size scaled by 0.9).
pub fn in_target(p: [f64; 3]) -> bool {
    (0..3).all(|k| (p[k] - TARGET_CENTRE[k]).abs() <= 0.9 * TARGET_HALF[k])
}

/// A recorded demonstration: the observation and the whole simulator state at every control
/// period, the initial state first.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Observations ([`crate::layout`]).
    pub states: Vec<[f32; STATE]>,
    /// The simulator state each observation was read from (what a reset needs).
    pub sims: Vec<SimState>,
    /// `actions[i]` took `states[i]` to `states[i + 1]`.
    pub actions: Vec<[f32; ACTION]>,
    /// Whether the box ended in the target compartment.
    pub placed: bool,
}

/// How the gripper goes to a waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Move {
    /// A minimum-jerk path in joint space to the arm posture (of several inverse-kinematics
    /// solutions) nearest in time: for the long moves, where a straight gripper path would
    /// meet a joint limit.
    Joint,
    /// A minimum-jerk straight line of the gripper, each control period's joint targets by
    /// inverse kinematics within the joints' speeds.
    Line,
}

/// One waypoint: where the gripper goes, how, in how many control periods (at least), and
/// whether the fingers are open and their axis set (across the box) or free.
#[derive(Debug, Clone, Copy)]
struct Waypoint {
    pos: [f64; 3],
    how: Move,
    steps: usize,
    open: bool,
    fingers: bool,
}

/// Indices the expert needs.
struct Ids {
    qpos: [usize; 7],
    dof: [usize; 7],
    range: [[f64; 2]; 7],
    gripper: usize,
    object: usize,
    object_qpos: usize,
}

fn ids(sim: &FetchSim) -> Result<Ids, FetchError> {
    let m = sim.data.model();
    let find = |kind, name: &str| {
        m.name_to_id(kind, name)
            .ok_or_else(|| FetchError::Layout(format!("no {name}")))
    };
    let mut out = Ids {
        qpos: [0; 7],
        dof: [0; 7],
        range: [[0.0; 2]; 7],
        gripper: find(MjtObjBase::mjOBJ_BODY, "robot0:gripper_link")?,
        object: find(MjtObjBase::mjOBJ_BODY, "obj0")?,
        object_qpos: 0,
    };
    for (k, name) in ARM_JOINTS.iter().enumerate() {
        let j = find(MjtObjBase::mjOBJ_JOINT, name)?;
        out.qpos[k] = m.jnt_qposadr()[j] as usize;
        out.dof[k] = m.jnt_dofadr()[j] as usize;
        out.range[k] = if m.jnt_limited()[j] {
            m.jnt_range()[j]
        } else {
            [-10.0, 10.0]
        };
    }
    let obj = find(MjtObjBase::mjOBJ_JOINT, "obj0")?;
    out.object_qpos = m.jnt_qposadr()[obj] as usize;
    Ok(out)
}

/// Column `c` of a row-major 3 × 3 matrix.
fn column(m: &[f64; 9], c: usize) -> [f64; 3] {
    [m[c], m[3 + c], m[6 + c]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The fastest each joint turns under its motor's torque against its damping (rad/s): the
/// inverse kinematics prefers the fast joints (the wrist's are slow: 7.36 N·m against a
/// damping of 50 N·m·s/rad).
const SPEED: [f64; 7] = [0.68, 2.6, 1.5, 1.3, 8.0, 0.5, 0.15];

/// Arm joint angles putting the gripper at `pos` with its x axis down and, if given, its y
/// axis (the fingers' axis) along `fingers`, by damped least squares from `q0`, each joint's
/// motion weighted by its speed. The simulator is left as it was.
fn inverse_kinematics(
    sim: &mut FetchSim,
    ids: &Ids,
    q0: [f64; 7],
    pos: [f64; 3],
    x_goal: [f64; 3],
    fingers: Option<[f64; 3]>,
    budget: Option<[f64; 7]>,
) -> ([f64; 7], f64) {
    let saved = sim.save();
    let rows = if fingers.is_some() { 6 } else { 5 };
    let mut q = q0;
    let mut residual = f64::INFINITY;
    for _ in 0..300 {
        {
            let qpos = sim.data.qpos_mut();
            for k in 0..7 {
                qpos[ids.qpos[k]] = q[k];
            }
        }
        sim.data.kinematics();
        sim.data.com_pos();
        let p = sim.data.xpos()[ids.gripper];
        let r = sim.data.xmat()[ids.gripper];
        let (x, y) = (column(&r, 0), column(&r, 1));
        let mut rot = cross(x, x_goal);
        if let Some(f) = fingers {
            let ey = cross(y, f);
            rot = [0, 1, 2].map(|k| 0.5 * (rot[k] + ey[k]));
        }
        let mut e = DVector::<f64>::zeros(rows);
        for k in 0..3 {
            e[k] = pos[k] - p[k];
        }
        for k in 3..rows {
            e[k] = rot[k - 3];
        }
        residual = e.norm();
        if residual < 1e-5 {
            break;
        }
        let (jp, jr) = sim.data.jac_body(true, true, ids.gripper);
        let nv = jp.len() / 3;
        let j = DMatrix::<f64>::from_fn(rows, 7, |row, c| {
            let d = ids.dof[c];
            if row < 3 {
                jp[row * nv + d]
            } else {
                jr[(row - 3) * nv + d]
            }
        });
        let w = DMatrix::<f64>::from_diagonal(&DVector::from_iterator(
            7,
            SPEED.iter().map(|v| v.powi(4)),
        ));
        let a = &j * &w * j.transpose() + DMatrix::<f64>::identity(rows, rows) * 0.01;
        let Some(chol) = a.cholesky() else { break };
        let dq = &w * j.transpose() * chol.solve(&e);
        let scale = (0.05 / dq.amax()).min(1.0);
        let mut moved = false;
        for k in 0..7 {
            let mut v = (q[k] + scale * dq[k]).clamp(ids.range[k][0], ids.range[k][1]);
            if let Some(b) = budget {
                v = v.clamp(q0[k] - b[k], q0[k] + b[k]);
            }
            moved |= v != q[k];
            q[k] = v;
        }
        if !moved {
            break;
        }
    }
    // Putting back a state it was saved from cannot fail.
    let _ = sim.restore(&saved);
    (q, residual)
}

/// The minimum-jerk blend from 0 to 1.
fn min_jerk(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// A uniform value in [−1, 1).
fn jitter(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Inverse-kinematics solutions from `q` and from fixed spread-out starts; the one nearest
/// `q` in time (each joint's change over its speed) among those within 0.1 mm and 1 mrad.
fn nearest_posture(
    sim: &mut FetchSim,
    ids: &Ids,
    q: [f64; 7],
    pos: [f64; 3],
    fingers: Option<[f64; 3]>,
) -> Option<[f64; 7]> {
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let mut best: Option<(f64, [f64; 7])> = None;
    for start in 0..48 {
        let q0: [f64; 7] = if start == 0 {
            q
        } else {
            std::array::from_fn(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 1.5
            })
        };
        let (mut sol, mut r) = (q0, f64::INFINITY);
        for _ in 0..4 {
            (sol, r) = inverse_kinematics(sim, ids, sol, pos, [0.0, 0.0, -1.0], fingers, None);
        }
        if r > 1e-4 {
            continue;
        }
        let cost = (0..7)
            .map(|k| (sol[k] - q[k]).abs() / SPEED[k])
            .fold(0.0, f64::max);
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, sol));
        }
    }
    best.map(|(_, s)| s)
}

/// Why the expert could not demonstrate.
fn unreachable(pos: [f64; 3]) -> FetchError {
    FetchError::Layout(format!(
        "the expert finds no arm posture for the gripper at {pos:?}"
    ))
}

/// Runs the expert in `sim` from its current state with the variations of `seed` (seed 0: none)
/// and records every control period.
pub fn demonstrate(sim: &mut FetchSim, seed: u64) -> Result<Recording, FetchError> {
    let ids = ids(sim)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let vary = |rng: &mut Xoshiro256PlusPlus, amount: f64| {
        if seed == 0 { 0.0 } else { amount * jitter(rng) }
    };
    // The box's start pose: shifted on the table and turned.
    {
        let (dx, dy, dyaw) = (
            vary(&mut rng, 0.04),
            vary(&mut rng, 0.04),
            vary(&mut rng, 0.2),
        );
        let a = ids.object_qpos;
        let qpos = sim.data.qpos_mut();
        qpos[a] += dx;
        qpos[a + 1] += dy;
        let (w, z) = (qpos[a + 3], qpos[a + 6]);
        let yaw = 2.0 * z.atan2(w) + dyaw;
        qpos[a + 3] = (yaw / 2.0).cos();
        qpos[a + 4] = 0.0;
        qpos[a + 5] = 0.0;
        qpos[a + 6] = (yaw / 2.0).sin();
        sim.data.forward();
    }
    let speed = 1.0 + vary(&mut rng, 0.15);
    let steps = |n: f64| ((n * speed).round() as usize).max(1);
    let place = [
        0.36 + vary(&mut rng, 0.04),
        0.88 + vary(&mut rng, 0.03),
        0.63,
    ];

    let mut rec = Recording {
        states: vec![sim.observe()],
        sims: vec![sim.save()],
        actions: Vec::new(),
        placed: false,
    };
    let q_of = |sim: &FetchSim| -> [f64; 7] {
        let qpos = sim.data.qpos();
        std::array::from_fn(|k| qpos[ids.qpos[k]])
    };
    // The box as it lies once it has settled (it starts a little above the table).
    let b = [
        sim.data.xpos()[ids.object][0],
        sim.data.xpos()[ids.object][1],
        0.53,
    ];
    let box_y = column(&sim.data.xmat()[ids.object], 1);
    let grip_y = column(&sim.data.xmat()[ids.gripper], 1);
    // The box's short axis, horizontal, with the sign nearer the gripper's present finger axis.
    let mut fingers = [box_y[0], box_y[1], 0.0];
    let n = dot(fingers, fingers).sqrt();
    fingers = fingers.map(|v| v / n);
    if dot(fingers, grip_y) < 0.0 {
        fingers = fingers.map(|v| -v);
    }
    use Move::{Joint, Line};
    let wp = |pos, how, n, open, fingers| Waypoint {
        pos,
        how,
        steps: steps(n),
        open,
        fingers,
    };
    let plan = [
        wp([b[0], b[1], b[2] + 0.12], Joint, 30.0, true, true),
        wp([b[0], b[1], b[2] + 0.005], Line, 20.0, true, true),
        wp([b[0], b[1], b[2] + 0.005], Line, 15.0, false, true),
        wp([b[0], b[1], b[2] + 0.22], Line, 20.0, false, false),
        wp([place[0], 0.62, 0.72], Joint, 40.0, false, false),
        wp(
            [place[0], place[1], place[2] + 0.03],
            Joint,
            25.0,
            false,
            false,
        ),
        wp(place, Line, 10.0, false, false),
        wp(place, Line, 12.0, true, false),
        wp(
            [place[0], place[1] - 0.08, place[2] + 0.06],
            Line,
            15.0,
            true,
            false,
        ),
    ];
    let damping: [f64; 7] = {
        let d = sim.data.model().dof_damping();
        std::array::from_fn(|k| d[ids.dof[k]])
    };
    let dt = crate::layout::TIMESTEP * crate::layout::SUBSTEPS as f64;
    let budget: [f64; 7] = std::array::from_fn(|k| 0.8 * SPEED[k] * dt);
    let down = [0.0, 0.0, -1.0];
    let mut q_ref = q_of(sim);
    let mut p_from = sim.data.xpos()[ids.gripper];
    for wp in plan {
        let f_goal = wp.fingers.then_some(fingers);
        // A joint move's end posture and its length: at least the waypoint's steps, long
        // enough that no joint exceeds 60 % of its speed.
        let joint_move = if wp.how == Joint {
            let q_to = nearest_posture(sim, &ids, q_ref, wp.pos, f_goal)
                .ok_or_else(|| unreachable(wp.pos))?;
            let slowest = (0..7)
                .map(|k| (q_to[k] - q_ref[k]).abs() / (0.6 * SPEED[k] * dt))
                .fold(0.0, f64::max);
            Some((q_ref, q_to, wp.steps.max(slowest.ceil() as usize)))
        } else {
            None
        };
        let mut t = 0;
        loop {
            let (q_next, residual) = match joint_move {
                Some((q_from, q_to, n)) => {
                    let blend = min_jerk((t + 1) as f64 / n as f64);
                    let q = std::array::from_fn(|k| q_from[k] + blend * (q_to[k] - q_from[k]));
                    (q, if t + 1 >= n { 0.0 } else { f64::INFINITY })
                }
                None => {
                    let blend = min_jerk((t + 1) as f64 / wp.steps as f64);
                    let p_ref =
                        std::array::from_fn(|k| p_from[k] + blend * (wp.pos[k] - p_from[k]));
                    inverse_kinematics(sim, &ids, q_ref, p_ref, down, f_goal, Some(budget))
                }
            };
            let q = q_of(sim);
            let (qvel, bias, passive) = (
                sim.data.qvel(),
                sim.data.qfrc_bias(),
                sim.data.qfrc_passive(),
            );
            let mut action = [0.0f32; ACTION];
            for k in 0..7 {
                let d = ids.dof[k];
                let v_ref = (q_next[k] - q_ref[k]) / dt;
                let tau = KP[k] * (q_next[k] - q[k])
                    + KD[k] * (v_ref - qvel[d])
                    + damping[k] * v_ref
                    + bias[d]
                    // The joint springs (the forearm roll's): the passive force less its damping.
                    - (passive[d] + damping[k] * qvel[d]);
                let [lo, hi] = sim.ranges[k];
                action[k] = ((2.0 * (tau - lo) / (hi - lo)) - 1.0).clamp(-1.0, 1.0) as f32;
            }
            q_ref = q_next;
            let finger = if wp.open { 1.0 } else { -1.0 };
            action[7] = finger;
            action[8] = finger;
            sim.step(&action);
            rec.actions.push(action);
            rec.states.push(sim.observe());
            rec.sims.push(sim.save());
            t += 1;
            let enough = joint_move.map_or(wp.steps, |(_, _, n)| n);
            if t >= enough && (residual < 5e-3 || t >= 4 * enough) {
                break;
            }
        }
        p_from = wp.pos;
    }
    rec.placed = in_target(sim.data.xpos()[ids.object]);
    Ok(rec)
}

/// Arm angles for the gripper at `pos` pointing down with its fingers along `fingers`, from
/// `q0`, with the largest distance to a joint limit among them (development aid).
pub fn posture(
    sim: &mut FetchSim,
    q0: [f64; 7],
    pos: [f64; 3],
    fingers: [f64; 3],
) -> Result<([f64; 7], f64, f64), FetchError> {
    let ids = ids(sim)?;
    let mut q = q0;
    let mut r = 0.0;
    for _ in 0..20 {
        (q, r) = inverse_kinematics(sim, &ids, q, pos, [0.0, 0.0, -1.0], Some(fingers), None);
    }
    let margin = (0..7)
        .filter(|&k| ids.range[k][1] < 9.0)
        .map(|k| (q[k] - ids.range[k][0]).min(ids.range[k][1] - q[k]))
        .fold(f64::INFINITY, f64::min);
    Ok((q, r, margin))
}
