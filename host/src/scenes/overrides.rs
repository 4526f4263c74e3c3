//! `--set KEY=VALUE`: edits of a case document before it is parsed, so an overridden value
//! gets every check a written one gets, with the same `FILE:LINE:COLUMN: \`KEY\`:` errors.
//!
//! `KEY` is a dotted path into the document, as the case errors spell it: `time.dt`,
//! `wall.collision.r0`, `probe[1].points` (the second `[[probe]]` table, counting from 0),
//! `sph.body_force[0]` (an element of an array). Tables on the path that the file does not have
//! are created (`--set fringe.rate=10` on a case without `[fringe]` adds the table; the case
//! parser then asks for its other keys). `VALUE` is read as a TOML value (`1e-4`, `true`,
//! `[0.0, 1.0]`, `"collision"`); what is not one is taken as a string, so
//! `--set wall.model=collision` needs no quotes. Edits apply in order; the rest of the document,
//! its comments and its line numbers are kept (a key the file already has stays on its line).

use anyhow::{anyhow, bail, Result};
use toml_edit::{DocumentMut, Item, Table, Value};

/// One parsed `KEY=VALUE`.
#[derive(Clone, Debug)]
pub struct Set {
    /// The path's segments: a key and, for an array (of tables), an index.
    pub path: Vec<(String, Option<usize>)>,
    /// The value as a TOML value.
    pub value: Value,
    /// The text as given (for messages).
    pub text: String,
}

/// Parses `KEY=VALUE`.
pub fn parse_set(s: &str) -> Result<Set> {
    let Some((key, value)) = s.split_once('=') else {
        bail!("--set `{s}`: expected KEY=VALUE")
    };
    let (key, value) = (key.trim(), value.trim());
    let mut path = Vec::new();
    for seg in key.split('.') {
        let (name, index) = match seg.split_once('[') {
            Some((name, rest)) => {
                let Some(i) = rest.strip_suffix(']').and_then(|i| i.parse::<usize>().ok()) else {
                    bail!("--set `{s}`: `{seg}` is not NAME or NAME[INDEX]")
                };
                (name, Some(i))
            }
            None => (seg, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            bail!("--set `{s}`: `{seg}` is not a key (letters, digits, `_`, `-`)");
        }
        path.push((name.to_string(), index));
    }
    let value = match value.parse::<Value>() {
        Ok(v) => v,
        Err(_) if !value.is_empty() => Value::from(value),
        Err(_) => bail!("--set `{s}`: no value"),
    };
    Ok(Set { path, value, text: s.to_string() })
}

/// The case text with the `sets` (each `KEY=VALUE`) applied in order. Text that is not a TOML
/// document is returned unchanged, so that the case parser reports the syntax error at its
/// line.
pub fn apply(text: &str, sets: &[String]) -> Result<String> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let parsed = sets.iter().map(|s| parse_set(s)).collect::<Result<Vec<_>>>()?;
    let Ok(mut doc) = text.parse::<DocumentMut>() else {
        return Ok(text.to_string());
    };
    for s in &parsed {
        set_in(doc.as_table_mut(), s)?;
    }
    Ok(doc.to_string())
}

/// Reads a case file, applies the `sets` and parses it; errors name the file.
pub fn load(path: &std::path::Path, sets: &[String]) -> Result<crate::scenes::Scene> {
    let text = apply(&crate::scenes::case::read(path)?, sets)?;
    Ok(crate::scenes::case::parse(&text, &path.display().to_string())?)
}

fn set_in(root: &mut Table, s: &Set) -> Result<()> {
    let err = |what: String| anyhow!("--set `{}`: {what}", s.text);
    let (last, parents) = s.path.split_last().ok_or_else(|| err("empty key".into()))?;
    let mut table: &mut dyn toml_edit::TableLike = root;
    for (name, index) in parents {
        let item = table.entry(name).or_insert_with(|| {
            let mut t = Table::new();
            t.set_implicit(true);
            Item::Table(t)
        });
        table = match (item, index) {
            (Item::ArrayOfTables(a), Some(i)) => {
                let n = a.len();
                a.get_mut(*i)
                    .map(|t| t as &mut dyn toml_edit::TableLike)
                    .ok_or_else(|| err(format!("the case has {n} `[[{name}]]` tables")))?
            }
            (Item::Value(Value::Array(a)), Some(i)) => {
                let n = a.len();
                match a.get_mut(*i) {
                    Some(Value::InlineTable(t)) => t,
                    Some(_) => return Err(err(format!("`{name}[{i}]` is not a table"))),
                    None => return Err(err(format!("`{name}` has {n} entries"))),
                }
            }
            (item, None) => item
                .as_table_like_mut()
                .ok_or_else(|| err(format!("`{name}` is not a table")))?,
            (_, Some(_)) => return Err(err(format!("`{name}` is not an array of tables"))),
        };
    }
    let (name, index) = last;
    let mut value = s.value.clone();
    match index {
        None => {
            if let Some(Item::Value(old)) = table.get_mut(name) {
                // keep the comment after the old value and the spacing before it
                *value.decor_mut() = old.decor().clone();
                *old = value;
            } else {
                table.insert(name, Item::Value(value));
            }
        }
        Some(i) => match table.get_mut(name) {
            Some(Item::Value(Value::Array(a))) => {
                let n = a.len();
                let old = a.get_mut(*i).ok_or_else(|| err(format!("`{name}` has {n} entries")))?;
                *value.decor_mut() = old.decor().clone();
                *old = value;
            }
            _ => return Err(err(format!("`{name}` is not an array"))),
        },
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const TEXT: &str = "version = 1\n[time]\ndt = 1e-3 # the step\nsteps = 10\n\n[[probe]]\nname = \"a\"\npoints = 3\n\n[[probe]]\nname = \"b\"\npoints = 4\n";

    #[test]
    fn sets_keep_lines_and_comments() {
        let t = apply(TEXT, &["time.dt=5e-4".into(), "probe[1].points=9".into()]).unwrap();
        assert_eq!(t.lines().nth(2), Some("dt = 5e-4 # the step"));
        assert!(t.contains("name = \"b\"\npoints = 9"));
        assert_eq!(t.lines().count(), TEXT.lines().count());
    }

    #[test]
    fn bare_words_are_strings_and_tables_are_created() {
        let t = apply(TEXT, &["wall.model=collision".into(), "wall.collision.r0=0.5".into()]).unwrap();
        let doc: toml::Table = t.parse().unwrap();
        assert_eq!(doc["wall"]["model"].as_str(), Some("collision"));
        assert_eq!(doc["wall"]["collision"]["r0"].as_float(), Some(0.5));
    }

    #[test]
    fn bad_sets_name_the_problem() {
        let e = |s: &str| apply(TEXT, &[s.into()]).unwrap_err().to_string();
        assert!(e("time.dt").contains("expected KEY=VALUE"));
        assert!(e("probe[2].points=1").contains("the case has 2 `[[probe]]` tables"));
        assert!(e("time.dt[0]=1").contains("`dt` is not an array"));
        assert!(e("time..dt=1").contains("is not a key"));
        assert!(e("version.x=1").contains("`version` is not a table"));
    }
}
