//! The run loop: check the time step, step, write outputs, summarise.

use std::fs;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use wcsph_core::{DtLimits, StepReport};

use crate::output::{self, Log};
use crate::probe;
use crate::scene::Scene;
use crate::sim::{self, Engine};

/// Scalar type of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Precision {
    /// `f32`, the product.
    #[default]
    F32,
    /// `f64`, the rounding cross-check.
    F64,
}

/// How to run a scene.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (`None`: write nothing).
    pub out: Option<PathBuf>,
    /// Run even when dt exceeds a stability limit.
    pub allow_unstable: bool,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Scalar type.
    pub precision: Precision,
    /// Threads for the per-particle loops (0: all cores, the default).
    pub threads: usize,
    /// Re-sort fluid particles into cell order every this many steps (0: never).
    pub sort_every: u64,
    /// Write `checkpoint.bin` every this many steps (0: never; needs `out` and `origin`).
    pub checkpoint_every: u64,
    /// How the scene was made (stored in checkpoints so `wcsph resume` can rebuild it).
    pub origin: Option<crate::checkpoint::Origin>,
    /// Continue from this checkpoint instead of starting at step 0.
    pub resume: Option<crate::checkpoint::Checkpoint>,
}

/// What a run produced.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub name: String,
    /// Wall model.
    pub wall_model: String,
    /// `f32` or `f64`.
    pub precision: String,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Particle capacity of the world used.
    pub capacity_particles: usize,
    /// Cell capacity of the world used.
    pub capacity_cells: usize,
    /// Static memory of that world (bytes).
    pub world_bytes: usize,
    /// Steps run.
    pub steps: u64,
    /// Time step (s).
    pub dt: f64,
    /// Simulated time (s).
    pub simulated_time: f64,
    /// Wall-clock seconds of the stepping loop (output excluded).
    pub wall_seconds: f64,
    /// Particles × steps / wall seconds.
    pub particle_steps_per_second: f64,
    /// Final digest, hex.
    pub final_digest: String,
    /// Penetrated fluid particles at the end.
    pub penetrations: u32,
    /// Most penetrated particles at any step.
    pub max_penetrations: u32,
    /// Particles out of the domain at the end.
    pub out_of_domain: u32,
    /// Most out-of-domain particles at any step.
    pub max_out_of_domain: u32,
    /// Non-finite values at the end.
    pub non_finite: u32,
    /// Largest neighbour count seen.
    pub max_neighbours: u32,
    /// Most fluid–wall pairs at r = 0 skipped by Lennard-Jones in one step.
    pub max_coincident_pairs: u32,
    /// Smallest of each stability limit over the run (s).
    pub dt_limits: DtLimitsOut,
    /// Steps whose limits were below dt.
    pub unstable_steps: u64,
    /// Final fluid density range.
    pub rho_min: f64,
    /// Final fluid density range.
    pub rho_max: f64,
    /// Final kinetic energy.
    pub kinetic_energy: f64,
    /// Final largest speed.
    pub max_speed: f64,
    /// Threads used.
    pub threads: usize,
    /// "completed" or the reason the run stopped.
    pub status: String,
}

/// Serializable stability limits.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct DtLimitsOut {
    /// CFL limit.
    pub cfl: f64,
    /// Viscous limit.
    pub viscous: f64,
    /// Force limit.
    pub force: f64,
}

impl From<DtLimits> for DtLimitsOut {
    fn from(l: DtLimits) -> Self {
        Self { cfl: l.cfl, viscous: l.viscous, force: l.force }
    }
}

/// Checks dt against the limits at the initial state.
pub fn check_dt(dt: f64, limits: &DtLimits) -> Result<()> {
    let (lim, name) = limits.min();
    if dt > lim {
        bail!(
            "time step dt = {dt:e} s exceeds the {name} stability limit {lim:e} s by a factor {:.3} \
             (use a smaller dt, or --allow-unstable to run anyway)",
            dt / lim
        );
    }
    Ok(())
}

