//! Fuzzing the two readers an entry reaches: the module loader and the manifest reader.
//!
//! Seeds are a corpus in the repository (the hostile modules of the sandbox's tests, the
//! sample controllers, as text and as binary, and `tests/fuzz-corpus/*.json`); each case is a
//! seed mutated by a seeded generator (bit flips, interesting bytes, truncation, deletion,
//! duplication, insertion, splicing two seeds). The properties:
//!
//! - nothing panics, whatever the bytes;
//! - every refusal is one line without control characters (it goes into verdicts and logs);
//! - a module that loads runs a few hundred steps without panicking, and loading the same bytes
//!   again gives the same answer.
//!
//! CI runs a short campaign (`ARMBENCH_FUZZ_CASES`, default 20 000 modules and 40 000 manifests,
//! a few seconds); a long one is the same test with a larger number, e.g.
//!
//! ```text
//! ARMBENCH_FUZZ_CASES=200000 ARMBENCH_FUZZ_SEED=7 cargo test --workspace --release --test batch -- fuzz_inputs --nocapture
//! ```
//!
//! A failure prints the seed and case number, and the mutant is written to
//! `target/fuzz-failures/` so it can be added to the corpus.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use armbench_batch::manifest::check_manifest;
use armbench_core::controller::FallibleController;
use armbench_sandbox::{SandboxLimits, WasmEngine, WasmModule};

/// xorshift64*: the same cases for the same seed on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const INTERESTING: &[u8] = &[
    0, 1, 0x7f, 0x80, 0xff, b'(', b')', b'"', b'\\', b'{', b'}', b'\n', 0x0b, 0x60, 0x41,
];

fn mutate(rng: &mut Rng, seed: &[u8], other: &[u8]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = bytes.len();
        match rng.below(7) {
            0 if len > 0 => {
                let i = rng.below(len);
                bytes[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                bytes[i] = INTERESTING[rng.below(INTERESTING.len())];
            }
            2 => bytes.truncate(rng.below(len + 1)),
            3 if len > 0 => {
                let at = rng.below(len);
                let n = rng.below((len - at).min(64) + 1);
                bytes.drain(at..at + n);
            }
            4 if len > 0 => {
                let at = rng.below(len);
                let n = rng.below((len - at).min(64) + 1);
                let slice = bytes[at..at + n].to_vec();
                let to = rng.below(bytes.len() + 1);
                bytes.splice(to..to, slice);
            }
            5 => {
                let to = rng.below(len + 1);
                let n = rng.below(8) + 1;
                let noise: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                bytes.splice(to..to, noise);
            }
            _ if !other.is_empty() => {
                // Splice: the head of this seed, the tail of another.
                let cut = rng.below(len + 1);
                let from = rng.below(other.len());
                bytes.truncate(cut);
                bytes.extend_from_slice(&other[from..]);
            }
            _ => {}
        }
    }
    bytes
}

