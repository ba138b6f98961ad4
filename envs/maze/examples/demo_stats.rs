//! Prints length and arc of the RRT demonstrations for seeds 1..=10.
#![allow(clippy::unwrap_used, missing_docs)]
fn main() {
    for seed in 1..=10 {
        let t = std::time::Instant::now();
        let d = dcil_maze::rrt::demo(seed, &Default::default()).unwrap();
        println!(
            "seed {seed}: {} states, arc {:.1}, {:.2} s",
            d.states.len(),
            d.arc_length(&dcil_maze::policy::goal_space()),
            t.elapsed().as_secs_f64()
        );
    }
}
