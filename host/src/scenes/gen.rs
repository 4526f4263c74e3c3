//! Case files of the validation scenes, generated at any resolution.
//!
//! Each function returns the TOML text of a case file (format: [`crate::scenes::case`]), so the scenes
//! `validate`, `bench` and `sweep` run are ordinary case files: `cases/poiseuille.toml`,
//! `cases/couette.toml`, `cases/cavity_re100.toml`, ... are these texts at their README
//! resolution (a test checks that they parse to the same scenes). Parse them with
//! [`crate::scenes::case::parse`]; fields a case file cannot express (the Taylor–Green initial
//! velocity, the hydrostatic initial density) are set on the parsed [`crate::scenes::Scene`] by
//! the validation case itself.
//!
//! Walls are `layers` rows of dummy particles at the fluid spacing, continuing the fluid's
//! cell-centred lattice (the first row at `dx/2` outside the wall line), so that the kernel
//! support of a fluid particle next to a wall is full of particles: the quintic kernel reaches
//! `3h = 3 dx`, hence three layers. The wall models (`[wall.collision]`, `[wall.lennard_jones]`)
//! act within their r0 of each wall particle on top of that.

use std::fmt::Write as _;

/// Formats a float so that TOML reads it back exactly (Rust's shortest round-trip form).
fn f(v: f64) -> String {
    let s = format!("{v:e}");
    // `1e0` is valid TOML; keep the shortest exact form
    s
}

fn pair(a: f64, b: f64) -> String {
    format!("[{}, {}]", f(a), f(b))
}

/// Which wall model a generated case selects.
pub fn wall_block(model: &str, collision: (f64, f64), lj: (f64, f64)) -> String {
    format!(
        "[wall]\nmodel = \"{model}\"\nsources = true\n[wall.collision]\nr0 = {}\nd_p = {}\n\
         [wall.lennard_jones]\nd = {}\nr0 = {}\nn1 = 12\nn2 = 4\n\n",
        f(collision.0),
        f(collision.1),
        f(lj.0),
        f(lj.1)
    )
}

/// A rectangle of wall particles on the lattice `spacing`, as a non-solid `[[wall_box]]`.
fn wall_box(out: &mut String, comment: &str, min: [f64; 2], max: [f64; 2], dx: f64, v: [f64; 2]) {
    let _ = writeln!(out, "[[wall_box]]            # {comment}");
    let _ = writeln!(
        out,
        "min = {}\nmax = {}\nspacing = {}",
        pair(min[0], min[1]),
        pair(max[0], max[1]),
        f(dx)
    );
    if v != [0.0, 0.0] {
        let _ = writeln!(out, "velocity = {}", pair(v[0], v[1]));
    }
    let _ = writeln!(out, "solid = false\n");
}

/// Time step and step count: the largest `dt <= dt_max` that lands exactly on `t_end`.
pub fn steps_for(t_end: f64, dt_max: f64) -> (f64, u64) {
    let steps = (t_end / dt_max).ceil().max(1.0) as u64;
    (t_end / steps as f64, steps)
}

/// Plane channel flows of Morris, Fox & Zhu (1997).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Body force F along +x, both plates fixed.
    Poiseuille,
    /// Upper plate moving at v0 along +x, no body force.
    Couette,
}

/// Morris et al. (1997) parameters (`reference/sph_analytic_benchmark_params.csv`).
pub mod morris {
    /// Plate gap L (m).
    pub const L: f64 = 1.0e-3;
    /// Kinematic viscosity (m²/s).
    pub const NU: f64 = 1.0e-6;
    /// Density (kg/m³).
    pub const RHO: f64 = 1.0e3;
    /// Poiseuille body force (m/s²).
    pub const F: f64 = 2.0e-4;
    /// Couette plate speed and Poiseuille steady peak speed (m/s).
    pub const V0: f64 = 2.5e-5;
}

/// Splits a trailing `+delta-sph` (δ-SPH diffusion, δ = 0.1) or `+delta-plus` (that and δ⁺
/// shifting) off a wall name: the rest, and the `[sph]` lines it asks for.
fn delta_suffix(wall: &str) -> (&str, &'static str) {
    if let Some(m) = wall.strip_suffix("+delta-plus") {
        (m, "density_diffusion = 0.1\ndiffusion_form = \"delta-sph\"\nshifting = 1.0\n")
    } else if let Some(m) = wall.strip_suffix("+delta-sph") {
        (m, "density_diffusion = 0.1\ndiffusion_form = \"delta-sph\"\n")
    } else {
        (wall, "")
    }
}

