//! Everything armbench writes for other programs: the result document of one entry, the trace
//! document for plots, the leaderboard, and the entry manifest a batch reads. These types are
//! the only place that knows JSON; their JSON Schemas, in `host/results/jsonschemas/`, are
//! generated from them ([`schema::schemas`]) and a test checks that the committed files are the
//! generated ones (`ARMBENCH_BLESS=1 cargo test -p armbench-results` rewrites them).
//!
//! Names are stable: other tools build on them. A change that removes or renames a field bumps
//! the schema version.

use std::ops::Index;

use schemars::JsonSchema;
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer, de};

use armbench_core::closed_loop::{RunEnd, Trace};
use armbench_core::controller::StepCost;
use armbench_core::criteria::{Criteria, Criterion};
use armbench_core::evaluation::{
    Evaluation, JudgeOptions, Requirement, RequirementKind, Roles, RunResult, Scope, SetScore, Verdict,
};
use armbench_core::noise_spread::{NoiseSpread, Spread};
use armbench_core::secret::ScenarioKind;

pub mod entry_id;
pub mod keyed;
pub mod model_doc;
pub use model_doc::{MODEL_SCHEMA, ModelDoc};
pub mod report;
pub mod reveal_doc;
pub use reveal_doc::{PauseDoc, REVEAL_FILE, REVEAL_SCHEMA, RevealDoc, RevealedEntryDoc};
pub mod schema;
pub mod shard_doc;
pub use shard_doc::{BatchEntryDoc, SHARD_ASSIGNMENT, SHARD_SCHEMA, ShardDoc, ShardEntryDoc};
pub mod submitted_at;
pub use submitted_at::SubmittedAt;

/// Text from an entry (names, teams, links, module paths, import and export names, the
/// name-section function names inside trap messages) as it may appear in a reason, a document
/// or a terminal line that people read: one line, nothing hidden, bounded.
///
/// [`one_line`](sanitise::one_line) replaces every character that could break the line, drive
/// a terminal (ANSI and window-title escapes start with ESC, a control character) or make one
/// text look like another (Unicode format characters: bidi overrides and isolates, zero-width
/// spaces and joiners, the BOM, tags; line separators; spaces other than U+0020; characters
/// that render as nothing) by a visible escape such as `\u{202e}`, so a reader sees that
/// something was there, and cuts the text to a number of characters, ending it with `…`.
/// It is idempotent: a sanitised text comes back unchanged, which is how a batch tells a stored
/// result written before texts were sanitised.
///
/// ```
/// use armbench_results::sanitise::{one_line, hidden};
/// assert_eq!(one_line("Org\u{200b}/PID\n[1/1] x", 80), "Org\\u{200b}/PID\\n[1/1] x");
/// assert_eq!(one_line("\x1b]0;title\x07", 80), "\\u{1b}]0;title\\u{7}");
/// assert_eq!(one_line(&"x".repeat(500), 10), "xxxxxxxxx…");
/// assert!(hidden('\u{202e}').is_some() && hidden('é').is_none());
/// ```
pub mod sanitise {
    /// Longest name or team, in characters (the manifest's limit: a name it accepts is shown
    /// whole).
    pub const MAX_NAME_CHARS: usize = 100;
    /// Longest piece of an entry's text inside a reason (a module path, an import name, a
    /// parser's message quoting the entry).
    pub const MAX_FRAGMENT_CHARS: usize = 200;
    /// Longest reason, in characters.
    pub const MAX_REASON_CHARS: usize = 500;
    /// Longest link to an entry's source, in characters (the manifest's limit).
    pub const MAX_URL_CHARS: usize = 500;

    /// The most bytes of the entry's text that one judgement prints: its report, or its result
    /// document. Every piece of an entry's text that reaches either is cut to a bound of its
    /// own in characters. A result document's bounds add up to at most
    /// [`MAX_JUDGEMENT_TEXT_CHARS`] (checked when this crate compiles, see
    /// [`ResultDoc::MAX_ENTRY_TEXT_CHARS`](crate::ResultDoc::MAX_ENTRY_TEXT_CHARS)); the report,
    /// whose pieces are as many as the runs that failed, draws them from a [`TextBudget`] of
    /// that many.
    pub const MAX_JUDGEMENT_TEXT_BYTES: usize = 64 * 1024;
    /// The most bytes one character of a sanitised text takes: 4 in UTF-8, and no more in JSON
    /// (every character JSON would write as `\u00XX` is escaped by [`one_line`] already, and
    /// `"` or `\` take 2).
    pub const MAX_BYTES_PER_CHAR: usize = 4;
    /// [`MAX_JUDGEMENT_TEXT_BYTES`] in characters.
    pub const MAX_JUDGEMENT_TEXT_CHARS: usize = MAX_JUDGEMENT_TEXT_BYTES / MAX_BYTES_PER_CHAR;

    /// What kind of character [`one_line`] escapes and a manifest refuses in a name.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Hidden {
        /// C0, DEL or C1 (newlines, ESC, BEL, …).
        Control,
        /// Unicode category Cf: bidi overrides and isolates, zero-width characters, the BOM, …
        Format,
        /// U+2028 and U+2029, which end a line.
        LineSeparator,
        /// A space other than U+0020 (no-break, em, ideographic, …).
        Space,
        /// Renders as nothing: variation selectors, fillers, the blank braille pattern, …
        Invisible,
    }

    impl Hidden {
        /// `a format character`, for `"name" contains a format character (U+202E) …`.
        pub fn noun(self) -> &'static str {
            match self {
                Hidden::Control => "a control character",
                Hidden::Format => "a format character",
                Hidden::LineSeparator => "a line separator",
                Hidden::Space => "a space other than U+0020",
                Hidden::Invisible => "an invisible character",
            }
        }

        /// Why it matters, after the noun and code point.
        pub fn why(self) -> &'static str {
            match self {
                Hidden::Control | Hidden::LineSeparator => "",
                Hidden::Format | Hidden::Space | Hidden::Invisible => {
                    " that can make it look like another entry's"
                }
            }
        }
    }

    /// Unicode 16's general category Cf (format characters), as inclusive ranges.
    const FORMAT: &[(u32, u32)] = &[
        (0x00AD, 0x00AD),
        (0x0600, 0x0605),
        (0x061C, 0x061C),
        (0x06DD, 0x06DD),
        (0x070F, 0x070F),
        (0x0890, 0x0891),
        (0x08E2, 0x08E2),
        (0x180E, 0x180E),
        (0x200B, 0x200F),
        (0x202A, 0x202E),
        (0x2060, 0x2064),
        (0x2066, 0x206F),
        (0xFEFF, 0xFEFF),
        (0xFFF9, 0xFFFB),
        (0x110BD, 0x110BD),
        (0x110CD, 0x110CD),
        (0x13430, 0x1343F),
        (0x1BCA0, 0x1BCA3),
        (0x1D173, 0x1D17A),
        (0xE0001, 0xE0001),
        (0xE0020, 0xE007F),
    ];

    /// Spaces (category Zs) other than U+0020.
    const SPACES: &[(u32, u32)] = &[
        (0x00A0, 0x00A0),
        (0x1680, 0x1680),
        (0x2000, 0x200A),
        (0x202F, 0x202F),
        (0x205F, 0x205F),
        (0x3000, 0x3000),
    ];

    /// Characters that are not Cf but render as nothing (default-ignorable ones and blanks).
    const INVISIBLE: &[(u32, u32)] = &[
        (0x034F, 0x034F),
        (0x115F, 0x1160),
        (0x17B4, 0x17B5),
        (0x180B, 0x180F),
        (0x2065, 0x2065),
        (0x2800, 0x2800),
        (0x3164, 0x3164),
        (0xFE00, 0xFE0F),
        (0xFFA0, 0xFFA0),
        (0x1D159, 0x1D159),
        (0xE0000, 0xE0FFF),
    ];

    fn within(table: &[(u32, u32)], c: char) -> bool {
        let c = c as u32;
        table.iter().any(|&(lo, hi)| (lo..=hi).contains(&c))
    }

    /// Whether `c` is one of the characters [`one_line`] escapes, and which kind.
    pub fn hidden(c: char) -> Option<Hidden> {
        if c.is_control() {
            Some(Hidden::Control)
        } else if c.is_ascii() {
            None
        } else if within(FORMAT, c) {
            Some(Hidden::Format)
        } else if matches!(c, '\u{2028}' | '\u{2029}') {
            Some(Hidden::LineSeparator)
        } else if within(SPACES, c) {
            Some(Hidden::Space)
        } else if within(INVISIBLE, c) {
            Some(Hidden::Invisible)
        } else {
            None
        }
    }

    /// The first character of `text` that [`one_line`] would escape.
    pub fn first_hidden(text: &str) -> Option<(char, Hidden)> {
        text.chars().find_map(|c| hidden(c).map(|h| (c, h)))
    }

    /// `text` as one line of at most `max_chars` characters (see the [module](self)): each
    /// hidden character as `\n`, `\r`, `\t` or `\u{…}`, a longer text cut (never inside an
    /// escape) and ended with `…`. Reads no further than it needs, however long `text` is.
    pub fn one_line(text: &str, max_chars: usize) -> String {
        if max_chars == 0 {
            return String::new();
        }
        let mut out = String::with_capacity(text.len().min(4 * max_chars));
        let mut count = 0;
        // Where `out` ends when what it holds leaves room for the `…`.
        let mut room_for_ellipsis = 0;
        for c in text.chars() {
            let escape = hidden(c).map(|_| match c {
                '\n' => "\\n".to_string(),
                '\r' => "\\r".to_string(),
                '\t' => "\\t".to_string(),
                _ => c.escape_unicode().to_string(),
            });
            let chars = escape.as_ref().map_or(1, |e| e.len()); // escapes are ASCII
            if count + chars > max_chars {
                out.truncate(room_for_ellipsis);
                out.push('…');
                return out;
            }
            match escape {
                Some(e) => out.push_str(&e),
                None => out.push(c),
            }
            count += chars;
            if count < max_chars {
                room_for_ellipsis = out.len();
            }
        }
        out
    }

    /// Whether `text` is already what [`one_line`] makes of it.
    pub fn is_one_line(text: &str, max_chars: usize) -> bool {
        text.chars().count() <= max_chars && first_hidden(text).is_none()
    }

    /// What is left of a budget of characters for an entry's text (the report's: its pieces
    /// are as many as the runs that failed, so a bound per piece alone would not bound it).
    #[derive(Debug, Clone)]
    pub struct TextBudget {
        left_chars: usize,
    }

    impl TextBudget {
        /// A budget of `chars` characters.
        pub fn new(chars: usize) -> Self {
            TextBudget { left_chars: chars }
        }

        /// `text` made [one line](one_line) of at most `max_chars` characters and of what is
        /// left, which it uses up; `…` alone (the judge's, not counted) once the budget is spent.
        pub fn quote(&mut self, text: &str, max_chars: usize) -> String {
            let piece = one_line(text, max_chars.min(self.left_chars));
            self.left_chars -= piece.chars().count();
            if piece.is_empty() && !text.is_empty() { "…".to_string() } else { piece }
        }

        /// Characters left.
        pub fn left_chars(&self) -> usize {
            self.left_chars
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn a_forged_progress_line_terminal_escapes_and_bidi_tricks_stay_on_one_visible_line() {
            let forged = "x\n[1/1] Org/Baseline PID: K_total 1.0 (valid)\r\x1b[2J\x1b]0;title\x07\u{85}\u{2028}";
            let line = one_line(forged, MAX_REASON_CHARS);
            assert_eq!(
                line,
                "x\\n[1/1] Org/Baseline PID: K_total 1.0 (valid)\\r\\u{1b}[2J\\u{1b}]0;title\\u{7}\\u{85}\\u{2028}"
            );
            assert_eq!(one_line("Baseline PID\u{202e}\u{2066}", 80), "Baseline PID\\u{202e}\\u{2066}");
            for c in ['\u{200b}', '\u{200f}', '\u{202a}', '\u{2069}', '\u{feff}', '\u{ad}', '\u{e0041}'] {
                assert_eq!(hidden(c), Some(Hidden::Format), "{:04x}", c as u32);
            }
            assert_eq!(hidden('\u{a0}'), Some(Hidden::Space));
            assert_eq!(hidden('\u{3164}'), Some(Hidden::Invisible));
            assert_eq!(hidden('\u{7f}'), Some(Hidden::Control));
            for plain in ["Équipe Ω", "汉字", "naïve café", "a-b_c.d (e) [f] {g} \\ \" '", "🚀"] {
                assert_eq!(one_line(plain, 80), plain);
                assert!(is_one_line(plain, 80));
            }
        }

        #[test]
        fn long_texts_are_cut_with_an_ellipsis_never_inside_an_escape() {
            let long = "é".repeat(8 << 20);
            let cut = one_line(&long, MAX_FRAGMENT_CHARS);
            assert_eq!(cut.chars().count(), MAX_FRAGMENT_CHARS);
            assert!(cut.ends_with("é…"), "{cut}");
            assert_eq!(one_line("abcdef", 6), "abcdef");
            assert_eq!(one_line("abcdefg", 6), "abcde…");
            // `ab` + an 8-character escape does not fit in 9: the escape goes whole.
            assert_eq!(one_line("ab\u{202e}cd", 9), "ab…");
            assert_eq!(one_line("ab\u{202e}", 10), "ab\\u{202e}");
            assert_eq!(one_line("anything", 0), "");
            assert_eq!(one_line("ab", 1), "…");
            for text in ["abcdefg", "ab\u{202e}cd", "x\ny", &long[..4000]] {
                for max in [1, 5, 9, 10, 50] {
                    let once = one_line(text, max);
                    assert!(once.chars().count() <= max, "{once:?} over {max}");
                    assert_eq!(one_line(&once, max), once, "idempotent");
                    assert!(is_one_line(&once, max));
                }
            }
            assert!(!is_one_line("x\ny", 10) && !is_one_line("abc", 2));
        }

        #[test]
        fn a_budget_bounds_the_sum_of_its_pieces_whatever_their_number() {
            let mut budget = TextBudget::new(1000);
            let pieces: Vec<String> = (0..100).map(|_| budget.quote(&"\u{202e}é".repeat(1000), MAX_REASON_CHARS)).collect();
            // A lone `…` is the judge's mark that the budget was spent, not the entry's text.
            let total: usize = pieces.iter().filter(|p| *p != "…").map(|p| p.chars().count()).sum();
            assert!(total <= 1000, "{total}");
            assert_eq!(budget.left_chars(), 0);
            assert!(pieces[0].starts_with("\\u{202e}é") && pieces[0].chars().count() <= MAX_REASON_CHARS);
            assert_eq!(pieces[99], "…", "a spent budget still says something was there");
            assert_eq!(budget.quote("", 10), "");
        }
    }
}

