//! What a sweep writes at its end: `runs.csv`, `summary.md`, `curves.csv`, the tables and the
//! paper's figures (3, 6 and 7, and the zones).

use std::fmt::Write as _;

use dcil_train::baselines::Method;
use dcil_train::config::Variant;

use crate::plot::{self, Curves, Series};

use super::*;

/// The tables a sweep writes into its folder (by these names, below).
pub(super) const TABLES: [&str; 3] = ["runs.csv", "summary.md", "curves.csv"];
/// The figures a sweep may draw (each as `.png` and `.svg`; by these names, below).
pub(super) const FIGURES: [&str; 4] = ["fig_ablation", "fig_zones", "fig6_baselines", "fig7_fetch"];

/// runs.csv, summary.md, curves.csv and the figures of `runs` (in task order).
pub(super) fn finish(args: &SweepArgs, plan: &Plan, runs: Vec<Run>) -> Result<(), String> {
    let base = &plan.base;
    let baselines = plan.baselines;
    let mut csv = String::from(
        "variant,demo,seed,chain_success,env_steps_to_first_chain,wall_seconds_to_first_chain,env_steps,wall_seconds,env_steps_per_second,skills_reached,skills_total,max_zone,env_steps_to_first_strict_chain,int8_chain_success,int8_chain_strict,int8_skills_reached,int8_bytes,box_placed,divergences,diverged,noisy_runs,noisy_f32_strict,noisy_int8_strict,noisy_f32_task,noisy_int8_task\n",
    );
    for r in &runs {
        csv.push_str(&r.row());
    }
    // Never through a link: a link under one of these names is refused, not followed.
    let write =
        |name: &str, text: &str| crate::files::replace(&args.out.join(name), text.as_bytes());
    write("runs.csv", &csv)?;
    let dcil_runs: Vec<Run> = runs
        .iter()
        .filter(|r| r.summary.method == Method::Dcil)
        .cloned()
        .collect();
    let with_dcil = args.methods.contains(&Method::Dcil);
    let (mut table, mut json) = if with_dcil {
        summary_table(&args.variants, &dcil_runs, base.dcil.max_steps)
    } else {
        (String::new(), Vec::new())
    };
    if with_dcil {
        table.push_str(&int8_table(&args.variants, &dcil_runs));
        table.push_str(&robustness_table(&args.variants, &dcil_runs));
    }
    let zones = crate::envs::of(&base.env.name)?.zones();
    // Runs that place an object (Fetch's box) get the paper's Figure 7.
    let placing = dcil_runs.iter().any(|r| r.summary.box_placed.is_some());
    let mut curves = String::new();
    // Drawn in a private folder, then moved in: never through a link under a figure's name.
    let scratch = crate::files::Scratch::new(&args.out)?;
    let at = scratch.path();
    if with_dcil {
        // Fetch has no zones: its figures are the ablation's share and Figure 7.
        curves = figures(args, at, &dcil_runs, base.dcil.max_steps, zones)?;
        if placing {
            figure_7(at, &dcil_runs, base.dcil.max_steps)?;
        }
    }
    if baselines {
        let (t6, j6, c6) = figure_6(args, at, &runs, base.dcil.max_steps)?;
        if !table.is_empty() {
            table.push('\n');
        }
        table.push_str(&t6);
        json.extend(j6);
        curves.push_str(&c6);
    }
    write("summary.md", &table)?;
    write("curves.csv", &curves)?;
    // The sweep's folder is its own: its figures are replaced, a link under their names is not.
    scratch.publish(&args.out, &|_| true)?;
    if args.json {
        println!("{}", serde_json::Value::Array(json));
    } else {
        print!("{table}");
        println!(
            "(per-run rows: {}; figures: {})",
            args.out.join("runs.csv").display(),
            args.out
                .join(if baselines {
                    "fig6_baselines.png"
                } else if placing {
                    "fig7_fetch.png"
                } else {
                    "fig_ablation.png"
                })
                .display()
        );
    }
    Ok(())
}

/// The env steps of Figure 6's table.
pub(super) const FIG6_AT: [u64; 3] = [100_000, 500_000, 1_000_000];