/// A channel case: `n` fluid rows across the gap (at `y = dx ... L - dx`, `dx = L/(n + 1)`;
/// the walls' first rows lie on the plates) `L = 1e-3 m`, periodic in x over
/// `max(n/2, 8)` columns, three wall layers on each side, `c = 10 v0`, `p = c² ρ`, quintic
/// kernel with `h = dx`, continuity density, stress viscosity; `dt` at 0.8 of the viscous limit
/// `0.125 h²/ν`, adjusted to land on `t_end`.
///
/// `wall` is a wall model name, or a name followed by `+generalised`: then the walls are the
/// generalised no-slip wall (Adami et al. 2012) under that model, and fluid and wall rows sit on
/// the cell centres of `dx = L/n` (fluid at `dx/2 ... L - dx/2`, walls from `dx/2` outside the
/// plates), the layout in which its extrapolation puts the no-slip line on the plates. Then
/// `+delta-sph` or `+delta-plus` may follow (δ-SPH diffusion; with δ⁺ shifting).
pub fn channel(kind: Channel, n: usize, wall: &str, t_end: f64) -> String {
    use morris::*;
    let (wall, sph_extra) = delta_suffix(wall);
    let (wall, generalised) = match wall.strip_suffix("+generalised") {
        Some(m) => (m, true),
        None => (wall, false),
    };
    let dx = if generalised { L / n as f64 } else { L / (n + 1) as f64 };
    let cols = (n / 2).max(8);
    let w = cols as f64 * dx;
    let layers = 3usize;
    let k = layers as f64;
    let (dt, steps) = steps_for(t_end, 0.8 * 0.125 * dx * dx / NU);
    let c = 10.0 * V0;
    let name = match kind {
        Channel::Poiseuille => "poiseuille",
        Channel::Couette => "couette",
    };
    let force = match kind {
        Channel::Poiseuille => F,
        Channel::Couette => 0.0,
    };
    let lid = match kind {
        Channel::Poiseuille => 0.0,
        Channel::Couette => V0,
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# {name} start-up flow (Morris, Fox & Zhu 1997): plates y = 0 and y = L = 1e-3 m, \
         periodic in x,\n# {n} fluid particles across the gap, {layers} layers of wall particles \
         on each side.\n# Generated by wcsph::validate::gen::channel; `wcsph validate` compares \
         the velocity profile\n# with the analytic series (reference/README.md).\n{}version = 1\n\
         name = \"{name}\"\n",
        if generalised { "# Generalised no-slip wall (Adami et al. 2012), particles on the cell centres.\n" } else { "" }
    );
    let margin = (k + 2.0) * dx;
    let _ = writeln!(
        s,
        "[domain]\nmin = {}\nmax = {}\nperiodic = [true, false]\n",
        pair(0.0, -margin),
        pair(w, L + margin)
    );
    let _ = writeln!(
        s,
        "[fluid]\nrho0 = {}\nc = {}\nnu = {}\neos = \"linear\"\ndx = {}\n",
        f(RHO),
        f(c),
        f(NU),
        f(dx)
    );
    let _ = writeln!(
        s,
        "[sph]\nkernel = \"quintic\"\nh = {}\ndensity = \"continuity\"\nviscosity = \"morris\"\n\
         body_force = {}\n{sph_extra}",
        f(dx),
        pair(force, 0.0)
    );
    let _ = writeln!(s, "[time]\ndt = {}\nsteps = {steps}\n", f(dt));
    let mut wb = wall_block(wall, (dx, dx), (1.0e-2, dx / 2.0));
    if generalised {
        wb = wb.replacen("sources = true\n", "sources = true\nsums = \"generalised\"\n", 1);
    }
    s.push_str(&wb);
    let _ = writeln!(
        s,
        "[container]\nmin = {}\nmax = {}\n",
        pair(0.0, 0.0),
        pair(w, L)
    );
    // the cell-centred layout of the generalised wall: shift every wall row dx/2 outwards
    let (fl, wl) = if generalised { (0.0, 0.5 * dx) } else { (dx / 2.0, 0.0) };
    // fluid rows at y = dx ... L - dx, wall rows at y = 0, -dx, ... and L, L + dx, ...: fixed
    // dummy particles put the effective no-slip line on the first wall row
    let _ = writeln!(
        s,
        "[[fluid_block]]\nmin = {}\nmax = {}\n",
        pair(0.0, fl),
        pair(w, L - fl)
    );
    let (x0, x1) = (dx / 2.0, w - dx / 2.0);
    wall_box(
        &mut s,
        "lower plate",
        [x0, -(k - 1.0) * dx - wl],
        [x1, 0.0 - wl],
        dx,
        [0.0, 0.0],
    );
    wall_box(
        &mut s,
        "upper plate",
        [x0, L + wl],
        [x1, L + (k - 1.0) * dx + wl],
        dx,
        [lid, 0.0],
    );
    let _ = writeln!(
        s,
        "[[probe]]\nname = \"profile\"\nfrom = {}\nto = {}\npoints = {}\n",
        pair(w / 2.0, 0.0),
        pair(w / 2.0, L),
        n + 1
    );
    let _ = writeln!(s, "[output]\nevery = 0\nu_ref = {}", f(V0));
    s
}