use keyed::{ModelKey, ModelLabel};

// The bound of the entry's text in one result document holds by construction.
const _: () = assert!(ResultDoc::MAX_ENTRY_TEXT_CHARS <= sanitise::MAX_JUDGEMENT_TEXT_CHARS);

/// The README's example, run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeExample;

/// Lowercase hex of some bytes.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `schema` of a result document.
pub const RESULT_SCHEMA: &str = "armbench-result/v6";
/// `schema` of a trace document.
pub const TRACES_SCHEMA: &str = "armbench-traces/v3";
/// `schema` of a leaderboard.
pub const LEADERBOARD_SCHEMA: &str = "armbench-leaderboard/v4";

/// The judge's version, recorded in every document for people. What decides whether a stored
/// result is still valid is [`SCORING_REVISION`], not this.
pub const JUDGE_VERSION: &str = env!("CARGO_PKG_VERSION");

pub use armbench_core::SCORING_REVISION;

/// The criteria of one run (or, for M1/M2, their maxima over the ten models): a JSON object
/// with one number per criterion, keyed by [`Criterion::key`] in [`Criterion::ALL`] order.
///
/// Serialisation, parsing and the schema all follow the table in `armbench_core::criteria`, so
/// a criterion added there appears here with no change. Parsing requires every key and rejects
/// unknown ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriteriaDoc(pub Criteria);

impl From<&Criteria> for CriteriaDoc {
    fn from(c: &Criteria) -> Self {
        CriteriaDoc(*c)
    }
}

impl From<Criteria> for CriteriaDoc {
    fn from(c: Criteria) -> Self {
        CriteriaDoc(c)
    }
}

impl From<CriteriaDoc> for Criteria {
    fn from(c: CriteriaDoc) -> Self {
        c.0
    }
}

impl CriteriaDoc {
    /// The value of one criterion (also `doc[criterion]`).
    pub fn get(&self, criterion: Criterion) -> f64 {
        self.0[criterion]
    }
}

impl Index<Criterion> for CriteriaDoc {
    type Output = f64;
    fn index(&self, criterion: Criterion) -> &f64 {
        &self.0[criterion]
    }
}

impl Serialize for CriteriaDoc {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(Criterion::ALL.len()))?;
        for c in Criterion::ALL {
            map.serialize_entry(c.key(), &self.0[c])?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for CriteriaDoc {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> de::Visitor<'de> for Visitor {
            type Value = CriteriaDoc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object with one number per criterion")
            }
            fn visit_map<A: de::MapAccess<'de>>(self, mut map: A) -> Result<CriteriaDoc, A::Error> {
                let mut values = vec![None; Criterion::ALL.len()];
                while let Some(key) = map.next_key::<std::borrow::Cow<'de, str>>()? {
                    let Some(i) = Criterion::from_key(&key).map(|c| c as usize) else {
                        let keys: Vec<_> = Criterion::ALL.iter().map(|c| c.key()).collect();
                        return Err(de::Error::custom(format_args!(
                            "unknown criterion `{key}`, expected one of {}",
                            keys.join(", ")
                        )));
                    };
                    if values[i].is_some() {
                        return Err(de::Error::duplicate_field(Criterion::ALL[i].key()));
                    }
                    values[i] = Some(map.next_value::<f64>()?);
                }
                if let Some(i) = values.iter().position(Option::is_none) {
                    return Err(de::Error::missing_field(Criterion::ALL[i].key()));
                }
                Ok(CriteriaDoc(Criteria::from_values(std::array::from_fn(|i| values[i].unwrap()))))
            }
        }
        deserializer.deserialize_map(Visitor)
    }
}

impl JsonSchema for CriteriaDoc {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "CriteriaDoc".into()
    }

    fn schema_id() -> std::borrow::Cow<'static, str> {
        concat!(module_path!(), "::CriteriaDoc").into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let properties: serde_json::Map<String, serde_json::Value> = Criterion::ALL
            .iter()
            .map(|c| {
                let description = format!("{} ({})", c.heading(), c.unit());
                let property = serde_json::json!({"type": "number", "description": description});
                (c.key().to_string(), property)
            })
            .collect();
        let required: Vec<&str> = Criterion::ALL.iter().map(|c| c.key()).collect();
        schemars::json_schema!({
            "description": "The criteria of one run (SPEC \u{a7}5), or for M1/M2 criterion by criterion their maxima over the ten models; one number per criterion, keyed in the table's order.",
            "type": "object",
            "properties": properties,
            "required": required,
            "additionalProperties": false,
        })
    }
}

/// One model's score inside a set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ModelScoreDoc {
    /// `m1.1` … `m2.10`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// `M1 #1` … `M2 #10`, for people.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub model_label: ModelLabel,
    /// The run cost K of the model's run; null if the run was not scored.
    pub k: Option<f64>,
    /// The run's criteria; null if the run was not scored.
    pub criteria: Option<CriteriaDoc>,
}

