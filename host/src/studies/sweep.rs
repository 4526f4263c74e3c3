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


use anyhow::{bail, ensure, Result};

use crate::scenes::Scene;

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