/// A lid-driven square cavity: side `l`, lid speed `u`, `n × n` fluid particles, `layers`
/// (>= 2) rows of wall particles at `dx` around it, the first rows on the walls (the lid rows
/// span the corners and move at `u`), quintic kernel with `h = dx`, continuity density,
/// `p = c² ρ`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cavity {
    /// Case name.
    pub name: String,
    /// Side (m).
    pub l: f64,
    /// Lid speed (m/s).
    pub u: f64,
    /// Kinematic viscosity (m²/s).
    pub nu: f64,
    /// Sound speed (m/s).
    pub c: f64,
    /// Density (kg/m³).
    pub rho0: f64,
    /// Particles per side.
    pub n: usize,
    /// Wall layers (>= 2).
    pub layers: usize,
    /// End time (s).
    pub t_end: f64,
    /// Largest dt wanted (s); the case uses `min(dt_max, 0.8 × CFL, 0.8 × viscous limit)`.
    pub dt_max: f64,
    /// Outputs (for averaging) every this many steps.
    pub every: u64,
    /// Wall model name.
    pub wall: String,
    /// Lennard-Jones D (m²/s²).
    pub lj_d: f64,
    /// Viscous term: `stress` or `morris`.
    pub viscosity: String,
    /// `true`: fluid on the nodes `dx ... n dx` with `dx = L/(n + 1)` and the first wall rows on
    /// the walls (fixed dummy particles put the no-slip line on their first row). `false`: the
    /// paper's layout, fluid at the cell centres of `dx = L/n` and the first wall rows on the
    /// walls, `dx/2` from the fluid.
    pub nodes: bool,
    /// Wall rows on the cell centres too, `dx/2` outside the wall lines (fluid at the cell
    /// centres of `dx = L/n`; overrides `nodes`): the layout of the generalised wall, whose
    /// extrapolation mirrors the fluid across the wall line halfway between the fluid's first
    /// row and the wall's.
    pub cell_walls: bool,
    /// Fluid formulation.
    pub form: Form,
    /// The generalised wall (Adami et al. 2012, no-slip) instead of fixed dummy particles.
    pub generalised: bool,
    /// The continuity density even with [`Form::Transport`] (whose default is the summation).
    pub continuity: bool,
}

impl Cavity {
    /// Re = 100 on the unit square (Ghia et al. 1982): U = 1, ν = 0.01, c = 10, run to t = 10.
    pub fn re100(n: usize) -> Cavity {
        Cavity {
            name: if n == 50 {
                "cavity_re100".into()
            } else {
                format!("cavity_re100_{n}")
            },
            l: 1.0,
            u: 1.0,
            nu: 0.01,
            c: 10.0,
            rho0: 1.0,
            n,
            layers: 3,
            t_end: 10.0,
            dt_max: 1.0,
            every: 0,
            wall: "collision".into(),
            lj_d: 1.0,
            viscosity: "morris".into(),
            nodes: true,
            cell_walls: false,
            form: Form::Standard,
            generalised: false,
            continuity: false,
        }
    }

