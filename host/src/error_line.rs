//! The one line a failed command prints on standard error.
//!
//! An error's chain is its own words and then each cause's, but many of the judge's error
//! types quote their cause in their own words as well (`R1 x.wasm: <the module's problem>`,
//! `judged, but the traces could not be written: <why>`), so printing every link of the chain
//! would say the same reason twice. And a reason quotes the entry (a path, an import name, a
//! parser's message about the entry's text), which may hold anything: a line separator, a
//! bidi override, megabytes on one line. The line is therefore each cause once, in order, made
//! [one line](sanitise::one_line) and cut to [`MAX_ERROR_LINE_CHARS`].

use armbench_results::sanitise;

/// Longest line a failed command prints, in characters. Room for a reason of the judge's
/// ([`sanitise::MAX_REASON_CHARS`]) behind the context that names where it happened, and for
/// the few reasons some refusals name (a reveal names three); a character is at most 4 bytes,
/// so the line is at most 8 000 bytes whatever the entry holds.
pub const MAX_ERROR_LINE_CHARS: usize = 4 * sanitise::MAX_REASON_CHARS;

/// The bounds at which error types quote a cause of theirs: a cause that appears in the line
/// cut to one of them has been said already.
const QUOTED_BOUNDS: [usize; 4] =
    [sanitise::MAX_NAME_CHARS, sanitise::MAX_FRAGMENT_CHARS, sanitise::MAX_REASON_CHARS, MAX_ERROR_LINE_CHARS];

/// `error` and the causes it does not already quote, joined by `: `, as one sanitised line
/// of at most [`MAX_ERROR_LINE_CHARS`] characters.
pub fn error_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let raw = cause.to_string();
        let said = QUOTED_BOUNDS.iter().any(|&bound| {
            let quoted = sanitise::one_line(&raw, bound);
            !quoted.is_empty() && line.contains(&quoted)
        });
        if said || raw.trim().is_empty() {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&sanitise::one_line(&raw, MAX_ERROR_LINE_CHARS));
        if line.chars().nth(MAX_ERROR_LINE_CHARS).is_some() {
            break;
        }
    }
    sanitise::one_line(&line, MAX_ERROR_LINE_CHARS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("R1 {path}: {}", sanitise::one_line(&.source.to_string(), sanitise::MAX_REASON_CHARS))]
    struct Quoting {
        path: String,
        #[source]
        source: std::io::Error,
    }

    #[test]
    fn a_cause_the_error_already_quotes_is_said_once_whole_or_cut() {
        let io = std::io::Error::other("cannot read: no such file");
        let e = anyhow::Error::new(Quoting { path: "x.wasm".into(), source: io });
        assert_eq!(error_line(&e), "R1 x.wasm: cannot read: no such file");

        let long = format!("bad\u{202e}{}", "A".repeat(10_000));
        let e = anyhow::Error::new(Quoting { path: "x.wasm".into(), source: std::io::Error::other(long) });
        let line = error_line(&e);
        assert_eq!(line.matches("bad\\u{202e}").count(), 1, "{line}");
        assert!(line.chars().count() <= sanitise::MAX_REASON_CHARS + 20, "{} characters", line.chars().count());

        // A context that does not quote its cause keeps it.
        let e = anyhow::anyhow!("no such file").context("secret file s.txt");
        assert_eq!(error_line(&e), "secret file s.txt: no such file");
    }

    #[test]
    fn the_line_is_bounded_and_nothing_hidden_reaches_the_terminal() {
        let e = anyhow::anyhow!("{}\u{2028}\n{}", "\u{202e}".repeat(1 << 20), "é".repeat(8 << 20)).context("module m.wat");
        let line = error_line(&e);
        assert!(line.chars().count() <= MAX_ERROR_LINE_CHARS);
        assert!(sanitise::first_hidden(&line).is_none(), "{line}");
        assert!(line.starts_with("module m.wat: \\u{202e}"), "{line}");
    }
}
