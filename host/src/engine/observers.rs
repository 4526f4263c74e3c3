//! The observers of a run: outputs, progress, the mean-speed controller, the measured wall
//! force and time-averaged line probes.

use std::fs::{self, File};
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};
use wcsph_core::StepReport;

use super::{Observer, RunOutcome};
use crate::engine::output::{self, fmt, write_atomic, Log};
use crate::engine::probe;
use crate::scenes::{Control, LineProbe, Scene};
use crate::engine::sim::Engine;

/// A CSV file of one row per step (first column: the step), appended with a buffer and cut
/// back to a checkpoint's step on resume.
pub struct RowFile {
    path: PathBuf,
    header: String,
    file: Option<BufWriter<File>>,
}

impl RowFile {
    /// A file at `path` with `header` (opened by [`RowFile::open`]).
    pub fn new(path: PathBuf, header: &str) -> Self {
        RowFile { path, header: header.to_string(), file: None }
    }

    /// Creates the file (fresh run) or keeps its rows up to `resume_step` (resumed run: rows
    /// written after the checkpoint and torn lines are dropped).
    pub fn open(&mut self, resume_step: Option<u64>) -> Result<()> {
        let cols = self.header.split(',').count();
        let mut kept = format!("{}\n", self.header);
        if let Some(step) = resume_step {
            let text = fs::read_to_string(&self.path).unwrap_or_default();
            for line in text.lines().skip(1) {
                let s = line.split(',').next().and_then(|v| v.parse::<u64>().ok());
                if matches!(s, Some(v) if v <= step) && line.split(',').count() == cols {
                    kept.push_str(line);
                    kept.push('\n');
                }
            }
        }
        write_atomic(&self.path, |w| {
            w.write_all(kept.as_bytes())?;
            Ok(())
        })?;
        let f = fs::OpenOptions::new()
            .append(true)
            .open(&self.path)
            .with_context(|| format!("opening {}", self.path.display()))?;
        self.file = Some(BufWriter::new(f));
        Ok(())
    }

    /// Appends a row.
    pub fn row(&mut self, line: &str) -> Result<()> {
        if let Some(f) = self.file.as_mut() {
            f.write_all(line.as_bytes())
                .and_then(|_| f.write_all(b"\n"))
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }

    /// Flushes to the file.
    pub fn flush(&mut self) -> Result<()> {
        if let Some(f) = self.file.as_mut() {
            f.flush().with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }
}

/// `log.csv`, the particle dumps every `output.every` steps, and at the end the final dump and
/// the line probes.
pub struct Outputs<'a> {
    scene: &'a Scene,
    dir: PathBuf,
    log: Option<Log>,
    resume_step: Option<u64>,
}

impl<'a> Outputs<'a> {
    /// Outputs of `scene` in `dir` (a resumed run continues from `resume_step`).
    pub fn new(scene: &'a Scene, dir: &Path, resume_step: Option<u64>) -> Self {
        Outputs { scene, dir: dir.to_path_buf(), log: None, resume_step }
    }

    fn dump(&self, e: &dyn Engine, ids: &[u32], tag: &str) -> Result<()> {
        let snap = e.snapshot().unpermuted(ids);
        output::write_particles(&self.dir.join(format!("particles_{tag}.csv")), &snap)?;
        if self.scene.output.vtk {
            output::write_vtk(&self.dir.join(format!("particles_{tag}.vtk")), &snap, &self.scene.name)?;
        }
        Ok(())
    }
}

/// Removes the files a previous run wrote in `dir` (dumps, lines, log, summary, series).
pub fn clear_old_outputs(dir: &Path) -> Result<()> {
    for entry in fs::read_dir(dir)? {
        let p = entry?.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let ours = (name.starts_with("particles_") || name.starts_with("line_"))
            && (name.ends_with(".csv") || name.ends_with(".vtk"))
            || matches!(name, "log.csv" | "summary.json" | "wall_force.csv" | "control.csv");
        if ours {
            fs::remove_file(&p).with_context(|| format!("removing old {}", p.display()))?;
        }
    }
    Ok(())
}

impl Observer for Outputs<'_> {
    fn name(&self) -> &'static str {
        "outputs"
    }
    fn begin(&mut self, e: &mut dyn Engine, resumed: bool) -> Result<()> {
        let path = self.dir.join("log.csv");
        self.log = Some(match self.resume_step {
            Some(step) => Log::resume(&path, step)?,
            None => Log::create(&path)?,
        });
        if self.scene.output.every > 0 && !resumed {
            let ids: Vec<u32> = (0..self.scene.particles.len() as u32).collect();
            self.dump(e, &ids, "000000")?;
        }
        Ok(())
    }
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, ids: &[u32]) -> Result<()> {
        let every = self.scene.output.every;
        if every > 0 && r.step.is_multiple_of(every) {
            if let Some(l) = self.log.as_mut() {
                l.row(r, e.digest())?;
            }
            self.dump(e, ids, &format!("{:06}", r.step))?;
        }
        Ok(())
    }
    fn end(&mut self, e: &mut dyn Engine, o: &RunOutcome) -> Result<()> {
        let every = self.scene.output.every;
        if every == 0 || !o.last.step.is_multiple_of(every) || !o.stop.completed() {
            if let Some(l) = self.log.as_mut() {
                l.row(&o.last, e.digest())?;
            }
        }
        self.dump(e, &o.ids, "final")?;
        let snap = e.snapshot().unpermuted(&o.ids);
        for p in self.scene.probes.iter().filter(|p| p.average.is_none()) {
            let samples = probe::sample(p, &snap, &self.scene.params);
            probe::write(&self.dir.join(format!("line_{}.csv", p.name)), &samples)?;
        }
        Ok(())
    }
}