    /// [`Cavity::re100`] in the accurate configuration: the transport-velocity formulation
    /// ([`Form::transport`]), the generalised no-slip wall with the collision wall on top, and
    /// both fluid and wall particles on the cell centres.
    pub fn re100_accurate(n: usize) -> Cavity {
        Cavity {
            name: if n == 50 { "cavity_re100_accurate".into() } else { format!("cavity_re100_accurate_{n}") },
            cell_walls: true,
            form: Form::transport(1.0, 10.0),
            generalised: true,
            ..Cavity::re100(n)
        }
    }

    /// [`Cavity::re100`] with δ⁺-SPH ([`Form::DeltaPlus`]: δ-SPH diffusion δ = 0.1 and Sun et
    /// al.'s shift), the generalised no-slip wall with the collision wall on top, and both fluid
    /// and wall particles on the cell centres.
    pub fn re100_delta_plus(n: usize) -> Cavity {
        Cavity {
            name: format!("cavity_re100_delta_plus_{n}"),
            cell_walls: true,
            form: Form::DeltaPlus { delta: 0.1, shift: 1.0 },
            generalised: true,
            continuity: true,
            ..Cavity::re100(n)
        }
    }

    /// The paper's cavity (SPEC §5.1: L = 1e-3 m, U = 1e-3 m/s, ν = 1e-6, c = 0.01, Re = 1,
    /// t = 0.15 s, dt = 5e-5 at n = 40) with three wall layers instead of the paper's one.
    pub fn paper_layers(n: usize) -> Cavity {
        Cavity {
            name: if n == 40 {
                "cavity_paper_3layer".into()
            } else {
                format!("cavity_paper_3layer_{n}")
            },
            l: 1.0e-3,
            u: 1.0e-3,
            nu: 1.0e-6,
            c: 0.01,
            rho0: 1000.0,
            n,
            layers: 3,
            t_end: 0.15,
            dt_max: 5.0e-5,
            every: 0,
            wall: "collision".into(),
            lj_d: 1.0e-2,
            viscosity: "stress".into(),
            nodes: false,
            cell_walls: false,
            form: Form::Standard,
            generalised: false,
            continuity: false,
        }
    }

    /// The paper's cavity in the accurate configuration: [`Cavity::paper_layers`] with the
    /// transport-velocity formulation ([`Form::transport`]) on the paper's continuity density
    /// (with the summation density one particle got through a corner; docs/accuracy.md), the
    /// generalised no-slip wall under the paper's collision wall, and fluid and wall particles
    /// on the cell centres.
    pub fn paper_accurate(n: usize) -> Cavity {
        Cavity {
            name: if n == 40 { "cavity_paper_accurate".into() } else { format!("cavity_paper_accurate_{n}") },
            cell_walls: true,
            form: Form::transport(1000.0, 0.01),
            generalised: true,
            continuity: true,
            ..Cavity::paper_layers(n)
        }
    }

    /// Particle spacing.
    pub fn dx(&self) -> f64 {
        self.l / (self.n + usize::from(self.nodes && !self.cell_walls)) as f64
    }

    /// Time step and steps.
    pub fn dt_steps(&self) -> (f64, u64) {
        let dx = self.dx();
        let cfl = 0.25 * dx / (self.c + self.u);
        let visc = 0.125 * dx * dx / self.nu;
        let (_, steps) = steps_for(self.t_end, self.dt_max.min(0.8 * cfl).min(0.8 * visc));
        // a multiple of 20, so that outputs every t_end/20 land on steps
        let steps = steps.div_ceil(20) * 20;
        (self.t_end / steps as f64, steps)
    }

