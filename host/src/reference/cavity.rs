//! Incompressible Navier–Stokes reference solution of the 2-D lid-driven cavity.
//!
//! # Problem
//!
//! Non-dimensional unit square `[0, 1]²` (lengths in units of the side `L`, velocities in units
//! of the lid speed `U`, time in `L/U`). The lid `y = 1` moves along +x at speed 1, the other
//! three walls are at rest, no-slip everywhere; `Re = U L / ν`. The fluid starts at rest and the
//! lid starts impulsively at `t = 0`. The run ends either at a given time ([`End::Time`]) or at
//! steady state ([`End::Steady`]).
//!
//! # Method
//!
//! Stream function–vorticity form on a uniform grid of `N × N` cells (`(N + 1)²` nodes, the
//! walls on nodes), second order in space:
//!
//! * vorticity transport `∂ω/∂t + u·∇ω = ∇²ω / Re` with central differences for both terms;
//! * `∇²ψ = -ω` (five-point, `ψ = 0` on the walls) by an exact direct solve: a sine transform
//!   in x and tridiagonal sweeps in y ([`super::poisson::DirichletPoisson`]);
//! * Thom's wall vorticity, `ω_w = -2 ψ₁ / h² - 2 U_w / h` (`ψ₁` the stream function one node
//!   inside, `U_w` the wall's tangential speed: 1 on the lid, 0 elsewhere);
//! * velocity at the interior nodes by central differences of `ψ`;
//! * time: three-stage SSP Runge–Kutta, the step chosen every step from the viscous
//!   (`8/(Re h²)`) and convective (`(|u|+|v|)max / h`) bounds of the scheme's stability region
//!   (module `transport`), the last step clipped to land exactly on the end time.
//!
//! Corner nodes belong to the lid for the velocity (`u = 1` at `(0, 1)` and `(1, 1)`, as the
//! top-row wall particles of the SPH case); no stencil uses the corner vorticity.
//!
//! # Accuracy and cost
//!
//! At `Re = 100`, `N = 128` the steady centreline profiles agree with Ghia, Ghia & Shin (1982,
//! their 129 × 129 grid) to an RMS of 0.0020 in `u` and 0.0042 in `v` over their table points
//! (the test asserts 0.005). Most of that is Ghia's own error: on refinement (N = 64, 128, 256)
//! this solver's extrema converge at second order to `u_min ≈ -0.2140`, `v_min ≈ -0.2538`,
//! `v_max ≈ 0.1796`, the values of high-accuracy solutions, while Ghia's are about 1.5 % (u) and
//! 3 % (v) smaller in magnitude.
//!
//! The time step is limited by the viscous bound, `dt ≈ 0.25 Re h²`, and each step costs three
//! Poisson solves, about 0.8 ms per step at `N = 128` (one core of the 2-core development
//! machine, optimised build). Hence: `Re = 100`, `N = 128` to steady state (tolerance 1e-4,
//! reached at `t ≈ 13.6` in about 10 800 steps) takes 8–10 s on an idle core (up to 16 s with the
//! other core busy compiling), and is the module's slowest test; `Re = 1`, `T = 0.15` takes
//! 0.05 s at `N = 32`, 0.5–0.8 s at `N = 64` and 7–11 s at `N = 128`; the cost of a run grows like
//! `N⁴ T / Re` while the viscous bound dominates. Central differencing needs the cell Reynolds
//! number `Re / N` to stay moderate (below about 10) for smooth profiles: at `Re = 1000`,
//! `N = 128` is stable but under-resolved by about 3 % at the extrema.
//!
//! # Output
//!
//! [`write_centrelines`] writes the two centreline profiles in the column layout of the SPH
//! line probes (`s,x,y,vx,vy,p,rho`), scaled to a dimensional run. The solver is incompressible
//! and does not compute a pressure, so `p` is written as 0 and `rho` as 1.

use std::path::Path;

