//! Geometry-independent pieces of the stream function–vorticity solvers: the node fields,
//! second-order central stencils for velocity and vorticity transport, the stable time step and
//! the SSP-RK3 integrator.
//!
//! Non-dimensional form, `ν = 1/Re`:
//!
//! ```text
//! ∂ω/∂t + u ∂ω/∂x + v ∂ω/∂y = ν ∇²ω,    ∇²ψ = -ω,    u = ∂ψ/∂y,  v = -∂ψ/∂x
//! ```
//!
//! A geometry supplies a [`Closure`]: given the interior vorticity it solves for the stream
//! function, sets the boundary vorticity and the velocity at the interior nodes. The stencils only
//! touch interior nodes and their four neighbours, so a periodic direction is handled by keeping a
//! halo column that the closure fills with periodic copies.

use anyhow::Result;

/// A uniform grid of `nx × ny` square cells of side `h`; nodes row-major by y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell side.
    pub h: f64,
}

impl Grid {
    /// Distance between rows in the node arrays.
    pub fn stride(&self) -> usize {
        self.nx + 1
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        (self.nx + 1) * (self.ny + 1)
    }
}

/// Vorticity, stream function and velocity at every node.
#[derive(Clone, Debug)]
pub(crate) struct Fields {
    pub grid: Grid,
    pub omega: Vec<f64>,
    pub psi: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
}

impl Fields {
    /// All fields zero.
    pub fn zeros(grid: Grid) -> Self {
        let n = grid.nodes();
        Fields {
            grid,
            omega: vec![0.0; n],
            psi: vec![0.0; n],
            u: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    /// `u = ∂ψ/∂y`, `v = -∂ψ/∂x` at the interior nodes by central differences.
    pub fn velocity_from_psi(&mut self) {
        let Grid { nx, ny, h } = self.grid;
        let s = self.grid.stride();
        let inv2h = 0.5 / h;
        let len = nx - 1;
        for j in 1..ny {
            let c = j * s;
            let psi = &self.psi;
            let (pw, pe) = (&psi[c..c + len], &psi[c + 2..c + 2 + len]);
            let (ps, pn) = (
                &psi[c - s + 1..c - s + 1 + len],
                &psi[c + s + 1..c + s + 1 + len],
            );
            let u = &mut self.u[c + 1..c + 1 + len];
            for k in 0..len {
                u[k] = (pn[k] - ps[k]) * inv2h;
            }
            let v = &mut self.v[c + 1..c + 1 + len];
            for k in 0..len {
                v[k] = (pw[k] - pe[k]) * inv2h;
            }
        }
    }

    /// Largest `|u|` and `|v|` over all nodes, and whether every velocity is finite.
    pub fn max_speeds(&self) -> (f64, f64, bool) {
        let (mut um, mut vm, mut sum) = (0.0f64, 0.0f64, 0.0f64);
        for (u, v) in self.u.iter().zip(&self.v) {
            um = um.max(u.abs());
            vm = vm.max(v.abs());
            sum += u.abs() + v.abs();
        }
        (um, vm, sum.is_finite())
    }
}

/// Makes the fields consistent with the interior vorticity: stream function, boundary
/// vorticity and interior velocity.
pub(crate) trait Closure {
    /// Updates `f.psi`, the boundary entries of `f.omega`, and `f.u`, `f.v`, from the interior of `f.omega`.
    fn close(&mut self, f: &mut Fields) -> Result<()>;
}

/// `out = -u ∂ω/∂x - v ∂ω/∂y + ν ∇²ω` at the interior nodes (second-order central differences).
/// Boundary entries of `out` are not written.
pub(crate) fn transport_rhs(f: &Fields, nu: f64, out: &mut [f64]) {
    let Grid { nx, ny, h } = f.grid;
    let s = f.grid.stride();
    let inv2h = 0.5 / h;
    let d = nu / (h * h);
    let len = nx - 1;
    for j in 1..ny {
        let c = j * s;
        let w = &f.omega;
        let (ww, wc, we) = (
            &w[c..c + len],
            &w[c + 1..c + 1 + len],
            &w[c + 2..c + 2 + len],
        );
        let (ws, wn) = (
            &w[c - s + 1..c - s + 1 + len],
            &w[c + s + 1..c + s + 1 + len],
        );
        let (u, v) = (&f.u[c + 1..c + 1 + len], &f.v[c + 1..c + 1 + len]);
        let o = &mut out[c + 1..c + 1 + len];
        for k in 0..len {
            let adv = u[k] * (we[k] - ww[k]) + v[k] * (wn[k] - ws[k]);
            let lap = we[k] + ww[k] + wn[k] + ws[k] - 4.0 * wc[k];
            o[k] = d * lap - inv2h * adv;
        }
    }
}

/// Fraction of the SSP-RK3 linear stability limit used.
pub(crate) const SAFETY: f64 = 0.8;

/// Largest stable SSP-RK3 step for the central-difference transport operator, times [`SAFETY`].
///
/// The operator's Fourier symbol has real part in `[-8ν/h², 0]` (viscous) and imaginary part
/// within `±(|u|max + |v|max)/h` (convective). SSP-RK3 is stable on `[-2.51, 0]` and on
/// `±i√3`, and on the triangle between them, hence
/// `dt (8ν/h²/2.51 + (|u|+|v|)/(√3 h)) ≤ SAFETY`.
pub(crate) fn stable_dt(h: f64, nu: f64, umax: f64, vmax: f64) -> f64 {
    let viscous = 8.0 * nu / (h * h) / 2.51;
    let convective = (umax + vmax) / (3.0f64.sqrt() * h);
    SAFETY / (viscous + convective)
}

/// Scratch for the three-stage strong-stability-preserving Runge–Kutta scheme (Shu & Osher).
#[derive(Clone, Debug)]
pub(crate) struct Rk3 {
    w0: Vec<f64>,
    rhs: Vec<f64>,
}

impl Rk3 {
    /// Scratch for a grid.
    pub fn new(grid: Grid) -> Self {
        Rk3 {
            w0: vec![0.0; grid.nodes()],
            rhs: vec![0.0; grid.nodes()],
        }
    }

    /// Advances `f` by `dt`. On entry the fields must be closed; on return they are closed at
    /// the new time (three closures per step).
    pub fn step(
        &mut self,
        f: &mut Fields,
        nu: f64,
        dt: f64,
        closure: &mut impl Closure,
    ) -> Result<()> {
        self.w0.copy_from_slice(&f.omega);
        // (weight of ω⁰, weight of the Euler update of the current stage)
        const STAGES: [(f64, f64); 3] = [(0.0, 1.0), (0.75, 0.25), (1.0 / 3.0, 2.0 / 3.0)];
        for (a, b) in STAGES {
            transport_rhs(f, nu, &mut self.rhs);
            // Whole arrays: boundary vorticity is overwritten by the closure, rhs is 0 there.
            for ((w, w0), r) in f.omega.iter_mut().zip(&self.w0).zip(&self.rhs) {
                *w = a * w0 + b * (*w + dt * r);
            }
            closure.close(f)?;
        }
        Ok(())
    }
}
