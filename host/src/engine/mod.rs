//! The engine layer: the one stepping loop ([`drive`]) and the observers that watch it.
//!
//! Every command that steps a world goes through [`drive`]: it checks the time step, steps,
//! keeps the run statistics, stops with a typed [`Stop`] when the state leaves the physics
//! (non-finite values, density ≤ 0), calls each [`Observer`] after every step, and writes
//! checkpoints that carry the observers' state, so that a resumed run of any command finishes
//! with the bits of an uninterrupted one.

pub mod observers;
pub mod outcome;
pub mod checkpoint;
pub mod decomposition;
#[cfg(feature = "mpi")]
pub mod distributed;
pub mod memory;
pub mod output;
pub mod probe;
pub mod run;
pub mod sim;
pub mod state;

use std::time::Instant;

use anyhow::{Context, Result};
use wcsph_core::StepReport;

use checkpoint::Origin;
use sim::{Engine, Threads};
pub use outcome::{RunOutcome, RunStats, Stop};

/// The record of how a run's scene was made, written into its output directory at the start
/// (the [`Origin`] as JSON), so that analyses of the directory rebuild the same scene.
pub const ORIGIN_FILE: &str = "case.json";

/// The scene of a run: the case text it records with the command-line overrides applied
/// (errors name the case file and its lines, for a fresh run and a resumed one alike).
pub fn scene_of(o: &Origin) -> Result<crate::scenes::Scene> {
    let text = crate::scenes::overrides::apply(&o.case_text, &o.sets)?;
    let mut scene = crate::scenes::refine::parse(&text, &o.case_path, o.refine)?;
    if let Some(w) = &o.wall {
        scene.set_wall(w).map_err(anyhow::Error::msg).context("--wall")?;
    }
    if let Some(s) = o.steps {
        anyhow::ensure!(s > 0, "--steps must be at least 1");
        scene.steps = s;
    }
    if let Some(e) = o.output_every {
        scene.output.every = e;
    }
    if o.vtk {
        scene.output.vtk = true;
    }
    Ok(scene)
}

/// Something that watches the loop. Observers are called in the order given, after the
/// engine's own checks.
pub trait Observer {
    /// Key of this observer's state in a checkpoint (unique within a run).
    fn name(&self) -> &'static str;
    /// Before the first step (of a fresh run or after a resume: `resumed`). An observer that
    /// drives the engine (a controller) applies its state here.
    fn begin(&mut self, _e: &mut dyn Engine, _resumed: bool) -> Result<()> {
        Ok(())
    }
    /// After each completed step (not after one that stopped the run).
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, ids: &[u32]) -> Result<()>;
    /// After the loop, whatever the stop.
    fn end(&mut self, _e: &mut dyn Engine, _outcome: &RunOutcome) -> Result<()> {
        Ok(())
    }
    /// State to carry in a checkpoint (flush what was written so far first).
    fn save(&mut self) -> Result<serde_json::Value> {
        Ok(serde_json::Value::Null)
    }
    /// Restores what [`Observer::save`] returned, before [`Observer::begin`].
    fn restore(&mut self, _state: &serde_json::Value, _step: u64) -> Result<()> {
        Ok(())
    }
}