/// The progress bar (drawn only on a terminal): steps, rate and the expected remaining time.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar to `end_step`, shown when `show` and stderr is a terminal.
    pub fn new(end_step: u64, show: bool) -> Self {
        let bar = if show && std::io::stderr().is_terminal() {
            let b = ProgressBar::with_draw_target(Some(end_step), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{bar:40} {pos}/{len} steps  {per_sec}  remaining {eta}  {msg}",
            ) {
                b.set_style(style);
            }
            b
        } else {
            ProgressBar::hidden()
        };
        Progress { bar }
    }
}

impl Observer for Progress {
    fn name(&self) -> &'static str {
        "progress"
    }
    fn begin(&mut self, e: &mut dyn Engine, _resumed: bool) -> Result<()> {
        self.bar.set_position(e.step_count());
        self.bar.reset_eta();
        Ok(())
    }
    fn step(&mut self, _e: &mut dyn Engine, _r: &StepReport, _ids: &[u32]) -> Result<()> {
        self.bar.inc(1);
        Ok(())
    }
    fn end(&mut self, _e: &mut dyn Engine, _o: &RunOutcome) -> Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

/// PI controller of the fluid's mean x-velocity through a uniform body force (`[control]`).
///
/// After each step of `dt` ending at `t`, with mean velocity `ū = Σ m vx / Σ m` over the fluid:
/// `e = U(t) − ū`, `I += e dt`, `f = f0 + (2/τ) e + I/τ²` (critically damped for a plant
/// `dū/dt = f − drag`), where `U(t)` ramps linearly from 0 to U over the ramp time and `f0` is
/// the case's body force (the feed-forward). The new force acts from the next step on; the
/// y-component of the body force is the case's and stays.
#[derive(Clone, Debug)]
pub struct SpeedController {
    /// Target speed.
    pub target: f64,
    /// Ramp time of the target (0: no ramp).
    pub ramp: f64,
    kp: f64,
    ki: f64,
    f0: f64,
    integral: f64,
}

impl SpeedController {
    /// Target `u`, ramp time, time constant `tau_c`, feed-forward force `f0`.
    pub fn new(target: f64, ramp: f64, tau_c: f64, f0: f64) -> Self {
        SpeedController { target, ramp, kp: 2.0 / tau_c, ki: 1.0 / (tau_c * tau_c), f0, integral: 0.0 }
    }
    /// The target at time `t`.
    pub fn target_at(&self, t: f64) -> f64 {
        if self.ramp > 0.0 {
            self.target * (t / self.ramp).clamp(0.0, 1.0)
        } else {
            self.target
        }
    }
    /// The force for the next step, after a step of `dt` ending at `t` with mean speed `mean`.
    pub fn update(&mut self, t: f64, mean: f64, dt: f64) -> f64 {
        let e = self.target_at(t) - mean;
        self.integral += e * dt;
        self.f0 + self.kp * e + self.ki * self.integral
    }
}