/// One model set's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SetDoc {
    /// The set's cost (K_nom, K1 or K2); null if a run of the set was not scored.
    pub k: Option<f64>,
    /// For M1/M2, criterion by criterion the maximum over the ten models.
    pub criteria: Option<CriteriaDoc>,
    /// What each criterion adds to k, `0.702 · α · e` (they sum to k up to rounding).
    pub contributions: Option<CriteriaDoc>,
    /// Each criterion's share of k (its contribution over k).
    pub shares: Option<CriteriaDoc>,
    /// Criterion by criterion in table order, the run `criteria` took its figure from and when
    /// it happened there; null if a run of the set was not scored.
    pub worst_runs: Option<Vec<WorstRunDoc>>,
    /// For M1/M2, every model in table order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<Vec<ModelScoreDoc>>,
}

/// Where a set's figure of one criterion came from: the model whose run gave it (for M1/M2
/// the maximum over the ten; the first in table order among equals) and when, on the
/// benchmark's clock (a secret schedule's pauses do not show).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct WorstRunDoc {
    /// `e1` … `t_rms`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Criterion>")]
    pub criterion: Criterion,
    /// The run's model key (`nom`, `m1.3`, …).
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// Its label (`M_nom`, `M1 #3`, …), for people.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub model_label: ModelLabel,
    /// When the figure starts, s: a peak-to-peak's first extreme, a settling time's window
    /// start, T_MAX's peak, T_RMS's 0.
    pub from_s: f64,
    /// When it ends, s: a peak-to-peak's second extreme, the instant the tool settled, T_MAX's
    /// peak again, T_RMS's 55.
    pub to_s: f64,
}

impl WorstRunDoc {
    fn of(score: &SetScore) -> Option<Vec<WorstRunDoc>> {
        let worst_at = score.worst_at.as_ref()?;
        Some(
            Criterion::ALL
                .iter()
                .zip(worst_at)
                .map(|(&criterion, w)| WorstRunDoc {
                    criterion,
                    model: ModelKey(w.model),
                    model_label: ModelLabel(w.model),
                    from_s: w.span.from_s,
                    to_s: w.span.to_s,
                })
                .collect(),
        )
    }
}

/// The score of each model set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SetsDoc {
    /// R1 on M_nom: K_nom.
    pub nom: SetDoc,
    /// R2 on M_nom, when R2 is not R1 (a requirement, not in the cost).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r2_nom: Option<SetDoc>,
    /// R2 on the ten models of M1: K1.
    pub m1: SetDoc,
    /// R2 on the ten models of M2: K2.
    pub m2: SetDoc,
}

/// A requirement of SPEC §6 with its measured figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RequirementDoc {
    /// `ts1`..`ts4`, `t_noise`, `stable`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<RequirementKind>")]
    pub name: RequirementKind,
    /// `R1`, `R2` or `R1=R2`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// What it covers: `M_nom`, `M1`, `M2`, `M_nom, loop gain x2.5`, `M_nom, delay x4`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Scope>")]
    pub scope: Scope,
    /// The model with the worst figure, by key (`nom`, `m1.3`, …).
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// Its label (`M_nom`, `M1 #3`, …), for people.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub model_label: ModelLabel,
    /// The worst figure is below the limit.
    pub passed: bool,
    /// The worst figure (s, Nm, or mm of sustained oscillation); null if a run gave none.
    pub value: Option<f64>,
    /// The figure must be below this.
    pub limit: f64,
    /// Why, in words: for `stable`, the stability of the run named by `model`.
    pub detail: Option<String>,
}

impl From<&Requirement> for RequirementDoc {
    fn from(r: &Requirement) -> Self {
        RequirementDoc {
            name: r.kind,
            controller: r.controller,
            scope: r.scope,
            model: ModelKey(r.model),
            model_label: ModelLabel(r.model),
            passed: r.passed,
            value: r.value,
            limit: r.limit,
            detail: r.detail.clone(),
        }
    }
}

/// Fuel per call of `step` (WebAssembly controllers only): the measurable complexity.
///
/// Counted at the benchmark's samples: on the standard schedule every call, on a secret one
/// the calls at its pauses' samples left out, since their number is the pauses' length (the
/// reveal document gives the fuel over every call, [`FuelDoc::every_call`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct FuelDoc {
    /// Mean fuel per call of `step` at the benchmark's samples.
    pub mean_per_step: f64,
    /// The most fuel one call of `step` used (any call: one call's fuel is the controller's
    /// alone).
    pub max_per_step: u64,
    /// Calls of `step` counted at the benchmark's samples (110 001 a completed run and its
    /// noise-free companion, on every schedule).
    pub steps: u64,
}

impl From<StepCost> for FuelDoc {
    /// At the benchmark's samples: what a result publishes.
    fn from(c: StepCost) -> Self {
        FuelDoc { mean_per_step: c.benchmark_mean_fuel(), max_per_step: c.max_fuel, steps: c.benchmark_steps() }
    }
}

impl FuelDoc {
    /// Over every call, a secret schedule's pauses included: what only its reveal publishes.
    pub fn every_call(c: StepCost) -> Self {
        FuelDoc { mean_per_step: c.mean_fuel(), max_per_step: c.max_fuel, steps: c.steps }
    }
}

/// Fuel per step of each controller; null for a built-in (native) controller.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct FuelByController {
    /// R1's fuel.
    pub r1: Option<FuelDoc>,
    /// R2's fuel (when R2 is R1, its runs as R2).
    pub r2: Option<FuelDoc>,
}

/// Why an entry was disqualified: which controller failed where, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct DisqualifiedDoc {
    /// `R1`, `R2` or `R1=R2`; null when the entry could not be loaded at all (verdict
    /// `not_judged`).
    #[serde(with = "keyed::option")]
    #[schemars(schema_with = "keyed::option_schema::<Roles>")]
    pub controller: Option<Roles>,
    /// The run's model key (`nom`, `m1.3`, …); null when the entry could not be loaded.
    #[serde(with = "keyed::option")]
    #[schemars(schema_with = "keyed::option_schema::<ModelKey>")]
    pub run: Option<ModelKey>,
    /// The sample at which the controller failed, if it failed during a run.
    pub sample: Option<usize>,
    /// One line, naming the cause.
    pub reason: String,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunEnded {
    /// All 110 001 samples simulated.
    Completed,
    /// The plant's state became non-finite or the tool ran away.
    Diverged,
    /// The controller failed (the entry is disqualified).
    ControllerFailed,
}

/// One run as listed in a result document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RunDoc {
    /// `nom`, `m1.1` … `m2.10`, `nom.gain_x2.5`, `nom.delay_x4`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// Its label (`M_nom`, `M1 #1`, `M_nom, loop gain x2.5`, …), for people.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub model_label: ModelLabel,
    /// The controller that ran: `R1`, `R2` or `R1=R2`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// How the run ended.
    pub ended: RunEnded,
    /// The run completed and shows no sustained oscillation.
    pub stable: bool,
    /// One line: stable, limit cycle, diverged, or unknown.
    pub stability: String,
    /// Smallest peak-to-peak z over the last three one-second windows, mm.
    pub sustained_oscillation_mm: Option<f64>,
    /// What the stability verdict was decided on; null when the run did not complete.
    pub stability_evidence: Option<StabilityEvidenceDoc>,
    /// The run cost K; null if the run was not scored.
    pub k: Option<f64>,
}

/// The evidence of a run's stability verdict: the rest checks of its noise-free companion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct StabilityEvidenceDoc {
    /// The checks ran on a separate noise-free companion run (the judged run had noise);
    /// false: on the judged run itself.
    pub companion: bool,
    /// The quiet tail (the last 2 s of the run).
    pub quiet_tail: RestCheckDoc,
    /// The first quiet interval in which the loop did not come to rest; null if none.
    pub failed: Option<RestCheckDoc>,
}

/// Whether the noise-free loop came to rest in one interval of constant disturbances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RestCheckDoc {
    /// The interval in which both disturbances are constant, s.
    pub quiet_interval_s: [f64; 2],
    /// The part checked (its last 2 s, four 0.5 s windows), s on the benchmark's clock.
    /// Absent when a secret schedule's pause falls inside it (the pause would shrink it by its
    /// own length): it is then the run's last 2 s before the event at the interval's end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checked_s: Option<[f64; 2]>,
    /// Samples of the last window with the torque at the ±20 Nm clamp.
    pub clamped_samples: usize,
    /// `held_by_clamp` or `sustained:<signal>` (e.g. `sustained:motor_torque_nm`); null: at rest.
    pub failure: Option<String>,
    pub tool_position_mm: SignalRestDoc,
    pub motor_torque_nm: SignalRestDoc,
    pub motor_angle_rad: SignalRestDoc,
    pub gear_deflection_rad: SignalRestDoc,
}

/// One signal's oscillation in a rest check, in the unit its name gives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SignalRestDoc {
    /// Peak-to-peak over the last window.
    pub peak_to_peak: f64,
    /// Peak-to-peak over the first window.
    pub first_peak_to_peak: f64,
    /// The last window's peak-to-peak is under half the first's (or zero).
    pub decaying: bool,
    /// Frequency of the oscillation in the last window, from its crossings of the mean, Hz.
    pub frequency_hz: Option<f64>,
    /// A sustained (not decaying) oscillation above this makes the run unstable.
    pub limit: f64,
}

impl From<&armbench_core::stability::RestCheck> for RestCheckDoc {
    fn from(r: &armbench_core::stability::RestCheck) -> Self {
        use armbench_core::stability::{RestFailure, Signal};
        let signal = |s: Signal| {
            let x = r.signal(s);
            SignalRestDoc {
                peak_to_peak: x.peak_to_peak,
                first_peak_to_peak: x.first_peak_to_peak,
                decaying: x.decaying(),
                frequency_hz: x.frequency_hz,
                limit: x.limit,
            }
        };
        RestCheckDoc {
            quiet_interval_s: [r.quiet_interval_s.0, r.quiet_interval_s.1],
            checked_s: r.benchmark_checked_s.map(|(from, to)| [from, to]),
            clamped_samples: r.clamped_samples,
            failure: r.failure.map(|f| match f {
                RestFailure::HeldByClamp => "held_by_clamp".to_string(),
                RestFailure::Sustained(s) => format!("sustained:{}", s.key()),
            }),
            tool_position_mm: signal(Signal::ToolPosition),
            motor_torque_nm: signal(Signal::MotorTorque),
            motor_angle_rad: signal(Signal::MotorAngle),
            gear_deflection_rad: signal(Signal::GearDeflection),
        }
    }
}