/// Where and how often to write checkpoints.
#[derive(Clone, Debug)]
pub struct Checkpointing {
    /// Output directory (`checkpoint.bin` goes there).
    pub dir: std::path::PathBuf,
    /// Every this many steps (0: never).
    pub every: u64,
    /// How to rebuild the scene.
    pub origin: Origin,
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct Policy {
    /// Step to run to.
    pub end_step: u64,
    /// Time step (s), to count steps over the limits.
    pub dt: f64,
    /// Check dt against the initial limits (and `extra_limits`) before a fresh start.
    pub check_dt: bool,
    /// More limits to check before the start: `(name, limit)`.
    pub extra_limits: Vec<(String, f64)>,
    /// Re-sort fluid particles into cell order every this many steps (0: never).
    pub sort_every: u64,
    /// Checkpoints.
    pub checkpoint: Option<Checkpointing>,
    /// Time each stage (and the re-sort) into this clock (`wcsph bench --perf`); the numerics
    /// are the same as an untimed step's.
    pub clock: Option<std::sync::Arc<crate::engine::sim::StageClock>>,
}

/// A run to continue: the checkpoint's step and carried state.
#[derive(Clone, Debug)]
pub struct Resume {
    /// The checkpoint.
    pub checkpoint: checkpoint::Checkpoint,
}

/// The one stepping loop. Starts fresh, or from `resume` (whose state arrays it restores).
/// Errors are for what is not the physics' fault (I/O, a bad checkpoint); the physics' own
/// stops, and a step the core refuses, come back as [`RunOutcome::stop`] (the observers'
/// `end` runs either way, so what was computed is written).
pub fn drive(
    e: &mut dyn Engine,
    params: &wcsph_core::Params,
    threads: &Threads,
    policy: &Policy,
    resume: Option<&Resume>,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let dt = policy.dt;
    let initial = e.initial_limits().map_err(|err| anyhow::anyhow!("{err}"))?;
    let mut stats = RunStats::start(&initial);
    let mut ids: Vec<u32> = (0..e.particle_count() as u32).collect();
    let refused = |dt: f64, limit: f64, name: &str| RunOutcome {
        stop: Stop::RefusedDt { dt, limit, name: name.to_string() },
        stats: RunStats::start(&initial),
        last: StepReport::default(),
        first_step: 0,
        session_seconds: 0.0,
        ids: Vec::new(),
    };
    match resume {
        Some(r) => {
            let ck = &r.checkpoint;
            anyhow::ensure!(
                ck.scalar_bytes as usize == e.scalar_bytes(),
                "the checkpoint was written by a {}-byte scalar world",
                ck.scalar_bytes
            );
            anyhow::ensure!(ck.step < policy.end_step, "the run had already finished ({} steps)", ck.step);
            e.restore_arrays(params, ck.step, &ck.arrays)?;
            stats = ck.progress.stats.clone();
            ids = ck.progress.ids.clone();
            for o in observers.iter_mut() {
                let state = ck.progress.observers.get(o.name()).cloned().unwrap_or_default();
                o.restore(&state, ck.step)
                    .with_context(|| format!("restoring the {} state from the checkpoint", o.name()))?;
            }
        }
        None if policy.check_dt => {
            let (lim, name) = initial.min();
            if dt > lim {
                return Ok(refused(dt, lim, name));
            }
            for (name, lim) in &policy.extra_limits {
                if dt > *lim {
                    return Ok(refused(dt, *lim, name));
                }
            }
        }
        None => {}
    }
    for o in observers.iter_mut() {
        o.begin(e, resume.is_some())?;
    }
    let first = e.step_count();
    let mut session = 0.0;
    let mut last = StepReport::default();
    let mut stop = Stop::Completed;
    for k in first..policy.end_step {
        let t0 = Instant::now();
        if policy.sort_every > 0 && k % policy.sort_every == 0 {
            e.sort_by_cell(&mut ids).map_err(|err| anyhow::anyhow!("{err}"))?;
            if let Some(c) = &policy.clock {
                c.add_sort(t0.elapsed().as_secs_f64());
            }
        }
        let stepped = match &policy.clock {
            Some(c) => e.step_timed(threads, c),
            None => e.step_on(threads),
        };
        let r = match stepped {
            Ok(r) => r,
            Err(err) => {
                session += t0.elapsed().as_secs_f64();
                stop = Stop::StepFailed { step: k + 1, error: err.to_string() };
                break;
            }
        };
        let spent = t0.elapsed().as_secs_f64();
        session += spent;
        stats.stepping_seconds += spent;
        stats.add(&r, dt);
        last = r;
        if r.non_finite > 0 {
            stop = Stop::NonFinite { step: r.step, count: r.non_finite, first: r.first_non_finite };
            break;
        }
        if r.nonpositive_density > 0 {
            stop = Stop::NonPositiveDensity { step: r.step, count: r.nonpositive_density };
            break;
        }
        stats.add_state(&r);
        for o in observers.iter_mut() {
            o.step(e, &r, &ids)?;
        }
        if let Some(c) = &policy.checkpoint {
            if c.every > 0 && r.step % c.every == 0 && r.step < policy.end_step {
                let mut states = std::collections::BTreeMap::new();
                for o in observers.iter_mut() {
                    states.insert(o.name().to_string(), o.save()?);
                }
                let p = checkpoint::Progress { stats: stats.clone(), ids: ids.clone(), observers: states };
                checkpoint::write(&c.dir, e.scalar_bytes() as u32, r.step, &c.origin, &p, &e.state_arrays())?;
            }
        }
    }
    let outcome = RunOutcome { stop, stats, last, first_step: first, session_seconds: session, ids };
    for o in observers.iter_mut() {
        o.end(e, &outcome)?;
    }
    Ok(outcome)
}