    /// The case file.
    pub fn toml(&self) -> String {
        let (l, n) = (self.l, self.n);
        let dx = self.dx();
        let k = self.layers.max(2) as f64;
        let (dt, steps) = self.dt_steps();
        let re = self.u * l / self.nu;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Lid-driven cavity, Re = U L / nu = {re}: side L = {l} m, lid y = L moving at U = {u} m/s \
             in +x,\n# nu = {nu} m²/s, {n} x {n} fluid particles at cell centres, {layers} layers of \
             wall particles\n# at dx continuing the fluid lattice (the lid rows span the corners \
             and move at U),\n# c = {c} m/s, {formulation},\n# t = {t} s. Generated by wcsph::validate::gen::Cavity.\n\
             version = 1\nname = \"{name}\"\n",
            formulation = match self.form {
                Form::Standard => format!("p = c² rho, quintic kernel h = dx, continuity density, {} viscosity", self.viscosity),
                Form::Transport { .. } => format!(
                    "p = c² (rho - rho0), quintic kernel h = dx, {} density, morris viscosity",
                    if self.continuity { "continuity" } else { "summation" }
                ),
                Form::DeltaPlus { .. } => {
                    "p = c² (rho - rho0), quintic kernel h = dx, continuity density, morris viscosity".to_string()
                }
            },
            u = self.u,
            nu = self.nu,
            layers = self.layers,
            c = self.c,
            t = self.t_end,
            name = self.name
        );
        let margin = (0.2 * l).max((k + 1.0) * dx);
        let _ = writeln!(
            s,
            "[domain]\nmin = {}\nmax = {}\n",
            pair(-margin, -margin),
            pair(l + margin, l + margin)
        );
        let (eos, density, viscosity, extra) = match self.form {
            Form::Standard => ("linear", "continuity", self.viscosity.as_str(), String::new()),
            Form::Transport { .. } => (
                "affine",
                if self.continuity { "continuity" } else { "summation" },
                "morris",
                self.form.sph_lines(),
            ),
            Form::DeltaPlus { .. } => ("affine", "continuity", "morris", self.form.sph_lines()),
        };
        if self.form != Form::Standard || self.generalised {
            let _ = writeln!(
                s,
                "# Accurate configuration: {}{}; fluid and wall particles on the cell centres.\n",
                self.form.name(),
                if self.generalised { ", generalised no-slip wall (Adami et al. 2012)" } else { "" }
            );
        }
        let _ = writeln!(
            s,
            "[fluid]\nrho0 = {}\nc = {}\nnu = {}\neos = \"{eos}\"\ndx = {}\n",
            f(self.rho0),
            f(self.c),
            f(self.nu),
            f(dx)
        );
        let _ = writeln!(
            s,
            "[sph]\nkernel = \"quintic\"\nh = {}\ndensity = \"{density}\"\nviscosity = \"{viscosity}\"\n{extra}",
            f(dx),
        );
        let _ = writeln!(s, "[time]\ndt = {}\nsteps = {steps}\n", f(dt));
        let mut wb = wall_block(&self.wall, (dx, dx), (self.lj_d, dx / 2.0));
        if self.generalised {
            wb = wb.replacen("sources = true\n", "sources = true\nsums = \"generalised\"\n", 1);
        }
        s.push_str(&wb);
        let _ = writeln!(
            s,
            "[container]\nmin = {}\nmax = {}\n",
            pair(0.0, 0.0),
            pair(l, l)
        );
        let e = if self.nodes && !self.cell_walls { dx / 2.0 } else { 0.0 };
        let _ = writeln!(
            s,
            "[[fluid_block]]\nmin = {}\nmax = {}\n",
            pair(e, e),
            pair(l - e, l - e)
        );
        // first wall rows on the walls (or dx/2 outside them); the side walls between the lid
        // and bottom rows
        let (a, b) = if self.cell_walls { ((k - 0.5) * dx, 0.5 * dx) } else { ((k - 1.0) * dx, 0.0) };
        wall_box(
            &mut s,
            "lid, corners included, moving at U",
            [-a, l + b],
            [l + a, l + a],
            dx,
            [self.u, 0.0],
        );
        wall_box(&mut s, "bottom", [-a, -a], [l + a, -b], dx, [0.0, 0.0]);
        let side = if self.cell_walls { dx / 2.0 } else { dx };
        wall_box(&mut s, "left", [-a, side], [-b, l - side], dx, [0.0, 0.0]);
        wall_box(
            &mut s,
            "right",
            [l + b, side],
            [l + a, l - side],
            dx,
            [0.0, 0.0],
        );
        let pts = 2 * n + 1;
        let _ = writeln!(
            s,
            "[[probe]]               # u(y) on x = L/2\nname = \"vertical\"\nfrom = {}\nto = {}\npoints = {pts}\n",
            pair(l / 2.0, 0.0),
            pair(l / 2.0, l)
        );
        let _ = writeln!(
            s,
            "[[probe]]               # v(x) on y = L/2\nname = \"horizontal\"\nfrom = {}\nto = {}\npoints = {pts}\n",
            pair(0.0, l / 2.0),
            pair(l, l / 2.0)
        );
        let _ = writeln!(s, "[output]\nevery = {}\nu_ref = {}", self.every, f(self.u));
        s
    }
}

