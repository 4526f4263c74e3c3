//! Output files. Every file but `log.csv` is written to a temporary name, flushed, synced and
//! renamed, so a crash never leaves a truncated file under its final name. `log.csv` grows by
//! one row per output step, each row written with a single `write` and flushed.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use wcsph_core::StepReport;

use crate::scenes::Kind;
use crate::engine::sim::Snapshot;

/// Writes `path` atomically: `path.tmp`, fsync, rename.
pub fn write_atomic(path: &Path, f: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let tmp = tmp_path(path);
    let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut w = BufWriter::new(file);
    f(&mut w).with_context(|| format!("writing {}", tmp.display()))?;
    let file = w.into_inner().map_err(|e| e.into_error()).with_context(|| format!("flushing {}", tmp.display()))?;
    file.sync_all().with_context(|| format!("syncing {}", tmp.display()))?;
    fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Header of the particle files: `id,kind,x,y,vx,vy,rho,p`, then `mass,tau_xy`.
pub const PARTICLE_HEADER: [&str; 10] = ["id", "kind", "x", "y", "vx", "vy", "rho", "p", "mass", "tau_xy"];

/// Writes a particle dump as CSV.
pub fn write_particles(path: &Path, s: &Snapshot) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(PARTICLE_HEADER)?;
        for i in 0..s.len() {
            let kind = if s.kind[i] == Kind::Fluid { "fluid" } else { "wall" };
            c.write_record([
                i.to_string(),
                kind.to_string(),
                fmt(s.x[i]),
                fmt(s.y[i]),
                fmt(s.vx[i]),
                fmt(s.vy[i]),
                fmt(s.rho[i]),
                fmt(s.p[i]),
                fmt(s.mass[i]),
                fmt(s.tau_xy[i]),
            ])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Reads a particle dump written by [`write_particles`] back into a snapshot (step and time 0).
pub fn read_particles(path: &Path) -> Result<Snapshot> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut s = Snapshot::default();
    for (row, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), row + 2))?;
        let g = |k: usize| -> Result<f64> {
            let v = rec.get(k).ok_or_else(|| anyhow::anyhow!("{}: row {} is short", path.display(), row + 2))?;
            v.trim().parse::<f64>().with_context(|| format!("{}: row {}: {v:?}", path.display(), row + 2))
        };
        s.kind.push(if rec.get(1) == Some("fluid") { Kind::Fluid } else { Kind::Wall });
        s.x.push(g(2)?);
        s.y.push(g(3)?);
        s.vx.push(g(4)?);
        s.vy.push(g(5)?);
        s.rho.push(g(6)?);
        s.p.push(g(7)?);
        s.mass.push(g(8)?);
        s.tau_xy.push(g(9)?);
    }
    Ok(s)
}

/// Shortest text that reads back to the same `f64` (and so to the same `f32`).
pub fn fmt(v: f64) -> String {
    format!("{v:e}")
}

/// Writes a legacy VTK poly-data file of the particles (points with vertex cells).
pub fn write_vtk(path: &Path, s: &Snapshot, title: &str) -> Result<()> {
    use vtkio::model::{
        Attribute, Attributes, ByteOrder, DataSet, Piece, PolyDataPiece, Version, VertexNumbers, Vtk,
    };
    let n = s.len();
    let mut points = Vec::with_capacity(3 * n);
    for i in 0..n {
        points.extend_from_slice(&[s.x[i], s.y[i], 0.0]);
    }
    let mut verts = Vec::with_capacity(2 * n);
    for i in 0..n as u32 {
        verts.extend_from_slice(&[1, i]);
    }
    let mut vel = Vec::with_capacity(3 * n);
    for i in 0..n {
        vel.extend_from_slice(&[s.vx[i], s.vy[i], 0.0]);
    }
    let kind: Vec<i32> = s.kind.iter().map(|k| if *k == Kind::Fluid { 0 } else { 1 }).collect();
    let data = Attributes {
        point: vec![
            Attribute::vectors("velocity").with_data(vel),
            Attribute::scalars("rho", 1).with_data(s.rho.clone()),
            Attribute::scalars("p", 1).with_data(s.p.clone()),
            Attribute::scalars("kind", 1).with_data(kind),
        ],
        cell: vec![],
    };
    let vtk = Vtk {
        version: Version::new((2, 0)),
        title: title.to_string(),
        byte_order: ByteOrder::BigEndian,
        file_path: None,
        data: DataSet::PolyData {
            meta: None,
            pieces: vec![Piece::Inline(Box::new(PolyDataPiece {
                points: points.into(),
                verts: Some(VertexNumbers::Legacy { num_cells: n as u32, vertices: verts }),
                data,
                ..Default::default()
            }))],
        },
    };
    write_atomic(path, |w| {
        let mut buf = Vec::new();
        vtk.write_legacy(&mut buf).map_err(|e| anyhow::anyhow!("VTK: {e:?}"))?;
        w.write_all(&buf)?;
        Ok(())
    })
}

/// Header of `log.csv`.
pub const LOG_HEADER: &str = "step,t,kinetic_energy,max_speed,rho_min,rho_max,penetrations,out_of_domain,non_finite,digest";

/// `log.csv`, one row per output step.
pub struct Log {
    file: File,
}

impl Log {
    /// Creates `log.csv` with its header.
    pub fn create(path: &Path) -> Result<Self> {
        let mut file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        file.write_all(format!("{LOG_HEADER}\n").as_bytes())?;
        file.flush()?;
        Ok(Self { file })
    }

    /// Reopens an existing `log.csv` to continue a resumed run: rows after step `step` (written
    /// after the checkpoint, before the run was stopped) are dropped, so no row is duplicated.
    pub fn resume(path: &Path, step: u64) -> Result<Self> {
        let text = fs::read_to_string(path).unwrap_or_default();
        let mut kept = format!("{LOG_HEADER}\n");
        for line in text.lines().skip(1) {
            let s = line.split(',').next().and_then(|v| v.parse::<u64>().ok());
            // a torn last line (no newline, unparsable) is dropped too
            if matches!(s, Some(v) if v <= step) && line.split(',').count() == 10 {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        write_atomic(path, |w| {
            w.write_all(kept.as_bytes())?;
            Ok(())
        })?;
        let file = fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self { file })
    }

    /// Appends a row (one `write`, flushed).
    pub fn row(&mut self, r: &StepReport, digest: u64) -> Result<()> {
        let line = format!(
            "{},{},{},{},{},{},{},{},{},{:016x}\n",
            r.step,
            fmt(r.time),
            fmt(r.kinetic_energy),
            fmt(r.max_speed),
            fmt(r.rho_min),
            fmt(r.rho_max),
            r.penetrations,
            r.out_of_domain,
            r.non_finite,
            digest
        );
        self.file.write_all(line.as_bytes()).context("writing log.csv")?;
        self.file.flush()?;
        Ok(())
    }
}
