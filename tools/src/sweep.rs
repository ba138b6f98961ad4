//! `dcil sweep`: demonstrations × seeds × variants, run one after the other (each run uses
//! both cores), with a summary table of chain success and time to the first full chain.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::job::{self, DemoSource, Job, Variant};

/// Arguments of `dcil sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// RRT demonstration seeds: a range `A..B` (inclusive) or a list `1,4,7`.
    #[arg(long, default_value = "1..10")]
    demos: String,
    /// Training seeds, same syntax.
    #[arg(long, default_value = "1..3")]
    seeds: String,
    /// Variants, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "full,no-overshoot,no-bonus,neither"
    )]
    variants: Vec<Variant>,
    /// Write one CSV row per run here.
    #[arg(long, default_value = "runs/sweep.csv")]
    csv: PathBuf,
    #[command(flatten)]
    train: crate::TrainArgs,
}

fn parse_set(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("'{s}' is not a range A..B or a list like 1,2,3");
    if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b {
            return Err(bad());
        }
        return Ok((a..=b).collect());
    }
    s.split(',')
        .map(|v| v.trim().parse().map_err(|_| bad()))
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Runs the sweep and prints the table.
pub fn run(args: &SweepArgs) -> Result<(), String> {
    let demos = parse_set(&args.demos)?;
    let seeds = parse_set(&args.seeds)?;
    let mut csv = String::from(
        "variant,demo,seed,chain_success,env_steps_to_first_chain,wall_seconds_to_first_chain,env_steps,wall_seconds,env_steps_per_second,skills_reached,skills_total,max_zone\n",
    );
    let mut rows: Vec<(Variant, job::Summary)> = Vec::new();
    let total = args.variants.len() * demos.len() * seeds.len();
    for &v in &args.variants {
        for &d in &demos {
            for &s in &seeds {
                let (dcil, cut) = crate::config(&args.train, s, v);
                let j = Job {
                    demo: DemoSource::Rrt(d),
                    cut,
                    dcil,
                };
                let o = job::run(&j, v, |_, _| {})?;
                let m = &o.summary;
                eprintln!(
                    "[{}/{total}] {} demo {d} seed {s}: {} ({}/{} skills, zone {}), first chain {} in {:.1} s",
                    rows.len() + 1,
                    v.name(),
                    if m.chain_success {
                        "chained"
                    } else {
                        "not chained"
                    },
                    m.skills_reached,
                    m.skills_total,
                    m.max_zone,
                    m.env_steps_to_first_chain
                        .map_or("none".into(), |x| format!("at {x} steps")),
                    m.wall_seconds_to_first_chain.unwrap_or(m.wall_seconds)
                );
                let opt = |x: Option<String>| x.unwrap_or_default();
                let _ = writeln!(
                    csv,
                    "{},{d},{s},{},{},{},{},{:.3},{:.1},{},{},{}",
                    v.name(),
                    m.chain_success as u8,
                    opt(m.env_steps_to_first_chain.map(|x| x.to_string())),
                    opt(m.wall_seconds_to_first_chain.map(|x| format!("{x:.3}"))),
                    m.env_steps,
                    m.wall_seconds,
                    m.env_steps_per_second,
                    m.skills_reached,
                    m.skills_total,
                    m.max_zone
                );
                rows.push((v, o.summary));
            }
        }
    }
    if let Some(p) = args.csv.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    std::fs::write(&args.csv, csv).map_err(|e| format!("{}: {e}", args.csv.display()))?;
    println!(
        "| variant | runs | full chains | median env steps to first chain | median s to first chain | max zone (mean ± std) | skills chained (mean ± std) | env steps/s (median) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &v in &args.variants {
        let r: Vec<&job::Summary> = rows
            .iter()
            .filter(|(x, _)| *x == v)
            .map(|(_, s)| s)
            .collect();
        let chains = r
            .iter()
            .filter(|s| s.env_steps_to_first_chain.is_some())
            .count();
        // Runs without a chain count as "more than the cap", so the median is over all runs.
        let steps = median(
            r.iter()
                .map(|s| {
                    s.env_steps_to_first_chain
                        .map_or(f64::INFINITY, |x| x as f64)
                })
                .collect(),
        );
        let secs = median(
            r.iter()
                .map(|s| s.wall_seconds_to_first_chain.unwrap_or(f64::INFINITY))
                .collect(),
        );
        let (zm, zs) = mean_std(&r.iter().map(|s| f64::from(s.max_zone)).collect::<Vec<_>>());
        let (km, ks) = mean_std(
            &r.iter()
                .map(|s| s.skills_reached as f64 / s.skills_total as f64 * 100.0)
                .collect::<Vec<_>>(),
        );
        let rate = median(r.iter().map(|s| s.env_steps_per_second).collect());
        let fmt = |x: f64, p: usize| {
            if x.is_finite() {
                format!("{x:.p$}")
            } else {
                format!("> {}", args.train.max_steps)
            }
        };
        println!(
            "| {} | {} | {} | {} | {} | {zm:.1} ± {zs:.1} | {km:.0}% ± {ks:.0}% | {rate:.0} |",
            v.name(),
            r.len(),
            chains,
            fmt(steps, 0),
            if secs.is_finite() {
                format!("{secs:.1}")
            } else {
                "—".into()
            },
        );
    }
    println!("(per-run rows: {})", args.csv.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_parse() {
        assert_eq!(parse_set("1..3").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_set("4, 7").unwrap(), vec![4, 7]);
        assert!(parse_set("3..1").is_err());
        assert!(parse_set("x").is_err());
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![1.0, f64::INFINITY]), f64::INFINITY);
    }
}