/// The `[control]` observer: applies the controller after every step and writes `control.csv`
/// (`step,t,mean_vx,body_force_x`: the mean velocity after the step and the force of the next).
pub struct Controller {
    ctrl: SpeedController,
    dt: f64,
    fy: f64,
    body: f64,
    file: Option<RowFile>,
}

impl Controller {
    /// The controller of `c` for a scene with time step `dt` and body force `body` (its x part
    /// is the feed-forward); `dir`: where `control.csv` goes (`None`: nowhere).
    pub fn new(c: &Control, dt: f64, body: [f64; 2], dir: Option<&Path>) -> Self {
        Controller {
            ctrl: SpeedController::new(c.mean_speed, c.ramp, c.time_constant, body[0]),
            dt,
            fy: body[1],
            body: body[0],
            file: dir.map(|d| RowFile::new(d.join("control.csv"), "step,t,mean_vx,body_force_x")),
        }
    }
    fn apply(&self, e: &mut dyn Engine) -> Result<()> {
        e.set_body_force([self.body, self.fy]).map_err(|err| anyhow::anyhow!("{err}"))
    }
}

fn bits(v: f64) -> Value {
    json!(v.to_bits())
}

fn from_bits(v: &Value, k: &str) -> Result<f64> {
    v.get(k)
        .and_then(Value::as_u64)
        .map(f64::from_bits)
        .ok_or_else(|| anyhow::anyhow!("the saved state has no `{k}`"))
}

impl Observer for Controller {
    fn name(&self) -> &'static str {
        "control"
    }
    fn begin(&mut self, e: &mut dyn Engine, resumed: bool) -> Result<()> {
        if !resumed {
            self.body = self.ctrl.update(0.0, 0.0, 0.0);
        }
        if let Some(f) = self.file.as_mut() {
            f.open(resumed.then(|| e.step_count()))?;
        }
        self.apply(e)
    }
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, _ids: &[u32]) -> Result<()> {
        let t = r.step as f64 * self.dt;
        let (m, mtot) = e.fluid_momentum_x();
        let mean = m / mtot;
        self.body = self.ctrl.update(t, mean, self.dt);
        if let Some(f) = self.file.as_mut() {
            f.row(&format!("{},{},{},{}", r.step, fmt(t), fmt(mean), fmt(self.body)))?;
        }
        self.apply(e)
    }
    fn end(&mut self, _e: &mut dyn Engine, _o: &RunOutcome) -> Result<()> {
        self.file.as_mut().map_or(Ok(()), RowFile::flush)
    }
    fn save(&mut self) -> Result<Value> {
        if let Some(f) = self.file.as_mut() {
            f.flush()?;
        }
        Ok(json!({ "integral": bits(self.ctrl.integral), "body": bits(self.body) }))
    }
    fn restore(&mut self, s: &Value, _step: u64) -> Result<()> {
        self.ctrl.integral = from_bits(s, "integral")?;
        self.body = from_bits(s, "body")?;
        Ok(())
    }
}

/// `output.forces`: the fluid's force on the measured wall box after every step, as
/// `wall_force.csv` (`step,t,fx,fy`, N per unit depth).
pub struct WallForce {
    file: RowFile,
    dt: f64,
}

impl WallForce {
    /// Writes `dir/wall_force.csv`.
    pub fn new(dir: &Path, dt: f64) -> Self {
        WallForce { file: RowFile::new(dir.join("wall_force.csv"), "step,t,fx,fy"), dt }
    }
}

impl Observer for WallForce {
    fn name(&self) -> &'static str {
        "wall_force"
    }
    fn begin(&mut self, e: &mut dyn Engine, resumed: bool) -> Result<()> {
        self.file.open(resumed.then(|| e.step_count()))
    }
    fn step(&mut self, _e: &mut dyn Engine, r: &StepReport, _ids: &[u32]) -> Result<()> {
        let f = r.wall_force;
        self.file.row(&format!("{},{},{},{}", r.step, fmt(r.step as f64 * self.dt), fmt(f[0]), fmt(f[1])))
    }
    fn end(&mut self, _e: &mut dyn Engine, _o: &RunOutcome) -> Result<()> {
        self.file.flush()
    }
    fn save(&mut self) -> Result<Value> {
        self.file.flush()?;
        Ok(Value::Null)
    }
}

/// The time-averaged line probes (`[[probe]]` with `average_from`): sampled every
/// `sample_every` steps from that time on, averaged, written as `line_NAME.csv` at the end with
/// the number of samples in `line_NAME.json`.
pub struct AveragedProbes<'a> {
    scene: &'a Scene,
    dir: PathBuf,
    probes: Vec<&'a LineProbe>,
    sums: Vec<Vec<[f64; 5]>>,
    n: u64,
}

