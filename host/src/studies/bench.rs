//! Speed against error at increasing resolution.
//!
//! For each wall model (collision, Lennard-Jones) and each resolution (`--sizes`, fluid
//! particles per side; default 20, 40, 80, quick 20, 40):
//! - `cavity-re1`: the paper cavity with three wall layers ([`gen::Cavity::paper_layers`]) to
//!   t = 0.15 s, error `max(σ(v_y), σ(v_x))` against the grid reference (128²) at Re = 1 and the
//!   same time;
//! - `cavity-re100`: the Re = 100 unit cavity ([`gen::Cavity::re100`]) to t = 2 (transient, to
//!   keep the fine runs affordable), error against the grid reference at Re = 100, t = 2;
//! - `poiseuille`: the channel ([`gen::channel`]) to t = 0.225 s, relative L2 error against the
//!   analytic series at that time.
//!
//! Writes `bench.csv` (case, wall, particles, steps, simulated time, wall s, particle-steps/s,
//! pair interactions/s, bytes per particle, error) and `bench.png` (error against particle-steps)
//! to `--out` (default `out/bench`). Pair interactions are the fluid particles' neighbours
//! within the support (minimum image), counted on the final state, times steps. Bytes per
//! particle: the static memory of the world used divided by the particles of the scene.
//! Timings are single runs on whatever machine runs this: a benchmark, not a test.


use anyhow::Result;


/// One row of bench.csv.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    /// Case.
    pub case: String,
    /// Wall model.
    pub wall: String,
    /// Particles per side.
    pub n: usize,
    /// Particles (fluid + wall).
    pub particles: usize,
    /// Steps run.
    pub steps: u64,
    /// Simulated time.
    pub simulated_time: f64,
    /// Stepping wall-clock seconds.
    pub wall_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Pair interactions per second.
    pub pair_interactions_per_s: f64,
    /// Static world bytes per particle.
    pub bytes_per_particle: f64,
    /// Error metric.
    pub error: f64,
    /// Metric name.
    pub metric: String,
    /// completed or the failure.
    pub status: String,
}

/// The bench's wall columns: the two wall models, and the collision wall with the accuracy
/// ingredients: the transport velocity (`accurate`) and δ⁺-SPH (`delta-plus`), each with the
/// generalised wall.
pub const BENCH_WALLS: [&str; 4] = ["collision", "lennard-jones", "collision+accurate", "collision+delta-plus"];

pub fn write_csv(dir: &std::path::Path, rows: &[BenchRow]) -> Result<()> {
    let mut w = csv::Writer::from_path(dir.join("bench.csv"))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}
