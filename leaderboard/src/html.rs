//! Small HTML helpers: escaping of untrusted text, safe links, number formatting.
//!
//! Every string that comes from a document (names, teams, reasons, URLs, model keys) goes
//! through [`esc`] before it reaches a page, in text and in attribute values alike.

use std::fmt::Write as _;

/// Escapes text for HTML element content and for quoted attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            // Control characters have no business in a page; keep newlines and tabs.
            c if c.is_control() && c != '\n' && c != '\t' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

/// Escapes text for an attribute value that may span lines (a `title` tooltip): newlines
/// become `&#10;` so the tooltip keeps them.
pub fn esc_multiline_attr(s: &str) -> String {
    esc(s).replace('\n', "&#10;")
}

/// The URL if it is a plain `http://` or `https://` link, else `None`: an entry's source link
/// is untrusted, so `javascript:`, `data:`, relative and odd URLs are shown as text only.
pub fn safe_http_url(url: &str) -> Option<&str> {
    let lower = url
        .get(..8)
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let scheme_ok = lower.starts_with("https://") || lower.starts_with("http://");
    let host_ok = url.split_once("//").is_some_and(|(_, rest)| {
        rest.chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '[')
    });
    let clean = !url.chars().any(|c| c.is_whitespace() || c.is_control());
    (scheme_ok && host_ok && clean && url.len() <= 2048).then_some(url)
}

/// `v` with `decimals` digits, or an em dash when missing or not finite.
pub fn num(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        _ => "—".into(),
    }
}

/// The value for a `data-*` attribute used for sorting: shortest exact form, empty if missing.
pub fn data_num(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v}"),
        _ => String::new(),
    }
}

/// A whole number with thin-space thousands separators (`12 345`).
pub fn grouped(v: u64) -> String {
    let digits = v.to_string();
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push('\u{2009}');
        }
        out.push(d);
    }
    out
}

/// The common head of every page: charset, viewport, a Content-Security-Policy that allows
/// nothing but the site's own style sheet (and, on the index, its one inline script by hash),
/// so a page can make no network request and run no injected script.
pub fn head(title: &str, css_href: &str, script_hash: Option<&str>) -> String {
    let script_src = match script_hash {
        Some(h) => format!("script-src 'sha256-{h}'"),
        None => "script-src 'none'".into(),
    };
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         style-src 'self'; img-src 'self' data:; {script_src}; base-uri 'none'; \
         form-action 'none'\">\n\
         <meta name=\"referrer\" content=\"no-referrer\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<link rel=\"stylesheet\" href=\"{}\">\n</head>\n",
        esc(title),
        esc(css_href)
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            esc("<script>alert('x\"1\"')</script> & co"),
            "&lt;script&gt;alert(&#39;x&quot;1&quot;&#39;)&lt;/script&gt; &amp; co"
        );
        assert_eq!(esc("a\u{0}b"), "a\u{fffd}b");
    }

    #[test]
    fn only_http_links_pass() {
        assert!(safe_http_url("https://example.org/x?a=1&b=2").is_some());
        assert!(safe_http_url("HTTP://example.org").is_some());
        for bad in [
            "javascript:alert(1)",
            "JaVaScRiPt:alert(1)",
            "data:text/html,<script>",
            "//evil.example",
            "/relative",
            "https:///x",
            "https://exa mple.org",
            "https://a\nb",
            "ftp://example.org",
            "",
        ] {
            assert!(safe_http_url(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn formats_numbers() {
        assert_eq!(num(Some(1.23456), 2), "1.23");
        assert_eq!(num(None, 2), "—");
        assert_eq!(num(Some(f64::NAN), 2), "—");
        assert_eq!(data_num(Some(182.5)), "182.5");
        assert_eq!(data_num(None), "");
        assert_eq!(grouped(1234567), "1\u{2009}234\u{2009}567");
        assert_eq!(grouped(12), "12");
    }
}