use anyhow::{bail, ensure, Context, Result};

use super::poisson::DirichletPoisson;
use super::transport::{stable_dt, Closure, Fields, Grid, Rk3};

/// Smallest number of cells per side accepted.
pub const MIN_N: usize = 8;
/// Largest number of cells per side accepted (memory and run time grow like `N²` and `N⁴`).
pub const MAX_N: usize = 4096;
/// Largest number of time steps a run may need before it is refused.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// When a cavity run ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    /// At this non-dimensional time `t U / L` (`>= 0`); the last step is clipped to land on it.
    Time(f64),
    /// When the largest change of velocity per unit time, `max |∂u/∂t|, |∂v/∂t|` over all
    /// nodes in units of `U² / L`, falls below `tol`; an error if that has not happened by
    /// `max_time`.
    Steady {
        /// Tolerance on the velocity change per unit time (`> 0`), e.g. `1e-4`.
        tol: f64,
        /// Give up (with an error) at this non-dimensional time (`> 0`).
        max_time: f64,
    },
}

/// Parameters of a cavity run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CavityConfig {
    /// Reynolds number `U L / ν` (`> 0`).
    pub re: f64,
    /// Cells per side (`MIN_N ..= MAX_N`); 128 gives Ghia's grid.
    pub n: usize,
    /// When to stop.
    pub end: End,
}

/// A cavity solution on the grid nodes, non-dimensional.
///
/// Node arrays hold `(n + 1)²` values row-major by y: node `(i, j)`, at `x = i / n`, `y = j / n`,
/// is at index `j * (n + 1) + i`.
#[derive(Clone, Debug)]
pub struct CavitySolution {
    /// Cells per side.
    pub n: usize,
    /// Reynolds number.
    pub re: f64,
    /// Time reached, `t U / L`.
    pub t: f64,
    /// Time steps taken.
    pub steps: u64,
    /// `max |∂u/∂t|, |∂v/∂t|` over the nodes during the last step (units `U² / L`);
    /// infinite when no step was taken.
    pub residual: f64,
    psi: Vec<f64>,
    omega: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
}

/// Solves the cavity flow described by `cfg`.
///
/// Errors on an invalid configuration (`n` outside `MIN_N..=MAX_N`, `re <= 0`, non-finite or
/// negative times and tolerances, a run needing more than [`MAX_STEPS`] steps), when the
/// solution stops being finite, and when a steady run has not converged by `max_time`.
pub fn solve(cfg: &CavityConfig) -> Result<CavitySolution> {
    validate(cfg)?;
    let n = cfg.n;
    let nu = 1.0 / cfg.re;
    let h = 1.0 / n as f64;
    let grid = Grid { nx: n, ny: n, h };
    let mut fields = Fields::zeros(grid);
    set_wall_velocity(&mut fields);
    let mut closure = CavityClosure::new(grid)?;
    closure.close(&mut fields)?;

    let horizon = match cfg.end {
        End::Time(t) => t,
        End::Steady { max_time, .. } => max_time,
    };
    // The first step is the largest the viscous bound allows (|u| <= 1 then, growing little).
    let (um, vm, _) = fields.max_speeds();
    let dt0 = stable_dt(h, nu, um, vm);
    let estimate = horizon / dt0;
    ensure!(
        estimate.is_finite() && estimate <= MAX_STEPS as f64,
        "cavity run would need about {estimate:.3e} time steps (limit {MAX_STEPS}); \
         raise Re or lower N or the end time"
    );

    let mut rk = Rk3::new(grid);
    let (mut u_prev, mut v_prev) = (fields.u.clone(), fields.v.clone());
    let mut t = 0.0f64;
    let mut steps = 0u64;
    let mut residual = f64::INFINITY;
    loop {
        match cfg.end {
            End::Time(end) if t >= end => break,
            End::Steady { tol, .. } if residual < tol => break,
            End::Steady { max_time, .. } if t >= max_time => bail!(
                "cavity at Re = {} on {n}x{n} not steady by t = {max_time}: \
                 max |du/dt| = {residual:.3e}",
                cfg.re
            ),
            _ => {}
        }
        let (um, vm, finite) = fields.max_speeds();
        ensure!(
            finite,
            "cavity solution diverged at t = {t} after {steps} steps"
        );
        let mut dt = stable_dt(h, nu, um, vm);
        let mut last = false;
        if t + dt >= horizon {
            dt = horizon - t;
            last = true;
        }
        ensure!(
            dt > 0.0 && t + dt > t,
            "cavity time step underflow at t = {t}"
        );
        u_prev.copy_from_slice(&fields.u);
        v_prev.copy_from_slice(&fields.v);
        rk.step(&mut fields, nu, dt, &mut closure)?;
        t = if last { horizon } else { t + dt };
        steps += 1;
        residual = max_change(&fields.u, &u_prev).max(max_change(&fields.v, &v_prev)) / dt;
        ensure!(
            residual.is_finite(),
            "cavity solution diverged at t = {t} after {steps} steps"
        );
    }
    let Fields {
        psi, omega, u, v, ..
    } = fields;
    Ok(CavitySolution {
        n,
        re: cfg.re,
        t,
        steps,
        residual,
        psi,
        omega,
        u,
        v,
    })
}

