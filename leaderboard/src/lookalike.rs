//! Names that look alike. A batch stores names in NFC and refuses floods of combining marks
//! (docs/organisers.md, "Names"), but two different names can still look the same: a Cyrillic
//! `а` for a Latin `a`, a digit `1` for an `l`. Such entries are marked on the ranking and on
//! their pages, never refused or reordered: the organisers decide.
//!
//! Two names look alike when they have the same confusable skeleton of Unicode's UTS #39
//! (`unicode_security::skeleton`; the same name twice is the same skeleton too). Teams look
//! alike when their skeletons agree but the spellings differ (one team sends several entries).
//! A name or team that mixes scripts (UTS #39 mixed-script detection) is marked as such.

use std::collections::HashMap;
use std::fmt::Write as _;

use armbench_results::LeaderboardRow;
use unicode_security::{MixedScript, skeleton};

use crate::html::esc;
use crate::load::LoadedEntry;

/// What an entry's name or team looks like among the batch's.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Lookalike {
    /// Ids of the other entries whose names have this one's skeleton, in leaderboard order.
    pub name_like: Vec<String>,
    /// Ids of the other entries whose teams look like this one's but are spelled otherwise.
    pub team_like: Vec<String>,
    /// The name mixes scripts.
    pub mixed_script_name: bool,
    /// The team mixes scripts.
    pub mixed_script_team: bool,
}

fn skeleton_of(text: &str) -> String {
    skeleton(text).collect()
}

/// The marks of every entry, given as `(id, name, team)` in leaderboard order: one skeleton
/// per name and team, so a batch of thousands costs thousands of skeletons, not their pairs.
pub fn marks(rows: &[(&str, &str, Option<&str>)]) -> Vec<Lookalike> {
    let names: Vec<String> = rows.iter().map(|r| skeleton_of(r.1)).collect();
    let teams: Vec<Option<String>> = rows.iter().map(|r| r.2.map(skeleton_of)).collect();
    let mut by_name: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, s) in names.iter().enumerate() {
        by_name.entry(s).or_default().push(i);
    }
    let mut by_team: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, s) in teams.iter().enumerate() {
        if let Some(s) = s {
            by_team.entry(s).or_default().push(i);
        }
    }
    let id = |j: usize| rows[j].0.to_string();
    rows.iter()
        .enumerate()
        .map(|(i, &(_, name, team))| Lookalike {
            name_like: by_name[names[i].as_str()].iter().filter(|&&j| j != i).map(|&j| id(j)).collect(),
            team_like: match (&teams[i], team) {
                (Some(s), Some(team)) => {
                    by_team[s.as_str()].iter().filter(|&&j| rows[j].2 != Some(team)).map(|&j| id(j)).collect()
                }
                _ => Vec::new(),
            },
            mixed_script_name: !name.is_single_script(),
            mixed_script_team: team.is_some_and(|t| !t.is_single_script()),
        })
        .collect()
}

/// [`marks`] of a leaderboard's rows.
pub fn marks_of(rows: &[LeaderboardRow]) -> Vec<Lookalike> {
    let named: Vec<(&str, &str, Option<&str>)> =
        rows.iter().map(|r| (r.id.as_str(), r.name.as_str(), r.team.as_deref())).collect();
    marks(&named)
}

/// `U+0430 U+0456`: the code points of `text` outside ASCII, where a look-alike hides (at
/// most a few, for a tooltip).
fn code_points(text: &str) -> String {
    const SHOWN: usize = 8;
    let points: Vec<String> = text.chars().filter(|c| !c.is_ascii()).map(|c| format!("U+{:04X}", c as u32)).collect();
    match points.len() {
        0 => "ASCII only".to_string(),
        n if n > SHOWN => format!("{} and {} more", points[..SHOWN].join(" "), n - SHOWN),
        _ => points.join(" "),
    }
}

fn find<'a>(all: &[&'a LoadedEntry], id: &str) -> Option<&'a LoadedEntry> {
    all.iter().copied().find(|e| e.row.id == id)
}

