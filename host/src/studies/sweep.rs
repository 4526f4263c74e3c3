//! A grid of parameter values (`wcsph sweep CASE --param KEY=V1,V2,... [--param KEY=...]`).
//!
//! Loads the case file, and for every combination of the given values sets the parameters,
//! runs the scene (f32) and records the error, the most penetrated particles and whether it
//! stayed stable. Keys: `wall.model` (none, lennard-jones, collision), `wall.d` (LJ D),
//! `wall.r0` (r0 of the selected model), `wall.d_p` (collision d_p), `wall.n1`, `wall.n2`,
//! `fluid.c`, `time.dt`, `time.steps`. The error: for a cavity case (probes `vertical` and
//! `horizontal`, a square container) `max(σ(v_y), σ(v_x))` against the grid reference at the
//! case's Re = U L/ν and end time; otherwise none (NaN). Writes `sweep.csv` and, for two
//! parameters, a heat map `sweep.png` of the error (grey: failed) to `--out` (default
//! `out/sweep`).


use anyhow::{bail, Context, Result};
use wcsph_core::WallModel;

use crate::scenes::Scene;

/// Sets one parameter on a scene.
pub fn set(scene: &mut Scene, key: &str, value: &str) -> Result<()> {
    let num = || -> Result<f64> {
        value
            .parse::<f64>()
            .with_context(|| format!("{key}: `{value}` is not a number"))
    };
    match key {
        "wall.model" => scene.set_wall(value).map_err(anyhow::Error::msg)?,
        "wall.d" | "wall.r0" | "wall.d_p" | "wall.n1" | "wall.n2" => {
            let v = num()?;
            let apply = |w: &mut WallModel| -> Result<()> {
                match (w, key) {
                    (WallModel::LennardJones { d, .. }, "wall.d") => *d = v,
                    (WallModel::LennardJones { r0, .. }, "wall.r0")
                    | (WallModel::Collision { r0, .. }, "wall.r0") => *r0 = v,
                    (WallModel::LennardJones { n1, .. }, "wall.n1") => *n1 = v as u32,
                    (WallModel::LennardJones { n2, .. }, "wall.n2") => *n2 = v as u32,
                    (WallModel::Collision { d_p, .. }, "wall.d_p") => *d_p = v,
                    _ => {}
                }
                Ok(())
            };
            let is_lj = matches!(scene.params.wall, WallModel::LennardJones { .. });
            let is_col = matches!(scene.params.wall, WallModel::Collision { .. });
            match key {
                "wall.d" | "wall.n1" | "wall.n2" if !is_lj => {
                    bail!("{key} needs wall.model = lennard-jones")
                }
                "wall.d_p" if !is_col => bail!("{key} needs wall.model = collision"),
                "wall.r0" if !is_lj && !is_col => bail!("{key} needs a wall model"),
                _ => {}
            }
            apply(&mut scene.params.wall)?;
            apply(&mut scene.wall_choices.lennard_jones)?;
            apply(&mut scene.wall_choices.collision)?;
            scene
                .params
                .validate()
                .map_err(|e| anyhow::anyhow!("{key} = {value}: {e}"))?;
        }
        "fluid.c" => scene.params.c = num()?,
        "time.dt" => scene.params.dt = num()?,
        "time.steps" => scene.steps = num()? as u64,
        other => bail!("unknown sweep key `{other}`"),
    }
    Ok(())
}