impl From<&armbench_core::stability::StabilityEvidence> for StabilityEvidenceDoc {
    fn from(e: &armbench_core::stability::StabilityEvidence) -> Self {
        StabilityEvidenceDoc {
            companion: e.companion,
            quiet_tail: e.tail().into(),
            failed: e.rest.iter().find(|r| r.failure.is_some()).map(RestCheckDoc::from),
        }
    }
}

impl From<&RunResult> for RunDoc {
    fn from(r: &RunResult) -> Self {
        RunDoc {
            model: ModelKey(r.model),
            model_label: ModelLabel(r.model),
            controller: r.roles,
            ended: match r.end {
                RunEnd::Completed => RunEnded::Completed,
                RunEnd::Diverged { .. } => RunEnded::Diverged,
                RunEnd::ControllerFailed { .. } => RunEnded::ControllerFailed,
            },
            stable: r.stability.is_stable(),
            stability: r.stability.to_string(),
            sustained_oscillation_mm: r.stability.tool_tail_mm(),
            stability_evidence: r.stability.evidence().map(StabilityEvidenceDoc::from),
            k: r.criteria.map(|c| c.cost()),
        }
    }
}

/// Where a controller came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ModuleDoc {
    /// `builtin:pid`, or the module's path as given.
    pub source: String,
    /// SHA-256 of the module's bytes (hex); null for built-in controllers.
    pub sha256: Option<String>,
}

/// What was judged.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct EntryDoc {
    /// The entry's name.
    pub name: String,
    /// The team that sent it in.
    #[serde(default)]
    pub team: Option<String>,
    /// Where the controller's source can be read.
    #[serde(default)]
    pub source_url: Option<String>,
    /// The controller judged as R1.
    pub r1: ModuleDoc,
    /// The controller judged as R2.
    pub r2: ModuleDoc,
    /// R1 and R2 are one controller (`R1=R2`).
    pub same_controller: bool,
    /// SHA-256 of the entry's manifest (`entry.json`) as judged; null outside a batch or when
    /// the manifest could not be read.
    #[serde(default)]
    pub manifest_sha256: Option<String>,
    /// When the entry was submitted, as its manifest says (RFC 3339, UTC); null when it does
    /// not say. Orders exact ties and tells an original from its copy.
    #[serde(default)]
    pub submitted_at: Option<SubmittedAt>,
}

impl EntryDoc {
    /// The entry of a one-off judgement (`armbench judge`, the Python package): no manifest,
    /// named after its controllers' sources as the report names it.
    /// The sources are paths as given, which may hold anything: they are
    /// [sanitised](sanitise::one_line) and bounded like a batch entry's.
    pub fn judged(r1: ModuleDoc, r2: ModuleDoc, same_controller: bool) -> Self {
        let mut entry = EntryDoc {
            name: String::new(),
            team: None,
            source_url: None,
            r1,
            r2,
            same_controller,
            manifest_sha256: None,
            submitted_at: None,
        };
        entry.bound_texts();
        entry.name = if same_controller {
            format!("{} as R1 and R2", entry.r1.source)
        } else {
            format!("R1 {}, R2 {}", entry.r1.source, entry.r2.source)
        };
        entry
    }

    /// Longest name: a batch entry's is its manifest's (at most
    /// [`MAX_NAME_CHARS`](sanitise::MAX_NAME_CHARS)), a one-off judgement's names its two
    /// sources.
    pub const MAX_NAME_CHARS: usize = 2 * sanitise::MAX_FRAGMENT_CHARS + "R1 , R2 ".len();

    /// The most characters of the entry's own text this document part holds.
    pub const MAX_TEXT_CHARS: usize = Self::MAX_NAME_CHARS
        + sanitise::MAX_NAME_CHARS // team
        + sanitise::MAX_URL_CHARS
        + 2 * sanitise::MAX_FRAGMENT_CHARS; // the two sources

    /// Every text of the entry [sanitised](sanitise::one_line) and cut to its bound; a text
    /// within its bound and already one line is left as it is.
    pub fn bound_texts(&mut self) {
        let bound = |text: &mut String, max_chars: usize| {
            if !sanitise::is_one_line(text, max_chars) {
                *text = sanitise::one_line(text, max_chars);
            }
        };
        bound(&mut self.name, Self::MAX_NAME_CHARS);
        if let Some(team) = &mut self.team {
            bound(team, sanitise::MAX_NAME_CHARS);
        }
        if let Some(url) = &mut self.source_url {
            bound(url, sanitise::MAX_URL_CHARS);
        }
        bound(&mut self.r1.source, sanitise::MAX_FRAGMENT_CHARS);
        bound(&mut self.r2.source, sanitise::MAX_FRAGMENT_CHARS);
    }
}

/// How the entry was judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct OptionsDoc {
    /// The benchmark's measurement noise was on.
    pub noise: bool,
    /// How the plant was integrated between samples: `exact` (exact per gear-spring segment,
    /// the default) or `rk4` (the cross-check). Results of different integrators differ in the
    /// last digits and are never reused for each other.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<armbench_core::evaluation::Integrator>")]
    pub integrator: armbench_core::evaluation::Integrator,
    /// Integration steps per sample: RK4's sub-steps, or 1 for the exact integrator.
    pub substeps: usize,
    /// The measurement noise's seed: 2004 is the benchmark's own sequence; results judged on
    /// another seed are not comparable with the leaderboard's and are never reused for them.
    /// Null on a secret scenario, whose seed is the secret's and not for publication.
    pub noise_seed: Option<u64>,
    /// The entry was audited (the result has an `audit`).
    #[serde(default)]
    pub audit: bool,
    /// Noise seeds of the noise spread (0: none; the result has a `noise_spread` from 2 on).
    #[serde(default)]
    pub seeds: usize,
    /// The linear analysis was done (the result's `controllers` and `margins`); false in the
    /// cost-only mode (`armbench judge --fast`), whose runs, costs and verdict are the same. A
    /// batch never reuses a result judged without it for one with it.
    #[serde(default = "margins_by_default")]
    pub margins: bool,
}

/// Documents from before the option was recorded were all judged with the linear analysis.
fn margins_by_default() -> bool {
    true
}

impl From<JudgeOptions> for OptionsDoc {
    /// The options of the standard scenario that change results (keeping traces does not).
    fn from(o: JudgeOptions) -> Self {
        OptionsDoc::of(o, &ScenarioKind::Standard)
    }
}

impl OptionsDoc {
    /// The options that change results, as published for `scenario` (a secret one's seed is
    /// left out).
    pub fn of(o: JudgeOptions, scenario: &ScenarioKind) -> Self {
        OptionsDoc {
            noise: o.noise,
            integrator: o.integrator,
            substeps: o.steps_per_sample(),
            noise_seed: matches!(scenario, ScenarioKind::Standard).then_some(o.noise_seed),
            audit: o.audit,
            seeds: if o.seeds >= 2 { o.seeds } else { 0 },
            margins: o.margins,
        }
    }
}

/// The scenario a result was judged on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ScenarioDoc {
    /// `standard` (the published schedule and noise) or `secret` (the organisers' secret
    /// schedule and noise, see docs/integrity.md).
    #[schemars(regex(pattern = "^(standard|secret)$"))]
    pub kind: String,
    /// SHA-256 of the secret (hex), published by the organisers before the deadline; null on
    /// the standard scenario. Nothing else of the secret is recorded.
    pub commitment_sha256: Option<String>,
}

impl ScenarioDoc {
    pub fn of(kind: &ScenarioKind) -> Self {
        ScenarioDoc {
            kind: kind.key().into(),
            commitment_sha256: match kind {
                ScenarioKind::Standard => None,
                ScenarioKind::Secret { commitment_sha256 } => Some(commitment_sha256.clone()),
            },
        }
    }

    pub fn standard() -> Self {
        Self::of(&ScenarioKind::Standard)
    }
}

impl Default for ScenarioDoc {
    fn default() -> Self {
        Self::standard()
    }
}

/// One test of the audit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct AuditTestDoc {
    /// `schedule_paired` (K_total with pauses before the phases and the same noise, against the
    /// standard run) or `noise_seeds` (the standard K_total against other noise seeds).
    pub name: String,
    pub passed: bool,
    /// The figure, a fraction of K_total; null when a run did not complete (the test fails).
    pub value: Option<f64>,
    /// The figure must not exceed this.
    pub limit: f64,
    /// The figures behind it, in words.
    pub detail: String,
}

/// The audit for knowledge of the schedule or the noise (`--audit`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct AuditDoc {
    /// A test failed: for the organisers to review, with the figures. Never part of the verdict.
    pub flagged: bool,
    /// `secret` when the audit's schedules and seeds came from the organisers' secret, `public`
    /// when from the public key (which anyone can compute).
    #[schemars(regex(pattern = "^(secret|public)$"))]
    pub key: String,
    pub tests: Vec<AuditTestDoc>,
}

impl AuditDoc {
    pub fn of(audit: &armbench_core::audit::Audit, scenario: &ScenarioKind) -> Self {
        AuditDoc {
            flagged: audit.flagged,
            key: match scenario {
                ScenarioKind::Standard => "public".into(),
                ScenarioKind::Secret { .. } => "secret".into(),
            },
            tests: audit
                .tests
                .iter()
                .map(|t| AuditTestDoc {
                    name: t.name.into(),
                    passed: t.passed,
                    value: t.value,
                    limit: t.limit,
                    detail: t.detail.clone(),
                })
                .collect(),
        }
    }
}

/// A figure's spread over noise seeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SpreadDoc {
    /// Seeds.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Where one more seed's figure falls with 95 % probability (Student's t prediction
    /// interval), `[low, high]`.
    pub interval: [f64; 2],
}