/// The paper's Figure 6: every method's progress through the maze against env steps (mean ±
/// std over runs; DCIL, BC and PWIL: the highest zone from the start; Backplay: the zones
/// gained from the start it trains from), its table (progress at 1e5, 5e5, 1e6 env steps and
/// the runs that went from the demonstration's start to its end) and the curves as CSV.
pub(super) fn figure_6(
    args: &SweepArgs,
    dir: &std::path::Path,
    runs: &[Run],
    max_steps: u64,
) -> Result<(String, Vec<serde_json::Value>, String), String> {
    const POINTS: u32 = 120;
    let (lo, hi) = (1e3f64, (max_steps as f64).max(1e4));
    let grid: Vec<u64> = (0..=POINTS)
        .map(|k| (lo * (hi / lo).powf(f64::from(k) / f64::from(POINTS))) as u64)
        .collect();
    let mut csv = String::from("method,env_steps,progress_mean,progress_std\n");
    let mut t = String::from(
        "| method | runs | progress at 1e5 | at 5e5 | at 1e6 (mean ± std) | runs from the start to the end (zone 23) | median env steps to it |\n|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    let mut series = Vec::new();
    for (k, &m) in args.methods.iter().enumerate() {
        let r = of_method(runs, m);
        let at = |x: u64| mean_std(&r.iter().map(|run| run.at(x).1).collect::<Vec<_>>());
        let cells: Vec<String> = FIG6_AT
            .iter()
            .map(|&x| {
                if x > max_steps {
                    "—".to_string()
                } else {
                    let (zm, zs) = at(x);
                    format!("{zm:.1} ± {zs:.1}")
                }
            })
            .collect();
        let ends: Vec<String> = r
            .iter()
            .filter(|x| x.summary.env_steps_to_first_chain.is_some())
            .map(|x| format!("demo {} seed {}", x.demo, x.summary.seed))
            .collect();
        let steps = median(
            r.iter()
                .map(|x| {
                    x.summary
                        .env_steps_to_first_chain
                        .map_or(f64::INFINITY, |v| v as f64)
                })
                .collect(),
        );
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} of {}{} | {} |",
            m.name(),
            r.len(),
            cells[0],
            cells[1],
            cells[2],
            ends.len(),
            r.len(),
            if ends.is_empty() || ends.len() == r.len() {
                String::new()
            } else {
                format!(" ({})", ends.join(", "))
            },
            if steps.is_finite() {
                format!("{steps:.0}")
            } else {
                format!("> {max_steps}")
            }
        );
        json.push(serde_json::json!({
            "method": m.name(),
            "runs": r.len(),
            "progress_at": FIG6_AT.iter().filter(|&&x| x <= max_steps).map(|&x| {
                let (zm, zs) = at(x);
                serde_json::json!({"env_steps": x, "mean": zm, "std": zs})
            }).collect::<Vec<_>>(),
            "reached_the_end": ends.len(),
        }));
        let (mut pts, mut band) = (Vec::new(), Vec::new());
        for &x in &grid {
            let (zm, zs) = at(x);
            let _ = writeln!(csv, "{},{x},{zm:.3},{zs:.3}", m.name());
            pts.push((x as f64, zm));
            band.push(zs);
        }
        series.push(Series {
            label: format!(
                "{} ({} runs){}",
                m.name(),
                r.len(),
                if m == Method::Backplay {
                    ": zones gained from its start"
                } else {
                    ""
                }
            ),
            points: pts,
            band: Some(band),
            color: k,
        });
    }
    plot::curve_figure(
        &dir.join("fig6_baselines"),
        &Curves {
            title: "Progress through the maze (mean ± std over runs)".into(),
            x_label: "env steps (log)".into(),
            y_label: "highest zone (of 23)".into(),
            y_max: 24.0,
            x_max: hi,
            log_x_from: Some(lo),
            series,
            stars: Vec::new(),
            smooth: 0,
        },
    )?;
    Ok((t, json, csv))
}

