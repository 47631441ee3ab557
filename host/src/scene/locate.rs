//! Where an error is written: the line of a key in the scene's TOML text, and serde's errors
//! as one line naming it (`FILE:LINE: [table] `key` …`).

use super::*;

/// Line (1-based) of `key` inside table `table` (`"stage"` with its index for arrays).
pub(super) fn locate(text: &str, table: &str, index: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen = 0usize;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            current = h.trim().to_string();
            if current == table {
                seen += 1;
            }
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            current = h.trim().to_string();
            continue;
        }
        let in_table = current == table && (table != "stage" || seen == index + 1);
        if in_table || (table.is_empty() && current.is_empty()) {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(n + 1);
                }
            }
        }
    }
    None
}

/// Where a key is: its table (`""` at the top, `"stage"` for `[[stage]]` with its index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key<'a> {
    /// the table
    pub table: &'a str,
    /// index in an array of tables
    pub index: usize,
    /// the key
    pub key: &'a str,
}

impl<'a> Key<'a> {
    /// A key of `[table]` (or of the top level with `""`).
    pub fn of(table: &'a str, key: &'a str) -> Self {
        Self { table, index: 0, key }
    }
    /// A key of the `index`-th `[[stage]]`.
    pub fn stage(index: usize, key: &'a str) -> Self {
        Self { table: "stage", index, key }
    }
    pub(super) fn shown(&self) -> String {
        match self.table {
            "stage" => format!("[[stage]] #{} `{}`", self.index + 1, self.key),
            "" => format!("`{}`", self.key),
            t => format!("[{t}] `{}`", self.key),
        }
    }
}

/// A TOML or serde error as one line: `FILE:LINE: \`key\`: message` (the key when the line
/// holds one and the message does not already name it).
pub(super) fn serde_error(text: &str, file: &str, e: &toml::de::Error) -> InputError {
    let msg = e.message().replace('\n', " ");
    let Some(span) = e.span() else { return InputError::at(file, None, None, msg) };
    let start = span.start.min(text.len());
    let line = text[..start].matches('\n').count() + 1;
    let key = text
        .lines()
        .nth(line - 1)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim().to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('[') && !msg.contains(&format!("`{k}`")));
    InputError::at(file, Some(line), key.map(|k| format!("`{k}`:")), msg)
}

/// A serde error inside a `[[stage]]` table, at its own line: toml reports such errors at the
/// start of the stage array (a stage is an internally tagged enum, read from a buffered
/// table), so each stage is read again alone to find the one at fault and the key: the key
/// the message names (an unknown field), else the key without which the error goes away (a
/// wrong type). `None` when every stage reads alone (the error is elsewhere).
pub(super) fn stage_error(text: &str, file: &str) -> Option<InputError> {
    let doc: toml::Table = toml::from_str(text).ok()?;
    for (i, st) in doc.get("stage")?.as_array()?.iter().enumerate() {
        let Err(e) = st.clone().try_into::<StageSpec>() else { continue };
        let msg = e.message().replace('\n', " ");
        let table = st.as_table()?;
        let named = table.keys().find(|k| msg.contains(&format!("`{k}`")));
        let culprit = named.or_else(|| {
            table.keys().filter(|k| *k != "kind").find(|k| {
                let mut t = table.clone();
                t.remove(*k);
                match toml::Value::Table(t).try_into::<StageSpec>() {
                    Ok(_) => true,
                    Err(e) => e.message().contains(&format!("missing field `{k}`")),
                }
            })
        })?;
        let key = Key::stage(i, culprit);
        return Some(InputError::at(file, locate(text, "stage", i, culprit), Some(format!("{}:", key.shown())), msg));
    }
    None
}
