//! `docs/benchmark.md` is the benchmark's definition a contestant reads; the judge's tables must
//! say the same. These tests read the page and compare it with the code.

use armbench::criteria::Criterion;
use armbench::model::PlantParameters;

fn page() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/benchmark.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The rows of the first table after `heading`, as trimmed cells.
fn table_after(page: &str, heading: &str) -> Vec<Vec<String>> {
    let start = page.find(heading).unwrap_or_else(|| panic!("no {heading:?}"));
    page[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

#[test]
fn section_5_lists_every_criterion_with_the_judges_weight() {
    let rows = table_after(&page(), "## 5. The fifteen criteria");
    assert_eq!(rows.len(), Criterion::COUNT);
    for (row, c) in rows.iter().zip(Criterion::ALL) {
        assert_eq!(row[0], c.heading(), "row order follows the criteria table");
        let weight: f64 = row.last().unwrap().parse().unwrap();
        assert_eq!(weight, c.weight(), "{}", c.heading());
    }
}

#[test]
fn section_1_gives_the_nominal_parameters_the_judge_uses() {
    let p = PlantParameters::nominal();
    let rows = table_after(&page(), "Nominal parameters (model M_nom)");
    let value = |name: &str| -> f64 {
        rows.iter()
            .flat_map(|r| [(&r[0], &r[1]), (&r[2], &r[3])])
            .find(|(n, _)| n.as_str() == name)
            .and_then(|(_, v)| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name}"))
    };
    assert_eq!(value("Jm"), p.motor_inertia_kg_m2);
    assert_eq!(value("Ja1"), p.arm_inertia_kg_m2[0]);
    assert_eq!(value("Ja2"), p.arm_inertia_kg_m2[1]);
    assert_eq!(value("k2"), p.arm_stiffness_nm_per_rad[0]);
    assert_eq!(value("k3"), p.arm_stiffness_nm_per_rad[1]);
    assert_eq!(value("d1"), p.damping_nm_s_per_rad[0]);
    assert_eq!(value("fm"), p.motor_friction_nm_s_per_rad);
    assert_eq!(value("k1 (k_high)"), p.gear_stiffness_high_nm_per_rad);
    assert_eq!(value("n (gear ratio)"), p.gear_ratio);
    assert_eq!(value("measurement delay Td") * 1e-3, p.measurement_delay_s);
}

#[test]
fn section_10_names_the_quiet_intervals_the_verdict_checks() {
    let listed = "0.5–5, 6–10.5, 21.5–25, 27.5–32, 32.5–37 and 48–55 s";
    assert!(page().contains(listed));
    let judged: Vec<String> = armbench::scenario::quiet_intervals_s()
        .into_iter()
        .filter(|(a, b)| b - a >= armbench::stability::MIN_QUIET_INTERVAL_S)
        .map(|(a, b)| format!("{a}–{b}"))
        .collect();
    assert_eq!(judged.join(", "), "0.5–5, 6–10.5, 21.5–25, 27.5–32, 32.5–37, 48–55");
}
