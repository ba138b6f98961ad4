//! The grid of a sweep: the sets `--demos` and `--seeds` name, and one task per run.

use dcil_train::baselines::Method;
use dcil_train::config::Variant;

use super::*;

/// Most demonstrations or seeds one sweep names (a grid of 10,000 × 10,000 is already far
/// beyond any cluster's budget).
pub(super) const MAX_SET: u64 = 10_000;

pub(super) fn parse_set(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("'{s}' is not a range A..B or a list like 1,2,3");
    if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b {
            return Err(bad());
        }
        if b - a >= MAX_SET {
            return Err(format!(
                "'{s}': {} values, at most {MAX_SET}",
                (b - a).saturating_add(1)
            ));
        }
        return Ok((a..=b).collect());
    }
    let values: Vec<u64> = s
        .split(',')
        .map(|v| v.trim().parse().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    if values.len() as u64 > MAX_SET {
        return Err(format!("'{s}': {} values, at most {MAX_SET}", values.len()));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(v) = values.iter().find(|v| !seen.insert(**v)) {
        return Err(format!(
            "'{s}': {v} is given twice (each run is one record)"
        ));
    }
    Ok(values)
}

/// At most this many runs in one sweep: each planned run holds its settings (about 2 KB),
/// and a grid beyond this is many machines' work (split it with --demos and --seeds).
pub(super) const MAX_TASKS: u64 = 100_000;

/// Checks the flags and lists the tasks.
pub(super) fn plan(args: &SweepArgs) -> Result<Plan, String> {
    let demos = parse_set(&args.demos)?;
    let seeds = parse_set(&args.seeds)?;
    let t = &args.train;
    for (set, flag, instead) in [
        (t.seed.is_some(), "--seed", "--seeds"),
        (t.demo_seed.is_some(), "--demo-seed", "--demos"),
        (t.demo.is_some(), "--demo", "--demos"),
        (t.variant.is_some(), "--variant", "--variants"),
    ] {
        if set {
            return Err(format!(
                "{flag} is not a sweep flag (a sweep sets it per run: use {instead})"
            ));
        }
    }
    if t.method.is_some() {
        return Err("--method is not a sweep flag (a sweep sets it per run: use --methods)".into());
    }
    let base = args.train.resolve()?;
    if args.variants.is_empty() {
        return Err("no variants".into());
    }
    if args.methods.is_empty() {
        return Err("no methods".into());
    }
    let baselines = args.methods.iter().any(|m| *m != Method::Dcil);
    if baselines && !crate::envs::of(&base.env.name)?.runs_baselines() {
        return Err("--methods: the baselines run on the maze (the paper's Figure 6)".into());
    }
    // DCIL runs each variant; a baseline is one run per demonstration and seed.
    let mut kinds: Vec<(Method, Variant)> = Vec::new();
    for &m in &args.methods {
        if m == Method::Dcil {
            kinds.extend(args.variants.iter().map(|&v| (m, v)));
        } else if !kinds.contains(&(m, Variant::Full)) {
            kinds.push((m, Variant::Full));
        }
    }
    let n = (kinds.len() as u64)
        .saturating_mul(demos.len() as u64)
        .saturating_mul(seeds.len() as u64);
    if n > MAX_TASKS {
        return Err(format!(
            "{n} runs ({} demonstrations × {} seeds × {} variants and methods), at most {MAX_TASKS} in one sweep (about {:.1} GB just to plan them): split the grid with --demos and --seeds",
            demos.len(),
            seeds.len(),
            kinds.len(),
            n as f64 * 2048.0 / 1e9
        ));
    }
    // One job's memory, times the jobs that run at once, must fit.
    crate::job::check_memory(
        &base,
        crate::job::memory_available().map(|m| m / args.jobs.max(1)),
    )
    .map_err(|e| {
        if args.jobs > 1 {
            format!("{e} for each of the --jobs {} runs at once", args.jobs)
        } else {
            e
        }
    })?;
    let mut tasks = Vec::with_capacity(n as usize);
    for &(method, variant) in &kinds {
        for &demo in &demos {
            for &seed in &seeds {
                let mut st = base.clone();
                (st.ablation, st.env.demo_seed, st.seed, st.env.demo) =
                    (variant.ablation(), demo, seed, None);
                st.method = method;
                tasks.push(Task {
                    method,
                    variant,
                    demo,
                    seed,
                    settings: st.to_toml(),
                    config: st,
                });
            }
        }
    }
    Ok(Plan {
        base,
        baselines,
        tasks,
    })
}
