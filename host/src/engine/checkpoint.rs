//! Checkpoints: the full state of a run in one file, written atomically, so that a killed run
//! resumes and finishes with the same bits as an uninterrupted one.
//!
//! File `checkpoint.bin` in the output directory:
//!
//! ```text
//! b"WCSPHCKP"  u32 format version (1)  u64 payload length  payload  u64 FNV-1a(payload)
//! payload = u32 header length, header (JSON: how to rebuild the scene, run statistics,
//!           particle ids), then the world state: for each array of the core's `State`
//!           (kind, x, y, vx, vy, rho, drho, ax, ay, u, du, mass) a u64 count and the values'
//!           exact bit patterns as little-endian u64
//! ```
//!
//! All integers are little-endian. The file is written to `checkpoint.bin.tmp`, synced and
//! renamed. A file with another magic, version, length or checksum is refused with a message
//! saying which.

use std::path::Path;

use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};
use wcsph_core::digest::Fnv1a;

use crate::engine::output::write_atomic;

const MAGIC: &[u8; 8] = b"WCSPHCKP";
/// Checkpoint format version this build writes and reads.
pub const VERSION: u32 = 1;
/// File name inside the output directory.
pub const FILE: &str = "checkpoint.bin";

/// How to rebuild the scene of a run: its case file and the command-line overrides.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// Path of the case file, as given (for messages).
    pub case_path: String,
    /// The case file's text when the run started.
    pub case_text: String,
    /// `--wall`.
    pub wall: Option<String>,
    /// `--steps`.
    pub steps: Option<u64>,
    /// `--output-every`.
    pub output_every: Option<u64>,
    /// `--refine`.
    pub refine: u32,
    /// `--vtk`.
    pub vtk: bool,
    /// `--f64`.
    pub f64: bool,
    /// `--allow-unstable`.
    pub allow_unstable: bool,
    /// `--sort-every`.
    pub sort_every: u64,
    /// `--checkpoint-every`.
    pub checkpoint_every: u64,
    /// `--set KEY=VALUE`, in order ([`crate::scenes::overrides`]).
    #[serde(default)]
    pub sets: Vec<String>,
}

/// Run statistics carried across a restart.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// The loop's statistics (its fields sit at the top level of the header).
    #[serde(flatten, with = "stats_json")]
    pub stats: crate::engine::outcome::RunStats,
    /// `ids[i]`: original index of the particle stored at i.
    pub ids: Vec<u32>,
    /// Each observer's state, by its name.
    #[serde(default)]
    pub observers: std::collections::BTreeMap<String, serde_json::Value>,
}

/// JSON has no infinities (a limit that never bit is +inf): non-finite numbers of the
/// statistics are written as the strings "inf", "-inf" and "nan".
mod stats_json {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use serde_json::Value;

    use crate::engine::outcome::RunStats;

    fn enc(v: f64) -> Value {
        if v.is_finite() {
            serde_json::json!(v)
        } else if v.is_nan() {
            Value::from("nan")
        } else if v > 0.0 {
            Value::from("inf")
        } else {
            Value::from("-inf")
        }
    }

    fn dec(v: &Value) -> Result<f64, String> {
        match v {
            Value::Number(n) => n.as_f64().ok_or_else(|| format!("bad number {n}")),
            Value::String(s) if s == "inf" => Ok(f64::INFINITY),
            Value::String(s) if s == "-inf" => Ok(f64::NEG_INFINITY),
            Value::String(s) if s == "nan" => Ok(f64::NAN),
            other => Err(format!("expected a number, got {other}")),
        }
    }