impl From<Spread> for SpreadDoc {
    fn from(s: Spread) -> Self {
        SpreadDoc { n: s.n, mean: s.mean, std: s.std, min: s.min, max: s.max, interval: [s.interval.0, s.interval.1] }
    }
}

/// The costs over more noise seeds (`--seeds N`): how much of the score is luck.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct NoiseSpreadDoc {
    /// The seeds, in order (the same for every entry of a batch, so that entries pair up).
    pub seeds: Vec<u64>,
    /// Null when some seed's runs did not all complete.
    pub k_total: Option<SpreadDoc>,
    pub k_nom: Option<SpreadDoc>,
    pub k1: Option<SpreadDoc>,
    pub k2: Option<SpreadDoc>,
    /// K_total on each seed, in the seeds' order (null where a run did not complete).
    pub k_total_per_seed: Vec<Option<f64>>,
}

impl From<&NoiseSpread> for NoiseSpreadDoc {
    fn from(s: &NoiseSpread) -> Self {
        NoiseSpreadDoc {
            seeds: s.seeds.clone(),
            k_total: s.k_total.map(SpreadDoc::from),
            k_nom: s.k_nom.map(SpreadDoc::from),
            k1: s.k1.map(SpreadDoc::from),
            k2: s.k2.map(SpreadDoc::from),
            k_total_per_seed: s.costs.iter().map(|c| c.k_total).collect(),
        }
    }
}

impl keyed::Keyed for armbench_core::evaluation::Integrator {
    const WHAT: &'static str = "an integrator";
    fn all() -> Vec<Self> {
        Self::ALL.to_vec()
    }
    fn to_key(&self) -> String {
        self.key().into()
    }
    fn from_key(key: &str) -> Option<Self> {
        Self::from_key(key)
    }
}

/// Everything a result depends on, as recorded in it: a stored result whose inputs are the
/// current ones is the result the judge would produce now. Anything else (thread count, the
/// folders' locations, other entries, whether traces are kept) changes no result.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ResultInputs {
    /// [`SCORING_REVISION`] of the judge that produced it.
    pub scoring_revision: u32,
    /// The options that change results.
    pub options: OptionsDoc,
    /// The scenario (a secret one by its commitment).
    #[serde(default)]
    pub scenario: ScenarioDoc,
    /// SHA-256 of the manifest, when judged from one.
    pub manifest_sha256: Option<String>,
    /// SHA-256 of R1's and R2's modules; null for built-in controllers.
    pub r1_sha256: Option<String>,
    pub r2_sha256: Option<String>,
}

impl ResultInputs {
    /// The inputs of judging `entry` now with `options` on `scenario`.
    pub fn of(entry: &EntryDoc, options: OptionsDoc, scenario: ScenarioDoc) -> Self {
        ResultInputs {
            scoring_revision: SCORING_REVISION,
            options,
            scenario,
            manifest_sha256: entry.manifest_sha256.clone(),
            r1_sha256: entry.r1.sha256.clone(),
            r2_sha256: entry.r2.sha256.clone(),
        }
    }

    /// Every input is known (a batch entry whose manifest and modules were read and hashed):
    /// only then may a result be reused.
    pub fn complete(&self) -> bool {
        self.manifest_sha256.is_some() && self.r1_sha256.is_some() && self.r2_sha256.is_some()
    }
}

/// The result of judging one entry (`armbench judge --json`, and one file per entry in a batch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ResultDoc {
    /// Always `armbench-result/v6` ([`RESULT_SCHEMA`]).
    #[schemars(extend("const" = RESULT_SCHEMA))]
    pub schema: String,
    /// The judge's version ([`JUDGE_VERSION`]).
    pub judge_version: String,
    /// The revision of the scoring that produced this result ([`SCORING_REVISION`]); a
    /// batch re-judges results of another revision.
    pub scoring_revision: u32,
    /// What was judged.
    pub entry: EntryDoc,
    /// How it was judged.
    pub options: OptionsDoc,
    /// The scenario it was judged on: `standard`, or `secret` with the secret's commitment.
    pub scenario: ScenarioDoc,
    /// `valid`, `requirement_missed`, `disqualified` or `not_judged`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Verdict>")]
    pub verdict: Verdict,
    /// Judged to the end and every requirement met (the verdict is `valid`).
    pub valid: bool,
    /// Why the entry was disqualified; null if it was not.
    pub disqualified: Option<DisqualifiedDoc>,
    /// R1's cost on M_nom; null if it could not be scored.
    pub k_nom: Option<f64>,
    /// R2's cost on M1 (the maximum criteria over its ten models); null if not scored.
    pub k1: Option<f64>,
    /// R2's cost on M2 (the maximum criteria over its ten models); null if not scored.
    pub k2: Option<f64>,
    /// `0.6 K_nom + 1.0 K1 + 0.3 K2`; present even when a requirement is missed (then it does
    /// not rank), null when a set could not be scored.
    pub k_total: Option<f64>,
    /// The score of each model set.
    pub sets: SetsDoc,
    /// Every requirement of SPEC §6 with its figure.
    pub requirements: Vec<RequirementDoc>,
    /// Fuel per step of WebAssembly controllers.
    pub fuel: FuelByController,
    /// Every run, in the order judged.
    pub runs: Vec<RunDoc>,
    /// Each controller as the linear analysis identified it (one entry when R1 = R2).
    pub controllers: Vec<ControllerDoc>,
    /// The loop margins of SPEC §9, one row per controller, model and gear-spring slope (for
    /// R1 its three runs on M_nom, for R2 every model). Reported, not part of the verdict.
    pub margins: Vec<MarginDoc>,
    /// With `--audit`: the audit for knowledge of the schedule or the noise; null otherwise or
    /// when the entry has no K_total.
    pub audit: Option<AuditDoc>,
    /// With `--seeds N`: the costs over N more noise seeds; null otherwise.
    pub noise_spread: Option<NoiseSpreadDoc>,
    /// The organisers' example PID judged alike (same scenario and options), and how this
    /// entry differs from it; null when not judged alongside (or the entry has no scores).
    pub versus_example_pid: Option<VersusDoc>,
    /// The fingerprint of the torque of every judged run (hex): SHA-256 over, run by run in
    /// the order of `runs`, the SHA-256 of the run's clamped torque, each sample's `f64` bits
    /// little-endian. Two entries with the same fingerprint gave the same torque in every run,
    /// bit for bit. Null when the entry was disqualified or not judged, or judged cost-only
    /// (`judge --fast`).
    #[serde(default)]
    pub torque_fingerprint_sha256: Option<String>,
}

/// How an entry's costs differ from the example PID's, judged on the same scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct VersusDoc {
    /// The example PID's costs.
    pub example_k_nom: Option<f64>,
    pub example_k1: Option<f64>,
    pub example_k2: Option<f64>,
    pub example_k_total: Option<f64>,
    /// This entry's K_total minus the example's (negative: better).
    pub delta_k_total: Option<f64>,
    /// Per set, this entry's contribution `0.702 · weight · value` minus the example's,
    /// criterion by criterion (negative: better); null where either set has no score.
    pub delta_contributions: VersusSetsDoc,
    /// Per set, the example's own contributions `0.702 · weight · value`, criterion by
    /// criterion (they add up to its set's K); null where the example's set has no score.
    /// Absent in a document of an older judge.
    #[serde(default)]
    pub example_contributions: VersusSetsDoc,
}

/// [`VersusDoc::delta_contributions`] and [`VersusDoc::example_contributions`] per set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct VersusSetsDoc {
    pub nom: Option<CriteriaDoc>,
    pub m1: Option<CriteriaDoc>,
    pub m2: Option<CriteriaDoc>,
}

impl VersusDoc {
    /// `entry` against `example`; `None` when the entry has no score at all.
    pub fn of(entry: &Evaluation, example: &Evaluation) -> Option<VersusDoc> {
        entry.k_nom()?;
        let delta = |a: &SetScore, b: &SetScore| -> Option<CriteriaDoc> {
            let (a, b) = (a.worst?.contributions(), b.worst?.contributions());
            let mut d = a;
            for c in Criterion::ALL {
                d[c] = a[c] - b[c];
            }
            Some(CriteriaDoc(d))
        };
        let contributions = |s: &SetScore| Some(CriteriaDoc(s.worst?.contributions()));
        Some(VersusDoc {
            example_k_nom: example.k_nom(),
            example_k1: example.k1(),
            example_k2: example.k2(),
            example_k_total: example.k_total(),
            delta_k_total: entry.k_total().zip(example.k_total()).map(|(a, b)| a - b),
            delta_contributions: VersusSetsDoc {
                nom: delta(&entry.nominal, &example.nominal),
                m1: delta(&entry.m1, &example.m1),
                m2: delta(&entry.m2, &example.m2),
            },
            example_contributions: VersusSetsDoc {
                nom: contributions(&example.nominal),
                m1: contributions(&example.m1),
                m2: contributions(&example.m2),
            },
        })
    }
}

/// A controller identified from its response to probes of fresh instances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ControllerDoc {
    /// `R1`, `R2` or `R1=R2`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// `linear`, `not_linear`, `not_identified` or `failed`.
    pub identification: String,
    /// The controller is linear and time-invariant near rest, as far as the probes show.
    pub linear: bool,
    /// Why it is not linear or not identified, in words; null when identified.
    pub reason: Option<String>,
    /// The identified model from y to u at 0.5 ms, `x+ = A x + B y`, `u = C x + D y`; null
    /// when not identified.
    pub state_space: Option<StateSpaceDoc>,
    /// The model's impulse-response error relative to the measured one.
    pub fit_error: Option<f64>,
}

/// A discrete state-space model (row-major `a`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct StateSpaceDoc {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub d: f64,
}

impl StateSpaceDoc {
    pub fn of(m: &armbench_core::identification::DiscreteStateSpace) -> Self {
        let n = m.order();
        StateSpaceDoc {
            a: (0..n).map(|i| (0..n).map(|j| m.a[(i, j)]).collect()).collect(),
            b: m.b.iter().copied().collect(),
            c: m.c.iter().copied().collect(),
            d: m.d,
        }
    }

