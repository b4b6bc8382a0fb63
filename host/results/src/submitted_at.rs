//! When an entry was submitted (`submitted_at` in `entry.json`): an RFC 3339 time in UTC,
//! `2026-03-01T12:00:00Z` or with a fraction of a second, `2026-03-01T12:00:00.250Z`. It orders
//! exact ties on the leaderboard and decides which of two identical entries is the original,
//! so it is read strictly: UTC only (`Z`; an offset would let one instant be written many
//! ways), a real calendar date, seconds 00–59.
//!
//! ```
//! use armbench_results::SubmittedAt;
//! let early: SubmittedAt = "2026-03-01T12:00:00Z".parse().unwrap();
//! let late: SubmittedAt = "2026-03-01T12:00:00.5Z".parse().unwrap();
//! assert!(early < late);
//! assert_eq!(late.as_str(), "2026-03-01T12:00:00.5Z");
//! assert_eq!(
//!     "2026-02-30T12:00:00Z".parse::<SubmittedAt>().unwrap_err().to_string(),
//!     "day 30 is not in February 2026"
//! );
//! ```

use std::cmp::Ordering;
use std::fmt;

use schemars::JsonSchema;
use serde::{Deserialize, Deserializer, Serialize, Serializer, de};

/// The form the error messages name.
pub const FORM: &str = "YYYY-MM-DDTHH:MM:SSZ, optionally with a fraction of a second before the Z";

/// A submission time: the text as written (what documents carry) and the instant it names.
#[derive(Debug, Clone)]
pub struct SubmittedAt {
    text: String,
    /// Seconds since 0000-03-01 (any fixed origin orders alike), then nanoseconds.
    instant: (i64, u32),
}

/// Why a text is not a submission time (one short line).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubmittedAtError(String);

impl fmt::Display for SubmittedAtError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SubmittedAtError {}

impl SubmittedAt {
    /// The text as written.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    fn parse_text(text: &str) -> Result<SubmittedAt, SubmittedAtError> {
        let fail = |why: String| Err(SubmittedAtError(why));
        let b = text.as_bytes();
        // YYYY-MM-DDTHH:MM:SS then [.fraction] then Z.
        let shape_ok = b.len() >= 19
            && b.iter().take(19).enumerate().all(|(i, c)| match i {
                4 | 7 => *c == b'-',
                10 => *c == b'T',
                13 | 16 => *c == b':',
                _ => c.is_ascii_digit(),
            });
        if !shape_ok {
            return fail(format!("not of the form {FORM}"));
        }
        let Some(rest) = text[19..].strip_suffix('Z') else {
            return fail("not in UTC: it must end in Z (no offset)".into());
        };
        let nanos = match rest {
            "" => 0,
            fraction => {
                let digits = fraction.strip_prefix('.').unwrap_or_default();
                if digits.is_empty() || digits.len() > 9 || !digits.bytes().all(|c| c.is_ascii_digit()) {
                    return fail("the fraction of a second is not 1 to 9 digits after a point".into());
                }
                digits.parse::<u32>().unwrap_or(0) * 10u32.pow(9 - digits.len() as u32)
            }
        };
        let number = |from: usize, to: usize| -> i64 { text[from..to].parse().unwrap_or(0) };
        let (year, month, day) = (number(0, 4), number(5, 7), number(8, 10));
        let (hour, minute, second) = (number(11, 13), number(14, 16), number(17, 19));
        if !(1..=12).contains(&month) {
            return fail(format!("month {month} is not 1 to 12"));
        }
        let leap = year % 4 == 0 && (year % 100 != 0 || year % 400 == 0);
        let days_in_month = match month {
            2 if leap => 29,
            2 => 28,
            4 | 6 | 9 | 11 => 30,
            _ => 31,
        };
        if !(1..=days_in_month).contains(&day) {
            const MONTHS: [&str; 12] = [
                "January", "February", "March", "April", "May", "June", "July", "August", "September", "October",
                "November", "December",
            ];
            return fail(format!("day {day} is not in {} {year}", MONTHS[month as usize - 1]));
        }
        if hour > 23 || minute > 59 || second > 59 {
            return fail(format!("the time of day {} is not 00:00:00 to 23:59:59", &text[11..19]));
        }
        // Days from 0000-03-01 (Howard Hinnant's days_from_civil, shifted so the year starts in March).
        let (y, m) = if month <= 2 { (year - 1, month + 9) } else { (year, month - 3) };
        let days = 365 * y + y.div_euclid(4) - y.div_euclid(100) + y.div_euclid(400) + (153 * m + 2) / 5 + day - 1;
        let seconds = days * 86_400 + hour * 3600 + minute * 60 + second;
        Ok(SubmittedAt { text: text.to_string(), instant: (seconds, nanos) })
    }
}

