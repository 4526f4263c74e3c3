//! Resolution override: the same case with every spacing divided by an integer `k`.
//!
//! Applied to the case schema (`scenes::case`'s `RawCase`, written back as TOML) before the
//! scene is built, so a refined case is validated exactly like a hand-written one. Lengths
//! that set the resolution scale by `1/k`: `fluid.dx`, `sph.h`, the wall models' `r0` and `d_p`, the `dx` of fluid blocks and the `spacing` of wall lines and
//! boxes; explicit masses scale by `1/k²` (a particle's area). The time step scales by `1/k`
//! (the CFL and force limits are proportional to h), or by `1/k²` where that is needed to stay
//! under the viscous limit `0.125 h²/ν`; `time.steps` and `output.every` grow so that the end
//! time and the output times stay the same. Geometry does not change: a wall made of several
//! `wall_line`s keeps its layers where they were (use `wall_box` for thick walls that should
//! gain layers when refined).

use anyhow::{anyhow, bail, Result};

/// The case text refined by `k` (k = 1 returns it unchanged).
pub fn refine_text(text: &str, k: u32) -> Result<String> {
    if k == 0 {
        bail!("--refine must be at least 1");
    }
    if k == 1 {
        return Ok(text.to_string());
    }
    crate::scenes::case::refine_text(text, k)
}

/// Loads a case refined by `k`.
pub fn load(path: &std::path::Path, k: u32) -> Result<crate::scenes::Scene> {
    parse(&crate::scenes::case::read(path)?, &path.display().to_string(), k)
}

/// Parses a case text refined by `k`. The text must be valid as written first, so errors
/// point at the user's lines.
pub fn parse(text: &str, origin: &str, k: u32) -> Result<crate::scenes::Scene> {
    let scene = crate::scenes::case::parse(text, origin)?;
    if k == 1 {
        return Ok(scene);
    }
    let refined = refine_text(text, k)?;
    let mut s = crate::scenes::case::parse(&refined, &format!("{origin} (refined ×{k})"))
        .map_err(|e| anyhow!("{e}"))?;
    s.name = scene.name;
    Ok(s)
}
