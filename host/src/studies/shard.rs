//! Sharded studies: `--shard K/N` runs the K-th of N interleaved parts of a study (items
//! `i` with `i mod N = K - 1`, so cheap and expensive items spread over the shards), and
//! `wcsph merge` combines the parts into the tables and figures of one unsharded run.
//!
//! A shard writes `shard.json` into its output directory: the study, `K`, `N`, the number
//! of items, the items it ran, what the study needs to draw its figures again (`meta`), and
//! its rows, each tagged with its item. The merge checks that the parts belong to the same
//! study with the same `meta` and `N`, and that every item was run by exactly one of them,
//! then hands the rows to the study in item order. Floats go through JSON exactly (serde_json's
//! `float_roundtrip`), so the merged files are the unsharded run's, byte for byte.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{anyhow, bail, ensure, Context, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The part of a study one process runs: the `k`-th (1-based) of `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This part, `1..=n`.
    pub k: usize,
    /// The number of parts.
    pub n: usize,
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}`: expected K/N with 1 <= K <= N (e.g. 2/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Whether item `i` belongs to this part.
    pub fn owns(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }
}

/// What one shard wrote (`shard.json`).
#[derive(Debug, Serialize, Deserialize)]
pub struct Part<M, R> {
    /// The study (`sweep`, `envelope`, `validate`).
    pub study: String,
    /// Which part.
    pub shard: Shard,
    /// Items of the whole study.
    pub total: usize,
    /// The items this part ran.
    pub items: Vec<usize>,
    /// What the study needs besides the rows to write its outputs; equal in every part.
    pub meta: M,
    /// Rows, each with the item it belongs to (an item may give several rows or none).
    pub rows: Vec<(usize, R)>,
}

/// The file a shard writes into its output directory.
pub const FILE: &str = "shard.json";

/// Writes `part` to `dir/shard.json`.
pub fn write<M: Serialize, R: Serialize>(dir: &Path, part: &Part<M, R>) -> Result<()> {
    let text = serde_json::to_string_pretty(part).context("writing the shard")?;
    crate::engine::output::write_atomic(&dir.join(FILE), |w| Ok(w.write_all(text.as_bytes())?))
}

/// The study a shard directory holds.
pub fn study_of(dir: &Path) -> Result<String> {
    Ok(read(dir)?.1)
}

/// `dir/shard.json`: its text and the study it belongs to.
fn read(dir: &Path) -> Result<(String, String)> {
    #[derive(Deserialize)]
    struct Head {
        study: String,
    }
    let path = dir.join(FILE);
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}: not a shard's output (run the study with --shard K/N)", path.display()))?;
    let h: Head = serde_json::from_str(&text).with_context(|| format!("{}: not a shard file", path.display()))?;
    Ok((text, h.study))
}

/// Reads the parts in `dirs`, checks that they are the whole of one `study`, and returns
/// their common `meta` and every row in item order (the rows of one item in the order the
/// shard wrote them), with the directories in the order of `dirs`.
pub fn merge<M, R>(dirs: &[PathBuf], study: &str) -> Result<(M, Vec<R>)>
where
    M: DeserializeOwned + Serialize,
    R: DeserializeOwned,
{
    ensure!(!dirs.is_empty(), "no shard directories to merge");
    let mut parts: Vec<Part<M, R>> = Vec::new();
    for d in dirs {
        let path = d.join(FILE);
        let (text, of) = read(d)?;
        ensure!(of == study, "{}: a {of} shard, not {study}", path.display());
        let p: Part<M, R> = serde_json::from_str(&text).with_context(|| format!("{}: not a {study} shard", path.display()))?;
        parts.push(p);
    }
    let first = &parts[0];
    let (n, total) = (first.shard.n, first.total);
    let meta0 = serde_json::to_value(&first.meta)?;
    let mut seen_k = BTreeSet::new();
    let mut items = BTreeSet::new();
    for (p, d) in parts.iter().zip(dirs) {
        let name = d.display();
        ensure!(p.shard.n == n, "{name}: shard {}/{}, the others are of {n}", p.shard.k, p.shard.n);
        ensure!(p.total == total, "{name}: {} items, the others {total}", p.total);
        ensure!(serde_json::to_value(&p.meta)? == meta0, "{name}: a different {study} (its settings differ from {})", dirs[0].display());
        ensure!(seen_k.insert(p.shard.k), "{name}: shard {}/{n} given twice", p.shard.k);
        for &i in &p.items {
            ensure!(i < total && Shard { k: p.shard.k, n }.owns(i), "{name}: item {i} does not belong to shard {}/{n}", p.shard.k);
            ensure!(items.insert(i), "{name}: item {i} run twice");
        }
        for (i, _) in &p.rows {
            ensure!(p.items.contains(i), "{name}: a row of item {i}, which the shard did not run");
        }
    }
    if items.len() != total {
        let missing: Vec<usize> = (1..=n).filter(|k| !seen_k.contains(k)).collect();
        bail!(
            "{} of {total} items merged: shard{} {} of {n} missing",
            items.len(),
            if missing.len() == 1 { "" } else { "s" },
            missing.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    let mut parts = parts.into_iter();
    let meta = parts.next().map(|p| {
        let mut rows = p.rows;
        rows.extend(parts.flat_map(|q| q.rows));
        (p.meta, rows)
    });
    let (meta, mut rows) = meta.ok_or_else(|| anyhow!("no shard directories to merge"))?;
    // stable: the rows of one item keep their order
    rows.sort_by_key(|(i, _)| *i);
    Ok((meta, rows.into_iter().map(|(_, r)| r).collect()))
}

/// Copies the plain files at the top of every directory in `dirs` (the figures a study drew
/// per item) into `out`, except those named in `skip`; a directory that is `out` itself is
/// left alone.
pub fn copy_files(dirs: &[PathBuf], out: &Path, skip: &[&str]) -> Result<()> {
    let same = |d: &Path| match (d.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    for d in dirs.iter().filter(|d| !same(d)) {
        for e in std::fs::read_dir(d).with_context(|| format!("reading {}", d.display()))? {
            let e = e.with_context(|| format!("reading {}", d.display()))?;
            let name = e.file_name();
            if !e.file_type()?.is_file() || skip.iter().any(|s| name == *s) {
                continue;
            }
            std::fs::copy(e.path(), out.join(&name))
                .with_context(|| format!("copying {} to {}", e.path().display(), out.display()))?;
        }
    }
    Ok(())
}

/// Serde for an `f64` that may be non-finite (JSON has no NaN or infinity): finite values as
/// numbers, the others as the strings `NaN`, `inf`, `-inf`. `#[serde(with = "float")]`.
pub mod float {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes `v`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else if v.is_nan() {
            s.serialize_str("NaN")
        } else if *v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    /// Reads what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum F {
            N(f64),
            S(String),
        }
        match F::deserialize(d)? {
            F::N(x) => Ok(x),
            F::S(s) => match s.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                other => Err(D::Error::custom(format!("expected a number, NaN, inf or -inf, got `{other}`"))),
            },
        }
    }
}

