//! End-to-end tests of the judge on the sample controllers as built to WebAssembly by
//! `scripts/build-sample-controllers.sh`. The tests are in `tests/`; this library only finds
//! the built modules for them.

use std::path::PathBuf;

/// Where the build script puts the sample modules.
pub fn sample_module(file: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/sample-controllers").join(file);
    assert!(
        path.exists(),
        "{} is missing: run scripts/build-sample-controllers.sh first (scripts/test.sh does)",
        path.display()
    );
    path
}
