//! The rule for an entry's id: it names the entry's files in a batch folder
//! (`results/<id>.json`, `traces/<id>.json`, `site/entries/<id>.html`), so the batch that makes
//! ids and the site that reads them back must agree on it: one rule, here.

/// Longest id: the batch's ids are at most 120 characters of a folder name plus a 9-character
/// hash suffix; this leaves room and still fits any file system's name limit.
pub const MAX_ENTRY_ID_CHARS: usize = 200;

/// A character an id may hold: ASCII letters, digits, `.`, `_`, `-`.
pub fn is_entry_id_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')
}

/// Whether `id` is a plain file name as entry ids must be: not empty, at most
/// [`MAX_ENTRY_ID_CHARS`], only [`is_entry_id_char`] characters, not starting with `.`.
pub fn is_valid_entry_id(id: &str) -> bool {
    !id.is_empty() && id.len() <= MAX_ENTRY_ID_CHARS && !id.starts_with('.') && id.chars().all(is_entry_id_char)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_file_names_only() {
        for good in ["pid", "team-a_v2.1", "X9"] {
            assert!(is_valid_entry_id(good), "{good}");
        }
        for bad in ["", ".hidden", "a/b", "..", "ü", "a b", &"x".repeat(201)] {
            assert!(!is_valid_entry_id(bad), "{bad}");
        }
    }
}
