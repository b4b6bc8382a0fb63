//! How much of a score is noise luck: the spread of a figure over noise seeds, and whether two
//! entries judged on the same seeds are tied.
//!
//! The intervals are for one more seed (prediction intervals, `mean ± t s sqrt(1 + 1/n)` with
//! Student's t at 95 %), because the question is "what would another realisation of the noise
//! have given", not "how well do we know the mean".

use crate::evaluation::{Costs, Entry, Judge, JudgeOptions};
use crate::schedule::Schedule;
use crate::secret::{Scenario, ScenarioKey, ScenarioKind};

/// The two-sided 95 % quantile of Student's t with `df` degrees of freedom.
pub fn t_quantile_95(df: usize) -> f64 {
    // Exact to the digits shown (standard tables) up to 30; beyond, the Cornish–Fisher
    // expansion about the normal quantile, within 1e-4 of the exact value.
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042,
    ];
    assert!(df >= 1, "a spread needs at least two values");
    if df <= TABLE.len() {
        return TABLE[df - 1];
    }
    let z = 1.959_963_984_540_054_f64;
    let n = df as f64;
    z + (z.powi(3) + z) / (4.0 * n) + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * n * n)
}

/// A figure over `n` seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator).
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Where the figure of one more seed falls with 95 % probability.
    pub interval: (f64, f64),
}

impl Spread {
    /// The spread of `values`; `None` for fewer than two.
    pub fn of(values: &[f64]) -> Option<Spread> {
        let n = values.len();
        if n < 2 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let std = var.sqrt();
        let half = t_quantile_95(n - 1) * std * (1.0 + 1.0 / n as f64).sqrt();
        Some(Spread {
            n,
            mean,
            std,
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            interval: (mean - half, mean + half),
        })
    }
}

/// Two entries' figures on the same seeds, seed by seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedDifference {
    /// The spread of `a − b` over the seeds.
    pub difference: Spread,
    /// Another seed could reverse their order: the interval of the difference holds 0.
    pub tied: bool,
}

impl PairedDifference {
    /// `a[i] − b[i]`; `None` unless both have the same number (≥ 2) of values.
    pub fn of(a: &[f64], b: &[f64]) -> Option<PairedDifference> {
        if a.len() != b.len() {
            return None;
        }
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        let difference = Spread::of(&d)?;
        let (lo, hi) = difference.interval;
        Some(PairedDifference { difference, tied: lo <= 0.0 && 0.0 <= hi })
    }
}

/// The label under which noise-spread seeds are drawn from a [`ScenarioKey`].
pub const SPREAD_PURPOSE: &str = "noise spread";

/// An entry's costs over `n` noise seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSpread {
    /// The seeds, in order; every entry of a batch gets the same ones.
    pub seeds: Vec<u64>,
    /// The costs on each seed, in the seeds' order.
    pub costs: Vec<Costs>,
    /// `None` when some seed did not give the figure (a run failed) or for fewer than two.
    pub k_total: Option<Spread>,
    pub k_nom: Option<Spread>,
    pub k1: Option<Spread>,
    pub k2: Option<Spread>,
}

impl NoiseSpread {
    /// Judges `entry`'s costs on `schedule` with the first `n` seeds of `key`.
    pub fn judge(options: JudgeOptions, schedule: &Schedule, key: &ScenarioKey, n: usize, entry: Entry<'_>) -> NoiseSpread {
        let seeds: Vec<u64> = (0..n as u64).map(|i| key.seed(SPREAD_PURPOSE, i)).collect();
        let costs: Vec<Costs> = match seeds.first() {
            Some(&noise_seed) => {
                let scenario = Scenario { kind: ScenarioKind::Standard, schedule: schedule.clone(), noise_seed, key: *key };
                let options = JudgeOptions { noise: true, keep_traces: false, ..options };
                Judge::on(options, scenario).costs_over_seeds(entry, &seeds)
            }
            None => Vec::new(),
        };
        let spread = |figure: fn(&Costs) -> Option<f64>| {
            costs.iter().map(figure).collect::<Option<Vec<f64>>>().and_then(|v| Spread::of(&v))
        };
        NoiseSpread {
            k_total: spread(|c| c.k_total),
            k_nom: spread(|c| c.k_nom),
            k1: spread(|c| c.k1),
            k2: spread(|c| c.k2),
            seeds,
            costs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables_and_tend_to_the_normal() {
        assert_eq!(t_quantile_95(1), 12.706);
        assert_eq!(t_quantile_95(19), 2.093);
        // Tables: t(40) = 2.021, t(60) = 2.000, t(120) = 1.980.
        for (df, t) in [(40, 2.021), (60, 2.000), (120, 1.980)] {
            assert!((t_quantile_95(df) - t).abs() < 1e-3, "df {df}: {}", t_quantile_95(df));
        }
        assert!((t_quantile_95(31) - 2.040).abs() < 1e-3);
    }

    #[test]
    fn the_spread_of_known_values() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!((s.n, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let half = 3.182 * s.std * 1.25f64.sqrt();
        assert!((s.interval.0 - (2.5 - half)).abs() < 1e-12 && (s.interval.1 - (2.5 + half)).abs() < 1e-12);
        assert_eq!(Spread::of(&[1.0]), None);
    }

    #[test]
    fn a_steady_gap_is_no_tie_and_a_gap_inside_the_noise_is() {
        let a: [f64; 4] = [100.0, 101.0, 99.5, 100.5];
        let steady: Vec<f64> = a.iter().map(|x| x + 2.0 + 0.01 * x.sin()).collect();
        assert!(!PairedDifference::of(&a, &steady).unwrap().tied);
        let noisy = [100.3, 100.6, 99.9, 100.2];
        assert!(PairedDifference::of(&a, &noisy).unwrap().tied);
        assert!(PairedDifference::of(&a, &a[..3]).is_none());
        // The same controller twice: every difference 0, a tie.
        assert!(PairedDifference::of(&a, &a).unwrap().tied);
    }
}