impl std::str::FromStr for SubmittedAt {
    type Err = SubmittedAtError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        SubmittedAt::parse_text(text)
    }
}

impl fmt::Display for SubmittedAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// By the instant: `…:00Z` and `…:00.000Z` are the same time.
impl PartialEq for SubmittedAt {
    fn eq(&self, other: &Self) -> bool {
        self.instant == other.instant
    }
}

impl Eq for SubmittedAt {}

impl PartialOrd for SubmittedAt {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for SubmittedAt {
    fn cmp(&self, other: &Self) -> Ordering {
        self.instant.cmp(&other.instant)
    }
}

impl Serialize for SubmittedAt {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.text)
    }
}

impl<'de> Deserialize<'de> for SubmittedAt {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = std::borrow::Cow::<'de, str>::deserialize(deserializer)?;
        SubmittedAt::parse_text(&text).map_err(|e| de::Error::custom(format_args!("submission time: {e}")))
    }
}

impl JsonSchema for SubmittedAt {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SubmittedAt".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "An RFC 3339 time in UTC: YYYY-MM-DDTHH:MM:SSZ, optionally with 1 to 9 digits of a second before the Z.",
            "type": "string",
            "pattern": "^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}(\\.[0-9]{1,9})?Z$",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(text: &str) -> Result<SubmittedAt, String> {
        text.parse::<SubmittedAt>().map_err(|e| e.to_string())
    }

    #[test]
    fn times_order_by_the_instant_they_name() {
        let order = [
            "1999-12-31T23:59:59Z",
            "2000-02-29T00:00:00Z",
            "2026-03-01T12:00:00Z",
            "2026-03-01T12:00:00.000000001Z",
            "2026-03-01T12:00:00.25Z",
            "2026-03-01T12:00:01Z",
            "2026-12-31T23:59:59.999999999Z",
            "2027-01-01T00:00:00Z",
        ];
        for pair in order.windows(2) {
            assert!(at(pair[0]).unwrap() < at(pair[1]).unwrap(), "{pair:?}");
        }
        assert_eq!(at("2026-03-01T12:00:00Z").unwrap(), at("2026-03-01T12:00:00.000Z").unwrap());
        let read: SubmittedAt = serde_json::from_str("\"2026-03-01T12:00:00.5Z\"").unwrap();
        assert_eq!(serde_json::to_string(&read).unwrap(), "\"2026-03-01T12:00:00.5Z\"");
    }

    #[test]
    fn anything_else_is_refused_with_the_reason() {
        for (text, why) in [
            ("2026-03-01", "not of the form"),
            ("2026-03-01 12:00:00Z", "not of the form"),
            ("2026-03-01T12:00:00+01:00", "not in UTC"),
            ("2026-03-01T12:00:00", "not in UTC"),
            ("2026-03-01T12:00:00z", "not in UTC"),
            ("2026-03-01T12:00:00.Z", "fraction"),
            ("2026-03-01T12:00:00éZ", "fraction"),
            ("2026-03-01T12:00:00.1234567890Z", "fraction"),
            ("2026-13-01T12:00:00Z", "month 13"),
            ("2026-00-01T12:00:00Z", "month 0"),
            ("2025-02-29T12:00:00Z", "day 29 is not in February 2025"),
            ("2100-02-29T12:00:00Z", "day 29 is not in February 2100"),
            ("2026-04-31T12:00:00Z", "day 31 is not in April 2026"),
            ("2026-03-01T24:00:00Z", "time of day 24:00:00"),
            ("2026-03-01T23:59:60Z", "time of day"),
        ] {
            let e = at(text).expect_err(text);
            assert!(e.contains(why), "{text}: {e}");
            assert!(e.len() < 120 && !e.contains('\n'), "{e}");
        }
        // The entry's own text is never echoed by the reason (the manifest error shows a bounded
        // fragment of it): a long fraction full of bidi controls gives a short, clean line.
        let hostile = format!("2026-03-01T12:00:00.{}Z", "\u{202e}1".repeat(100_000));
        let e = at(&hostile).expect_err("not a fraction");
        assert!(e.len() < 120 && !e.contains('\u{202e}'), "{e}");
        assert!(at("2024-02-29T00:00:00Z").is_ok() && at("2000-02-29T00:00:00Z").is_ok());
        assert!(serde_json::from_str::<SubmittedAt>("\"yesterday\"").is_err());
    }
}
