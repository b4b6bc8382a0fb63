//! Sharded batches: `armbench batch ENTRIES --out OUT_K --shard K/N` judges the entries of shard
//! K alone and writes `OUT_K/shard.json` ([`ShardDoc`]) instead of a leaderboard; `armbench
//! merge` ([`crate::merge`]) checks the N shard folders and writes the leaderboard.
//!
//! **The assignment** is a pure function of the entry id (the entry folder's name, for a plain
//! name): the first 8 bytes of SHA-256(id), read as a big-endian u64, modulo N
//! ([`shard_of`]). It does not depend on the machine, the order a folder is listed in, the
//! other entries or the judge's version, so every shard computes the same split on its own,
//! and an entry added to the folder does not move the others. SHA-256 spreads ids evenly: with
//! E entries a shard gets about E/N of them (the binomial spread, ±√(E/N)).
//!
//! Every shard lists the whole entries folder (cheap: one `read_dir`), so that ids are given
//! exactly as in an unsharded batch, and records them all in its `shard.json`: the merge can
//! then name every entry that is missing, also those of a shard that never ran.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};

use armbench_core::secret::{MIN_SECRET_BITS, MIN_SECRET_BYTES, estimated_entropy_bits};
use armbench_results::{BatchEntryDoc, SCORING_REVISION, SHARD_ASSIGNMENT, SHARD_SCHEMA, ShardDoc, ShardEntryDoc};

use crate::entries::{EntryFolder, check_inside};
use crate::manifest::{check_manifest, read_manifest_bytes};
use crate::store::{EntryFiles, write_atomic};
use crate::submission::{ReadEntry, sha256_hex};

/// A shard's document in its output folder.
pub const SHARD_FILE: &str = "shard.json";

/// Shard `index` of `count` (`--shard K/N`, K from 0 to N − 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    index: u32,
    count: u32,
}

/// Why a `K/N` was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("{0:?} is not K/N (shard K of N, K from 0 to N-1, e.g. 0/4)")]
    Syntax(String),
    #[error("N must be at least 1")]
    NoShards,
    #[error("K is {index}, but shard indices of {count} shards go from 0 to {}", .count - 1)]
    OutOfRange { index: u32, count: u32 },
}

impl Shard {
    pub fn new(index: u32, count: u32) -> Result<Shard, ShardError> {
        if count == 0 {
            Err(ShardError::NoShards)
        } else if index >= count {
            Err(ShardError::OutOfRange { index, count })
        } else {
            Ok(Shard { index, count })
        }
    }

    pub fn index(self) -> u32 {
        self.index
    }

    pub fn count(self) -> u32 {
        self.count
    }

    /// Whether the entry `id` is this shard's.
    pub fn holds(self, id: &str) -> bool {
        shard_of(id, self.count) == self.index
    }
}

impl fmt::Display for Shard {
    /// `K/N`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let number = |t: &str| {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(syntax());
            }
            t.parse::<u32>().map_err(|_| syntax())
        };
        Shard::new(number(k)?, number(n)?)
    }
}

/// The shard of `count` that the entry `id` belongs to: the first 8 bytes of SHA-256(id) as a
/// big-endian u64, modulo `count` (see the module docs). `count` must be at least 1.
pub fn shard_of(id: &str, count: u32) -> u32 {
    assert!(count >= 1, "a batch has at least one shard");
    let digest = Sha256::digest(id.as_bytes());
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    (u64::from_be_bytes(first) % u64::from(count)) as u32
}

/// The hashes of an entry's inputs, read as judging reads them (nothing of a folder that is
/// a link out of the entries folder; a manifest and modules that pass its checks): what a
/// result of the entry records in its inputs when it was judged.
pub fn entry_inputs(entries_dir: &Path, folder: &EntryFolder, module_limit: usize) -> BatchEntryDoc {
    let mut doc = BatchEntryDoc { id: folder.id.clone(), manifest_sha256: None, r1_sha256: None, r2_sha256: None };
    if check_inside(entries_dir, folder).is_err() {
        return doc;
    }
    let Ok(bytes) = read_manifest_bytes(&folder.path) else { return doc };
    doc.manifest_sha256 = Some(sha256_hex(&bytes));
    let Ok(manifest) = check_manifest(&folder.path, &bytes) else { return doc };
    if let Ok(read) = ReadEntry::read(&manifest.r1, &manifest.r2, module_limit) {
        let (r1, r2) = read.docs();
        doc.r1_sha256 = r1.sha256;
        doc.r2_sha256 = r2.sha256;
    }
    doc
}

