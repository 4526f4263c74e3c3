//! A grid of parameter values (`wcsph sweep CASE --param KEY=V1,V2,... [--param KEY=...]`).
//!
//! Loads the case file, and for every combination of the given values sets the parameters,
//! runs the scene (f32) and records the error, the most penetrated particles and whether it
//! stayed stable. Keys: `wall.model` (none, lennard-jones, collision), `wall.d` (LJ D),
//! `wall.r0` (r0 of the selected model), `wall.d_p` (collision d_p), `wall.n1`, `wall.n2`, and
//! any case key (`fluid.c`, `time.dt`, `time.steps`, `sph.h`, ...): each combination is the
//! case document with the values set, validated like a written case. The error: for a cavity case (probes `vertical` and
//! `horizontal`, a square container) `max(σ(v_y), σ(v_x))` against the grid reference at the
//! case's Re = U L/ν and end time; otherwise none (NaN). Writes `sweep.csv` and, for two
//! parameters, a heat map `sweep.png` of the error (grey: failed) to `--out` (default
//! `out/sweep`).


use std::path::Path;

use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};

use crate::plot;
use crate::scenes::Scene;
use crate::studies::shard::{self, Part, Shard};
use crate::studies::validate::{self, drive};

/// The case-file key a sweep key sets. The short wall keys name the selected model's table
/// (`wall.r0` is `wall.collision.r0` or `wall.lennard_jones.r0`); every other key is a case key
/// as written (`fluid.c`, `time.dt`, `sph.h`, `probe[0].points`, ...).
pub fn case_key(key: &str, model: &str) -> Result<String> {
    Ok(match key {
        "wall.d" | "wall.n1" | "wall.n2" => {
            ensure!(model == "lennard-jones", "{key} needs wall.model = lennard-jones");
            format!("wall.lennard_jones.{}", &key["wall.".len()..])
        }
        "wall.d_p" => {
            ensure!(model == "collision", "{key} needs wall.model = collision");
            "wall.collision.d_p".to_string()
        }
        "wall.r0" => match model {
            "collision" => "wall.collision.r0".to_string(),
            "lennard-jones" => "wall.lennard_jones.r0".to_string(),
            _ => bail!("{key} needs a wall model"),
        },
        k => k.to_string(),
    })
}

/// One combination's scene: the case text with each `(key, value)` set in the document
/// ([`crate::scenes::overrides`]), then parsed and validated like a written case, so a value
/// out of range is refused with the case parser's message. `model` is the case's wall model
/// (a `wall.model` in `combo` takes precedence).
pub fn scene_for(text: &str, origin: &str, model: &str, combo: &[(&str, &str)]) -> Result<Scene> {
    let model = combo
        .iter()
        .find(|(k, _)| *k == "wall.model")
        .map_or(model, |(_, v)| *v);
    let sets = combo
        .iter()
        .map(|(k, v)| Ok(format!("{}={v}", case_key(k, model)?)))
        .collect::<Result<Vec<_>>>()?;
    let text = crate::scenes::overrides::apply(text, &sets)?;
    Ok(crate::scenes::case::parse(&text, origin)?)
}

/// A sweep's grid: the case's name and the parameter axes (the wall model first), each a
/// key and its values. What a shard records so that the merge can write the outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// The case's name (the heat map's title).
    pub name: String,
    /// `(key, values)`; the grid is their product, the last axis varying fastest.
    pub axes: Vec<(String, Vec<String>)>,
}

impl Meta {
    /// The axes of `--param KEY=V1,V2,...` arguments, the wall model first.
    pub fn new(name: &str, params: &[String]) -> Result<Meta> {
        let mut axes: Vec<(String, Vec<String>)> = Vec::new();
        for p in params {
            let Some((k, vs)) = p.split_once('=') else {
                bail!("--param `{p}`: expected KEY=V1,V2,...")
            };
            let vals: Vec<String> =
                vs.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
            if vals.is_empty() {
                bail!("--param `{p}`: no values");
            }
            axes.push((k.trim().to_string(), vals));
        }
        // the wall model first, so that model-specific keys apply to it
        axes.sort_by_key(|(k, _)| k != "wall.model");
        Ok(Meta { name: name.to_string(), axes })
    }

    /// The number of combinations.
    pub fn total(&self) -> usize {
        self.axes.iter().map(|a| a.1.len()).product()
    }

    /// The values of combination `idx`.
    pub fn combination(&self, idx: usize) -> Vec<String> {
        let mut rem = idx;
        let mut combo = Vec::new();
        for (_, vals) in self.axes.iter().rev() {
            combo.push(vals[rem % vals.len()].clone());
            rem /= vals.len();
        }
        combo.reverse();
        combo
    }
}

/// One combination's result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// The values, one per axis.
    pub combo: Vec<String>,
    /// The error against the grid reference (NaN where there is none).
    #[serde(with = "shard::float")]
    pub error: f64,
    /// The most particles through a wall at any step.
    pub max_penetrations: u32,
    /// `stable`, the failure, or why the combination was refused.
    pub status: String,
}

/// How the combinations run.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The part of the grid to run.
    pub part: Shard,
    /// Grid reference resolution for cavity cases.
    pub grid: usize,
    /// Run a time step above the initial stability limits.
    pub allow_unstable: bool,
}