fn validate(cfg: &CavityConfig) -> Result<()> {
    ensure!(
        (MIN_N..=MAX_N).contains(&cfg.n),
        "cavity needs {MIN_N} to {MAX_N} cells per side, got {}",
        cfg.n
    );
    ensure!(
        cfg.re.is_finite() && cfg.re > 0.0,
        "cavity Reynolds number must be positive and finite, got {}",
        cfg.re
    );
    match cfg.end {
        End::Time(t) => ensure!(
            t.is_finite() && t >= 0.0,
            "cavity end time must be finite and >= 0, got {t}"
        ),
        End::Steady { tol, max_time } => {
            ensure!(
                tol.is_finite() && tol > 0.0,
                "cavity steady tolerance must be positive and finite, got {tol}"
            );
            ensure!(
                max_time.is_finite() && max_time > 0.0,
                "cavity steady max_time must be positive and finite, got {max_time}"
            );
        }
    }
    Ok(())
}

fn max_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| {
        let d = (x - y).abs();
        // NaN-propagating maximum.
        if d > m || d.is_nan() {
            d
        } else {
            m
        }
    })
}

/// Boundary velocities: lid row (corners included) `u = 1`, everything else 0.
fn set_wall_velocity(f: &mut Fields) {
    let Grid { nx, ny, .. } = f.grid;
    let s = f.grid.stride();
    for i in 0..=nx {
        f.u[ny * s + i] = 1.0;
    }
}

/// Poisson solve, Thom's wall vorticity and interior velocity for the cavity.
struct CavityClosure {
    poisson: DirichletPoisson,
    rhs: Vec<f64>,
}

impl CavityClosure {
    fn new(grid: Grid) -> Result<Self> {
        Ok(CavityClosure {
            poisson: DirichletPoisson::new(grid.nx, grid.ny, grid.h)?,
            rhs: vec![0.0; grid.nodes()],
        })
    }
}

impl Closure for CavityClosure {
    fn close(&mut self, f: &mut Fields) -> Result<()> {
        for (r, w) in self.rhs.iter_mut().zip(&f.omega) {
            *r = -w;
        }
        // psi's boundary stays 0 (all walls on one streamline).
        self.poisson.solve(&self.rhs, &mut f.psi)?;
        let Grid { nx, ny, h } = f.grid;
        let s = f.grid.stride();
        let c = -2.0 / (h * h);
        let lid = -2.0 / h;
        for i in 1..nx {
            f.omega[i] = c * f.psi[s + i];
            f.omega[ny * s + i] = c * f.psi[(ny - 1) * s + i] + lid;
        }
        for j in 1..ny {
            f.omega[j * s] = c * f.psi[j * s + 1];
            f.omega[j * s + nx] = c * f.psi[j * s + nx - 1];
        }
        f.velocity_from_psi();
        Ok(())
    }
}

