//! The measurement noise (SPEC §3): a Gaussian sequence held over each sample, from one fixed
//! seed, so every run of every entry sees exactly the same noise.
//!
//! The generator is written out here rather than taken from a crate on purpose: the sequence is
//! part of the benchmark's definition and must never change because a dependency changed its
//! algorithm.

/// Standard deviation of the held noise: `sqrt(0.5e-10 / 0.5e-3)` rad.
pub const NOISE_STD_RAD: f64 = 3.162_277_660_168_379_5e-4;

/// The benchmark's seed. Changing it changes every published figure that depends on noise.
pub const BENCHMARK_SEED: u64 = 2004;

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, full-period and statistically sound for this use.
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1]: never 0, so the logarithm below is finite.
    fn next_open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// `n` independent standard-normal samples times `std`, by the Box–Muller transform.
pub fn gaussian_sequence(seed: u64, n: usize, std: f64) -> Vec<f64> {
    let mut rng = SplitMix64(seed);
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        // libm's log, cos and sin, not the platform's: the same bits on every processor.
        let r = (-2.0 * libm::log(rng.next_open_unit())).sqrt();
        let theta = 2.0 * std::f64::consts::PI * rng.next_open_unit();
        out.push(std * r * libm::cos(theta));
        out.push(std * r * libm::sin(theta));
    }
    out.truncate(n);
    out
}

/// [`gaussian_sequence`]`(seed, SAMPLES, NOISE_STD_RAD)`, the noise of a run on the standard
/// schedule, shared: the last few seeds asked for are kept, so that the judges of one process
/// that use the same seed (an entry's and the example PID's) draw it once.
pub fn shared_sequence(seed: u64) -> std::sync::Arc<[f64]> {
    use std::sync::{Arc, Mutex};
    const KEPT: usize = 4;
    static RECENT: Mutex<Vec<(u64, Arc<[f64]>)>> = Mutex::new(Vec::new());
    let find = |recent: &Vec<(u64, Arc<[f64]>)>| recent.iter().find(|(s, _)| *s == seed).map(|(_, n)| Arc::clone(n));
    if let Some(noise) = find(&RECENT.lock().unwrap_or_else(|e| e.into_inner())) {
        return noise;
    }
    let noise: Arc<[f64]> = gaussian_sequence(seed, crate::scenario::SAMPLES, NOISE_STD_RAD).into();
    let mut recent = RECENT.lock().unwrap_or_else(|e| e.into_inner());
    if find(&recent).is_none() {
        if recent.len() == KEPT {
            recent.remove(0);
        }
        recent.push((seed, Arc::clone(&noise)));
    }
    noise
}

/// The benchmark's noise: one value per sample instant.
pub fn benchmark_noise() -> Vec<f64> {
    gaussian_sequence(BENCHMARK_SEED, crate::scenario::SAMPLES, NOISE_STD_RAD)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_specified_standard_deviation_and_zero_mean() {
        let n = benchmark_noise();
        assert_eq!(n.len(), crate::scenario::SAMPLES);
        let mean = n.iter().sum::<f64>() / n.len() as f64;
        let var = n.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n.len() as f64;
        assert!(mean.abs() < 3.0 * NOISE_STD_RAD / (n.len() as f64).sqrt());
        assert!((var.sqrt() / NOISE_STD_RAD - 1.0).abs() < 0.01, "std {}", var.sqrt());
        assert!((NOISE_STD_RAD - (0.5e-10f64 / 0.5e-3).sqrt()).abs() < 1e-18);
    }

    #[test]
    fn noise_is_white() {
        let n = benchmark_noise();
        let var: f64 = n.iter().map(|x| x * x).sum();
        for lag in 1..5 {
            let c: f64 = n.iter().zip(&n[lag..]).map(|(a, b)| a * b).sum();
            assert!((c / var).abs() < 0.01, "lag {lag}: {}", c / var);
        }
    }

    #[test]
    fn the_shared_sequence_is_the_sequence() {
        for seed in [BENCHMARK_SEED, 7, BENCHMARK_SEED] {
            let shared = shared_sequence(seed);
            assert_eq!(&shared[..], &gaussian_sequence(seed, crate::scenario::SAMPLES, NOISE_STD_RAD)[..]);
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_bits() {
        assert_eq!(benchmark_noise(), benchmark_noise());
        assert_ne!(gaussian_sequence(1, 10, 1.0), gaussian_sequence(2, 10, 1.0));
    }
}