fn cases(default: usize) -> usize {
    std::env::var("ARMBENCH_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn seed() -> u64 {
    std::env::var("ARMBENCH_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2004)
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn save_failure(kind: &str, case: usize, bytes: &[u8]) -> PathBuf {
    let dir = repo().join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{kind}-{}-{case}", seed()));
    let _ = std::fs::write(&path, bytes);
    path
}

fn assert_one_line(what: &str, text: &str) {
    assert!(
        !text.chars().any(char::is_control),
        "{what}: a refusal with a control character: {text:?}"
    );
}

fn module_corpus() -> Vec<Vec<u8>> {
    let mut texts: Vec<PathBuf> = std::fs::read_dir(repo().join("host/sandbox/tests/hostile"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wat"))
        .collect();
    texts.push(repo().join("sample-controllers/pid-wat/pid.wat"));
    texts.push(repo().join("controller-abi/examples/minimal.wat"));
    texts.sort();
    let mut corpus = Vec::new();
    for path in texts {
        let text = std::fs::read(&path).unwrap();
        // The binary too, so mutations reach the binary parser, not only the text one.
        if let Ok(binary) = wat::parse_bytes(&text) {
            corpus.push(binary.into_owned());
        }
        corpus.push(text);
    }
    corpus
}

#[test]
fn mutated_modules_never_panic_the_loader_and_every_refusal_is_one_line() {
    let limits = SandboxLimits {
        setup_fuel: 1_000_000,
        ..SandboxLimits::ABI_V1
    };
    let engine = WasmEngine::with_worker(limits, None).unwrap();
    let corpus = module_corpus();
    let mut rng = Rng(seed() | 1);
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..cases(20_000) {
        let a = rng.below(corpus.len());
        let b = rng.below(corpus.len());
        let bytes = mutate(&mut rng, &corpus[a], &corpus[b]);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let first = WasmModule::from_bytes(&engine, &bytes);
            let steps = first.as_ref().ok().map(|module| {
                let mut faults = Vec::new();
                if let Ok(mut c) = module.instantiate_controller() {
                    for k in 0..300 {
                        if let Err(f) = c.try_step(f64::from(k) * 1e-3) {
                            faults.push(f.to_string());
                            break;
                        }
                    }
                }
                faults
            });
            let again = if case % 8 == 0 {
                Some(
                    WasmModule::from_bytes(&engine, &bytes)
                        .map(|_| ())
                        .map_err(|e| e.to_string()),
                )
            } else {
                None
            };
            (first.map(|_| ()).map_err(|e| e.to_string()), steps, again)
        }));
        let Ok((first, steps, again)) = outcome else {
            panic!(
                "case {case} (seed {}) panicked: {}",
                seed(),
                save_failure("module", case, &bytes).display()
            );
        };
        if let Some(again) = again {
            assert_eq!(
                first, again,
                "case {case}: a second load answered otherwise"
            );
        }
        for fault in steps.into_iter().flatten() {
            assert_one_line("a fault", &fault);
        }
        match first {
            Ok(()) => loaded += 1,
            Err(reason) => {
                assert_one_line("a module refusal", &reason);
                refused += 1;
            }
        }
    }
    eprintln!(
        "modules: {loaded} loaded, {refused} refused (seed {})",
        seed()
    );
    assert!(
        refused > 0 && loaded > 0,
        "the mutations reach both outcomes"
    );
}

#[test]
fn mutated_manifests_never_panic_the_reader_and_every_refusal_is_one_line() {
    let corpus_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&corpus_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    let corpus: Vec<Vec<u8>> = paths.iter().map(|p| std::fs::read(p).unwrap()).collect();
    assert!(corpus.len() >= 5);
    let tmp = tempfile::tempdir().unwrap();
    let entry = tmp.path().join("entry");
    std::fs::create_dir_all(&entry).unwrap();
    std::fs::write(
        entry.join("c.wat"),
        include_str!("../../../../sample-controllers/pid-wat/pid.wat"),
    )
    .unwrap();
    let mut rng = Rng(seed().rotate_left(17) | 1);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..cases(20_000) * 2 {
        let a = rng.below(corpus.len());
        let b = rng.below(corpus.len());
        let bytes = mutate(&mut rng, &corpus[a], &corpus[b]);
        let Ok(result) = catch_unwind(AssertUnwindSafe(|| {
            check_manifest(&entry, &bytes).map_err(|e| e.to_string())
        })) else {
            panic!(
                "case {case} (seed {}) panicked: {}",
                seed(),
                save_failure("manifest", case, &bytes).display()
            );
        };
        match result {
            Ok(_) => accepted += 1,
            Err(reason) => {
                assert_one_line("a manifest refusal", &reason);
                refused += 1;
            }
        }
    }
    eprintln!(
        "manifests: {accepted} accepted, {refused} refused (seed {})",
        seed()
    );
    assert!(
        refused > 0 && accepted > 0,
        "the mutations reach both outcomes"
    );
}
