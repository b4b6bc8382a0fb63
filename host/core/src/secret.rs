//! The scenario a run is judged on, and the secret ones official judging uses.
//!
//! The rules forbid "knowledge of deterministic nature about the noise and disturbances"; a
//! black box cannot be read, so the judge makes such knowledge useless instead. A secret
//! scenario, derived from a secret only the organisers know, has its own noise seed and quiet
//! pauses of random length (whole samples, [`PAUSE_SAMPLES`]) before the phases of the
//! disturbance sequence ([`crate::schedule`]). A time-invariant controller meets the same
//! phases with the same noise statistics and scores as on the standard scenario, up to noise
//! luck; a controller keyed to the sample count or to the published noise sequence meets the
//! events at the wrong times.
//!
//! The organisers publish the secret's commitment, `SHA-256(secret)` in hex (what
//! `printf %s "$SECRET" | sha256sum` prints), before the deadline and the secret after it;
//! anyone can then check the commitment and re-judge. Results carry only the commitment: the
//! noise seed and the pauses are derived from the secret through SHA-256 under another label,
//! so no result tells them.

use sha2::{Digest, Sha256};

use crate::noise::BENCHMARK_SEED;
use crate::schedule::{PAUSE_POINTS_S, Pause, Schedule};
use crate::scenario::sample_index;

/// A secret shorter than this could be found from its published commitment by trying
/// candidates; 16 random bytes (`openssl rand -hex 16` gives 32 characters) cannot.
pub const MIN_SECRET_BYTES: usize = 16;

/// The least [`estimated_entropy_bits`] a secret must have: 16 bytes of one letter are 16
/// bytes, but a search that tries the few secrets people type finds them from the commitment.
/// `openssl rand -hex 16` estimates at about 100 bits or more.
pub const MIN_SECRET_BITS: u32 = 64;

/// The length of each pause of a secret or audit schedule is drawn uniformly from this range of
/// samples (0.1 s to 1 s): at least 0.1 s so that a feed-forward keyed to the sample count
/// misses every later event by more than a chirp period, at most 1 s so that a run stays
/// within 10 s of the benchmark's 55 s.
pub const PAUSE_SAMPLES: std::ops::RangeInclusive<usize> = 200..=2000;

/// Why a secret was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SecretError {
    #[error(
        "the secret has {0} bytes; use at least {MIN_SECRET_BYTES} random ones (e.g. `openssl rand -hex 16`), or its commitment gives it away"
    )]
    TooShort(usize),
    #[error(
        "the secret's entropy is estimated at {bits} bits, under {MIN_SECRET_BITS} (repeated or consecutive characters and a small alphabet count little); use random bytes (e.g. `openssl rand -hex 16`), or its commitment gives it away"
    )]
    Weak { bits: u32 },
}

/// Bytes of the same kind: digits, lower-case and upper-case ASCII letters, other printable
/// ASCII (space included), anything else. A secret's alphabet is the union of its kinds.
const CLASS_SIZES: [u32; 5] = [10, 26, 26, 33, 256];

fn class_of(b: u8) -> usize {
    match b {
        b'0'..=b'9' => 0,
        b'a'..=b'z' => 1,
        b'A'..=b'Z' => 2,
        0x20..=0x7e => 3,
        _ => 4,
    }
}

/// A conservative estimate of how many bits of a secret a search must guess: the smaller of
/// two counts. (1) Each byte is worth log2 of the secret's alphabet (the sizes of the kinds of
/// byte it uses: digits 10, lower-case 26, upper-case 26, other printable ASCII 33; any other
/// byte makes it 256), except a byte that repeats the byte before it or the step between the
/// two before it (`aaaa`, `abcd`, `2468`), which is worth nothing. (2) The length times the
/// Shannon entropy of the secret's byte frequencies, with the Miller–Madow correction for a
/// short sample (`abcabc…` uses three symbols: 1.6 bits a byte). It cannot see words or
/// dates; it refuses what is plainly not random.
pub fn estimated_entropy_bits(bytes: &[u8]) -> f64 {
    if bytes.is_empty() {
        return 0.0;
    }
    let mut used = [false; CLASS_SIZES.len()];
    let mut counts = [0u32; 256];
    for &b in bytes {
        used[class_of(b)] = true;
        counts[usize::from(b)] += 1;
    }
    let alphabet: u32 =
        if used[4] { 256 } else { used.iter().zip(CLASS_SIZES).filter(|(u, _)| **u).map(|(_, n)| n).sum() };
    let step = |i: usize| i32::from(bytes[i]) - i32::from(bytes[i - 1]);
    let fresh = (0..bytes.len()).filter(|&i| !(i >= 1 && (step(i) == 0 || (i >= 2 && step(i) == step(i - 1))))).count();
    let by_pattern = fresh as f64 * libm::log2(f64::from(alphabet));
    let n = bytes.len() as f64;
    let by_frequency = counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = f64::from(c) / n;
            -p * libm::log2(p)
        })
        .sum::<f64>();
    let distinct = counts.iter().filter(|&&c| c > 0).count() as f64;
    let by_frequency = (by_frequency + (distinct - 1.0) / (2.0 * n * core::f64::consts::LN_2)) * n;
    by_pattern.min(by_frequency)
}

