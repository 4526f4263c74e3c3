//! `wcsph bench`: speed against error, and the stage timings with `--perf` (the studies: [`crate::studies::bench`], [`crate::studies::perf`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{Context, Result};
use crate::scenes::case;
use crate::scenes::gen::{self, Channel};
use crate::plot;
use crate::studies::validate::{self, drive};
use crate::studies::bench::*;

/// Arguments of `wcsph bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Small sizes only (20, 40).
    #[arg(long)]
    pub quick: bool,
    /// Fluid particles per side, comma separated (overrides the default 20,40,80).
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<usize>,
    /// Cases, comma separated: cavity-re1, cavity-re100, poiseuille.
    #[arg(long, value_delimiter = ',')]
    pub cases: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Throughput instead of accuracy: particle-steps/s, pairs/s, time per stage and thread
    /// scaling at about 10⁴, 10⁵, 10⁶ particles (`--sizes` then gives target particle counts;
    /// `--quick`: 10³, 10⁴ in seconds). Writes perf.csv (host/src/studies/perf.rs).
    #[arg(long)]
    pub perf: bool,
    /// With --perf: case files, comma separated (default cases/cavity_paper.toml,cases/dam_break.toml).
    #[arg(long, value_delimiter = ',')]
    pub perf_cases: Vec<PathBuf>,
    /// With --perf: thread counts, comma separated (default 1,2).
    #[arg(long, value_delimiter = ',')]
    pub threads: Vec<usize>,
    /// With --perf: measured rounds after the warm-up (default 5; --quick 3).
    #[arg(long)]
    pub repeats: Option<usize>,
    /// With --perf: particle-steps per run (default 1.5e6; --quick 1e5).
    #[arg(long)]
    pub budget: Option<f64>,
    /// With --perf: cell-order sort every N steps within a run (0: never, as `wcsph run`).
    #[arg(long, default_value_t = 0)]
    pub sort_every: u64,
    /// With --perf: keep the pair list shared by the step's pair passes (as `wcsph run
    /// --pair-list`).
    #[arg(long)]
    pub pair_list: bool,
}

