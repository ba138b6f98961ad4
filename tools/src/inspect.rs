//! `dcil inspect` and `dcil eval`: what is in a policy blob, and what it does in the maze.

use std::path::Path;

use dcil_core::format::{self, BlobView, LoadedPolicy};
use dcil_core::{GoalKind, MlpParams};
use dcil_train::dcil;
use dcil_train::env::DubinsMaze;

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Prints the header, sizes, normaliser, skills, provenance and both checks; fails on any
/// invalid blob.
pub fn inspect(path: &Path, json: bool) -> Result<(), String> {
    let bytes = read(path)?;
    let view = BlobView::parse(&bytes)
        .map_err(|e| format!("{}: invalid policy blob: {e}", path.display()))?;
    let m = view.meta();
    // The golden vector needs the compiled sizes: check it where this tool has them.
    let golden = golden_check(&bytes, m.arch);
    if json {
        let skills: Vec<_> = m.skills.iter().map(|s| serde_json::json!({"goal": s.goal.as_slice(), "eps": s.eps, "budget": s.budget})).collect();
        let v = serde_json::json!({
            "file": path.display().to_string(),
            "bytes": bytes.len(),
            "format_version": format::FORMAT_VERSION,
            "crc32": format!("{:#010x}", view.crc()),
            "arch": {"state": m.arch.state, "goal": m.arch.goal, "hidden": m.arch.hidden, "action": m.arch.action},
            "weights": view.weight_count(),
            "weights_offset": view.weights_offset(),
            "normaliser": {"mean": m.norm_mean.as_slice(), "inv_std": m.norm_inv_std.as_slice(), "clip": m.norm_clip},
            "action_bounds": {"low": m.action_low.as_slice(), "high": m.action_high.as_slice()},
            "initial_state": m.initial_state.as_slice(),
            "skills": skills,
            "provenance": {"seed": m.provenance.seed, "config_hash": format!("{:#018x}", m.provenance.config_hash), "code_rev": m.provenance.code_rev.as_str()},
            "golden_check": golden.as_ref().map(|_| "ok").unwrap_or_else(|e| e.as_str()),
        });
        println!("{v}");
    } else {
        println!(
            "{}: dcil policy blob, format {}, {} bytes, CRC-32 {:#010x} (verified)",
            path.display(),
            format::FORMAT_VERSION,
            bytes.len(),
            view.crc()
        );
        println!(
            "policy   [state {} + goal {}] -> {} -> {} -> {} actions, {} f32 weights at offset {}",
            m.arch.state,
            m.arch.goal,
            m.arch.hidden[0],
            m.arch.hidden[1],
            m.arch.action,
            view.weight_count(),
            view.weights_offset()
        );
        let dims: Vec<String> = m
            .goal_space
            .iter()
            .map(|d| {
                format!(
                    "s[{}]{}",
                    d.index,
                    if d.kind == GoalKind::Flag {
                        " (flag)"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        println!("goal     p_G = ({})", dims.join(", "));
        println!("norm     mean {:?}", m.norm_mean.as_slice());
        println!(
            "         inv_std {:?}, clip {}",
            m.norm_inv_std.as_slice(),
            m.norm_clip
        );
        println!(
            "actions  low {:?} high {:?}",
            m.action_low.as_slice(),
            m.action_high.as_slice()
        );
        println!("start    {:?}", m.initial_state.as_slice());
        println!("skills   {}:", m.skills.len());
        for (i, s) in m.skills.iter().enumerate() {
            println!(
                "  {i:>2}  goal {:?}  eps {}  budget {}",
                s.goal.as_slice(),
                s.eps,
                s.budget
            );
        }
        println!(
            "origin   seed {}, config {:#018x}, code {}",
            m.provenance.seed, m.provenance.config_hash, m.provenance.code_rev
        );
        match &golden {
            Ok(()) => println!(
                "golden   {:?} -> {:?}: reproduced bit for bit",
                m.golden_input.as_slice(),
                m.golden_output.as_slice()
            ),
            Err(e) => println!("golden   {e}"),
        }
    }
    golden.map_err(|e| format!("{}: {e}", path.display()))
}

/// Loads a blob of the shapes this tool is built for (the maze: 3 + 2 inputs, 1 action,
/// hidden 64 × 64) and runs `f` on it.
fn with_maze_policy<T>(
    bytes: &[u8],
    f: impl FnOnce(&LoadedPolicy<'_, 3, 2, 5, 64, 64, 1, 32>) -> T,
) -> Result<T, String> {
    let mut p = MlpParams::<5, 64, 64, 1>::ZERO;
    let l =
        format::load_into::<3, 2, 5, 64, 64, 1, 32>(bytes, &mut p).map_err(|e| e.to_string())?;
    Ok(f(&l))
}

fn golden_check(bytes: &[u8], arch: format::Arch) -> Result<(), String> {
    if (arch.state, arch.goal, arch.hidden, arch.action) != (3, 2, [64, 64], 1) {
        return Err(format!(
            "not re-computed: this tool runs maze policies (3 + 2 inputs, hidden [64, 64], 1 action), the blob is {} + {} -> {:?} -> {}",
            arch.state, arch.goal, arch.hidden, arch.action
        ));
    }
    with_maze_policy(bytes, |_| ())
}

/// Skill goals with their success radii.
pub type Goals = Vec<([f32; 2], f32)>;

/// The blob's chained run in the maze and its skill goals with their success radii.
pub fn maze_chain(bytes: &[u8]) -> Result<(dcil::ChainRun<3>, Goals), String> {
    with_maze_policy(bytes, |l| {
        let goals = l.skills.skills().iter().map(|s| (s.goal, s.eps)).collect();
        (dcil::run_loaded(&mut DubinsMaze::new(), l), goals)
    })
}

/// Chains the blob's skills in the maze simulator from its initial state.
pub fn eval(path: &Path, json: bool) -> Result<(), String> {
    let bytes = read(path)?;
    let (run, _) = maze_chain(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let total = run
        .events
        .iter()
        .filter(|e| !matches!(e, dcil_core::ChainEvent::Started { .. }))
        .count();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "chain_success": run.chain_success, "skills_reached": run.skills_reached, "skills_total": total,
                "max_zone": run.max_zone, "ticks": run.states.len(),
            })
        );
    } else {
        println!(
            "{}: {} ({} of {} skills reached, zone {} of 23, {} ticks)",
            path.display(),
            if run.chain_success {
                "chained to the end"
            } else {
                "chain not completed"
            },
            run.skills_reached,
            total,
            run.max_zone,
            run.states.len()
        );
        for e in &run.events {
            println!("  {e:?}");
        }
    }
    Ok(())
}