/// Runs the combinations of `meta` that belong to `opts.part` on the case `text` (its scene
/// `base`), calling `progress` with the rows so far after each; returns them with their
/// combination's index.
pub fn run(
    (text, origin, base): (&str, &str, &Scene),
    meta: &Meta,
    opts: Options,
    mut progress: impl FnMut(&[(usize, Row)]) -> Result<()>,
) -> Result<Vec<(usize, Row)>> {
    let Options { part, grid, allow_unstable } = opts;
    let is_cavity = ["vertical", "horizontal"]
        .iter()
        .all(|n| base.probes.iter().any(|p| p.name == *n))
        && base.params.barriers.container.is_some();
    let pts = validate::paper_points();
    let mut reference = None;
    let mut rows = Vec::new();
    for idx in (0..meta.total()).filter(|&i| part.owns(i)) {
        let combo = meta.combination(idx);
        let pairs: Vec<(&str, &str)> =
            meta.axes.iter().zip(&combo).map(|((k, _), v)| (k.as_str(), v.as_str())).collect();
        let setup = scene_for(text, origin, base.params.wall.name(), &pairs);
        eprintln!(
            "sweep: {} ...",
            pairs.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
        );
        let (error, max_penetrations, status) = match setup {
            Err(e) => (f64::NAN, 0, format!("invalid: {e:#}")),
            Ok(scene) => {
                let r = validate::cavity_run_opts(
                    scene.clone(),
                    &[scene.steps],
                    pts.clone(),
                    pts.clone(),
                    allow_unstable,
                )?;
                let o = &r.outcome;
                let err = match (is_cavity, o.samples.first()) {
                    (true, Some((_, (u, v)))) if o.ok() => {
                        let (l, uu) = validate::cavity_scale(&scene);
                        let re = uu * l / scene.params.nu;
                        let t = scene.steps as f64 * scene.params.dt * uu / l;
                        if reference.as_ref().map(|(a, b, _): &(f64, f64, _)| (*a, *b)) != Some((re, t)) {
                            reference = Some((re, t, validate::grid_reference(re, t, grid)?));
                        }
                        match reference.as_ref().map(|r| &r.2) {
                            Some(g) => drive::sigma(u, &g.u_on_vertical_centreline(&pts))
                                .max(drive::sigma(v, &g.v_on_horizontal_centreline(&pts))),
                            None => f64::NAN,
                        }
                    }
                    _ => f64::NAN,
                };
                (err, o.max_penetrations, o.failure.clone().unwrap_or_else(|| "stable".into()))
            }
        };
        rows.push((idx, Row { combo, error, max_penetrations, status }));
        progress(&rows)?;
    }
    Ok(rows)
}

/// Writes `sweep.csv` (one row per combination in `rows`, in their order) to `out`.
pub fn write_csv(out: &Path, meta: &Meta, rows: &[Row]) -> Result<()> {
    let path = out.join("sweep.csv");
    let mut w = csv::Writer::from_path(&path).with_context(|| format!("{}", path.display()))?;
    let mut head: Vec<String> = meta.axes.iter().map(|a| a.0.clone()).collect();
    head.extend(["error".into(), "max_penetrations".into(), "status".into()]);
    w.write_record(&head)?;
    for r in rows {
        let mut rec = r.combo.clone();
        rec.extend([r.error.to_string(), r.max_penetrations.to_string(), r.status.clone()]);
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

/// The outputs of the whole sweep (`rows` holds every combination in order): `sweep.csv`,
/// and for two parameters the heat map `sweep.png`; prints the rows.
pub fn finish(out: &Path, meta: &Meta, rows: &[Row]) -> Result<()> {
    ensure!(rows.len() == meta.total(), "{} of {} combinations", rows.len(), meta.total());
    write_csv(out, meta, rows)?;
    for r in rows {
        println!(
            "{}  error {:.5}  max penetrations {}  {}",
            r.combo.join(" "),
            r.error,
            r.max_penetrations,
            r.status
        );
    }
    if meta.axes.len() == 2 {
        let (cols, rws) = (&meta.axes[1].1, &meta.axes[0].1);
        let values: Vec<Vec<f64>> = (0..rws.len())
            .map(|i| (0..cols.len()).map(|j| rows[i * cols.len() + j].error).collect())
            .collect();
        plot::heatmap(
            &out.join("sweep.png"),
            &format!("{}: error", meta.name),
            &meta.axes[1].0,
            &meta.axes[0].0,
            cols,
            rws,
            &values,
        )?;
    }
    println!("\nsweep.csv in {}", out.display());
    Ok(())
}

/// Writes a shard's rows (`sweep.csv` of its combinations and `shard.json`).
pub fn write_part(out: &Path, meta: &Meta, part: Shard, rows: Vec<(usize, Row)>) -> Result<()> {
    let only: Vec<Row> = rows.iter().map(|(_, r)| r.clone()).collect();
    write_csv(out, meta, &only)?;
    let items = (0..meta.total()).filter(|&i| part.owns(i)).collect();
    shard::write(out, &Part { study: "sweep".into(), shard: part, total: meta.total(), items, meta: meta.clone(), rows })?;
    println!("shard {}/{}: {} of {} combinations; shard.json in {}", part.k, part.n, only.len(), meta.total(), out.display());
    Ok(())
}
