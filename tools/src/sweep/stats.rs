//! The statistics of the tables: medians, means, Welch's unequal-variance t-test.

use dcil_train::baselines::Method;
use dcil_train::config::Variant;
use statrs::distribution::{ContinuousCDF, StudentsT};
use statrs::statistics::{Data, Median, Statistics};

use super::*;

/// The median (statrs); +inf counts as a value, so runs "beyond the cap" still count.
pub(super) fn median(v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    Data::new(v).median()
}

/// Mean and sample standard deviation (statrs; 0 for one value).
pub(super) fn mean_std(v: &[f64]) -> (f64, f64) {
    let std = if v.len() > 1 { v.std_dev() } else { 0.0 };
    (v.mean(), std)
}

/// Welch's unequal-variance t-test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// t statistic (a − b).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub dof: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's t-test of `a` against `b`; `None` with fewer than two samples on a side. Two
/// constant samples give p = 1 when they are equal and p = 0 when they differ.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, sa) = mean_std(a);
    let (mb, sb) = mean_std(b);
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let se2 = va + vb;
    if se2 == 0.0 {
        let dof = (a.len() + b.len() - 2) as f64;
        return Some(if ma == mb {
            Welch {
                t: 0.0,
                dof,
                p: 1.0,
            }
        } else {
            Welch {
                t: (ma - mb).signum() * f64::INFINITY,
                dof,
                p: 0.0,
            }
        });
    }
    let t = (ma - mb) / se2.sqrt();
    let dof = se2 * se2 / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    let p = StudentsT::new(0.0, 1.0, dof)
        .map(|d| 2.0 * (1.0 - d.cdf(t.abs())))
        .unwrap_or(f64::NAN);
    Some(Welch { t, dof, p })
}

pub(super) fn of(runs: &[Run], v: Variant) -> Vec<&Run> {
    runs.iter().filter(|r| r.summary.variant == v).collect()
}

/// Full DCIL's runs (as "dcil" in Figure 6), or a baseline's.
pub(super) fn of_method(runs: &[Run], m: Method) -> Vec<&Run> {
    runs.iter()
        .filter(|r| {
            r.summary.method == m && (m != Method::Dcil || r.summary.variant == Variant::Full)
        })
        .collect()
}

pub(super) fn skills_pct(r: &Run) -> f64 {
    r.summary.skills_reached as f64 / r.summary.skills_total.max(1) as f64 * 100.0
}