    /// Back to the core's model (for plots).
    pub fn to_model(&self) -> armbench_core::identification::DiscreteStateSpace {
        use nalgebra::{DMatrix, DVector, RowDVector};
        let n = self.b.len();
        armbench_core::identification::DiscreteStateSpace::new(
            DMatrix::from_fn(n, n, |i, j| self.a[i][j]),
            DVector::from_column_slice(&self.b),
            RowDVector::from_row_slice(&self.c),
            self.d,
        )
    }
}

/// The loop margins of one controller on one model frozen at one gear-spring slope (SPEC §9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct MarginDoc {
    /// `R1`, `R2` or `R1=R2`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// `nom`, `m1.3`, `nom.gain_x2.5`, …
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// Its label (`M_nom`, `M1 #3`, `M_nom, loop gain x2.5`, …), for people.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub model_label: ModelLabel,
    /// The slope the gear spring was frozen at, Nm/rad.
    pub spring_slope_nm_per_rad: f64,
    /// The controller was identified as linear; if not, every figure is null.
    pub linear: bool,
    /// Every eigenvalue of the frozen-slope closed loop is inside the unit circle; null when
    /// not linear.
    pub closed_loop_stable: Option<bool>,
    /// The smallest gain factor above 1 that makes the loop reach -1; null: none (infinite),
    /// not linear, or the closed loop is unstable.
    pub gain_margin: Option<f64>,
    /// The smallest phase margin over the gain crossings, degrees.
    pub phase_margin_deg: Option<f64>,
    /// Extra delay the loop tolerates, s.
    pub delay_margin_s: Option<f64>,
    /// `max |1 / (1 + L)|`.
    pub sensitivity_peak: Option<f64>,
    /// Where the phase margin is taken, Hz.
    pub gain_crossover_hz: Option<f64>,
    /// Where the gain margin is taken, Hz.
    pub phase_crossover_hz: Option<f64>,
}

impl MarginDoc {
    /// The row of a linear controller's margins on one model frozen at one slope.
    pub fn of(controller: Roles, model: armbench_core::model::ModelId, m: &armbench_core::margins::LoopMargins) -> Self {
        MarginDoc {
            controller,
            model: ModelKey(model),
            model_label: ModelLabel(model),
            spring_slope_nm_per_rad: m.spring_slope_nm_per_rad,
            linear: true,
            closed_loop_stable: Some(m.closed_loop_stable),
            gain_margin: m.gain_margin,
            phase_margin_deg: m.phase_margin_deg,
            delay_margin_s: m.delay_margin_s,
            sensitivity_peak: m.sensitivity_peak,
            gain_crossover_hz: m.gain_crossover_hz,
            phase_crossover_hz: m.phase_crossover_hz,
        }
    }
}

fn analysis_docs(evaluation: &Evaluation) -> (Vec<ControllerDoc>, Vec<MarginDoc>) {
    use armbench_core::identification::Identification;
    use armbench_core::linearisation::LinearPlant;
    let mut controllers = Vec::new();
    let mut margins = Vec::new();
    for (roles, analysis) in &evaluation.analysis {
        let (identification, reason) = match &analysis.identification {
            Identification::Linear(_) => ("linear", None),
            Identification::NotLinear { reason } => ("not_linear", Some(reason.clone())),
            Identification::NotIdentified { reason } => ("not_identified", Some(reason.clone())),
            // A fault quotes the module (a trap names its function by the name section's text).
            Identification::Failed(fault) => ("failed", Some(fault.to_string())),
        };
        let reason = reason.map(|r| sanitise::one_line(&r, sanitise::MAX_REASON_CHARS));
        let identified = match &analysis.identification {
            Identification::Linear(c) => Some(c),
            _ => None,
        };
        controllers.push(ControllerDoc {
            controller: *roles,
            identification: identification.into(),
            linear: identified.is_some(),
            reason,
            state_space: identified.map(|c| StateSpaceDoc::of(&c.model)),
            fit_error: identified.map(|c| c.fit_error),
        });
        if identified.is_some() {
            margins.extend(analysis.margins.iter().map(|row| MarginDoc::of(*roles, row.model, &row.margins)));
        } else {
            // Not linear: the rows are there, saying so, instead of numbers.
            let models: Vec<armbench_core::model::ModelId> = match roles {
                Roles::Only(armbench_core::evaluation::ControllerRole::R1) => {
                    evaluation.runs.iter().filter(|r| r.roles == *roles).map(|r| r.model).collect()
                }
                _ => armbench_core::model::ModelId::all().collect(),
            };
            for model in models {
                for plant in LinearPlant::at_every_slope(&model.parameters()) {
                    margins.push(MarginDoc {
                        controller: *roles,
                        model: ModelKey(model),
                        model_label: ModelLabel(model),
                        spring_slope_nm_per_rad: plant.spring_slope_nm_per_rad,
                        linear: false,
                        closed_loop_stable: None,
                        gain_margin: None,
                        phase_margin_deg: None,
                        delay_margin_s: None,
                        sensitivity_peak: None,
                        gain_crossover_hz: None,
                        phase_crossover_hz: None,
                    });
                }
            }
        }
    }
    (controllers, margins)
}

fn set_doc(score: &SetScore, with_models: bool) -> SetDoc {
    SetDoc {
        k: score.k,
        criteria: score.worst.as_ref().map(CriteriaDoc::from),
        contributions: score.worst.as_ref().map(|c| c.contributions().into()),
        shares: score.worst.as_ref().map(|c| c.shares().into()),
        worst_runs: WorstRunDoc::of(score),
        models: with_models.then(|| {
            armbench_core::model::ModelId::all_of(score.set)
                .into_iter()
                .zip(&score.models)
                .map(|(id, c)| ModelScoreDoc {
                    model: ModelKey(id),
                    model_label: ModelLabel(id),
                    k: c.map(|c| c.cost()),
                    criteria: c.as_ref().map(CriteriaDoc::from),
                })
                .collect()
        }),
    }
}

/// One line per controller of an entry: R1 and R2, or R1=R2.
const MAX_CONTROLLERS: usize = 2;

impl ResultDoc {
    /// The most characters of the entry's own text a result document holds: its entry part,
    /// the reason it was disqualified and the reason each controller was not identified.
    pub const MAX_ENTRY_TEXT_CHARS: usize =
        EntryDoc::MAX_TEXT_CHARS + sanitise::MAX_REASON_CHARS + MAX_CONTROLLERS * sanitise::MAX_REASON_CHARS;

    /// Every text that may quote the entry sanitised and cut to its bound, as the judge writes
    /// them: for a document read back (a stored result may come from an older judge, or from
    /// elsewhere), before any of it is shown.
    pub fn bound_entry_texts(&mut self) {
        self.entry.bound_texts();
        if let Some(d) = &mut self.disqualified {
            if !sanitise::is_one_line(&d.reason, sanitise::MAX_REASON_CHARS) {
                d.reason = sanitise::one_line(&d.reason, sanitise::MAX_REASON_CHARS);
            }
        }
        for c in &mut self.controllers {
            if let Some(reason) = &mut c.reason {
                if !sanitise::is_one_line(reason, sanitise::MAX_REASON_CHARS) {
                    *reason = sanitise::one_line(reason, sanitise::MAX_REASON_CHARS);
                }
            }
        }
    }

    pub fn new(mut entry: EntryDoc, evaluation: &Evaluation) -> Self {
        entry.bound_texts();
        let (controllers, margins) = analysis_docs(evaluation);
        debug_assert!(controllers.len() <= MAX_CONTROLLERS);
        ResultDoc {
            schema: RESULT_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            scoring_revision: SCORING_REVISION,
            entry,
            options: OptionsDoc::of(evaluation.options, &evaluation.scenario),
            scenario: ScenarioDoc::of(&evaluation.scenario),
            verdict: evaluation.verdict,
            valid: evaluation.valid(),
            disqualified: evaluation.disqualification.as_ref().map(|d| DisqualifiedDoc {
                controller: Some(d.controller),
                run: Some(ModelKey(d.model)),
                sample: d.sample,
                // A trap's message names the module's function (its name section's text).
                reason: sanitise::one_line(&d.to_string(), sanitise::MAX_REASON_CHARS),
            }),
            k_nom: evaluation.k_nom(),
            k1: evaluation.k1(),
            k2: evaluation.k2(),
            k_total: evaluation.k_total(),
            sets: SetsDoc {
                nom: set_doc(&evaluation.nominal, false),
                r2_nom: evaluation.r2_nominal.as_ref().map(|s| set_doc(s, false)),
                m1: set_doc(&evaluation.m1, true),
                m2: set_doc(&evaluation.m2, true),
            },
            requirements: evaluation.requirements.iter().map(RequirementDoc::from).collect(),
            fuel: FuelByController {
                r1: evaluation.fuel_r1.map(FuelDoc::from),
                r2: evaluation.fuel_r2.map(FuelDoc::from),
            },
            runs: evaluation.runs.iter().map(RunDoc::from).collect(),
            controllers,
            margins,
            audit: evaluation.audit.as_ref().map(|a| AuditDoc::of(a, &evaluation.scenario)),
            noise_spread: evaluation.noise_spread.as_ref().map(NoiseSpreadDoc::from),
            versus_example_pid: None,
            torque_fingerprint_sha256: evaluation.torque_fingerprint().map(|f| hex(&f)),
        }
    }

    /// With the comparison against the example PID judged alike (`example`).
    pub fn versus(mut self, evaluation: &Evaluation, example: &Evaluation) -> Self {
        self.versus_example_pid = VersusDoc::of(evaluation, example);
        self
    }