impl CavitySolution {
    /// Grid spacing `1 / n`.
    pub fn h(&self) -> f64 {
        1.0 / self.n as f64
    }

    /// Stream function at the nodes (0 on the walls), layout as described on the type.
    pub fn stream_function(&self) -> &[f64] {
        &self.psi
    }

    /// Vorticity `∂v/∂x - ∂u/∂y` at the nodes (Thom's values on the walls; the corners hold 0).
    pub fn vorticity(&self) -> &[f64] {
        &self.omega
    }

    /// `u / U` at the nodes.
    pub fn u_nodes(&self) -> &[f64] {
        &self.u
    }

    /// `v / U` at the nodes.
    pub fn v_nodes(&self) -> &[f64] {
        &self.v
    }

    /// Velocity `(u, v) / U` at a point of the unit square by bilinear interpolation of the node
    /// values (exact at the nodes). Points outside are clamped onto the square; a non-finite
    /// coordinate gives `(NaN, NaN)`.
    pub fn velocity(&self, x: f64, y: f64) -> (f64, f64) {
        if !x.is_finite() || !y.is_finite() {
            return (f64::NAN, f64::NAN);
        }
        let n = self.n;
        let s = n + 1;
        let locate = |c: f64| {
            let g = c.clamp(0.0, 1.0) * n as f64;
            let i = (g.floor() as usize).min(n - 1);
            (i, g - i as f64)
        };
        let (i, tx) = locate(x);
        let (j, ty) = locate(y);
        let at = |a: &[f64]| {
            let k = j * s + i;
            let (a00, a10, a01, a11) = (a[k], a[k + 1], a[k + s], a[k + s + 1]);
            (1.0 - ty) * ((1.0 - tx) * a00 + tx * a10) + ty * ((1.0 - tx) * a01 + tx * a11)
        };
        (at(&self.u), at(&self.v))
    }

    /// `u / U` on the vertical centreline `x = 0.5` at the given `y` values.
    pub fn u_on_vertical_centreline(&self, ys: &[f64]) -> Vec<f64> {
        ys.iter().map(|&y| self.velocity(0.5, y).0).collect()
    }

    /// `v / U` on the horizontal centreline `y = 0.5` at the given `x` values.
    pub fn v_on_horizontal_centreline(&self, xs: &[f64]) -> Vec<f64> {
        xs.iter().map(|&x| self.velocity(x, 0.5).1).collect()
    }
}