/// Taylor–Green vortex, periodic unit square, U = 1, Re = 100 (ν = 0.01), ρ0 = 1, c = 10,
/// `n × n` particles, quintic kernel h = dx, continuity density, stress viscosity, `p = c² ρ`,
/// no walls. The initial velocity and pressure are set by the validation case.
pub fn taylor_green(n: usize, t_end: f64) -> String {
    taylor_green_form(n, t_end, Form::Standard)
}

/// The fluid formulation of a generated periodic or cavity scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Form {
    /// The solver's defaults: `p = c² ρ`, continuity density (and the scene's own viscosity).
    Standard,
    /// The transport-velocity formulation (Adami, Hu & Adams 2013): `p = c² (ρ - ρ0)`,
    /// summation density, Morris viscosity, background pressure `p_b` (Pa).
    Transport {
        /// Background pressure.
        pb: f64,
    },
    /// δ⁺-SPH (Sun et al. 2017): `p = c² (ρ - ρ0)`, continuity density, Morris viscosity,
    /// δ-SPH density diffusion with the renormalised gradient, and particle shifting.
    DeltaPlus {
        /// Diffusion δ.
        delta: f64,
        /// Multiple of Sun et al.'s shift.
        shift: f64,
    },
}

impl Form {
    /// The transport-velocity formulation with `p_b = 8 ρ0 c²`, the background pressure the
    /// Taylor–Green and cavity measurements of docs/accuracy.md settled on.
    pub fn transport(rho0: f64, c: f64) -> Self {
        Form::Transport { pb: 8.0 * rho0 * c * c }
    }

    /// Short name for tables.
    pub fn name(&self) -> String {
        match self {
            Form::Standard => "standard".into(),
            Form::Transport { pb } => format!("TVF p_b = {pb}"),
            Form::DeltaPlus { delta, shift } => format!("δ⁺ (δ = {delta}, shift × {shift})"),
        }
    }

    /// The `[sph]` lines of the form's extra terms.
    fn sph_lines(&self) -> String {
        match *self {
            Form::Standard => String::new(),
            Form::Transport { pb } => format!("transport_pressure = {}\n", f(pb)),
            Form::DeltaPlus { delta, shift } => format!(
                "density_diffusion = {}\ndiffusion_form = \"delta-sph\"\nshifting = {}\n",
                f(delta),
                f(shift)
            ),
        }
    }
}

/// [`taylor_green`] with the fluid formulation `form`.
pub fn taylor_green_form(n: usize, t_end: f64, form: Form) -> String {
    let dx = 1.0 / n as f64;
    let c = 10.0;
    let (dt, steps) = steps_for(
        t_end,
        (0.8 * 0.25 * dx / (c + 1.0)).min(0.8 * 0.125 * dx * dx / 0.01),
    );
    let (eos, density, viscosity, extra, what) = match form {
        Form::Standard => ("linear", "continuity", "stress", String::new(), String::new()),
        Form::Transport { pb } => (
            "affine",
            "summation",
            "morris",
            form.sph_lines(),
            format!("# Transport-velocity formulation, background pressure p_b = {pb} Pa.\n"),
        ),
        Form::DeltaPlus { .. } => (
            "affine",
            "continuity",
            "morris",
            form.sph_lines(),
            format!("# {}: delta-SPH diffusion and particle shifting (Sun et al. 2017).\n", form.name()),
        ),
    };
    format!(
        "# Taylor-Green vortex (Adami, Hu & Adams 2013 set-up): periodic [0, 1]², U = 1, Re = 100,\n\
         # {n} x {n} particles; u = -cos 2pi x sin 2pi y, v = sin 2pi x cos 2pi y and the matching\n\
         # pressure are set by `wcsph validate` (a case file has no per-particle velocity).\n\
         {what}# Generated by wcsph::validate::gen::taylor_green.\nversion = 1\nname = \"taylor_green\"\n\n\
         [domain]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\nperiodic = [true, true]\n\n\
         [fluid]\nrho0 = 1.0\nc = {c:e}\nnu = 1e-2\neos = \"{eos}\"\ndx = {dx:e}\n\n\
         [sph]\nkernel = \"quintic\"\nh = {dx:e}\ndensity = \"{density}\"\nviscosity = \"{viscosity}\"\n{extra}\n\
         [time]\ndt = {dt:e}\nsteps = {steps}\n\n\
         [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n\n[output]\nevery = 0\nu_ref = 1.0\n"
    )
}