/// The summary as a Markdown table and as JSON (one object per variant).
pub(super) fn summary_table(
    variants: &[Variant],
    runs: &[Run],
    max_steps: u64,
) -> (String, Vec<serde_json::Value>) {
    let mut json = Vec::new();
    // Fetch has no zones: its column is the box in the target compartment at the end.
    let fetch = runs.iter().any(|r| r.summary.box_placed.is_some());
    let mut t = format!(
        "| variant | runs | full chains (strict: every goal, no timeout) | median env steps to first chain | median s to first chain | {} | skills chained (mean ± std) | env steps/s (median) | diverged runs (rolled back / stopped) | Welch vs full: skills chained (t, p) |\n|---|---|---|---|---|---|---|---|---|---|\n",
        if fetch {
            "box in the compartment at the end"
        } else {
            "max zone (mean ± std)"
        }
    );
    let full: Vec<f64> = of(runs, Variant::Full)
        .into_iter()
        .map(skills_pct)
        .collect();
    for &v in variants {
        let r = of(runs, v);
        let chains = r
            .iter()
            .filter(|s| s.summary.env_steps_to_first_chain.is_some())
            .count();
        let strict = r
            .iter()
            .filter(|s| s.summary.env_steps_to_first_strict_chain.is_some())
            .count();
        let unknown = r.iter().filter(|s| !s.summary.strict_known()).count();
        let chains_cell = if unknown == 0 {
            format!("{chains} ({strict})")
        } else {
            format!("{chains} ({strict}; {unknown} runs recorded before the strict count)")
        };
        // Runs without a chain count as "more than the cap", so the median is over all runs.
        let steps = median(
            r.iter()
                .map(|s| {
                    s.summary
                        .env_steps_to_first_chain
                        .map_or(f64::INFINITY, |x| x as f64)
                })
                .collect(),
        );
        let secs = median(
            r.iter()
                .map(|s| {
                    s.summary
                        .wall_seconds_to_first_chain
                        .unwrap_or(f64::INFINITY)
                })
                .collect(),
        );
        let (zm, zs) = mean_std(
            &r.iter()
                .map(|s| f64::from(s.summary.max_zone))
                .collect::<Vec<_>>(),
        );
        let placed = r
            .iter()
            .filter(|s| s.summary.box_placed == Some(true))
            .count();
        let progress = if fetch {
            format!("{placed} of {}", r.len())
        } else {
            format!("{zm:.1} ± {zs:.1}")
        };
        let pct: Vec<f64> = r.iter().map(|s| skills_pct(s)).collect();
        let (km, ks) = mean_std(&pct);
        let rate = median(r.iter().map(|s| s.summary.env_steps_per_second).collect());
        let rolled = r.iter().filter(|s| s.summary.divergences > 0).count();
        let stopped = r.iter().filter(|s| s.summary.diverged).count();
        let w = (v != Variant::Full).then(|| welch(&pct, &full)).flatten();
        let welch_cell = match (v, w) {
            (Variant::Full, _) => "—".to_string(),
            (_, Some(w)) => format!("{:.2}, {:.3}", w.t, w.p),
            (_, None) => "needs ≥ 2 runs of each".into(),
        };
        let finite = |x: f64| x.is_finite().then_some(x);
        json.push(serde_json::json!({
            "variant": v.name(),
            "runs": r.len(),
            "full_chains": chains,
            "strict_chains": strict,
            "strict_unknown": unknown,
            "median_env_steps_to_first_chain": finite(steps),
            "median_seconds_to_first_chain": finite(secs),
            "max_zone_mean": zm,
            "max_zone_std": zs,
            "box_placed": fetch.then_some(placed),
            "skills_chained_pct_mean": km,
            "skills_chained_pct_std": ks,
            "env_steps_per_second_median": finite(rate),
            "diverged_runs": rolled,
            "diverged_runs_stopped": stopped,
            "welch_vs_full": w.map(|w| serde_json::json!({"t": finite(w.t), "dof": w.dof, "p": w.p})),
        }));
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {progress} | {km:.0}% ± {ks:.0}% | {rate:.0} | {rolled} / {stopped} | {welch_cell} |",
            v.name(),
            r.len(),
            chains_cell,
            if steps.is_finite() {
                format!("{steps:.0}")
            } else {
                format!("> {max_steps}")
            },
            if secs.is_finite() {
                format!("{secs:.1}")
            } else {
                "—".into()
            },
        );
    }
    (t, json)
}

