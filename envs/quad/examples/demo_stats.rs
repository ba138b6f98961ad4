//! Prints each seeded demonstration's length, arc, largest tilt and speed, and its skills at
//! the quadrotor's default cut: `cargo run -p dcil-quad --features train --example demo_stats`.

fn main() {
    let c = dcil_quad::env::train_config();
    let space = dcil_quad::policy::goal_space();
    println!("seed states arc_m max_tilt_rad max_speed_ms backward_m skills");
    for seed in 1..=10 {
        let d = match dcil_quad::expert::demo(seed) {
            Ok(d) => d,
            Err(e) => {
                println!("{seed} {e}");
                continue;
            }
        };
        let tilt = d.states.iter().map(|s| s[2].abs()).fold(0.0f32, f32::max);
        let speed = d
            .states
            .iter()
            .map(|s| s[3].hypot(s[4]))
            .fold(0.0f32, f32::max);
        // How far the flight goes back against the slalom's direction, in all.
        let back: f32 = d
            .states
            .windows(2)
            .map(|w| (w[0][0] - w[1][0]).max(0.0))
            .sum();
        let skills = dcil_train::skills::extract(&d, &space, &c.skills).map(|k| k.skills.len());
        println!(
            "{seed} {} {:.2} {tilt:.2} {speed:.2} {back:.2} {skills:?}",
            d.states.len(),
            d.arc_length(&space)
        );
    }
}