/// Hydrostatic tank (Adami, Hu & Adams 2012, §6): tank 2 × 1, water depth H = 0.9, g = 1 down,
/// ρ0 = 1000, c = 10 sqrt(g H), Tait EOS, continuity density, artificial viscosity α = 0.1,
/// quintic kernel h = dx, `n` particle layers over the depth, three wall layers, run to
/// `t_end`. The initial density is set hydrostatic by the validation case.
///
/// `wall` may end in `+generalised`: the generalised wall (Adami et al. 2012) under that model;
/// then in `+delta-sph` (δ-SPH diffusion, δ = 0.1) or `+delta-plus` (that and δ⁺ shifting).
pub fn hydrostatic(n: usize, wall: &str, t_end: f64) -> String {
    let (wall, sph_extra) = delta_suffix(wall);
    let (wall, generalised) = match wall.strip_suffix("+generalised") {
        Some(m) => (m, true),
        None => (wall, false),
    };
    let (lx, ly, depth, g) = (2.0f64, 1.0f64, 0.9f64, 1.0f64);
    let dx = depth / n as f64;
    let c = 10.0 * (g * depth).sqrt();
    let (dt, steps) = steps_for(t_end, 0.8 * 0.25 * dx / c);
    let k = 3.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Hydrostatic tank (Adami, Hu & Adams 2012, Sec. 6): tank 2 x 1, water depth H = 0.9,\n\
         # g = 1 downwards, c = 10 sqrt(g H), Tait EOS; {n} particle layers over the depth and three\n\
         # layers of wall particles. `wcsph validate` sets the initial density hydrostatic and\n\
         # compares the settled pressure with rho g (H - y).\n\
         # Generated by wcsph::validate::gen::hydrostatic.\nversion = 1\nname = \"hydrostatic\"\n"
    );
    let m = (k + 2.0) * dx;
    let _ = writeln!(
        s,
        "[domain]\nmin = {}\nmax = {}\n",
        pair(-m, -m),
        pair(lx + m, ly + 0.5)
    );
    let _ = writeln!(
        s,
        "[fluid]\nrho0 = 1000.0\nc = {}\neos = \"tait\"\ngamma = 7\ndx = {}\n",
        f(c),
        f(dx)
    );
    let _ = writeln!(
        s,
        "[sph]\nkernel = \"quintic\"\nh = {}\ndensity = \"continuity\"\nviscosity = \"artificial\"\n\
         alpha = 0.1\nbody_force = {}\n{sph_extra}",
        f(dx),
        pair(0.0, -g)
    );
    let _ = writeln!(s, "[time]\ndt = {}\nsteps = {steps}\n", f(dt));
    let mut wb = wall_block(wall, (dx, dx), (5.0 * g * depth, dx / 2.0));
    if generalised {
        wb = wb.replacen("sources = true\n", "sources = true\nsums = \"generalised\"\n", 1);
    }
    s.push_str(&wb);
    let _ = writeln!(
        s,
        "[container]\nmin = {}\nmax = {}\n",
        pair(0.0, 0.0),
        pair(lx, ly)
    );
    let _ = writeln!(
        s,
        "[[fluid_block]]\nmin = {}\nmax = {}\n",
        pair(0.0, 0.0),
        pair(lx, depth)
    );
    let a = (k - 0.5) * dx;
    let b = dx / 2.0;
    wall_box(&mut s, "floor", [-a, -a], [lx + a, -b], dx, [0.0, 0.0]);
    wall_box(&mut s, "left wall", [-a, b], [-b, ly - b], dx, [0.0, 0.0]);
    wall_box(
        &mut s,
        "right wall",
        [lx + b, b],
        [lx + a, ly - b],
        dx,
        [0.0, 0.0],
    );
    let _ = writeln!(
        s,
        "[[probe]]\nname = \"pressure\"\nfrom = {}\nto = {}\npoints = 10\n",
        pair(1.0, 0.0),
        pair(1.0, depth)
    );
    let _ = writeln!(s, "[output]\nevery = 0");
    s
}