/// The exported policies under the train-end noise (`summary.robustness`), over the runs that
/// measured it (empty if none did, as in sweeps recorded before it).
pub(super) fn robustness_table(variants: &[Variant], runs: &[Run]) -> String {
    let mut t = String::new();
    for &v in variants {
        let r: Vec<&crate::record::Robustness> = of(runs, v)
            .into_iter()
            .filter_map(|s| s.summary.robustness.as_ref())
            .collect();
        let Some(first) = r.first() else { continue };
        if t.is_empty() {
            let _ = write!(
                t,
                "\nUnder noise ({}, {} runs per policy from noise seed {}):\n\n| variant | policies | f32: strict chains of the noisy runs (mean) | f32 policies at ≥ 95 % | int8: strict chains (mean) | int8 policies at ≥ 90 % | the task done, a timed-out skill handing over (mean): f32 / int8 |\n|---|---|---|---|---|---|---|\n",
                first.noise, first.runs, first.seed
            );
        }
        let share = |x: u64, n: u64| 100.0 * x as f64 / n.max(1) as f64;
        let (f32_mean, _) = mean_std(
            &r.iter()
                .map(|x| share(x.f32_strict, x.runs))
                .collect::<Vec<_>>(),
        );
        let f32_ok = r
            .iter()
            .filter(|x| share(x.f32_strict, x.runs) >= 95.0)
            .count();
        let q: Vec<f64> = r
            .iter()
            .filter_map(|x| x.int8_strict.map(|k| share(k, x.runs)))
            .collect();
        let (int8_mean, _) = mean_std(&q);
        let int8_ok = q.iter().filter(|&&x| x >= 90.0).count();
        // Records before the task counts have none: their mean is not made of zeros.
        let task = |count: fn(&crate::record::Robustness) -> Option<u64>| {
            let t: Vec<f64> = r
                .iter()
                .filter_map(|x| count(x).map(|k| share(k, x.runs)))
                .collect();
            if t.is_empty() {
                "–".to_string()
            } else {
                format!("{:.1} %", mean_std(&t).0)
            }
        };
        let _ = writeln!(
            t,
            "| {} | {} | {f32_mean:.1} % | {f32_ok} | {int8_mean:.1} % | {int8_ok} of {} | {} / {} |",
            v.name(),
            r.len(),
            q.len(),
            task(|x| x.f32_task),
            task(|x| x.int8_task)
        );
    }
    t
}

/// The int8 policies beside the f32 ones, over the runs that have one (empty if none does).
pub(super) fn int8_table(variants: &[Variant], runs: &[Run]) -> String {
    let mut t = String::new();
    for &v in variants {
        let r: Vec<&Run> = of(runs, v)
            .into_iter()
            .filter(|s| s.summary.int8.is_some())
            .collect();
        let q: Vec<&crate::job::Int8Summary> =
            r.iter().filter_map(|s| s.summary.int8.as_ref()).collect();
        if q.is_empty() {
            continue;
        }
        if t.is_empty() {
            t.push_str("\n| variant | runs with an int8 policy | f32 policy: final chain (strict) | int8 policy: final chain (strict) | int8 skills chained (mean) | blob bytes f32 → int8 (median) |\n|---|---|---|---|---|---|\n");
        }
        let f32_chains = r.iter().filter(|s| s.summary.chain_success).count();
        let f32_strict = r.iter().filter(|s| s.summary.chain_strict).count();
        let chains = q.iter().filter(|x| x.chain_success).count();
        let strict = q.iter().filter(|x| x.chain_strict).count();
        let (km, _) = mean_std(
            &r.iter()
                .zip(&q)
                .map(|(s, x)| {
                    100.0 * x.skills_reached as f64 / s.summary.skills_total.max(1) as f64
                })
                .collect::<Vec<_>>(),
        );
        let f32_bytes = median(q.iter().map(|x| x.f32_bytes as f64).collect());
        let bytes = median(q.iter().map(|x| x.bytes as f64).collect());
        let _ = writeln!(
            t,
            "| {} | {} | {f32_chains} ({f32_strict}) | {chains} ({strict}) | {km:.0}% | {f32_bytes:.0} → {bytes:.0} |",
            v.name(),
            q.len(),
        );
    }
    t
}

