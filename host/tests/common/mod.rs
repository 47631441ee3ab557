//! What the tests that check the README share: its text, its tables, and agreement of a
//! figure with the program's value to the digits shown. (Each test binary uses a part.)
#![allow(dead_code)]

/// The README, as the tests read it.
pub const README: &str = include_str!("../../../README.md");

/// `shown` (a number as the README writes it, thousands separated by commas) is `actual`
/// rounded to the digits shown.
pub fn agrees(shown: &str, actual: f64) -> bool {
    let s = shown.replace(',', "");
    let Ok(v) = s.parse::<f64>() else { return false };
    if v == 0.0 {
        return actual == 0.0;
    }
    let (mantissa, exponent) = match s.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (s.as_str(), 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len() as i32);
    let half_unit = 0.5 * 10f64.powi(exponent - decimals);
    (actual - v).abs() <= half_unit * (1.0 + 1e-9)
}

/// The cells of the README's table row that starts with `| first |`.
pub fn row(first: &str) -> Vec<String> {
    let line = README
        .lines()
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("the README has no row `{first}`"));
    line.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect()
}

/// The rows of the README's table whose header line starts with `header`, each as its cells.
pub fn table(header: &str) -> Vec<Vec<String>> {
    let start = README.find(header).unwrap_or_else(|| panic!("the README has no table `{header}`"));
    README[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}