/// Runs a scene. Returns the summary; on a mid-run failure (non-finite values) the outputs so
/// far, a final dump and the summary are written and an error is returned.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary> {
    match opts.precision {
        Precision::F32 => sim::with_engine::<f32, _, _>(scene, |e| drive(scene, opts, e)),
        Precision::F64 => sim::with_engine::<f64, _, _>(scene, |e| drive(scene, opts, e)),
    }
}

fn file(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

fn drive(scene: &Scene, opts: &RunOptions, e: &mut dyn Engine) -> Result<Summary> {
    let dt = scene.params.dt;
    let threads = sim::Threads::new(opts.threads)?;
    let initial = e.initial_limits().map_err(|err| anyhow::anyhow!("{err}"))?;
    if !opts.allow_unstable && opts.resume.is_none() {
        check_dt(dt, &initial)?;
    }
    let mut progress = crate::checkpoint::Progress {
        min_limits: [initial.cfl, initial.viscous, initial.force],
        ids: (0..scene.particles.len() as u32).collect(),
        ..Default::default()
    };
    if let Some(ck) = &opts.resume {
        anyhow::ensure!(
            ck.scalar_bytes as usize == e.scalar_bytes(),
            "the checkpoint was written by a {}-byte scalar world",
            ck.scalar_bytes
        );
        anyhow::ensure!(ck.step < scene.steps, "the run had already finished ({} steps)", ck.step);
        e.restore_arrays(&scene.params, ck.step, &ck.arrays)?;
        progress = ck.progress.clone();
    }
    // only now, with the scene valid, touch the output directory
    let out = opts.out.as_deref();
    let mut log = None;
    if let (Some(dir), Some(ck)) = (out, &opts.resume) {
        log = Some(Log::resume(&file(dir, "log.csv"), ck.step)?);
    } else if let Some(dir) = out {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for entry in fs::read_dir(dir)? {
            let p = entry?.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let ours = (name.starts_with("particles_") || name.starts_with("line_"))
                && (name.ends_with(".csv") || name.ends_with(".vtk"))
                || name == "log.csv"
                || name == "summary.json";
            if ours {
                fs::remove_file(&p).with_context(|| format!("removing old {}", p.display()))?;
            }
        }
        log = Some(Log::create(&file(dir, "log.csv"))?);
    }
    let every = scene.output.every;
    let mut ids: Vec<u32> = std::mem::take(&mut progress.ids);
    let dump = |e: &dyn Engine, ids: &[u32], tag: &str| -> Result<()> {
        if let Some(dir) = out {
            let snap = e.snapshot().unpermuted(ids);
            output::write_particles(&file(dir, &format!("particles_{tag}.csv")), &snap)?;
            if scene.output.vtk {
                output::write_vtk(&file(dir, &format!("particles_{tag}.vtk")), &snap, &scene.name)?;
            }
        }
        Ok(())
    };
    if every > 0 && opts.resume.is_none() {
        dump(e, &ids, "000000")?;
    }

    let bar = if opts.progress && std::io::stderr().is_terminal() {
        let b = ProgressBar::with_draw_target(Some(scene.steps), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };

    let n = scene.particles.len();
    let [cfl, viscous, force] = progress.min_limits;
    let mut min_lim = DtLimits { cfl, viscous, force };
    let mut unstable = progress.unstable_steps;
    let mut max_pen = progress.max_penetrations;
    let mut max_ood = progress.max_out_of_domain;
    let mut max_nb = progress.max_neighbours;
    let mut max_coincident = 0;
    let mut last = StepReport::default();
    let mut status = String::from("completed");
    let mut stepping = progress.stepping_seconds;
    let first = e.step_count();
    bar.set_position(first);
    for k in first..scene.steps {
        let t0 = Instant::now();
        if opts.sort_every > 0 && k % opts.sort_every == 0 {
            e.sort_by_cell(&mut ids).map_err(|err| anyhow::anyhow!("{err}"))?;
        }
        let r = e.step_on(&threads).map_err(|err| anyhow::anyhow!("{err}"))?;
        stepping += t0.elapsed().as_secs_f64();
        min_lim.cfl = min_lim.cfl.min(r.limits.cfl);
        min_lim.viscous = min_lim.viscous.min(r.limits.viscous);
        min_lim.force = min_lim.force.min(r.limits.force);
        if r.limits.min().0 < dt {
            unstable += 1;
        }
        max_pen = max_pen.max(r.penetrations);
        max_ood = max_ood.max(r.out_of_domain);
        max_nb = max_nb.max(r.max_neighbours);
        max_coincident = max_coincident.max(r.coincident_pairs);
        last = r;
        bar.inc(1);
        if r.non_finite > 0 {
            status = format!(
                "the run blew up: stopped at step {} with {} non-finite values (first at particle {})",
                r.step,
                r.non_finite,
                r.first_non_finite.map_or("none".into(), |i| i.to_string())
            );
            break;
        }
        if r.nonpositive_density > 0 {
            status = format!(
                "the run blew up: stopped at step {} with {} fluid particles at density <= 0",
                r.step, r.nonpositive_density
            );
            break;
        }
        if every > 0 && r.step % every == 0 {
            if let Some(l) = log.as_mut() {
                l.row(&r, e.digest())?;
            }
            dump(e, &ids, &format!("{:06}", r.step))?;
        }
        if let (Some(dir), Some(origin)) = (out, &opts.origin) {
            if opts.checkpoint_every > 0 && r.step % opts.checkpoint_every == 0 && r.step < scene.steps {
                let p = crate::checkpoint::Progress {
                    max_penetrations: max_pen,
                    max_out_of_domain: max_ood,
                    max_neighbours: max_nb,
                    unstable_steps: unstable,
                    min_limits: [min_lim.cfl, min_lim.viscous, min_lim.force],
                    stepping_seconds: stepping,
                    ids: ids.clone(),
                };
                crate::checkpoint::write(dir, e.scalar_bytes() as u32, r.step, origin, &p, &e.state_arrays())?;
            }
        }
    }
    bar.finish_and_clear();

    let snap = e.snapshot().unpermuted(&ids);
    if let Some(dir) = out {
        if every == 0 || last.step % every != 0 || status != "completed" {
            if let Some(l) = log.as_mut() {
                l.row(&last, e.digest())?;
            }
        }
        output::write_particles(&file(dir, "particles_final.csv"), &snap)?;
        if scene.output.vtk {
            output::write_vtk(&file(dir, "particles_final.vtk"), &snap, &scene.name)?;
        }
        for p in &scene.probes {
            let samples = probe::sample(p, &snap, scene.params.kernel, scene.params.h);
            probe::write(&file(dir, &format!("line_{}.csv", p.name)), &samples)?;
        }
    }
    let (cap_n, cap_c) = e.capacity();
    let steps = e.step_count();
    let summary = Summary {
        name: scene.name.clone(),
        wall_model: scene.params.wall.name().to_string(),
        precision: if e.scalar_bytes() == 4 { "f32" } else { "f64" }.to_string(),
        fluid_particles: scene.n_fluid(),
        wall_particles: scene.n_wall(),
        capacity_particles: cap_n,
        capacity_cells: cap_c,
        world_bytes: e.static_bytes(),
        steps,
        dt,
        simulated_time: steps as f64 * dt,
        wall_seconds: stepping,
        particle_steps_per_second: if stepping > 0.0 {
            (n as f64) * (steps - first) as f64 / (stepping - progress.stepping_seconds).max(1e-12)
        } else {
            0.0
        },
        final_digest: format!("{:016x}", e.digest()),
        penetrations: last.penetrations,
        max_penetrations: max_pen,
        out_of_domain: last.out_of_domain,
        max_out_of_domain: max_ood,
        non_finite: last.non_finite,
        max_neighbours: max_nb,
        max_coincident_pairs: max_coincident,
        dt_limits: min_lim.into(),
        unstable_steps: unstable,
        rho_min: last.rho_min,
        rho_max: last.rho_max,
        kinetic_energy: last.kinetic_energy,
        max_speed: last.max_speed,
        threads: threads.count(),
        status: status.clone(),
    };
    if let Some(dir) = out {
        output::write_atomic(&file(dir, "summary.json"), |w| {
            serde_json::to_writer_pretty(&mut *w, &summary)?;
            w.write_all(b"\n")?;
            Ok(())
        })?;
    }
    if status != "completed" {
        bail!("{status}; outputs up to that step were written");
    }
    Ok(summary)
}
