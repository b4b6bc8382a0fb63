//! The hash of the index page's inline script for its Content-Security-Policy
//! (`script-src 'sha256-…'`), so that the policy follows the script whenever it is edited.
//! SHA-256 is the `sha2` crate the judge already uses for module hashes; base64 is the
//! `base64` crate's standard alphabet with padding, the encoding CSP hash sources use.

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use sha2::{Digest, Sha256};

/// The CSP source hash of an inline script's text: base64 of its SHA-256.
pub fn csp_sha256(script: &str) -> String {
    STANDARD.encode(Sha256::digest(script.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csp_hash_matches_what_chromium_reports() {
        // Chromium's console suggested this hash for the inline script
        // `document.getElementById('x').textContent='js ran'`.
        assert_eq!(
            csp_sha256("document.getElementById('x').textContent='js ran'"),
            "80KagTqBGCRWNpNORPbRbNo8awmVXwfPys1o6e9Kl+k="
        );
    }
}
