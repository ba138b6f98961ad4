#![allow(clippy::unwrap_used, missing_docs)]
use dcil_fetch::layout::{GRASPED, GRIPPER_POS, OBJECT_POS};
use dcil_fetch::sim::{FetchSim, assets_dir};

fn main() {
    let seed: u64 = std::env::args().nth(1).map_or(0, |s| s.parse().unwrap());
    let mut sim = FetchSim::load(&assets_dir().unwrap()).unwrap();
    let rec = dcil_fetch::expert::demonstrate(&mut sim, seed).unwrap();
    for (t, s) in rec.states.iter().enumerate() {
        if t % 5 == 0 || t + 1 == rec.states.len() {
            let g = &s[GRIPPER_POS..GRIPPER_POS + 3];
            let o = &s[OBJECT_POS..OBJECT_POS + 3];
            println!(
                "{t:4} grip {:6.3} {:6.3} {:6.3}  obj {:6.3} {:6.3} {:6.3} grasped {} contacts {:?}",
                g[0],
                g[1],
                g[2],
                o[0],
                o[1],
                o[2],
                s[GRASPED],
                &s[GRASPED - 3..GRASPED]
            );
        }
    }
    println!("placed {}", rec.placed);
}