    /// The float fields of the statistics, by key.
    fn floats(s: &RunStats) -> [(&'static str, Vec<f64>); 4] {
        [
            ("min_limits", s.min_limits.to_vec()),
            ("stepping_seconds", vec![s.stepping_seconds]),
            ("rho_range", s.rho_range.to_vec()),
            ("max_speed", vec![s.max_speed]),
        ]
    }

    pub fn serialize<S: Serializer>(s: &RunStats, ser: S) -> Result<S::Ok, S::Error> {
        // serde_json writes non-finite floats as null: encode them first
        let mut v = serde_json::to_value(s).map_err(serde::ser::Error::custom)?;
        for (k, vals) in floats(s) {
            v[k] = if k == "min_limits" || k == "rho_range" {
                Value::Array(vals.into_iter().map(enc).collect())
            } else {
                enc(vals[0])
            };
        }
        v.serialize(ser)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<RunStats, D::Error> {
        let v = Value::deserialize(de)?;
        let e = serde::de::Error::custom;
        let num = |k: &str| -> Result<Option<f64>, String> { v.get(k).map(dec).transpose() };
        let arr = |k: &str, n: usize| -> Result<Option<Vec<f64>>, String> {
            match v.get(k) {
                None => Ok(None),
                Some(Value::Array(a)) if a.len() == n => a.iter().map(dec).collect::<Result<_, _>>().map(Some),
                Some(other) => Err(format!("{k} must hold {n} numbers, got {other}")),
            }
        };
        let u = |k: &str| v.get(k).and_then(Value::as_u64).unwrap_or(0);
        let mut s = RunStats {
            max_penetrations: u("max_penetrations") as u32,
            max_out_of_domain: u("max_out_of_domain") as u32,
            max_neighbours: u("max_neighbours") as u32,
            max_coincident_pairs: u("max_coincident_pairs") as u32,
            unstable_steps: u("unstable_steps"),
            pairs: u("pairs"),
            first_penetration: v.get("first_penetration").and_then(Value::as_u64),
            ..RunStats::default()
        };
        if let Some(l) = arr("min_limits", 3).map_err(e)? {
            s.min_limits = [l[0], l[1], l[2]];
        }
        if let Some(l) = arr("rho_range", 2).map_err(e)? {
            s.rho_range = [l[0], l[1]];
        }
        if let Some(x) = num("stepping_seconds").map_err(e)? {
            s.stepping_seconds = x;
        }
        if let Some(x) = num("max_speed").map_err(e)? {
            s.max_speed = x;
        }
        Ok(s)
    }
}

#[derive(Serialize, Deserialize)]
struct Header {
    scalar_bytes: u32,
    step: u64,
    particles: u64,
    origin: Origin,
    progress: Progress,
}

/// A decoded checkpoint.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// Bytes per scalar of the world that wrote it (4: f32, 8: f64).
    pub scalar_bytes: u32,
    /// Steps taken.
    pub step: u64,
    /// How to rebuild the scene.
    pub origin: Origin,
    /// Statistics so far.
    pub progress: Progress,
    /// The world state arrays (see the module docs).
    pub arrays: Vec<Vec<u64>>,
}

/// Writes `dir/checkpoint.bin` atomically.
pub fn write(
    dir: &Path,
    scalar_bytes: u32,
    step: u64,
    origin: &Origin,
    progress: &Progress,
    arrays: &[Vec<u64>],
) -> Result<()> {
    let header = Header {
        scalar_bytes,
        step,
        particles: arrays.first().map_or(0, |a| a.len() as u64),
        origin: origin.clone(),
        progress: progress.clone(),
    };
    let json = serde_json::to_vec(&header)?;
    let mut payload = Vec::with_capacity(json.len() + 8 * arrays.iter().map(Vec::len).sum::<usize>() + 128);
    payload.extend_from_slice(&(json.len() as u32).to_le_bytes());
    payload.extend_from_slice(&json);
    for a in arrays {
        payload.extend_from_slice(&(a.len() as u64).to_le_bytes());
        for v in a {
            payload.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut h = Fnv1a::new();
    h.write(&payload);
    write_atomic(&dir.join(FILE), |w| {
        w.write_all(MAGIC)?;
        w.write_all(&VERSION.to_le_bytes())?;
        w.write_all(&(payload.len() as u64).to_le_bytes())?;
        w.write_all(&payload)?;
        w.write_all(&h.finish().to_le_bytes())?;
        Ok(())
    })
}

fn take<'a>(b: &mut &'a [u8], n: usize, what: &str) -> Result<&'a [u8]> {
    if b.len() < n {
        bail!("the checkpoint is truncated (reading {what})");
    }
    let (head, rest) = b.split_at(n);
    *b = rest;
    Ok(head)
}

fn u32_at(b: &mut &[u8], what: &str) -> Result<u32> {
    let s = take(b, 4, what)?;
    Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

fn u64_at(b: &mut &[u8], what: &str) -> Result<u64> {
    let s = take(b, 8, what)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(s);
    Ok(u64::from_le_bytes(a))
}

/// Reads and checks `dir/checkpoint.bin`.
pub fn read(dir: &Path) -> Result<Checkpoint> {
    let path = dir.join(FILE);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    decode(&bytes).with_context(|| format!("{} is not a usable checkpoint", path.display()))
}

/// Decodes and checks checkpoint bytes.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint> {
    let mut b = bytes;
    let magic = take(&mut b, 8, "the magic number")?;
    ensure!(magic == MAGIC, "not a wcsph checkpoint (bad magic number)");
    let version = u32_at(&mut b, "the format version")?;
    ensure!(version == VERSION, "checkpoint format version {version}; this build reads version {VERSION}");
    let len = u64_at(&mut b, "the payload length")? as usize;
    ensure!(
        b.len() == len.saturating_add(8),
        "the checkpoint is truncated or has trailing bytes ({} bytes of payload and checksum, expected {})",
        b.len(),
        len.saturating_add(8)
    );
    let payload = take(&mut b, len, "the payload")?;
    let sum = u64_at(&mut b, "the checksum")?;
    let mut h = Fnv1a::new();
    h.write(payload);
    ensure!(h.finish() == sum, "the checksum does not match: the checkpoint is corrupt");
    let mut p = payload;
    let hl = u32_at(&mut p, "the header length")? as usize;
    let header: Header = serde_json::from_slice(take(&mut p, hl, "the header")?).context("the header")?;
    let mut arrays: Vec<Vec<u64>> = Vec::new();
    while !p.is_empty() {
        let n = u64_at(&mut p, "an array length")? as usize;
        let raw = take(&mut p, n.saturating_mul(8), "an array")?;
        arrays.push(raw.chunks_exact(8).map(|c| {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            u64::from_le_bytes(a)
        }).collect());
    }
    ensure!(
        arrays.len() == 12 && arrays[0].len() as u64 == header.particles,
        "the checkpoint's state arrays are inconsistent"
    );
    ensure!(
        header.progress.ids.len() as u64 == header.particles,
        "the checkpoint's particle ids are inconsistent"
    );
    Ok(Checkpoint {
        scalar_bytes: header.scalar_bytes,
        step: header.step,
        origin: header.origin,
        progress: header.progress,
        arrays,
    })
}
