//! Resolution override: the same case with every spacing divided by an integer `k`.
//!
//! Applied to the case text before it is parsed, so a refined case is validated exactly like a
//! hand-written one. Lengths that set the resolution scale by `1/k`: `fluid.dx`, `sph.h`, the
//! wall models' `r0` and `d_p`, the `dx` of fluid blocks and the `spacing` of wall lines and
//! boxes; explicit masses scale by `1/k²` (a particle's area). The time step scales by `1/k`
//! (the CFL and force limits are proportional to h), or by `1/k²` where that is needed to stay
//! under the viscous limit `0.125 h²/ν`; `time.steps` and `output.every` grow so that the end
//! time and the output times stay the same. Geometry does not change: a wall made of several
//! `wall_line`s keeps its layers where they were (use `wall_box` for thick walls that should
//! gain layers when refined).

use anyhow::{anyhow, bail, Context, Result};
use toml::{Table, Value};

fn scale_key(t: &mut Table, key: &str, f: f64) {
    if let Some(v) = t.get_mut(key) {
        let x = match v {
            Value::Float(x) => Some(*x),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        if let Some(x) = x {
            *v = Value::Float(x * f);
        }
    }
}

fn table<'a>(t: &'a mut Table, key: &str) -> Option<&'a mut Table> {
    t.get_mut(key).and_then(Value::as_table_mut)
}

fn number(t: &Table, path: &[&str]) -> Option<f64> {
    let mut cur = t;
    for (i, k) in path.iter().enumerate() {
        let v = cur.get(*k)?;
        if i + 1 == path.len() {
            return match v {
                Value::Float(x) => Some(*x),
                Value::Integer(n) => Some(*n as f64),
                _ => None,
            };
        }
        cur = v.as_table()?;
    }
    None
}

/// The case text refined by `k` (k = 1 returns it unchanged).
pub fn refine_text(text: &str, k: u32) -> Result<String> {
    if k == 0 {
        bail!("--refine must be at least 1");
    }
    if k == 1 {
        return Ok(text.to_string());
    }
    let kf = k as f64;
    let (l, m) = (1.0 / kf, 1.0 / (kf * kf));
    let mut t: Table = text.parse().context("reading the case for refinement")?;
    if let Some(f) = table(&mut t, "fluid") {
        scale_key(f, "dx", l);
    }
    if let Some(s) = table(&mut t, "sph") {
        scale_key(s, "h", l);
    }
    // every wall model's table: its lengths are `r0` and `d_p`
    if let Some(w) = table(&mut t, "wall") {
        for (_, model) in w.iter_mut() {
            if let Some(m) = model.as_table_mut() {
                scale_key(m, "r0", l);
                scale_key(m, "d_p", l);
            }
        }
    }
    for (list, spacing) in [("fluid_block", "dx"), ("wall_line", "spacing"), ("wall_box", "spacing")] {
        if let Some(Value::Array(items)) = t.get_mut(list) {
            for item in items.iter_mut().filter_map(Value::as_table_mut) {
                scale_key(item, spacing, l);
                scale_key(item, "mass", m);
            }
        }
    }
    // time step: 1/k, or 1/k² where the viscous limit requires it
    let dt = number(&t, &["time", "dt"]).ok_or_else(|| anyhow!("the case has no time.dt"))?;
    let steps = number(&t, &["time", "steps"]).ok_or_else(|| anyhow!("the case has no time.steps"))?;
    let h = number(&t, &["sph", "h"]).unwrap_or(0.0);
    let nu = number(&t, &["fluid", "nu"]).unwrap_or(0.0);
    let mut factor = kf;
    if nu > 0.0 && dt / kf > 0.125 * h * h / nu {
        factor = kf * kf;
    }
    let new_steps = (steps * factor).round();
    if let Some(time) = table(&mut t, "time") {
        time.insert("dt".into(), Value::Float(dt / factor));
        time.insert("steps".into(), Value::Integer(new_steps as i64));
    }
    if let Some(o) = table(&mut t, "output") {
        if let Some(Value::Integer(e)) = o.get("every").cloned() {
            o.insert("every".into(), Value::Integer(((e as f64) * factor).round() as i64));
        }
    }
    toml::to_string(&t).context("writing the refined case")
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