/// Writes the centreline profiles of `sol` as `line_vertical.csv` (from `(0.5, 0)` to
/// `(0.5, 1)`) and `line_horizontal.csv` (from `(0, 0.5)` to `(1, 0.5)`) in `dir` (created if
/// missing), `points` samples per line, ends included, columns `s,x,y,vx,vy,p,rho`.
///
/// `s` is the distance from the line's start. Coordinates are multiplied by `length` (the
/// cavity side, e.g. 1e-3 m) and velocities by `speed` (the lid speed, e.g. 1e-3 m/s), so the
/// files compare directly with a dimensional SPH run's line probes. The incompressible solver
/// has no equation of state: `p` is written as 0 and `rho` as 1.
pub fn write_centrelines(
    sol: &CavitySolution,
    dir: &Path,
    points: usize,
    length: f64,
    speed: f64,
) -> Result<()> {
    ensure!(
        points >= 2,
        "a centreline needs at least 2 points, got {points}"
    );
    ensure!(
        length.is_finite() && length > 0.0,
        "centreline length scale must be positive and finite, got {length}"
    );
    ensure!(
        speed.is_finite() && speed > 0.0,
        "centreline speed scale must be positive and finite, got {speed}"
    );
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, vertical) in [("line_vertical.csv", true), ("line_horizontal.csv", false)] {
        let path = dir.join(name);
        let mut w = csv::Writer::from_path(&path)
            .with_context(|| format!("creating {}", path.display()))?;
        w.write_record(["s", "x", "y", "vx", "vy", "p", "rho"])?;
        for k in 0..points {
            let s = k as f64 / (points - 1) as f64;
            let (x, y) = if vertical { (0.5, s) } else { (s, 0.5) };
            let (u, v) = sol.velocity(x, y);
            let row = [
                s * length,
                x * length,
                y * length,
                u * speed,
                v * speed,
                0.0,
                1.0,
            ];
            w.write_record(row.iter().map(|x| x.to_string()))?;
        }
        w.flush()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn read_table(name: &str) -> Vec<(f64, f64)> {
        let path = format!(
            "{}/../../shared/reference/{name}",
            env!("CARGO_MANIFEST_DIR")
        );
        let mut r = csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let h = r.headers().unwrap().clone();
        let col = |c: &str| {
            h.iter()
                .position(|x| x == c)
                .unwrap_or_else(|| panic!("{path}: no {c}"))
        };
        let (grid, val) = if name.ends_with("_u.csv") {
            (col("y_grid"), col("u"))
        } else {
            (col("x_grid"), col("v"))
        };
        r.records()
            .map(|rec| {
                let rec = rec.unwrap();
                (rec[grid].parse().unwrap(), rec[val].parse().unwrap())
            })
            .collect()
    }

    fn rms(q: &[f64], table: &[(f64, f64)]) -> f64 {
        (q.iter()
            .zip(table)
            .map(|(a, (_, b))| (a - b).powi(2))
            .sum::<f64>()
            / table.len() as f64)
            .sqrt()
    }

    /// Steady Re = 100 on Ghia's 129 x 129 node grid against their Tables I and II.
    #[test]
    fn ghia_re100_centrelines() {
        let start = std::time::Instant::now();
        let sol = solve(&CavityConfig {
            re: 100.0,
            n: 128,
            end: End::Steady {
                tol: 1e-4,
                max_time: 100.0,
            },
        })
        .unwrap();
        let elapsed = start.elapsed().as_secs_f64();
        let tu = read_table("ghia1982_re100_u.csv");
        let tv = read_table("ghia1982_re100_v.csv");
        assert_eq!((tu.len(), tv.len()), (17, 17));
        let u = sol.u_on_vertical_centreline(&tu.iter().map(|p| p.0).collect::<Vec<_>>());
        let v = sol.v_on_horizontal_centreline(&tv.iter().map(|p| p.0).collect::<Vec<_>>());
        let (su, sv) = (rms(&u, &tu), rms(&v, &tv));
        println!(
            "Ghia Re=100 N=128: sigma_u = {su:.5}, sigma_v = {sv:.5} (t = {:.3}, {} steps, residual {:.2e}, {elapsed:.2} s)",
            sol.t, sol.steps, sol.residual
        );
        assert!(su <= 0.005 && sv <= 0.005, "sigma_u {su}, sigma_v {sv}");
    }

    #[test]
    fn bad_configs_are_errors() {
        let ok = CavityConfig {
            re: 1.0,
            n: 16,
            end: End::Time(0.01),
        };
        let bad = [
            CavityConfig { n: 7, ..ok },
            CavityConfig { n: 0, ..ok },
            CavityConfig { n: MAX_N + 1, ..ok },
            CavityConfig { re: 0.0, ..ok },
            CavityConfig { re: -1.0, ..ok },
            CavityConfig { re: f64::NAN, ..ok },
            CavityConfig {
                re: f64::INFINITY,
                ..ok
            },
            CavityConfig {
                end: End::Time(-1.0),
                ..ok
            },
            CavityConfig {
                end: End::Time(f64::NAN),
                ..ok
            },
            CavityConfig {
                end: End::Time(f64::INFINITY),
                ..ok
            },
            CavityConfig {
                end: End::Steady {
                    tol: 0.0,
                    max_time: 1.0,
                },
                ..ok
            },
            CavityConfig {
                end: End::Steady {
                    tol: f64::NAN,
                    max_time: 1.0,
                },
                ..ok
            },
            CavityConfig {
                end: End::Steady {
                    tol: 1e-3,
                    max_time: 0.0,
                },
                ..ok
            },
            CavityConfig {
                end: End::Steady {
                    tol: 1e-3,
                    max_time: f64::INFINITY,
                },
                ..ok
            },
            // Far too many steps: refused up front instead of running for ever.
            CavityConfig { re: 1e-12, ..ok },
        ];
        for cfg in bad {
            assert!(solve(&cfg).is_err(), "{cfg:?} accepted");
        }
        // Not steady in the time allowed.
        assert!(solve(&CavityConfig {
            end: End::Steady {
                tol: 1e-9,
                max_time: 0.01
            },
            ..ok
        })
        .is_err());
        let sol = solve(&ok).unwrap();
        let dir = std::env::temp_dir();
        assert!(write_centrelines(&sol, &dir, 1, 1.0, 1.0).is_err());
        assert!(write_centrelines(&sol, &dir, 5, 0.0, 1.0).is_err());
        assert!(write_centrelines(&sol, &dir, 5, 1.0, f64::NAN).is_err());
        let (u, v) = sol.velocity(f64::NAN, 0.5);
        assert!(u.is_nan() && v.is_nan());
    }

    /// Re = 1 at T = 0.15: the run lands on T, the N = 32 and N = 64 profiles agree, the lid and
    /// walls are honoured.
    #[test]
    fn grid_consistency_re1() {
        let run = |n| {
            solve(&CavityConfig {
                re: 1.0,
                n,
                end: End::Time(0.15),
            })
            .unwrap()
        };
        let (coarse, fine) = (run(32), run(64));
        assert_eq!(coarse.t, 0.15);
        assert_eq!(fine.t, 0.15);
        let s: Vec<f64> = (0..=40).map(|k| k as f64 / 40.0).collect();
        let du = coarse
            .u_on_vertical_centreline(&s)
            .iter()
            .zip(fine.u_on_vertical_centreline(&s))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let dv = coarse
            .v_on_horizontal_centreline(&s)
            .iter()
            .zip(fine.v_on_horizontal_centreline(&s))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let uc = fine.velocity(0.5, 0.5).0;
        println!(
            "Re=1 T=0.15: u(0.5,0.5) N=32 {:.5} N=64 {uc:.5}; max |du| {du:.2e}, max |dv| {dv:.2e}",
            coarse.velocity(0.5, 0.5).0
        );
        assert!(du < 5e-3 && dv < 5e-3, "du {du}, dv {dv}");
        assert!(uc < -0.1 && uc > -0.3, "u(0.5, 0.5) = {uc}");
        assert_eq!(fine.velocity(0.5, 1.0), (1.0, 0.0));
        assert_eq!(fine.velocity(0.5, 0.0), (0.0, 0.0));
        assert_eq!(fine.velocity(0.0, 0.5), (0.0, 0.0));
        // Centreline files: header, ends included, scaled.
        let dir = std::env::temp_dir().join(format!("wcsph-cavity-{}", std::process::id()));
        write_centrelines(&fine, &dir, 41, 1e-3, 1e-3).unwrap();
        let text = std::fs::read_to_string(dir.join("line_vertical.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "s,x,y,vx,vy,p,rho");
        assert_eq!(lines.len(), 42);
        assert_eq!(lines[41], "0.001,0.0005,0.001,0.001,0,0,1");
        let h = std::fs::read_to_string(dir.join("line_horizontal.csv")).unwrap();
        assert!(h.lines().nth(1).unwrap().starts_with("0,0,0.0005,0,0,"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
