//! Copies on the site: an entry whose modules are byte for byte an earlier-submitted entry's
//! (`duplicate_of`), or whose every run gave an earlier entry's torque bit for bit
//! (`identical_results_to`). Such entries have the same K on every seed, so their order is the
//! submission order, never noise luck, and the site says so instead of calling them tied. An
//! identical result is a mark, not a verdict: two independent designs may coincide.

use std::fmt::Write as _;

use armbench_results::LeaderboardRow;

use crate::html::esc;
use crate::load::LoadedEntry;

/// How an entry repeats an earlier one.
#[derive(Clone, Copy)]
pub enum Repeat<'a> {
    /// R1 and R2 are byte for byte the other entry's.
    Duplicate(&'a LoadedEntry),
    /// Other modules, but every judged run gave the other entry's torque bit for bit.
    Identical(&'a LoadedEntry),
}

impl<'a> Repeat<'a> {
    /// What `row` repeats, found among `all` by id.
    pub fn of(row: &LeaderboardRow, all: &[&'a LoadedEntry]) -> Option<Repeat<'a>> {
        let find = |id: &str| all.iter().copied().find(|e| e.row.id == id);
        match (&row.duplicate_of, &row.identical_results_to) {
            (Some(id), _) => find(id).map(Repeat::Duplicate),
            (None, Some(id)) => find(id).map(Repeat::Identical),
            (None, None) => None,
        }
    }

    fn original(self) -> &'a LoadedEntry {
        match self {
            Repeat::Duplicate(e) | Repeat::Identical(e) => e,
        }
    }

    fn words(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Repeat::Duplicate(_) => (
                "duplicate",
                "duplicate of",
                "its R1 and R2 modules are byte for byte those of an entry before it in submission order",
            ),
            Repeat::Identical(_) => (
                "identical",
                "identical results to",
                "other modules, but every judged run gave the torque of an entry before it in \
                 submission order, bit for bit (a copy with renamed exports or added sections, or two \
                 designs that coincide: a mark for the organisers, not a verdict)",
            ),
        }
    }
}

/// `#1 Original Authors`, or the name alone for an entry without a rank.
fn label(e: &LoadedEntry) -> String {
    match e.row.rank {
        Some(r) => format!("#{r} {}", e.row.name),
        None => e.row.name.clone(),
    }
}

/// Whether two rows gave the same results bit for bit: one repeats the other, or both repeat
/// the same entry. Their K are then equal on every seed.
pub fn same_results(a: &LeaderboardRow, b: &LeaderboardRow) -> bool {
    let root = |r: &LeaderboardRow| -> (String, String) {
        (
            r.duplicate_of.clone().unwrap_or_else(|| r.id.clone()),
            r.identical_results_to.clone().unwrap_or_else(|| r.id.clone()),
        )
    };
    let (a, b) = (root(a), root(b));
    a.0 == b.0 || a.1 == b.1
}

/// The mark beside a repeating entry's name on the ranking; empty for the others.
pub fn badge(row: &LeaderboardRow, all: &[&LoadedEntry], href_prefix: &str) -> String {
    let Some(repeat) = Repeat::of(row, all) else {
        return String::new();
    };
    let (class, words, why) = repeat.words();
    let original = repeat.original();
    // Glyphs the system fonts have (DejaVu included): the site loads no font.
    let mark = if matches!(repeat, Repeat::Duplicate(_)) { "≡" } else { "=" };
    format!(
        " <span class=\"badge copy {class}\" data-{class}-of=\"{id}\" title=\"{}\">{mark} {words} \
         <a href=\"{href_prefix}{id}.html\">{}</a></span>",
        esc(&format!("{why}: {}", original.row.name)),
        esc(&label(original)),
        id = esc(&original.row.id),
    )
}

/// The entry page's lines on copies: what this entry repeats, and which entries repeat it.
pub fn entry_part(e: &LoadedEntry, all: &[&LoadedEntry]) -> String {
    let mut lines = Vec::new();
    if let Some(repeat) = Repeat::of(&e.row, all) {
        let (class, words, why) = repeat.words();
        let original = repeat.original();
        lines.push(format!(
            "<li class=\"{class}\" id=\"repeats\"><b>{}</b> <a href=\"{}.html\">{}</a>: {why}. \
             It ranks after that entry when their K<sub>total</sub> are equal.</li>",
            esc(&capitalised(words)),
            esc(&original.row.id),
            esc(&label(original)),
        ));
    }
    let repeats: Vec<(Repeat<'_>, &LoadedEntry)> = all
        .iter()
        .filter(|o| o.row.id != e.row.id)
        .filter_map(|o| Repeat::of(&o.row, all).map(|r| (r, *o)))
        .filter(|(r, _)| r.original().row.id == e.row.id)
        .collect();
    for (repeat, other) in repeats {
        let (class, words, _) = repeat.words();
        lines.push(format!(
            "<li class=\"{class}\" data-repeated-by=\"{id}\"><a href=\"{id}.html\">{}</a>, later in \
             submission order, is marked <i>{words}</i> this entry.</li>",
            esc(&label(other)),
            id = esc(&other.row.id),
        ));
    }
    if lines.is_empty() {
        return String::new();
    }
    let mut s = String::from("<h3>Copies</h3><ul class=\"copies\">");
    for line in lines {
        let _ = write!(s, "{line}");
    }
    s.push_str("</ul>");
    s
}

fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}
