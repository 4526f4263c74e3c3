//! The `wall_penetration` target's input: a wall scene from fuzzer bytes. The scenes, their
//! runs and the envelope live in the host crate (`wcsph::scenes::walls`, shared with `wcsph envelope`)
//! and are re-exported here; [`run`] takes every step through the step checks of [`check`].

use arbitrary::Arbitrary;
use wcsph_core::{Eos, KernelKind, Real, StepReport, Viscosity, WorldError};

pub use wcsph::scenes::walls::*;

use crate::check;
use crate::num::{lin, log, signed};

/// The fuzzer's input: a wall scene in dimensionless units.
#[derive(Arbitrary, Clone, Debug)]
pub struct WallInput {
    /// Geometry.
    pub geometry: Geometry,
    /// Wall spacing `s/h` in `0.25..=2` (u8, linear).
    pub spacing: u8,
    /// Wall model.
    pub model: ModelIn,
    /// Walls take part in the SPH sums.
    pub sources: bool,
    /// Kernel (mod 3).
    pub kernel: u8,
    /// EOS: even = linear, odd = Tait γ = 7.
    pub eos: u8,
    /// Viscosity (mod 4): none, stress, Morris, artificial.
    pub viscosity: u8,
    /// `c dt / h`, log in `1e-3..=0.5`.
    pub cfl: u16,
    /// Largest initial speed `|v| dt / h`, log in `1e-4..=1`.
    pub speed: u16,
    /// Instead of `speed`: the largest initial speed as a fraction `0.3..=1` of the envelope's
    /// speed limit for this scene ([`Spec::speed_limit`]), to put runs near the envelope's edge.
    pub relative: Option<u16>,
    /// Body force `g dt² / h` per axis, `±1e-3` (i8 linear).
    pub body: (i8, i8),
    /// Steps, `1 + steps % 200`.
    pub steps: u8,
    /// Physical scale: which `(h, dt)` pair.
    pub scale: u8,
    /// Compute in `f64` instead of `f32`.
    pub double: bool,
    /// Fluid particles (first 8 used; at least one).
    pub fluid: Vec<FluidIn>,
}

/// Wall model, dimensionless.
#[derive(Arbitrary, Clone, Copy, Debug)]
pub enum ModelIn {
    /// No reaction force.
    None,
    /// Lennard-Jones.
    LennardJones {
        /// `r0/h` in `0.25..=1.5`.
        r0: u16,
        /// `D dt²/h²`, log in `1e-8..=1e-1`.
        d: u16,
        /// Exponents: 0 = (12, 4) (the paper's), otherwise `n2 = 1 + e % 6`, `n1 = n2 + 1 + e/6 % 12`.
        exps: u8,
    },
    /// Particle collision.
    Collision {
        /// `r0/h` in `0.25..=2`.
        r0: u16,
        /// `d_p/h` in `0.25..=2`.
        dp: u16,
        /// Collide only approaching pairs.
        approach_only: bool,
        /// Form: `% 3` = 0 impulse (guarded), 1 impulse without the guard, 2 literal.
        form: u8,
    },
}

/// One fluid particle: a place relative to the geometry and a velocity direction.
#[derive(Arbitrary, Clone, Copy, Debug)]
pub struct FluidIn {
    /// First coordinate (meaning depends on the geometry).
    pub a: u16,
    /// Second coordinate.
    pub b: u16,
    /// Velocity x component, times the input's `speed`.
    pub vx: i16,
    /// Velocity y component.
    pub vy: i16,
}

