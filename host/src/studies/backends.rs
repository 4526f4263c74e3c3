//! The same scene in every scalar backend of the core — f64, f32 (libm),
//! f32 with micromath's approximate square root, and I32F32 fixed point — compared with the f64
//! run and with the grid reference, with the time each takes.
//!
//! Every backend runs the scene in natural units ([`Units::natural`]: lengths in h, velocities
//! in the reference speed, masses in ρ0 h²), so that fixed point can hold it; results are
//! scaled back before comparison.

use anyhow::Result;
use wcsph_core::Real;

use crate::engine::probe::{self, Sample};
use crate::scenes::{Scene, Units};
use crate::engine::{self, Policy};
use crate::engine::sim::{self, Engine, Threads};

/// One backend's result.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Backend name.
    pub name: &'static str,
    /// Steps completed.
    pub steps: u64,
    /// Stepping seconds.
    pub seconds: f64,
    /// Error text if the run stopped.
    pub failure: Option<String>,
    /// Vertical and horizontal centreline samples, in SI units.
    pub lines: Option<(Vec<Sample>, Vec<Sample>)>,
    /// Bytes of the world.
    pub world_bytes: usize,
}

/// Runs `scene` in backend `R` (in natural units) and samples its centrelines.
pub fn run_backend<R: Real + Send>(name: &'static str, scene: &Scene, units: Units) -> Result<Outcome> {
    let s = scene.scaled(units);
    let steps = s.steps;
    sim::with_engine::<R, _, _>(&s, |e: &mut dyn Engine| {
        let policy = Policy { end_step: steps, dt: s.params.dt, ..Default::default() };
        let outcome = engine::drive(e, &s.params, &Threads::serial(), &policy, None, &mut [])?;
        let done = outcome.last.step;
        let seconds = outcome.session_seconds;
        let failure = (!outcome.stop.completed()).then(|| outcome.stop.to_string());
        let snap = e.snapshot();
        let vel = units.length / units.time;
        let find = |name: &str| s.probes.iter().find(|p| p.name == name);
        let sample = |name: &str| {
            find(name).map(|p| {
                probe::sample(p, &snap, &s.params)
                    .into_iter()
                    .map(|q| Sample {
                        s: q.s * units.length,
                        x: q.x * units.length,
                        y: q.y * units.length,
                        vx: q.vx * vel,
                        vy: q.vy * vel,
                        ..q
                    })
                    .collect::<Vec<_>>()
            })
        };
        let lines = match (sample("vertical"), sample("horizontal")) {
            (Some(v), Some(h)) if failure.is_none() => Some((v, h)),
            _ => None,
        };
        Ok(Outcome { name, steps: done, seconds, failure, lines, world_bytes: e.static_bytes() })
    })
}
