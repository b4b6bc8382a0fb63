//! An output folder's files (results, traces, the leaderboard) by path, and the check that two
//! folders hold the same ones, byte for byte: a resumed or sharded batch against a plain one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `results/*`, `traces/*` and `leaderboard.json` of `dir`, by their path inside it.
pub fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for sub in ["results", "traces"] {
        for item in std::fs::read_dir(dir.join(sub)).unwrap() {
            let path = item.unwrap().path();
            out.insert(
                path.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&path).unwrap(),
            );
        }
    }
    out.insert(
        "leaderboard.json".into(),
        std::fs::read(dir.join("leaderboard.json")).unwrap(),
    );
    out
}

/// The same files in both folders (no temporary one left over), each with the same bytes.
pub fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "the same files in {a:?} and {b:?}"
    );
    for (path, bytes) in &fa {
        assert!(
            bytes == &fb[path],
            "{} differs between {a:?} and {b:?}",
            path.display()
        );
    }
}