impl WallInput {
    /// The dimensionless scene of this input.
    pub fn spec(&self) -> Option<Spec> {
        if self.fluid.is_empty() {
            return None;
        }
        let kernel = [
            KernelKind::Quintic,
            KernelKind::CubicSpline,
            KernelKind::WendlandC2,
        ][self.kernel as usize % 3];
        let model = match self.model {
            ModelIn::None => Model::None,
            ModelIn::LennardJones { r0, d, exps } => {
                let (n1, n2) = if exps == 0 {
                    (12, 4)
                } else {
                    let n2 = 1 + (exps as u32 % 6);
                    (n2 + 1 + (exps as u32 / 6) % 12, n2)
                };
                Model::LennardJones {
                    r0: lin(r0, 0.25, 1.5),
                    d: log(d, 1e-8, 1e-1),
                    n1,
                    n2,
                }
            }
            ModelIn::Collision {
                r0,
                dp,
                approach_only,
                form,
            } => Model::Collision {
                r0: lin(r0, 0.25, 2.0),
                dp: lin(dp, 0.25, 2.0),
                approach_only,
                form: collision_form(form),
            },
        };
        let vmax = log(self.speed, 1e-4, 1.0);
        let fluid = self
            .fluid
            .iter()
            .take(8)
            .map(|f| {
                let pos = match self.geometry {
                    Geometry::Straight { .. } => [lin(f.a, 0.0, 1.0), lin(f.b, 0.0, 3.0)],
                    Geometry::Corner { .. } => [lin(f.a, 0.0, 3.0), lin(f.b, 0.0, 3.0)],
                    Geometry::Box { .. } => [lin(f.a, 0.0, 1.0), lin(f.b, 0.0, 1.0)],
                    Geometry::Solid { .. } => [lin(f.a, 0.0, 4.0), lin(f.b, 0.0, 3.0)],
                };
                (pos, [signed(f.vx) * vmax, signed(f.vy) * vmax])
            })
            .collect();
        let mut spec = Spec {
            geometry: self.geometry,
            s: lin(self.spacing as u16 * 257, 0.25, 2.0),
            model,
            sources: self.sources,
            kernel,
            eos: if self.eos % 2 == 0 {
                Eos::Linear
            } else {
                Eos::Tait { gamma: 7 }
            },
            viscosity: match self.viscosity % 4 {
                0 => Viscosity::None,
                1 => Viscosity::Stress,
                2 => Viscosity::Morris,
                _ => Viscosity::Artificial {
                    alpha: 0.1,
                    beta: 0.0,
                },
            },
            cfl: log(self.cfl, 1e-3, 0.5),
            body: [
                self.body.0 as f64 / 128.0 * 1e-3,
                self.body.1 as f64 / 128.0 * 1e-3,
            ],
            steps: 1 + self.steps as u32 % 200,
            scale: SCALES[self.scale as usize % SCALES.len()],
            double: self.double,
            fluid,
        };
        if let Some(f) = self.relative {
            let limit = spec.speed_limit(&Limits::DEFAULT);
            let now = spec
                .fluid
                .iter()
                .map(|(_, v)| v[0].hypot(v[1]))
                .fold(0.0, f64::max);
            if limit > 0.0 && now > 0.0 {
                let k = lin(f, 0.3, 1.0) * limit / now;
                for (_, v) in spec.fluid.iter_mut() {
                    *v = [v[0] * k, v[1] * k];
                }
            }
        }
        Some(spec)
    }
}

/// Steps through [`check::step_checked`]: a failed step or a broken invariant panics (the
/// fuzzer's crash).
#[derive(Clone, Copy, Debug, Default)]
pub struct Checked;

impl Stepper for Checked {
    fn step<R: Real>(&mut self, w: &mut WallWorld<R>) -> Result<StepReport, WorldError> {
        let g = check::grid_of(w);
        Ok(check::step_checked(w, &g))
    }
}

/// Runs a scene in `f32` or `f64`, checking every step (see [`check`]); `None` when the world
/// refuses the scene (capacity, parameters).
pub fn run(sc: &WallScene) -> Option<Outcome> {
    run_with(sc, &mut Checked)
}

/// The collision form a fuzzer byte selects.
pub fn collision_form(b: u8) -> wcsph_core::CollisionForm {
    [
        wcsph_core::CollisionForm::Impulse,
        wcsph_core::CollisionForm::ImpulseUnguarded,
        wcsph_core::CollisionForm::Literal,
    ][b as usize % 3]
}