/// The shard document of `shard` once its entries are written: `entries` are its entries (in
/// the folder's order) and whether each has traces, `batch_entries` every entry of the batch
/// with its input hashes. Reads each result and traces file back to hash the bytes the merge
/// will find; signs the document with `key` when there is one.
pub(crate) fn shard_doc(
    shard: Shard,
    out_dir: &Path,
    options: &crate::BatchOptions,
    batch_entries: Vec<BatchEntryDoc>,
    entries: &[(String, bool)],
) -> std::io::Result<ShardDoc> {
    let judge_options = options.judge_options();
    let scenario = options.scenario();
    let mut docs = Vec::with_capacity(entries.len());
    for (id, has_traces) in entries {
        let files = EntryFiles::new(out_dir, id);
        let traces_sha256 = if *has_traces { Some(sha256_file(&files.traces)?) } else { None };
        docs.push(ShardEntryDoc { id: id.clone(), result_sha256: sha256_file(&files.result)?, traces_sha256 });
    }
    let mut doc = ShardDoc {
        schema: SHARD_SCHEMA.into(),
        judge_version: armbench_results::JUDGE_VERSION.into(),
        shard_index: shard.index,
        shard_count: shard.count,
        assignment: SHARD_ASSIGNMENT.into(),
        scoring_revision: SCORING_REVISION,
        options: armbench_results::OptionsDoc::of(judge_options, &scenario.kind),
        scenario: armbench_results::ScenarioDoc::of(&scenario.kind),
        traces: judge_options.keep_traces,
        batch_entries,
        entries: docs,
        hmac_sha256: None,
    };
    if let Some(key) = &options.shard_key {
        doc.hmac_sha256 = Some(key.tag(&doc));
    }
    Ok(doc)
}

/// SHA-256 (hex) of a file's bytes, read in pieces (a traces file is megabytes).
pub(crate) fn sha256_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    Ok(hasher.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// Writes `doc` as `OUT/shard.json`, atomically.
pub(crate) fn write_shard_doc(
    out_dir: &Path,
    doc: &ShardDoc,
) -> std::io::Result<std::path::PathBuf> {
    let path = out_dir.join(SHARD_FILE);
    let mut bytes = serde_json::to_vec_pretty(doc).map_err(std::io::Error::other)?;
    bytes.push(b'\n');
    write_atomic(&path, &bytes)?;
    Ok(path)
}

/// The organisers' key that signs every `shard.json` of a batch and that the merge checks
/// them with (`--shard-key FILE` for both): HMAC-SHA256 over [`ShardDoc::signed_bytes`]. A shard
/// folder carried between machines can then not be altered, results and traces included
/// (`shard.json` records their SHA-256), by anyone without the key. Held like a secret: at
/// least [`MIN_SECRET_BYTES`] bytes of [`MIN_SECRET_BITS`] estimated bits, never printed.
#[derive(Clone, PartialEq, Eq)]
pub struct ShardKey(Vec<u8>);

impl fmt::Debug for ShardKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ShardKey(…)")
    }
}

/// Why a shard key was refused: one line naming the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardKeyError {
    #[error("shard key {}: cannot read: {message}", .path.display())]
    Unreadable { path: PathBuf, message: String },
    #[error(
        "shard key {}: {bytes} bytes; use at least {MIN_SECRET_BYTES} random ones (e.g. `openssl rand -hex 32`)", .path.display()
    )]
    TooShort { path: PathBuf, bytes: usize },
    #[error(
        "shard key {}: its entropy is estimated at {bits} bits, under {MIN_SECRET_BITS} (repeated or consecutive characters and a small alphabet count little); use random bytes (e.g. `openssl rand -hex 32`)", .path.display()
    )]
    Weak { path: PathBuf, bits: u32 },
}

type HmacSha256 = Hmac<Sha256>;

impl ShardKey {
    /// Reads the key from `path` (one trailing newline is not part of it, as for a secret file).
    pub fn from_file(path: &Path) -> Result<ShardKey, ShardKeyError> {
        let mut bytes = std::fs::read(path)
            .map_err(|e| ShardKeyError::Unreadable { path: path.to_path_buf(), message: e.to_string() })?;
        if bytes.ends_with(b"\n") {
            bytes.pop();
            if bytes.ends_with(b"\r") {
                bytes.pop();
            }
        }
        if bytes.len() < MIN_SECRET_BYTES {
            return Err(ShardKeyError::TooShort { path: path.to_path_buf(), bytes: bytes.len() });
        }
        let bits = estimated_entropy_bits(&bytes);
        if bits < f64::from(MIN_SECRET_BITS) {
            return Err(ShardKeyError::Weak { path: path.to_path_buf(), bits: bits as u32 });
        }
        Ok(ShardKey(bytes))
    }

    fn mac(&self, doc: &ShardDoc) -> HmacSha256 {
        let mut mac = HmacSha256::new_from_slice(&self.0).expect("HMAC takes a key of any length");
        mac.update(&doc.signed_bytes());
        mac
    }

