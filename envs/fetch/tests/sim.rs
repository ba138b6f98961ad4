//! The Fetch scene on MuJoCo: it loads as the layout says, steps deterministically, and a saved
//! state restores bit for bit (DCIL resets to demonstration states). Needs `--features mujoco`
//! and `source target/mujoco/env.sh` (`bash ci.sh fetch` does both).
#![cfg(feature = "mujoco")]
#![allow(clippy::unwrap_used, missing_docs)]

use dcil_fetch::layout::{self, ACTION, GRASPED, OBJECT_POS, STATE};
use dcil_fetch::sim::{FetchSim, assets_dir};

fn sim() -> FetchSim {
    FetchSim::load(&assets_dir().unwrap()).unwrap()
}

/// A fixed, varied action sequence.
fn actions(n: usize) -> Vec<[f32; ACTION]> {
    (0..n)
        .map(|t| std::array::from_fn(|k| ((t * 7 + k * 3) as f32 * 0.37).sin()))
        .collect()
}

fn bits(s: &[f32; STATE]) -> Vec<u32> {
    s.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_scene_loads_as_the_layout_describes() {
    let s = sim();
    let obs = s.observe();
    assert!(obs.iter().all(|v| v.is_finite()));
    // The box starts on the table, in front of the robot, not grasped.
    let obj = &obs[OBJECT_POS..OBJECT_POS + 3];
    assert!(
        (obj[0] - 0.7169).abs() < 1e-4 && (obj[1] + 0.3359).abs() < 1e-4,
        "{obj:?}"
    );
    assert_eq!(obs[GRASPED], 0.0);
    assert_eq!(layout::goal_space().project(&obs)[3], 0.0);
}

#[test]
fn the_box_settles_on_the_table_and_an_action_lasts_40_ms() {
    let mut s = sim();
    let zero = [0.0f32; ACTION];
    for _ in 0..25 {
        s.step(&zero);
    }
    assert!(
        (s.time() - 1.0).abs() < 1e-9,
        "25 actions are 1 s: {}",
        s.time()
    );
    let obs = s.observe();
    let z = obs[OBJECT_POS + 2];
    // Half a box height (0.03) above the table top (0.5).
    assert!((z - 0.53).abs() < 0.005, "box at z = {z}");
    assert_eq!(obs[layout::CONTACTS + 2], 1.0, "the box touches the table");
    assert_eq!(obs[GRASPED], 0.0);
}

#[test]
fn the_same_actions_give_the_same_bits() {
    let (mut a, mut b) = (sim(), sim());
    for act in actions(50) {
        a.step(&act);
        b.step(&act);
    }
    assert_eq!(bits(&a.observe()), bits(&b.observe()));
}

#[test]
fn a_saved_state_restores_bit_for_bit() {
    let mut s = sim();
    let acts = actions(60);
    for act in &acts[..30] {
        s.step(act);
    }
    let saved = s.save();
    for act in &acts[30..] {
        s.step(act);
    }
    let first = s.observe();
    // Back to the saved state, in this simulator and in a fresh one.
    s.restore(&saved).unwrap();
    let mut fresh = sim();
    fresh.restore(&saved).unwrap();
    for act in &acts[30..] {
        s.step(act);
        fresh.step(act);
    }
    assert_eq!(bits(&s.observe()), bits(&first));
    assert_eq!(bits(&fresh.observe()), bits(&first));
    // A state of another size is refused.
    let mut short = saved.clone();
    short.0.pop();
    assert!(s.restore(&short).is_err());
}

#[test]
fn actions_are_clipped_and_nan_is_the_middle() {
    let (mut a, mut b) = (sim(), sim());
    let mut wild = [5.0f32; ACTION];
    wild[3] = f32::NAN;
    let mut tame = [1.0f32; ACTION];
    tame[3] = 0.0;
    a.step(&wild);
    b.step(&tame);
    assert_eq!(bits(&a.observe()), bits(&b.observe()));
}