/// The words of each mark, with links to the entries it names (`href_prefix` before `<id>.html`).
fn lines(e: &LoadedEntry, all: &[&LoadedEntry], href_prefix: &str) -> Vec<(&'static str, String)> {
    let link = |id: &str| match find(all, id) {
        Some(o) => format!("<a href=\"{href_prefix}{}.html\">{}</a>", esc(&o.row.id), esc(&o.row.name)),
        None => esc(id),
    };
    let mark = &e.lookalike;
    let mut out = Vec::new();
    if !mark.name_like.is_empty() {
        let others: Vec<String> = mark.name_like.iter().map(|id| link(id)).collect();
        out.push(("name", format!("name looks like {}", others.join(", "))));
    }
    if !mark.team_like.is_empty() {
        let others: Vec<String> = mark
            .team_like
            .iter()
            .map(|id| match find(all, id).and_then(|o| o.row.team.as_deref()) {
                Some(team) => format!("{} ({})", esc(team), link(id)),
                None => link(id),
            })
            .collect();
        out.push(("team", format!("team looks like {}", others.join(", "))));
    }
    if mark.mixed_script_name {
        out.push(("mixed-script", "name mixes scripts".to_string()));
    }
    if mark.mixed_script_team {
        out.push(("mixed-script", "team mixes scripts".to_string()));
    }
    out
}

/// Why the marks matter and what to look at, for a tooltip.
fn tooltip(e: &LoadedEntry) -> String {
    let mut why = format!(
        "looks like another entry's, or mixes scripts (Unicode UTS #39): check that it is who it seems. \
         Name: {}",
        code_points(&e.row.name)
    );
    if let Some(team) = &e.row.team {
        let _ = write!(why, "; team: {}", code_points(team));
    }
    why
}

/// The mark beside the name on the ranking; empty when the name and team look like no other.
pub fn badge(e: &LoadedEntry, all: &[&LoadedEntry], href_prefix: &str) -> String {
    let lines = lines(e, all, href_prefix);
    if lines.is_empty() {
        return String::new();
    }
    let words: Vec<String> = lines.into_iter().map(|(_, w)| w).collect();
    // A glyph the system fonts have (DejaVu included): the site loads no font.
    format!(
        " <span class=\"badge lookalike\" title=\"{}\">⚠ {}</span>",
        esc(&tooltip(e)),
        words.join("; ")
    )
}

/// The entry page's warning, under its name; empty when there is nothing to mark.
pub fn entry_part(e: &LoadedEntry, all: &[&LoadedEntry]) -> String {
    let lines = lines(e, all, "");
    if lines.is_empty() {
        return String::new();
    }
    let mut s = format!("<div class=\"alert warn lookalike\" id=\"lookalike\" title=\"{}\"><b>⚠ Look-alike</b><ul>", esc(&tooltip(e)));
    for (class, words) in lines {
        let _ = write!(s, "<li class=\"{class}\">This entry's {words}.</li>");
    }
    let _ = write!(
        s,
        "</ul>Names are compared by their confusable skeletons (Unicode UTS #39): letters of other \
         scripts and digits that look like letters count as the letters. Code points outside ASCII: {}.</div>",
        esc(&code_points(&e.row.name))
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn homoglyphs_and_repeated_names_are_marked_and_distinct_names_are_not() {
        let rows = [
            ("a", "Baseline PID", Some("Organisers")),
            // A Cyrillic а and a digit 1 for Latin letters.
            ("b", "B\u{430}se1ine PID", Some("0rganisers")),
            ("c", "Notch filter", Some("Organisers")),
            ("d", "Équipe Ω", None),
        ];
        let marks = marks(&rows);
        assert_eq!(marks[0].name_like, ["b"]);
        assert_eq!(marks[1].name_like, ["a"]);
        assert!(marks[1].mixed_script_name && !marks[0].mixed_script_name);
        assert_eq!(marks[1].team_like, ["a", "c"], "the same team spelled otherwise");
        assert_eq!(marks[0].team_like, ["b"], "one team's own entries are not look-alikes");
        assert!(marks[2].name_like.is_empty());
        assert!(marks[3].mixed_script_name && marks[3].name_like.is_empty());
    }
}