    /// The document's signature, lower-case hex.
    pub fn tag(&self, doc: &ShardDoc) -> String {
        self.mac(doc).finalize().into_bytes().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Whether `doc` carries its signature under this key (compared in constant time).
    pub fn verifies(&self, doc: &ShardDoc) -> bool {
        let Some(tag) = doc.hmac_sha256.as_deref().and_then(from_hex) else { return false };
        self.mac(doc).verify_slice(&tag).is_ok()
    }
}

/// Lower-case or upper-case hex to bytes; `None` for anything else.
fn from_hex(text: &str) -> Option<Vec<u8>> {
    if text.len() % 2 != 0 || !text.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| text.get(i..i + 2).and_then(|pair| u8::from_str_radix(pair, 16).ok()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ids of every kind the entries folder can give: plain names, sanitised ones with their
    /// hash suffix, long ones.
    fn ids(n: usize) -> Vec<String> {
        (0..n)
            .map(|i| match i % 4 {
                0 => format!("team-{i}"),
                1 => format!("entry_{i}.v2"),
                2 => crate::entry_id(std::ffi::OsStr::new(&format!("team {i}/ü"))),
                _ => format!("{}{i}", "x".repeat(100)),
            })
            .collect()
    }

    #[test]
    fn k_of_n_is_parsed_and_checked() {
        assert_eq!("0/4".parse::<Shard>(), Ok(Shard::new(0, 4).unwrap()));
        assert_eq!("3/4".parse::<Shard>().unwrap().to_string(), "3/4");
        assert_eq!("0/1".parse::<Shard>().unwrap().count(), 1);
        assert_eq!(
            "4/4".parse::<Shard>(),
            Err(ShardError::OutOfRange { index: 4, count: 4 })
        );
        assert_eq!(
            "4/4".parse::<Shard>().unwrap_err().to_string(),
            "K is 4, but shard indices of 4 shards go from 0 to 3"
        );
        assert_eq!("0/0".parse::<Shard>(), Err(ShardError::NoShards));
        for bad in [
            "",
            "1",
            "1/",
            "/4",
            "-1/4",
            "+1/4",
            "1/4/2",
            " 1/4",
            "a/b",
            "1.0/4",
            "99999999999/4",
        ] {
            assert_eq!(
                bad.parse::<Shard>(),
                Err(ShardError::Syntax(bad.into())),
                "{bad:?}"
            );
        }
    }

    /// The documented rule, by an independent computation for a few ids (the figures are part
    /// of the rule: a change here moves entries between shards of a running study).
    #[test]
    fn the_assignment_is_the_documented_rule() {
        for id in ["pid", "team-a", "entry_7.v2"] {
            let digest = Sha256::digest(id.as_bytes());
            let value = digest[..8]
                .iter()
                .fold(0u64, |v, b| (v << 8) | u64::from(*b));
            for n in [1, 2, 3, 4, 7, 64, 1000] {
                assert_eq!(u64::from(shard_of(id, n)), value % u64::from(n), "{id} {n}");
            }
        }
        // SHA-256("pid") starts with ce71df4dc560de1e (`printf pid | sha256sum`).
        assert_eq!(shard_of("pid", 4), (0xce71_df4d_c560_de1e_u64 % 4) as u32);
    }

    #[test]
    fn the_assignment_depends_only_on_the_id_and_covers_every_shard() {
        let all = ids(400);
        for n in [1u32, 2, 3, 4, 5, 8, 16] {
            let of: Vec<u32> = all.iter().map(|id| shard_of(id, n)).collect();
            // The same ids in another order, among other ids: the same shards.
            let mut shuffled: Vec<(usize, &String)> = all.iter().enumerate().collect();
            shuffled.reverse();
            shuffled.rotate_left(37);
            for (i, id) in shuffled {
                assert_eq!(shard_of(id, n), of[i]);
                assert_eq!(shard_of(&id.clone(), n), of[i], "a fresh copy of the id");
            }
            // Every entry in exactly one shard, every shard used, none far from E/N.
            let mut sizes = vec![0usize; n as usize];
            for &k in &of {
                assert!(k < n);
                sizes[k as usize] += 1;
            }
            let mean = all.len() as f64 / f64::from(n);
            for (k, &size) in sizes.iter().enumerate() {
                assert!(size > 0, "shard {k}/{n} is empty");
                assert!(
                    (size as f64 - mean).abs() <= 5.0 * mean.sqrt() + 1.0,
                    "shard {k}/{n}: {size} of {}",
                    all.len()
                );
            }
            let shards: Vec<Shard> = (0..n).map(|k| Shard::new(k, n).unwrap()).collect();
            for id in &all {
                assert_eq!(shards.iter().filter(|s| s.holds(id)).count(), 1, "{id}");
            }
        }
    }
}