/// The organisers' secret. Its bytes never leave this type except through SHA-256.
#[derive(Clone, PartialEq, Eq)]
pub struct Secret(Vec<u8>);

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Secret(commitment {})", self.commitment_sha256())
    }
}

impl Secret {
    pub fn new(bytes: impl Into<Vec<u8>>) -> Result<Secret, SecretError> {
        let bytes = bytes.into();
        if bytes.len() < MIN_SECRET_BYTES {
            return Err(SecretError::TooShort(bytes.len()));
        }
        let bits = estimated_entropy_bits(&bytes);
        if bits < f64::from(MIN_SECRET_BITS) {
            return Err(SecretError::Weak { bits: bits as u32 });
        }
        Ok(Secret(bytes))
    }

    /// `SHA-256(secret)`, lower-case hex: what the organisers publish before the deadline.
    pub fn commitment_sha256(&self) -> String {
        hex(&Sha256::digest(&self.0))
    }

    /// The key every scenario of this secret is drawn from.
    pub fn key(&self) -> ScenarioKey {
        let mut h = Sha256::new();
        h.update(b"armbench secret scenario key v1\0");
        h.update(&self.0);
        ScenarioKey(h.finalize().into())
    }
}

/// Where scenarios are drawn from: a secret's key, or the public key (for audits and noise
/// spreads without a secret; anyone can compute its schedules, so they only show what an
/// honest controller does).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ScenarioKey([u8; 32]);

impl std::fmt::Debug for ScenarioKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ScenarioKey(…)")
    }
}

impl ScenarioKey {
    /// The key of judging without a secret.
    pub fn public() -> ScenarioKey {
        ScenarioKey(Sha256::digest(b"armbench public scenario key v1").into())
    }

    fn draw(&self, purpose: &str, index: u64) -> [u8; 32] {
        let mut h = Sha256::new();
        h.update(self.0);
        h.update(purpose.as_bytes());
        h.update([0]);
        h.update(index.to_le_bytes());
        h.finalize().into()
    }

    /// A noise seed for `purpose` number `index` (never the benchmark's own seed).
    pub fn seed(&self, purpose: &str, index: u64) -> u64 {
        let bytes = self.draw(purpose, index);
        let seed = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
        if seed == BENCHMARK_SEED { seed ^ 1 } else { seed }
    }

    /// A schedule with a pause of [`PAUSE_SAMPLES`] before every pause point.
    pub fn schedule(&self, purpose: &str, index: u64) -> Schedule {
        let bytes = self.draw(purpose, index);
        let mut state = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
        let span = (PAUSE_SAMPLES.end() - PAUSE_SAMPLES.start() + 1) as u64;
        let pauses = PAUSE_POINTS_S.map(|t| {
            // Rejection-free to within 2^-53: the span is tiny against 2^64.
            let draw = splitmix64(&mut state) % span;
            Pause { before: sample_index(t), samples: PAUSE_SAMPLES.start() + draw as usize }
        });
        Schedule::with_pauses(pauses).expect("the pause points are valid")
    }

    /// The official scenario of this key: its own schedule and noise seed.
    pub fn scenario(&self) -> (Schedule, u64) {
        (self.schedule("official schedule", 0), self.seed("official noise", 0))
    }
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Which scenario an evaluation was judged on.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub enum ScenarioKind {
    /// The benchmark's published schedule and the noise of the judged seed.
    #[default]
    Standard,
    /// A secret's schedule and noise; only the commitment is known.
    Secret { commitment_sha256: String },
}

impl ScenarioKind {
    /// `standard` or `secret`.
    pub fn key(&self) -> &'static str {
        match self {
            ScenarioKind::Standard => "standard",
            ScenarioKind::Secret { .. } => "secret",
        }
    }
}

/// A scenario: its kind, its timeline and its noise seed, and the key its audit schedules and
/// noise-spread seeds are drawn from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scenario {
    pub kind: ScenarioKind,
    pub schedule: Schedule,
    pub noise_seed: u64,
    pub key: ScenarioKey,
}