/// Runs `wcsph bench`.
pub fn run(a: &Args) -> Result<()> {
    if a.perf {
        let mut p = crate::studies::perf::PerfArgs::new(a.quick, a.out.clone());
        if !a.perf_cases.is_empty() {
            p.cases = a.perf_cases.clone();
        }
        if !a.sizes.is_empty() {
            p.targets = a.sizes.clone();
        }
        if !a.threads.is_empty() {
            p.threads = a.threads.clone();
        }
        if let Some(r) = a.repeats {
            p.repeats = r;
        }
        if let Some(b) = a.budget {
            anyhow::ensure!(b > 0.0, "--budget must be > 0");
            p.budget = b;
        }
        p.sort_every = a.sort_every;
        p.pair_list = a.pair_list;
        crate::studies::perf::run(&p)?;
        return Ok(());
    }
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let sizes = if !a.sizes.is_empty() {
        a.sizes.clone()
    } else if a.quick {
        vec![20, 40]
    } else {
        vec![20, 40, 80]
    };
    let cases: Vec<String> = if a.cases.is_empty() {
        vec![
            "cavity-re1".into(),
            "cavity-re100".into(),
            "poiseuille".into(),
        ]
    } else {
        a.cases.clone()
    };
    let ref1 = validate::grid_reference(1.0, 0.15, 128)?;
    let ref100 = validate::grid_reference(100.0, 2.0, 128)?;
    let pts = validate::paper_points();
    let mut rows = Vec::new();
    for c in &cases {
        // `collision+accurate`: the accuracy ingredients (docs/accuracy.md) under the collision
        // wall: the cavities' accurate configurations, the generalised wall in the channel
        for wall in BENCH_WALLS {
            let accurate = wall == "collision+accurate";
            let delta_plus = wall == "collision+delta-plus";
            let dp_form = gen::Form::DeltaPlus { delta: 0.1, shift: 1.0 };
            for &n in &sizes {
                eprintln!("bench: {c} {wall} {n} ...");
                let (scene, err, metric, o_steps, o_wall, o_bytes, pairs, status) = match c.as_str()
                {
                    "cavity-re1" | "cavity-re100" => {
                        let (cav, reference) = if c == "cavity-re1" {
                            (
                                if accurate {
                                    gen::Cavity::paper_accurate(n)
                                } else if delta_plus {
                                    gen::Cavity { form: dp_form, ..gen::Cavity::paper_accurate(n) }
                                } else {
                                    gen::Cavity {
                                        wall: wall.into(),
                                        ..gen::Cavity::paper_layers(n)
                                    }
                                },
                                &ref1,
                            )
                        } else {
                            (
                                gen::Cavity {
                                    wall: if accurate || delta_plus { "collision".into() } else { wall.into() },
                                    t_end: 2.0,
                                    ..if accurate {
                                        gen::Cavity::re100_accurate(n)
                                    } else if delta_plus {
                                        gen::Cavity::re100_delta_plus(n)
                                    } else {
                                        gen::Cavity::re100(n)
                                    }
                                },
                                &ref100,
                            )
                        };
                        let scene = case::parse(&cav.toml(), "generated cavity")?;
                        let r = validate::cavity_run(
                            scene.clone(),
                            &[scene.steps],
                            pts.clone(),
                            pts.clone(),
                        )?;
                        let o = &r.outcome;
                        let err = match o.samples.first() {
                            Some((_, (u, v))) if o.ok() => {
                                let su = drive::sigma(u, &reference.u_on_vertical_centreline(&pts));
                                let sv =
                                    drive::sigma(v, &reference.v_on_horizontal_centreline(&pts));
                                su.max(sv)
                            }
                            _ => f64::NAN,
                        };
                        let pairs = drive::fluid_pairs(&o.last, &scene);
                        (
                            scene,
                            err,
                            "max(sigma_vy, sigma_vx) vs grid",
                            o.steps,
                            o.wall_seconds,
                            o.world_bytes,
                            pairs,
                            o.failure.clone(),
                        )
                    }
                    "poiseuille" => {
                        let w = if accurate {
                            "collision+generalised"
                        } else if delta_plus {
                            "collision+generalised+delta-plus"
                        } else {
                            wall
                        };
                        let r = validate::channel_run(Channel::Poiseuille, n, w, 0.225)?;
                        let o = &r.outcome;
                        let err = if o.ok() {
                            o.samples.last().map_or(f64::NAN, |s| s.1 .1)
                        } else {
                            f64::NAN
                        };
                        let pairs = drive::fluid_pairs(&o.last, &r.scene);
                        (
                            r.scene.clone(),
                            err,
                            "L2 rel. v_x at t = 0.225 s",
                            o.steps,
                            o.wall_seconds,
                            o.world_bytes,
                            pairs,
                            o.failure.clone(),
                        )
                    }
                    other => anyhow::bail!(
                        "unknown bench case `{other}` (cavity-re1, cavity-re100, poiseuille)"
                    ),
                };
                let np = scene.particles.len();
                let ps = if o_wall > 0.0 {
                    np as f64 * o_steps as f64 / o_wall
                } else {
                    f64::NAN
                };
                rows.push(BenchRow {
                    case: c.clone(),
                    wall: wall.into(),
                    n,
                    particles: np,
                    steps: o_steps,
                    simulated_time: o_steps as f64 * scene.params.dt,
                    wall_s: o_wall,
                    particle_steps_per_s: ps,
                    pair_interactions_per_s: if o_wall > 0.0 {
                        pairs as f64 * o_steps as f64 / o_wall
                    } else {
                        f64::NAN
                    },
                    bytes_per_particle: o_bytes as f64 / np as f64,
                    error: err,
                    metric: metric.into(),
                    status: status.unwrap_or_else(|| "completed".into()),
                });
                write_csv(&a.out, &rows)?;
            }
        }
    }
    println!(
        "{:<13} {:<14} {:>4} {:>9} {:>7} {:>8} {:>9} {:>12} {:>12} {:>9} {:>10}  status",
        "case",
        "wall",
        "n",
        "particles",
        "steps",
        "t",
        "wall s",
        "p-steps/s",
        "pairs/s",
        "B/part",
        "error"
    );
    for r in &rows {
        println!(
            "{:<13} {:<14} {:>4} {:>9} {:>7} {:>8.4} {:>9.2} {:>12.3e} {:>12.3e} {:>9.1} {:>10.5}  {}",
            r.case, r.wall, r.n, r.particles, r.steps, r.simulated_time, r.wall_s, r.particle_steps_per_s, r.pair_interactions_per_s, r.bytes_per_particle, r.error, r.status
        );
    }
    let mut series = Vec::new();
    let mut k = 0;
    for c in &cases {
        for wall in BENCH_WALLS {
            k += 1;
            series.push(plot::Series {
                label: format!("{c} {wall}"),
                points: rows
                    .iter()
                    .filter(|r| &r.case == c && r.wall == wall)
                    .map(|r| (r.wall_s, r.error))
                    .collect(),
                mark: plot::Mark::LineDots,
                color: plot::PALETTE[k % plot::PALETTE.len()],
            });
        }
    }
    plot::line_chart(
        &a.out.join("bench.png"),
        "Error against wall time",
        "wall s (one thread)",
        "error",
        &series,
        (true, true),
    )?;
    println!("\nbench.csv and bench.png in {}", a.out.display());
    Ok(())
}