impl<'a> AveragedProbes<'a> {
    /// The averaged probes of `scene` (none: an observer that does nothing).
    pub fn new(scene: &'a Scene, dir: &Path) -> Self {
        let probes: Vec<&LineProbe> = scene.probes.iter().filter(|p| p.average.is_some()).collect();
        let sums = probes.iter().map(|p| vec![[0.0; 5]; p.points.max(2)]).collect();
        AveragedProbes { scene, dir: dir.to_path_buf(), probes, sums, n: 0 }
    }
    /// Whether the scene has any.
    pub fn any(&self) -> bool {
        !self.probes.is_empty()
    }
}

impl Observer for AveragedProbes<'_> {
    fn name(&self) -> &'static str {
        "averaged_probes"
    }
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, ids: &[u32]) -> Result<()> {
        let t = r.step as f64 * self.scene.params.dt;
        let due: Vec<usize> = (0..self.probes.len())
            .filter(|&k| {
                self.probes[k]
                    .average
                    .is_some_and(|a| t >= a.from * (1.0 - 1e-12) && r.step.is_multiple_of(a.every))
            })
            .collect();
        if due.is_empty() {
            return Ok(());
        }
        let snap = e.snapshot().unpermuted(ids);
        let it = probe::Interp::new(&snap, &self.scene.params);
        for k in due {
            let pts = probe::points(self.probes[k]);
            for (acc, (x, y)) in self.sums[k].iter_mut().zip(pts) {
                let v = it.at(x, y);
                for (a, b) in acc.iter_mut().zip(v) {
                    *a += b;
                }
            }
        }
        self.n += 1;
        Ok(())
    }
    fn end(&mut self, _e: &mut dyn Engine, _o: &RunOutcome) -> Result<()> {
        for (k, p) in self.probes.iter().enumerate() {
            let inv = if self.n > 0 { 1.0 / self.n as f64 } else { f64::NAN };
            let samples: Vec<probe::Sample> = probe::points(p)
                .into_iter()
                .zip(&self.sums[k])
                .enumerate()
                .map(|(i, ((x, y), acc))| probe::Sample {
                    s: probe::distance(p, i),
                    x,
                    y,
                    vx: acc[0] * inv,
                    vy: acc[1] * inv,
                    p: acc[2] * inv,
                    rho: acc[3] * inv,
                    tau_xy: acc[4] * inv,
                })
                .collect();
            probe::write(&self.dir.join(format!("line_{}.csv", p.name)), &samples)?;
            let Some(a) = p.average else {
                anyhow::bail!("probe {}: the time-averaging observer holds only averaged probes", p.name);
            };
            write_atomic(&self.dir.join(format!("line_{}.json", p.name)), |w| {
                serde_json::to_writer_pretty(
                    &mut *w,
                    &json!({ "average_from": a.from, "sample_every": a.every, "samples": self.n }),
                )?;
                w.write_all(b"\n")?;
                Ok(())
            })?;
        }
        Ok(())
    }
    fn save(&mut self) -> Result<Value> {
        let sums: Vec<Vec<u64>> =
            self.sums.iter().map(|s| s.iter().flatten().map(|v| v.to_bits()).collect()).collect();
        Ok(json!({ "n": self.n, "sums": sums }))
    }
    fn restore(&mut self, s: &Value, _step: u64) -> Result<()> {
        if !self.any() {
            return Ok(());
        }
        self.n = s.get("n").and_then(Value::as_u64).ok_or_else(|| anyhow::anyhow!("no sample count"))?;
        let sums: Vec<Vec<u64>> = serde_json::from_value(s.get("sums").cloned().unwrap_or_default())
            .context("the probe sums")?;
        anyhow::ensure!(sums.len() == self.sums.len(), "the checkpoint holds {} averaged probes", sums.len());
        for (dst, src) in self.sums.iter_mut().zip(sums) {
            anyhow::ensure!(src.len() == 5 * dst.len(), "an averaged probe's point count changed");
            for (d, c) in dst.iter_mut().zip(src.chunks_exact(5)) {
                for (a, b) in d.iter_mut().zip(c) {
                    *a = f64::from_bits(*b);
                }
            }
        }
        Ok(())
    }
}