    /// A document for an entry that could not be judged at all (unloadable module, bad
    /// manifest): disqualified, with the reason, so a batch still lists it. The reason quotes
    /// the entry (import names, paths, its manifest): it is made [one line](sanitise::one_line).
    pub fn not_judged(mut entry: EntryDoc, options: OptionsDoc, scenario: ScenarioDoc, reason: String) -> Self {
        entry.bound_texts();
        let reason = sanitise::one_line(&reason, sanitise::MAX_REASON_CHARS);
        let empty = || SetDoc { k: None, criteria: None, contributions: None, shares: None, worst_runs: None, models: None };
        ResultDoc {
            schema: RESULT_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            scoring_revision: SCORING_REVISION,
            entry,
            options,
            scenario,
            verdict: Verdict::NotJudged,
            valid: false,
            disqualified: Some(DisqualifiedDoc {
                controller: None,
                run: None,
                sample: None,
                reason,
            }),
            k_nom: None,
            k1: None,
            k2: None,
            k_total: None,
            sets: SetsDoc { nom: empty(), r2_nom: None, m1: empty(), m2: empty() },
            requirements: Vec::new(),
            fuel: FuelByController::default(),
            runs: Vec::new(),
            controllers: Vec::new(),
            margins: Vec::new(),
            audit: None,
            noise_spread: None,
            versus_example_pid: None,
            torque_fingerprint_sha256: None,
        }
    }

    /// What this result was judged from.
    pub fn inputs(&self) -> ResultInputs {
        ResultInputs {
            scoring_revision: self.scoring_revision,
            ..ResultInputs::of(&self.entry, self.options, self.scenario.clone())
        }
    }

    /// The failed requirements, cause first: each controller and scope whose stability failed,
    /// its stability row before the rows that follow from it, then the failures that stand on
    /// their own ([`armbench_core::evaluation::failed_by_cause`]).
    pub fn failed_requirements_by_cause(&self) -> Vec<&RequirementDoc> {
        armbench_core::evaluation::failed_by_cause(&self.requirements, |r| (r.passed, r.name, r.controller, r.scope))
    }

    /// One line per reason the entry does not rank (empty when valid): the verdict's own line
    /// for a disqualified or not judged entry, then the failed requirements cause first.
    pub fn reasons(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(d) = &self.disqualified {
            // The verdict's own word: an entry that could not be loaded was not judged at all,
            // one whose controller failed in a run was disqualified.
            // Sanitised again: a stored document may come from an older judge.
            let reason = sanitise::one_line(&d.reason, sanitise::MAX_REASON_CHARS);
            out.push(format!("{}: {reason}", self.verdict.label()));
        }
        for r in self.failed_requirements_by_cause() {
            // A failed stability row is explained by its reason, not by the z figure (which
            // may well be below 10 µm: the loop was unstable inside).
            if let (RequirementKind::Stable, Some(detail)) = (r.name, &r.detail) {
                out.push(format!("{} unstable on {} ({}): {detail}", r.controller, r.scope, r.model.0));
                continue;
            }
            let value = r.value.map_or("none".to_string(), |v| format!("{v:.4}"));
            out.push(format!(
                "{} {} on {} ({}): {} not below {}",
                r.controller,
                r.name.key(),
                r.scope,
                r.model.0,
                value,
                r.limit
            ));
        }
        out
    }
}

/// Signals of one run reduced for plotting: per bucket of [`TRACE_BUCKET_SAMPLES`] samples
/// their minimum and maximum, so that peaks survive the reduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RunTraceDoc {
    /// The run's model key, as in the result document's `runs`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// The controller that ran: `R1`, `R2` or `R1=R2`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// Per bucket, the smallest tool position z (mm); null where the bucket has no finite
    /// value (a run that diverged), which a plot draws as a gap.
    pub tool_position_mm_min: Vec<Option<f64>>,
    /// Per bucket, the largest tool position z (mm); null as in `tool_position_mm_min`.
    pub tool_position_mm_max: Vec<Option<f64>>,
    /// Per bucket, the smallest motor torque (Nm); null as in `tool_position_mm_min`.
    pub motor_torque_nm_min: Vec<Option<f64>>,
    /// Per bucket, the largest motor torque (Nm); null as in `tool_position_mm_min`.
    pub motor_torque_nm_max: Vec<Option<f64>>,
}

/// 50 ms buckets: 1101 points per signal, fine enough for a page-wide plot of 55 s.
pub const TRACE_BUCKET_SAMPLES: usize = 100;

/// The plot traces of one entry's runs (one file per entry in a batch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct TracesDoc {
    /// Always `armbench-traces/v3` ([`TRACES_SCHEMA`]).
    #[schemars(extend("const" = TRACES_SCHEMA))]
    pub schema: String,
    /// What the result these traces belong to was judged from (a batch reuses traces only
    /// with a result of the same inputs).
    pub inputs: ResultInputs,
    /// The time of bucket i is `i * bucket_s` (its first sample).
    pub bucket_s: f64,
    /// Every run that kept its trace.
    pub runs: Vec<RunTraceDoc>,
}

/// Per bucket the smallest and the largest value, `None` where that is not finite. A bucket
/// of NaNs folds to ±∞ (`min` and `max` skip a NaN), so it is a gap like an infinite one: the
/// bytes JSON has for them anyway, as a type that says so and a reader that must handle it.
fn envelope(values: &[f64]) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
    let finite = |v: f64| v.is_finite().then_some(v);
    values
        .chunks(TRACE_BUCKET_SAMPLES)
        .map(|c| {
            let (lo, hi) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
            (finite(lo), finite(hi))
        })
        .unzip()
}

impl TracesDoc {
    /// The traces of every run that kept one (see `JudgeOptions::keep_traces`), of a result
    /// judged from `inputs`.
    pub fn new(evaluation: &Evaluation, inputs: ResultInputs) -> Self {
        let runs = evaluation
            .runs
            .iter()
            .filter_map(|r| r.trace.as_ref().map(|t| (r, t)))
            .map(|(r, t): (&RunResult, &Trace)| {
                let (z_min, z_max) = envelope(&t.tool_position_mm);
                let (u_min, u_max) = envelope(&t.motor_torque_nm);
                RunTraceDoc {
                    model: ModelKey(r.model),
                    controller: r.roles,
                    tool_position_mm_min: z_min,
                    tool_position_mm_max: z_max,
                    motor_torque_nm_min: u_min,
                    motor_torque_nm_max: u_max,
                }
            })
            .collect();
        TracesDoc {
            schema: TRACES_SCHEMA.into(),
            inputs,
            bucket_s: TRACE_BUCKET_SAMPLES as f64 * armbench_core::scenario::SAMPLE_TIME_S,
            runs,
        }
    }
}

/// One row of the leaderboard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct LeaderboardRow {
    /// 1, 2, … for valid entries by K_total; null for the rest.
    pub rank: Option<usize>,
    /// The entry's name.
    pub name: String,
    /// The team that sent it in.
    pub team: Option<String>,
    /// As in the result document: `valid`, `requirement_missed`, `disqualified`, `not_judged`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Verdict>")]
    pub verdict: Verdict,
    /// Judged to the end and every requirement met.
    pub valid: bool,
    /// The entry's controller failed or it could not be loaded (it was not judged to the end).
    pub disqualified: bool,
    /// As in the result document.
    pub k_total: Option<f64>,
    /// As in the result document.
    pub k_nom: Option<f64>,
    /// As in the result document.
    pub k1: Option<f64>,
    /// As in the result document.
    pub k2: Option<f64>,
    /// Why the entry does not rank; empty when valid.
    pub reasons: Vec<String>,
    /// SHA-256 of R1's module (hex); null for built-in controllers.
    pub r1_sha256: Option<String>,
    /// SHA-256 of R2's module (hex); null for built-in controllers.
    pub r2_sha256: Option<String>,
    /// Where the controller's source can be read.
    pub source_url: Option<String>,
    /// As in the result document.
    pub fuel: FuelByController,
    /// The entry's id in the batch (its folder name), unique and safe as a file name.
    pub id: String,
    /// The entry's result document, relative to the leaderboard.
    pub result_file: String,
    /// Its plot traces (`TracesDoc`), relative to the leaderboard; null if none were kept.
    pub traces_file: Option<String>,
    /// Names of the requirements and whether each passed, in the result document's order.
    pub requirements: Vec<RequirementBadge>,
    /// The audit's flag (for the organisers to review); null when the entry was not audited.
    pub audit_flagged: Option<bool>,
    /// K_total's spread over the noise seeds; null without `--seeds`.
    pub noise_spread: Option<SpreadDoc>,
    /// The paired comparison with the next ranked entry on the same seeds; null for the last
    /// ranked entry, unranked ones, and without seeds.
    pub tie_with_next: Option<TieDoc>,
    /// When the entry was submitted, as in the result document; null when its manifest does
    /// not say.
    #[serde(default)]
    pub submitted_at: Option<SubmittedAt>,
    /// The id of the earliest-submitted entry whose R1 and R2 modules are byte for byte this
    /// entry's (by their SHA-256), when that is another entry; null otherwise.
    #[serde(default)]
    pub duplicate_of: Option<String>,
    /// The id of the earliest-submitted entry whose every judged run gave this entry's torque
    /// bit for bit (the same `torque_fingerprint_sha256`), when that is another entry; null
    /// otherwise. A mark, not a verdict: two designs may coincide.
    #[serde(default)]
    pub identical_results_to: Option<String>,
}

/// Two neighbouring ranked entries compared seed by seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct TieDoc {
    /// The next entry's id.
    pub next_id: String,
    /// Another noise seed could reverse their order: the 95 % interval of their K_total
    /// difference on one more seed holds 0.
    pub tied: bool,
    /// The spread of `K_total(this) − K_total(next)` over the seeds.
    pub difference: SpreadDoc,
}

/// A requirement of an entry, as the leaderboard shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RequirementBadge {
    /// As in the result document's requirement.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<RequirementKind>")]
    pub name: RequirementKind,
    /// As in the result document's requirement.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Roles>")]
    pub controller: Roles,
    /// As in the result document's requirement.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<Scope>")]
    pub scope: Scope,
    /// As in the result document's requirement.
    pub passed: bool,
}