/// Serde for the core's [`wcsph_core::CollisionForm`] by its case-file name.
pub mod form {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};
    use wcsph_core::CollisionForm;

    /// Writes the form's name.
    pub fn serialize<S: Serializer>(v: &CollisionForm, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    /// Reads a form's name.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<CollisionForm, D::Error> {
        let s = String::deserialize(d)?;
        CollisionForm::from_name(&s).ok_or_else(|| D::Error::custom(format!("unknown collision form `{s}`")))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_owns_interleaved_items() {
        let s: Shard = "2/3".parse().expect("2/3");
        assert_eq!(s, Shard { k: 2, n: 3 });
        assert_eq!((0..7).filter(|&i| s.owns(i)).collect::<Vec<_>>(), [1, 4]);
        for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert!((0..5).all(|i| Shard::ALL.owns(i)));
    }

    #[test]
    fn floats_go_through_json_exactly() {
        #[derive(Serialize, Deserialize)]
        struct X(#[serde(with = "float")] f64);
        for v in [0.1, -3.0e-300, 1.0 / 3.0, f64::MAX, f64::INFINITY, f64::NEG_INFINITY] {
            let t = serde_json::to_string(&X(v)).expect("json");
            let back: X = serde_json::from_str(&t).expect("back");
            assert_eq!(back.0.to_bits(), v.to_bits(), "{t}");
        }
        let t = serde_json::to_string(&X(f64::NAN)).expect("json");
        assert!(serde_json::from_str::<X>(&t).expect("nan").0.is_nan());
    }

    #[test]
    fn merge_checks_the_parts_cover_the_study_once() {
        let dir = std::env::temp_dir().join(format!("wcsph-shard-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let part = |k: usize, items: Vec<usize>, meta: &str| Part {
            study: "sweep".into(),
            shard: Shard { k, n: 2 },
            total: 3,
            rows: items.iter().map(|&i| (i, format!("row {i}"))).collect(),
            items,
            meta: meta.to_string(),
        };
        let d = |name: &str| dir.join(name);
        for (name, p) in [("a", part(1, vec![0, 2], "m")), ("b", part(2, vec![1], "m")), ("c", part(2, vec![1], "other"))] {
            std::fs::create_dir_all(d(name)).expect("dir");
            write(&d(name), &p).expect("write");
        }
        let (meta, rows): (String, Vec<String>) = merge(&[d("b"), d("a")], "sweep").expect("merge");
        assert_eq!(meta, "m");
        assert_eq!(rows, ["row 0", "row 1", "row 2"]);
        let e = merge::<String, String>(&[d("a")], "sweep").expect_err("missing");
        assert!(e.to_string().contains("shard 2 of 2 missing"), "{e}");
        let e = merge::<String, String>(&[d("a"), d("c")], "sweep").expect_err("meta");
        assert!(e.to_string().contains("settings differ"), "{e}");
        let e = merge::<String, String>(&[d("a"), d("a")], "sweep").expect_err("twice");
        assert!(e.to_string().contains("given twice"), "{e}");
        let e = merge::<String, String>(&[d("a"), d("b")], "envelope").expect_err("study");
        assert!(e.to_string().contains("not envelope"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