/// The sweep figures (the zone figure with `zones`) and their data as CSV.
pub(super) fn figures(
    args: &SweepArgs,
    dir: &std::path::Path,
    runs: &[Run],
    max_steps: u64,
    zones_figure: bool,
) -> Result<String, String> {
    const POINTS: u64 = 100;
    const CHECKS: u64 = 10;
    let grid: Vec<u64> = (0..=POINTS).map(|k| k * max_steps / POINTS).collect();
    let mut csv = String::from("variant,env_steps,share_chained,zone_mean,zone_std\n");
    let (mut share, mut zones) = (Vec::new(), Vec::new());
    let mut stars = Vec::new();
    let full = of(runs, Variant::Full);
    for (k, &v) in args.variants.iter().enumerate() {
        let r = of(runs, v);
        let (mut sp, mut zp, mut zb) = (Vec::new(), Vec::new(), Vec::new());
        for &x in &grid {
            let at: Vec<(f64, f64)> = r.iter().map(|run| run.at(x)).collect();
            let (c, _) = mean_std(&at.iter().map(|a| a.0).collect::<Vec<_>>());
            let (zm, zs) = mean_std(&at.iter().map(|a| a.1).collect::<Vec<_>>());
            let _ = writeln!(csv, "{},{x},{c:.4},{zm:.3},{zs:.3}", v.name());
            sp.push((x as f64, c));
            zp.push((x as f64, zm));
            // The band is the standard error of the mean: four std bands overlap into one.
            zb.push(zs / (at.len().max(1) as f64).sqrt());
        }
        if v != Variant::Full && !full.is_empty() {
            for j in 1..=CHECKS {
                let x = j * max_steps / CHECKS;
                let a: Vec<f64> = r.iter().map(|run| run.at(x).0).collect();
                let b: Vec<f64> = full.iter().map(|run| run.at(x).0).collect();
                if welch(&a, &b).is_some_and(|w| w.p < 0.05) {
                    stars.push((x as f64, 1.02 + 0.03 * k as f64, k));
                }
            }
        }
        let label = format!("{} ({} runs)", v.name(), r.len());
        share.push(Series {
            label: label.clone(),
            points: sp,
            band: None,
            color: k,
        });
        zones.push(Series {
            label,
            points: zp,
            band: Some(zb),
            color: k,
        });
    }
    let n = runs.len();
    plot::curve_figure(
        &dir.join("fig_ablation"),
        &Curves {
            title: format!(
                "Share of runs that chained the whole demonstration ({n} runs; * Welch p < 0.05 vs full)"
            ),
            x_label: "env steps".into(),
            y_label: "share of runs chained".into(),
            y_max: 1.15,
            x_max: max_steps as f64,
            log_x_from: None,
            series: share,
            stars,
            smooth: 0,
        },
    )?;
    if !zones_figure {
        return Ok(csv);
    }
    plot::curve_figure(
        &dir.join("fig_zones"),
        &Curves {
            title: "Max zone reached by the chained policy (mean ± standard error over runs)"
                .into(),
            x_label: "env steps".into(),
            y_label: "max zone (of 23)".into(),
            y_max: 24.0,
            x_max: max_steps as f64,
            log_x_from: None,
            series: zones,
            stars: Vec::new(),
            smooth: 0,
        },
    )?;
    Ok(csv)
}

/// The paper's Figure 7 from a sweep's full-DCIL runs ([`crate::plot::figure_7`]).
pub(super) fn figure_7(dir: &std::path::Path, runs: &[Run], max_steps: u64) -> Result<(), String> {
    let first: Vec<Option<u64>> = of(runs, Variant::Full)
        .iter()
        .map(|r| r.summary.env_steps_to_first_chain)
        .collect();
    plot::figure_7(&dir.join("fig7_fetch"), &first, max_steps, "DCIL (dcil)").map(drop)
}
