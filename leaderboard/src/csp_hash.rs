//! The hash of the index page's inline script for its Content-Security-Policy
//! (`script-src 'sha256-…'`), so that the policy follows the script whenever it is edited.
//! SHA-256 is the `sha2` crate the judge already uses for module hashes; base64 is the dozen
//! lines below, not worth a dependency.

use sha2::{Digest, Sha256};

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let n = (u32::from(chunk[0]) << 16)
            | (u32::from(*chunk.get(1).unwrap_or(&0)) << 8)
            | u32::from(*chunk.get(2).unwrap_or(&0));
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The CSP source hash of an inline script's text: base64 of its SHA-256.
pub fn csp_sha256(script: &str) -> String {
    base64(&Sha256::digest(script.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_pads() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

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