impl Scenario {
    /// The benchmark's schedule with the noise of `noise_seed` (the benchmark's is
    /// [`BENCHMARK_SEED`]).
    pub fn standard(noise_seed: u64) -> Scenario {
        Scenario { kind: ScenarioKind::Standard, schedule: Schedule::standard(), noise_seed, key: ScenarioKey::public() }
    }

    /// The secret scenario of `secret`.
    pub fn secret(secret: &Secret) -> Scenario {
        let key = secret.key();
        let (schedule, noise_seed) = key.scenario();
        Scenario { kind: ScenarioKind::Secret { commitment_sha256: secret.commitment_sha256() }, schedule, noise_seed, key }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_commitment_is_the_plain_sha256_of_the_secret() {
        let s = Secret::new("correct horse battery staple").unwrap();
        // printf %s 'correct horse battery staple' | sha256sum
        assert_eq!(s.commitment_sha256(), "c4bbcb1fbec99d65bf59d85c8cb62ee2db963f0fe106f483d9afa73bd4e39a8a");
        assert!(!format!("{s:?}").contains("horse"));
    }

    #[test]
    fn short_secrets_are_refused() {
        assert_eq!(Secret::new("hunter2"), Err(SecretError::TooShort(7)));
    }

    #[test]
    fn a_secret_of_sixteen_bytes_or_more_without_randomness_is_refused() {
        for weak in ["aaaaaaaaaaaaaaaa", "abcdefghijklmnopqrstuvwxyz", "0123456789abcdef-a", "abcabcabcabcabcabcabcabc", "2468024680246802468"] {
            match Secret::new(weak) {
                Err(SecretError::Weak { bits }) => assert!(bits < MIN_SECRET_BITS, "{weak}: {bits}"),
                other => panic!("{weak}: {other:?}"),
            }
        }
        assert_eq!(estimated_entropy_bits(b"aaaaaaaaaaaaaaaa"), 0.0);
        let message = Secret::new("a".repeat(16)).unwrap_err().to_string();
        assert_eq!(
            message,
            "the secret's entropy is estimated at 0 bits, under 64 (repeated or consecutive characters and a small alphabet count little); use random bytes (e.g. `openssl rand -hex 16`), or its commitment gives it away"
        );
    }

    /// What the documents recommend always passes: 32 hex characters of 16 random bytes (the
    /// output of `openssl rand -hex 16`), and 32 random bytes as they are, over many draws.
    #[test]
    fn random_secrets_as_the_documents_make_them_are_accepted() {
        let mut state = 0x5eed_u64;
        let mut lowest = f64::INFINITY;
        for _ in 0..20_000 {
            let bytes: Vec<u8> = (0..32).map(|_| splitmix64(&mut state) as u8).collect();
            let hex_text = hex(&bytes[..16]);
            for candidate in [hex_text.as_bytes(), &bytes[..]] {
                let bits = estimated_entropy_bits(candidate);
                lowest = lowest.min(bits);
                assert!(Secret::new(candidate).is_ok(), "{hex_text}: {bits} bits");
            }
        }
        assert!(lowest > f64::from(MIN_SECRET_BITS) + 20.0, "the margin of a random secret: {lowest}");
        for honest in ["correct horse battery staple", "integrity-test-secret-7d3f0a9c41b2"] {
            assert!(Secret::new(honest).is_ok(), "{honest}");
        }
    }

    #[test]
    fn a_secret_gives_one_scenario_and_another_secret_another() {
        let a = Scenario::secret(&Secret::new("3f9a0c71d2e84b56-a").unwrap());
        let again = Scenario::secret(&Secret::new("3f9a0c71d2e84b56-a").unwrap());
        let b = Scenario::secret(&Secret::new("3f9a0c71d2e84b56-b").unwrap());
        assert_eq!(a, again);
        assert_ne!(a.schedule, b.schedule);
        assert_ne!(a.noise_seed, b.noise_seed);
        assert_eq!(a.schedule.pauses().len(), PAUSE_POINTS_S.len());
        assert!(a.schedule.pauses().iter().all(|p| PAUSE_SAMPLES.contains(&p.samples)));
    }

    #[test]
    fn purposes_and_indices_draw_independently() {
        let k = ScenarioKey::public();
        assert_ne!(k.seed("noise spread", 0), k.seed("noise spread", 1));
        assert_ne!(k.seed("noise spread", 0), k.seed("audit noise", 0));
        assert_ne!(k.schedule("audit schedule", 0), k.schedule("audit schedule", 1));
    }
}