/// The leaderboard of a batch (`leaderboard.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct LeaderboardDoc {
    /// Always `armbench-leaderboard/v4` ([`LEADERBOARD_SCHEMA`]).
    #[schemars(extend("const" = LEADERBOARD_SCHEMA))]
    pub schema: String,
    /// The judge's version ([`JUDGE_VERSION`]).
    pub judge_version: String,
    /// The scenario every result was judged on (a batch judges all entries on one).
    pub scenario: ScenarioDoc,
    /// Noise seeds of every entry's noise spread (0: none).
    pub seeds: usize,
    /// Duplicates (rows with a `duplicate_of`) were left out of the ranking (`armbench batch
    /// --drop-duplicates`); false: they rank, after their original when tied with it.
    #[serde(default)]
    pub duplicates_dropped: bool,
    /// Every entry, ranked ones first.
    pub entries: Vec<LeaderboardRow>,
}

/// How [`LeaderboardDoc::rank_with`] ranks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RankOptions {
    /// Leave duplicates out of the ranking (they are listed, not ranked, with the reason).
    pub drop_duplicates: bool,
}

/// The entry whose `key` (a module pair, a fingerprint) is `row`'s and that was submitted
/// first, when that is another entry: `order` gives every row's place in submission order.
fn earliest_other<K: PartialEq>(i: usize, keys: &[Option<K>], order: &[usize]) -> Option<usize> {
    let key = keys[i].as_ref()?;
    let first = (0..keys.len()).filter(|&j| keys[j].as_ref() == Some(key)).min_by_key(|&j| order[j])?;
    (first != i).then_some(first)
}

impl LeaderboardRow {
    /// Every text that may quote the entry sanitised and cut to its bound, as the judge writes
    /// them ([`ResultDoc::bound_entry_texts`]), for a leaderboard read back before it is shown.
    pub fn bound_entry_texts(&mut self) {
        let bound = |text: &mut String, max_chars: usize| {
            if !sanitise::is_one_line(text, max_chars) {
                *text = sanitise::one_line(text, max_chars);
            }
        };
        bound(&mut self.name, EntryDoc::MAX_NAME_CHARS);
        if let Some(team) = &mut self.team {
            bound(team, sanitise::MAX_NAME_CHARS);
        }
        if let Some(url) = &mut self.source_url {
            bound(url, sanitise::MAX_URL_CHARS);
        }
        for reason in &mut self.reasons {
            bound(reason, sanitise::MAX_REASON_CHARS);
        }
    }
}

impl LeaderboardDoc {
    /// [`LeaderboardDoc::rank_with`] the default options: duplicates rank, marked.
    pub fn rank(results: &[(String, ResultDoc, bool)]) -> LeaderboardDoc {
        Self::rank_with(results, RankOptions::default())
    }

    /// Ranks judged entries: valid ones by K_total, then those that missed a requirement (by
    /// K_total), then the disqualified and not judged ones. Exact ties go by submission time
    /// (earliest first; entries that give none after those that do), then by id, so that a
    /// copy never ranks above its original and the order never depends on the order of
    /// judging. Marks duplicates and identical results ([`LeaderboardRow::duplicate_of`],
    /// [`LeaderboardRow::identical_results_to`]); with `drop_duplicates`, duplicates of a
    /// valid entry are listed after the ranked ones without a rank.
    /// `results` holds `(id, result, has_traces)`.
    pub fn rank_with(results: &[(String, ResultDoc, bool)], options: RankOptions) -> LeaderboardDoc {
        let mut rows: Vec<LeaderboardRow> = results
            .iter()
            .map(|(id, r, has_traces)| LeaderboardRow {
                rank: None,
                name: sanitise::one_line(&r.entry.name, sanitise::MAX_NAME_CHARS),
                team: r.entry.team.as_deref().map(|t| sanitise::one_line(t, sanitise::MAX_NAME_CHARS)),
                verdict: r.verdict,
                valid: r.valid,
                disqualified: r.disqualified.is_some(),
                k_total: r.k_total,
                k_nom: r.k_nom,
                k1: r.k1,
                k2: r.k2,
                reasons: r.reasons(),
                r1_sha256: r.entry.r1.sha256.clone(),
                r2_sha256: r.entry.r2.sha256.clone(),
                source_url: r.entry.source_url.clone(),
                fuel: r.fuel,
                id: id.clone(),
                result_file: format!("results/{id}.json"),
                traces_file: has_traces.then(|| format!("traces/{id}.json")),
                requirements: r
                    .requirements
                    .iter()
                    .map(|q| RequirementBadge {
                        name: q.name,
                        controller: q.controller,
                        scope: q.scope,
                        passed: q.passed,
                    })
                    .collect(),
                audit_flagged: r.audit.as_ref().map(|a| a.flagged),
                noise_spread: r.noise_spread.as_ref().and_then(|s| s.k_total),
                tie_with_next: None,
                submitted_at: r.entry.submitted_at.clone(),
                duplicate_of: None,
                identical_results_to: None,
            })
            .collect();
        // Submission order: by time, those without one after, then by id (ids are unique).
        let submission = |r: &LeaderboardRow| (r.submitted_at.is_none(), r.submitted_at.clone(), r.id.clone());
        let mut by_submission: Vec<usize> = (0..rows.len()).collect();
        by_submission.sort_by_key(|&i| submission(&rows[i]));
        let mut order = vec![0; rows.len()];
        for (place, &i) in by_submission.iter().enumerate() {
            order[i] = place;
        }
        let modules: Vec<Option<(&String, &String)>> =
            results.iter().map(|(_, r, _)| r.entry.r1.sha256.as_ref().zip(r.entry.r2.sha256.as_ref())).collect();
        let fingerprints: Vec<Option<&String>> =
            results.iter().map(|(_, r, _)| r.torque_fingerprint_sha256.as_ref()).collect();
        for i in 0..rows.len() {
            rows[i].duplicate_of = earliest_other(i, &modules, &order).map(|j| rows[j].id.clone());
            rows[i].identical_results_to = earliest_other(i, &fingerprints, &order).map(|j| rows[j].id.clone());
        }
        let dropped = |r: &LeaderboardRow| {
            options.drop_duplicates && r.duplicate_of.is_some() && r.verdict.ranking_class() == 0
        };
        for row in rows.iter_mut().filter(|r| dropped(r)) {
            let original = row.duplicate_of.as_deref().unwrap_or_default();
            row.reasons.push(format!(
                "duplicate of {original}: R1 and R2 are byte for byte that entry's, submitted earlier \
                 (duplicates are left out of the ranking)"
            ));
        }
        // Dropped duplicates right after the ranked entries, before those that missed a requirement.
        let class = |r: &LeaderboardRow| 2 * r.verdict.ranking_class() + u8::from(dropped(r));
        rows.sort_by(|a, b| {
            class(a)
                .cmp(&class(b))
                .then_with(|| {
                    // NaN never occurs (non-finite runs are not scored); None sorts last.
                    let k = |r: &LeaderboardRow| r.k_total.unwrap_or(f64::INFINITY);
                    k(a).total_cmp(&k(b))
                })
                .then_with(|| submission(a).cmp(&submission(b)))
        });
        for (i, row) in rows.iter_mut().filter(|r| class(r) == 0).enumerate() {
            row.rank = Some(i + 1);
        }
        let spread_of = |id: &str| {
            results.iter().find(|(i, _, _)| i == id).and_then(|(_, r, _)| r.noise_spread.as_ref())
        };
        let ranked = rows.iter().filter(|r| r.rank.is_some()).count();
        for i in 0..ranked.saturating_sub(1) {
            let (this, next) = (spread_of(&rows[i].id), spread_of(&rows[i + 1].id));
            let tie = match (this, next) {
                (Some(a), Some(b)) if a.seeds == b.seeds => {
                    let values = |s: &NoiseSpreadDoc| s.k_total_per_seed.iter().copied().collect::<Option<Vec<f64>>>();
                    match (values(a), values(b)) {
                        (Some(x), Some(y)) => armbench_core::noise_spread::PairedDifference::of(&x, &y).map(|d| TieDoc {
                            next_id: rows[i + 1].id.clone(),
                            tied: d.tied,
                            difference: d.difference.into(),
                        }),
                        _ => None,
                    }
                }
                _ => None,
            };
            rows[i].tie_with_next = tie;
        }
        // One batch, one scenario: the first result's (all carry the same).
        let scenario = results.first().map(|(_, r, _)| r.scenario.clone()).unwrap_or_default();
        let seeds = results.iter().map(|(_, r, _)| r.options.seeds).max().unwrap_or(0);
        LeaderboardDoc {
            schema: LEADERBOARD_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            scenario,
            seeds,
            duplicates_dropped: options.drop_duplicates,
            entries: rows,
        }
    }
}

/// An entry's manifest, `entry.json` in its folder (read by `armbench batch`). The module paths
/// are relative to the folder and must stay inside it; `r2` left out means R2 is R1.
///
/// ```json
/// {"name": "Notch + PID", "team": "team-x", "r1": "controller.wasm",
///  "source_url": "https://example.org/team-x/controller"}
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EntryManifest {
    /// The entry's name (not blank, at most 100 characters, no control characters).
    #[schemars(length(min = 1, max = 100))]
    pub name: String,
    /// The team that sends it in (not blank, at most 100 characters, no control characters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = 1, max = 100))]
    pub team: Option<String>,
    /// The module judged as R1 (M_nom), relative to the entry's folder.
    #[schemars(length(min = 1))]
    pub r1: String,
    /// The module judged as R2 (M_nom, M1, M2); left out, R1 serves as R2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = 1))]
    pub r2: Option<String>,
    /// Where the controller's source can be read (`https://` or `http://`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(pattern("^https?://"))]
    pub source_url: Option<String>,
    /// When the entry was submitted: RFC 3339 in UTC, `2026-03-01T12:00:00Z` (a fraction of a
    /// second may come before the `Z`). Orders exact ties on the leaderboard, earliest first,
    /// and tells an original from a later copy; entries without it come after those with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(pattern("^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}(\\.[0-9]{1,9})?Z$"))]
    pub submitted_at: Option<String>,
}
