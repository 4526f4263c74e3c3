//! Wall reaction-force models (SPEC §3).
//!
//! Wall ("dummy") particles sit on the wall, are never integrated, and carry the wall's
//! prescribed velocity. On top of their part in the SPH sums, a wall model adds an acceleration
//! to fluid particle i from every wall particle j closer than the model's range `r0`.
//! Adding a model means adding a variant here and its arm in [`WallConsts::acceleration`].
//!
//! # The collision wall as an impulse, and why it is stable
//!
//! The paper gives the collision's momentum change per time step, `ΔK_ij = -m_i (v_i - v_j) w_ij`
//! with `w_ij = 1/(1 + 5 r_ij²/d_p²)` (Eq. 25), but not where in the leapfrog it enters. As an
//! acceleration `a = ΔK/(m dt)` in the predicted state ([`CollisionForm::Literal`]) it is lagged:
//! with `F = Σ_j w_ij` the damper `a = -F v/dt` inside the predictor has the recurrence
//! `v' = (1 - F) v + (F²/2) v_prev`, whose second root is negative for every `F > 0` (-0.24 at
//! `F = 0.57`, the value along a straight wall of the paper's spacing; -0.54 at 0.86 in a corner)
//! and leaves the unit circle at `F ≈ 1.24`: the velocity flips sign every step and grows.
//!
//! [`CollisionForm::Impulse`] (the default) applies the momentum change as what it is, a jump of
//! the velocity that moves the particle: after the kick (and the XSPH correction), before the
//! drift, on `v*`. With `F_i = Σ_j w_ij` and `S_i = Σ_j w_ij ṽ_j` over the wall particles in
//! contact,
//!
//! `v_i ← v*_i - (F_i v*_i - S_i) / max(1, F_i)`.
//!
//! For `F ≤ 1` this is exactly the sum of the paper's impulses; it can be written
//! `v_i = (1 - F) v*_i + F v̄` with `v̄ = S/F` the contacts' mean wall velocity, so
//! `v_i - v̄ = (1 - F)(v*_i - v̄)`: a contraction toward the wall's velocity, with no
//! sign-flipping mode and no lag. Where contacts pile up (`F > 1`, a corner, a particle pressed
//! between wall particles) the cap gives `v_i = v̄`: the summed impulses would overshoot, the
//! capped one stops the particle relative to the wall. The new speed is a convex combination of
//! `|v*|` and the wall speeds, so the impulse never adds energy, at any `F`, `dt` or `d_p`.
//!
//! A dummy particle never moves along the line of centres (β = 0 in Eq. 24: it is fixed), so a
//! moving wall exchanges only its surface (tangential) velocity:
//! `ṽ_j = v_j - (v_j·e_ij) e_ij`, `e_ij = x_ij/r_ij` (identical to `v_j` for a stationary wall).
//! With `approach_only` (the default of the impulse form) a pair collides only when
//! `(v*_i - ṽ_j)·x_ij < 0`.

use crate::grid::{any_cell_near, for_each_within, Bins, Grid};
use crate::error::{Param, ParamError};
use crate::real::{powi, Real};
use crate::particle::Kind;

/// The wall model of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum WallModel {
    /// No reaction force (paper Fig. 4).
    #[default]
    None,
    /// Lennard-Jones repulsion (Eq. 18; Monaghan 1994; Liu & Liu `external_force`):
    /// `a_i += D [(r0/r)^n1 - (r0/r)^n2] x_ij / r²` for `r < r0`.
    ///
    /// The paper prints `x_ij / r`; an acceleration with D in m²/s² needs `x_ij / r²`, which is
    /// what the reference code computes. A wall and a fluid particle at the same point
    /// (`r = 0`) have no direction: the pair is skipped and counted in
    /// [`crate::StepReport::coincident_pairs`].
    LennardJones {
        /// Strength D (m²/s²), of the order of the largest velocity squared.
        d: f64,
        /// Cut-off r0 (m).
        r0: f64,
        /// Repulsive exponent n1 (12).
        n1: u32,
        /// Attractive exponent n2 (4).
        n2: u32,
    },
    /// The paper's particle-collision reaction force (Eqs. 19-27): with the wall particle fixed
    /// (β = 0), α = r_ij, `I_c = m d_p²/10` and no particle spin,
    /// `ΔK_ij = -m_i (v_i - v_j) / (1 + 5 r_ij²/d_p²)` and `a_i += ΔK_ij / (m_i dt)`.
    ///
    /// Where the impulse enters the step is `form` (see the module documentation): a capped
    /// velocity impulse before the drift (default), or the literal acceleration.
    ///
    /// The paper does not say whether separating pairs collide: `approach_only = false` applies
    /// to every pair inside r0, `approach_only = true` only to pairs with `(v_i - v_j)·x_ij < 0`.
    Collision {
        /// Range r0 (m); the paper: "about the initial particle distance".
        r0: f64,
        /// Particle diameter d_p (m); the paper: about h.
        d_p: f64,
        /// Collide only approaching pairs.
        approach_only: bool,
        /// Where the collision acts in the step.
        form: CollisionForm,
    },
}

/// Where the collision wall's momentum change enters the leapfrog step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CollisionForm {
    /// A velocity impulse after the kick, before the drift, capped where contacts pile up, with
    /// the wall's tangential velocity: monotone and unlagged; with the drift guard, which keeps
    /// the drift from crossing the wall line ([`Contacts`]) (the default).
    #[default]
    Impulse,
    /// The impulse without the drift guard (to study the collision alone).
    ImpulseUnguarded,
    /// The guarded impulse along the line of centres only: each contact damps the normal part
    /// `((v_i - ṽ_j)·e_ij) e_ij` of the relative velocity and leaves the tangential part, a
    /// frictionless collision. Not the paper's Eq. 25 (which damps the whole relative velocity
    /// and so holds fluid on a wall it slides along): a variant for free-surface flows along
    /// walls. With `A = Σ_j w_ij e_ij e_ijᵀ`, `b = Σ_j w_ij e_ij (e_ij·ṽ_j)` and `F = Σ_j w_ij`,
    /// `v_i ← v*_i - (A v*_i - b)/max(1, F)`; A's eigenvalues lie in `[0, F]`, so this is a
    /// contraction of the normal relative velocity and adds no energy.
    ImpulseNormal,
    /// The paper read literally: `a_i += ΔK_ij/(m_i dt)` summed into the acceleration of the
    /// predicted state, with the full wall velocity. Unstable where `Σ w_ij` exceeds about 1.2;
    /// kept to reproduce the paper's set-up.
    Literal,
}

impl CollisionForm {
    /// Every form's name, in declaration order (the case files' and the command line's values).
    pub const NAMES: [&'static str; 4] = ["impulse", "impulse-unguarded", "impulse-normal", "literal"];

    /// The form of a name in [`CollisionForm::NAMES`].
    pub fn from_name(name: &str) -> Option<CollisionForm> {
        [
            CollisionForm::Impulse,
            CollisionForm::ImpulseUnguarded,
            CollisionForm::ImpulseNormal,
            CollisionForm::Literal,
        ]
        .into_iter()
        .find(|f| f.name() == name)
    }

    /// Name, as in case files.
    pub const fn name(self) -> &'static str {
        match self {
            CollisionForm::Impulse => "impulse",
            CollisionForm::ImpulseUnguarded => "impulse-unguarded",
            CollisionForm::ImpulseNormal => "impulse-normal",
            CollisionForm::Literal => "literal",
        }
    }
}

impl WallModel {
    /// Range of the model (m), 0 for `None`.
    pub fn range(&self) -> f64 {
        match *self {
            WallModel::None => 0.0,
            WallModel::LennardJones { r0, .. } | WallModel::Collision { r0, .. } => r0,
        }
    }

    /// Every model's name, in declaration order (the values of the command line's `--wall`).
    pub const NAMES: [&'static str; 3] = ["none", "lennard-jones", "collision"];

    /// The same model in units of `length` (m) and `time` (s): lengths divided by `length`,
    /// the Lennard-Jones strength (a velocity squared) by `(length/time)²`. Exponents and
    /// switches are unit-free.
    pub fn scaled(self, length: f64, time: f64) -> WallModel {
        let vel = length / time;
        match self {
            WallModel::None => WallModel::None,
            WallModel::LennardJones { d, r0, n1, n2 } => WallModel::LennardJones {
                d: d / (vel * vel),
                r0: r0 / length,
                n1,
                n2,
            },
            WallModel::Collision { r0, d_p, approach_only, form } => WallModel::Collision {
                r0: r0 / length,
                d_p: d_p / length,
                approach_only,
                form,
            },
        }
    }

    /// Short name, as on the command line.
    pub const fn name(&self) -> &'static str {
        match self {
            WallModel::None => "none",
            WallModel::LennardJones { .. } => "lennard-jones",
            WallModel::Collision { .. } => "collision",
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ParamError> {
        let pos = |v: f64, what| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ParamError::NotPositive { what, value: v })
            }
        };
        match *self {
            WallModel::None => Ok(()),
            WallModel::LennardJones { d, r0, n1, n2 } => {
                pos(d, Param::WallD)?;
                pos(r0, Param::WallR0)?;
                if n1 <= n2 || n1 > 24 || n2 == 0 {
                    return Err(ParamError::BadExponent {
                        what: Param::WallExponents,
                        value: n1,
                    });
                }
                Ok(())
            }
            WallModel::Collision { r0, d_p, .. } => {
                pos(r0, Param::WallR0)?;
                pos(d_p, Param::WallDp)
            }
        }
    }
}

/// A wall model with its constants converted to the world's scalar type.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) enum WallConsts<R> {
    #[default]
    None,
    LennardJones {
        d: R,
        r0: R,
        r0sq: R,
        n1: u32,
        n2: u32,
    },
    Collision {
        r0sq: R,
        five_over_dp2: R,
        inv_dt: R,
        approach_only: bool,
        impulse: bool,
        guard: bool,
        /// The guard's bound as a fraction of the wall spacing ([`crate::Params::wall_guard`]).
        guard_frac: R,
        normal: bool,
    },
}

/// The impulse form's constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ImpulseConsts<R> {
    pub r0sq: R,
    pub five_over_dp2: R,
    pub approach_only: bool,
    pub guard: bool,
    pub guard_frac: R,
    pub normal: bool,
}

/// What one wall pair contributes.
pub(crate) struct WallKick<R> {
    pub ax: R,
    pub ay: R,
    pub coincident: bool,
}

impl<R: Real> WallConsts<R> {
    pub(crate) fn new(model: &WallModel, dt: f64, guard_frac: f64) -> Self {
        match *model {
            WallModel::None => WallConsts::None,
            WallModel::LennardJones { d, r0, n1, n2 } => WallConsts::LennardJones {
                d: R::from_f64(d),
                r0: R::from_f64(r0),
                r0sq: R::from_f64(r0 * r0),
                n1,
                n2,
            },
            WallModel::Collision {
                r0,
                d_p,
                approach_only,
                form,
            } => WallConsts::Collision {
                r0sq: R::from_f64(r0 * r0),
                five_over_dp2: R::from_f64(5.0 / (d_p * d_p)),
                inv_dt: R::from_f64(1.0 / dt),
                approach_only,
                impulse: form != CollisionForm::Literal,
                guard: matches!(form, CollisionForm::Impulse | CollisionForm::ImpulseNormal),
                guard_frac: R::from_f64(guard_frac),
                normal: form == CollisionForm::ImpulseNormal,
            },
        }
    }

    pub(crate) fn all_finite(&self) -> bool {
        match *self {
            WallConsts::None => true,
            WallConsts::LennardJones { d, r0, r0sq, .. } => d.is_finite() && r0.is_finite() && r0sq.is_finite(),
            WallConsts::Collision { r0sq, five_over_dp2, inv_dt, .. } => {
                r0sq.is_finite() && five_over_dp2.is_finite() && inv_dt.is_finite()
            }
        }
    }

    /// Does the model add an acceleration in the force loop? (Not the impulse form, which acts
    /// at the kick: [`WallConsts::impulse`].)
    pub(crate) fn in_force_loop(&self) -> bool {
        match *self {
            WallConsts::None => false,
            WallConsts::LennardJones { .. } => true,
            WallConsts::Collision { impulse, .. } => !impulse,
        }
    }

    /// The impulse form's constants, if that is the model.
    pub(crate) fn impulse(&self) -> Option<ImpulseConsts<R>> {
        match *self {
            WallConsts::Collision {
                r0sq,
                five_over_dp2,
                approach_only,
                impulse: true,
                guard,
                guard_frac,
                normal,
                ..
            } => Some(ImpulseConsts { r0sq, five_over_dp2, approach_only, guard, guard_frac, normal }),
            _ => None,
        }
    }

    /// Acceleration of fluid particle i from wall particle j, given `x_ij`, `r²` and
    /// `v_ij = v_i - v_j`.
    #[inline(always)]
    pub(crate) fn acceleration(&self, xij: R, yij: R, r2: R, vxij: R, vyij: R) -> WallKick<R> {
        let zero = WallKick {
            ax: R::ZERO,
            ay: R::ZERO,
            coincident: false,
        };
        match *self {
            WallConsts::None => zero,
            WallConsts::LennardJones {
                d,
                r0,
                r0sq,
                n1,
                n2,
            } => {
                if r2 >= r0sq {
                    return zero;
                }
                if r2 <= R::ZERO {
                    return WallKick {
                        coincident: true,
                        ..zero
                    };
                }
                let s = r0 / r2.sqrt();
                let f = d * (powi(s, n1) - powi(s, n2)) / r2;
                WallKick {
                    ax: f * xij,
                    ay: f * yij,
                    coincident: false,
                }
            }
            WallConsts::Collision {
                r0sq,
                five_over_dp2,
                inv_dt,
                approach_only,
                impulse,
                ..
            } => {
                if impulse || r2 >= r0sq {
                    return zero;
                }
                if approach_only && vxij * xij + vyij * yij >= R::ZERO {
                    return zero;
                }
                let f = -inv_dt / (R::ONE + five_over_dp2 * r2);
                WallKick {
                    ax: f * vxij,
                    ay: f * vyij,
                    coincident: false,
                }
            }
        }
    }
}

/// What the impulse form reads: the wall's constants, the binned positions (unchanged since the
/// rates were evaluated), the kinds and the velocities after the kick (walls: prescribed).
pub(crate) struct Contacts<'a, R> {
    pub r0sq: R,
    pub five_over_dp2: R,
    pub approach_only: bool,
    /// Apply the drift guard.
    pub guard: bool,
    /// The guard's bound as a fraction of the local wall spacing.
    pub guard_frac: R,
    /// Damp only the relative velocity along the line of centres ([`CollisionForm::ImpulseNormal`]).
    pub normal: bool,
    /// `min(2 r0, support)²`: where the drift guard looks for the wall line.
    pub guard_r2: R,
    /// How far the pass looks: `r0`, or with the guard `min(2 r0, support)`.
    pub reach: R,
    pub inv_dt: R,
    /// Measured wall particles `lo..hi`.
    pub measured: (u32, u32),
    pub grid: &'a Grid<R>,
    pub bins: Bins<'a>,
    /// For each cell-order slot, nonzero where it is the first of a cell that holds a wall
    /// particle (when the world keeps its cell index).
    pub wall_cells: Option<&'a [u32]>,
    pub kind: &'a [Kind],
    pub x: &'a [R],
    pub y: &'a [R],
    pub vx: &'a [R],
    pub vy: &'a [R],
}

/// The impulse of fluid particle i: its new velocity, and the share of the velocity change
/// due to the measured wall particles.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Impulse<R> {
    pub vx: R,
    pub vy: R,
    pub mx: R,
    pub my: R,
}

impl<R: Real> Contacts<'_, R> {
    /// Can any wall particle be among i's scanned neighbours? False only where no cell around i
    /// holds one: then the scan meets no wall, and the impulse leaves i's velocity as it is.
    #[inline(always)]
    fn walls_near(&self, i: usize) -> bool {
        let Some(w) = self.wall_cells else {
            return true;
        };
        let start = self.bins.start;
        any_cell_near(self.grid, self.x[i], self.y[i], |c| {
            let s = start[c] as usize;
            s < start[c + 1] as usize && w.get(s).is_some_and(|&f| f != 0)
        })
    }

    /// `v_i ← v*_i - (F v*_i - S)/max(1, F)` over i's wall contacts (module documentation),
    /// summed in the grid's fixed pair order. Wall particles keep their velocity.
    #[inline]
    pub(crate) fn impulse(&self, i: usize) -> Impulse<R> {
        let (vxi, vyi) = (self.vx[i], self.vy[i]);
        let mut out = Impulse {
            vx: vxi,
            vy: vyi,
            mx: R::ZERO,
            my: R::ZERO,
        };
        if self.kind[i] != Kind::Fluid || !self.walls_near(i) {
            return out;
        }
        if self.normal {
            return self.impulse_normal(i, out);
        }
        let (mut f, mut sx, mut sy) = (R::ZERO, R::ZERO, R::ZERO);
        let (mut fm, mut smx, mut smy) = (R::ZERO, R::ZERO, R::ZERO);
        let (mlo, mhi) = self.measured;
        let mut near = NearWalls::<R>::new();
        let (x, y) = (self.x, self.y);
        for_each_within(self.grid, &self.bins, x, y, x[i], y[i], self.reach, |j, xij, yij, r2| {
            let j = j as usize;
            if self.kind.get(j) != Some(&Kind::Wall) {
                return;
            }
            if self.guard && r2 < self.guard_r2 {
                // a full list keeps the first NEAR_WALLS in pair order
                let _ = near.push(Near { j: j as u32, xij, yij, r2 });
            }
            if r2 >= self.r0sq {
                return;
            }
            // the wall's surface velocity: its part along the line of centres taken out
            let (wx, wy) = (self.vx[j], self.vy[j]);
            let (tx, ty) = if r2 > R::ZERO {
                let s = (wx * xij + wy * yij) / r2;
                (wx - s * xij, wy - s * yij)
            } else {
                (wx, wy)
            };
            if self.approach_only && (vxi - tx) * xij + (vyi - ty) * yij >= R::ZERO {
                return;
            }
            let w = R::ONE / (R::ONE + self.five_over_dp2 * r2);
            f += w;
            sx += w * tx;
            sy += w * ty;
            if (j as u32) >= mlo && (j as u32) < mhi {
                fm += w;
                smx += w * tx;
                smy += w * ty;
            }
        });
        if f > R::ZERO {
            let d = f.max(R::ONE);
            out.vx = vxi - (f * vxi - sx) / d;
            out.vy = vyi - (f * vyi - sy) / d;
            out.mx = -(fm * vxi - smx) / d;
            out.my = -(fm * vyi - smy) / d;
        }
        if self.guard {
            self.guard(&near, &mut out);
        }
        out
    }

    /// [`CollisionForm::ImpulseNormal`]: `v_i ← v*_i - (A v*_i - b)/max(1, F)` with
    /// `A = Σ w e eᵀ`, `b = Σ w e (e·ṽ)` over the contacts (approaching along e if
    /// `approach_only`), then the drift guard; summed in the grid's fixed pair order.
    fn impulse_normal(&self, i: usize, mut out: Impulse<R>) -> Impulse<R> {
        let (vxi, vyi) = (self.vx[i], self.vy[i]);
        let (mut f, mut axx, mut axy, mut ayy, mut bx, mut by) = (R::ZERO, R::ZERO, R::ZERO, R::ZERO, R::ZERO, R::ZERO);
        let (mut fxx, mut fxy, mut fyy, mut mbx, mut mby) = (R::ZERO, R::ZERO, R::ZERO, R::ZERO, R::ZERO);
        let (mlo, mhi) = self.measured;
        let mut near = NearWalls::<R>::new();
        let (x, y) = (self.x, self.y);
        for_each_within(self.grid, &self.bins, x, y, x[i], y[i], self.reach, |j, xij, yij, r2| {
            let j = j as usize;
            if self.kind.get(j) != Some(&Kind::Wall) {
                return;
            }
            if self.guard && r2 < self.guard_r2 {
                // a full list keeps the first NEAR_WALLS in pair order
                let _ = near.push(Near { j: j as u32, xij, yij, r2 });
            }
            // a coincident pair has no line of centres: it exchanges nothing
            if r2 >= self.r0sq || r2 <= R::ZERO {
                return;
            }
            // the wall's normal speed along x_ij (its tangential part does not enter)
            let wn = (self.vx[j] * xij + self.vy[j] * yij) / r2;
            let vn = (vxi * xij + vyi * yij) / r2 - wn;
            if self.approach_only && vn >= R::ZERO {
                return;
            }
            // w e eᵀ = (w / r²) x xᵀ, w e (e·ṽ) = w wn x
            let w = R::ONE / (R::ONE + self.five_over_dp2 * r2);
            let wr = w / r2;
            f += w;
            axx += wr * xij * xij;
            axy += wr * xij * yij;
            ayy += wr * yij * yij;
            bx += w * wn * xij;
            by += w * wn * yij;
            if (j as u32) >= mlo && (j as u32) < mhi {
                fxx += wr * xij * xij;
                fxy += wr * xij * yij;
                fyy += wr * yij * yij;
                mbx += w * wn * xij;
                mby += w * wn * yij;
            }
        });
        if f > R::ZERO {
            let d = f.max(R::ONE);
            out.vx = vxi - (axx * vxi + axy * vyi - bx) / d;
            out.vy = vyi - (axy * vxi + ayy * vyi - by) / d;
            out.mx = -(fxx * vxi + fxy * vyi - mbx) / d;
            out.my = -(fxy * vxi + fyy * vyi - mby) / d;
        }
        if self.guard {
            self.guard(&near, &mut out);
        }
        out
    }

    /// The drift guard ([`CollisionForm::Impulse`]): the wall line near i is taken through its
    /// nearest wall particle `k1` (if in contact, `r < r0`) and each wall particle adjacent to
    /// it (not farther from it than 1.1 × the distance `s` of its nearest wall neighbour, so a
    /// straight wall's two neighbours, a corner's two, never a diagonal). Where i projects onto
    /// such a segment, at distance d from it with unit normal n toward i, the drift may bring it
    /// no closer than `d_min = g s` (`g` = [`crate::Params::wall_guard`], default 1/4): the normal velocity relative to the wall (the larger of the
    /// segment ends' normal speeds) must be at least `(d_min - d)/dt`, or 0 once `d ≤ d_min`.
    /// A velocity below that is reflected half-way back inside the bound (restitution ½), so
    /// particles do not stack on the line `d = d_min` exactly. The velocity change counts in
    /// the measured-wall force when `k1` is measured.
    fn guard(&self, near: &NearWalls<R>, out: &mut Impulse<R>) {
        let n = near.len();
        if n == 0 {
            return;
        }
        // the nearest wall particle (the first in pair order among equals), if in contact
        let mut k1 = 0;
        for k in 1..n {
            if near[k].r2 < near[k1].r2 {
                k1 = k;
            }
        }
        if near[k1].r2 >= self.r0sq {
            return;
        }
        // wall positions relative to i
        let (p1x, p1y) = (-near[k1].xij, -near[k1].yij);
        let rel = |k: usize| (-near[k].xij - p1x, -near[k].yij - p1y);
        // the local wall spacing: k1's distance to its nearest wall neighbour
        let mut s2 = R::ZERO;
        for k in 0..n {
            let (ex, ey) = rel(k);
            let d2 = ex * ex + ey * ey;
            if k != k1 && d2 > R::ZERO && (s2 == R::ZERO || d2 < s2) {
                s2 = d2;
            }
        }
        if s2 == R::ZERO {
            return;
        }
        let adjacent = R::from_f64(1.21) * s2;
        let dmin = self.guard_frac * s2.sqrt();
        let j1 = near[k1].j as usize;
        let (mlo, mhi) = self.measured;
        let measured = (j1 as u32) >= mlo && (j1 as u32) < mhi;
        for k in 0..n {
            let (ex, ey) = rel(k);
            let l2 = ex * ex + ey * ey;
            if k == k1 || !(l2 > R::ZERO && l2 <= adjacent) {
                continue;
            }
            // i projected onto the segment from k1 to k
            let t = -(p1x * ex + p1y * ey) / l2;
            if t < R::ZERO || t > R::ONE {
                continue;
            }
            let (fx, fy) = (p1x + t * ex, p1y + t * ey);
            let d2 = fx * fx + fy * fy;
            if d2 <= R::ZERO {
                // on the line: no side to keep
                continue;
            }
            let d = d2.sqrt();
            let (nx, ny) = (-fx / d, -fy / d);
            // the segment's normal speed: the larger of its ends' (a moving lid's corner
            // particle slides along the side wall, it does not move the side wall)
            let j = near[k].j as usize;
            let wn = (self.vx[j1] * nx + self.vy[j1] * ny).max(self.vx[j] * nx + self.vy[j] * ny);
            let vn = out.vx * nx + out.vy * ny - wn;
            let lim = if d > dmin { (dmin - d) * self.inv_dt } else { R::ZERO };
            if vn < lim {
                let dv = R::from_f64(1.5) * (lim - vn);
                out.vx += dv * nx;
                out.vy += dv * ny;
                if measured {
                    out.mx += dv * nx;
                    out.my += dv * ny;
                }
            }
        }
    }
}

/// Wall particles near a fluid particle, for the drift guard: at most this many (the guard
/// uses the nearest and its neighbours; at a lattice wall with `r0 = dx` a fluid particle has
/// at most about 13 wall particles within `2 r0`; a full list keeps the first in pair order).
const NEAR_WALLS: usize = 32;

/// A wall particle near a fluid particle: its index, `x_ij` and `r²`.
#[derive(Clone, Copy)]
struct Near<R> {
    j: u32,
    xij: R,
    yij: R,
    r2: R,
}

type NearWalls<R> = heapless::Vec<Near<R>, NEAR_WALLS>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes::PAPER_COLLISION;
    use crate::Params;

    #[test]
    fn names_list_every_model_and_form() {
        let lj = WallModel::LennardJones { d: 1.0, r0: 1.0, n1: 12, n2: 4 };
        let models = [WallModel::None, lj, PAPER_COLLISION];
        assert_eq!(models.map(|m| m.name()), WallModel::NAMES);
        for n in CollisionForm::NAMES {
            assert_eq!(CollisionForm::from_name(n).map(CollisionForm::name), Some(n));
        }
        assert_eq!(CollisionForm::from_name("elastic"), None);
    }

    #[test]
    fn scaling_divides_lengths_and_the_strength() {
        let lj = WallModel::LennardJones { d: 8.0, r0: 3.0, n1: 12, n2: 4 };
        // length 2, time 4: velocity 0.5, so d / 0.25
        assert_eq!(lj.scaled(2.0, 4.0), WallModel::LennardJones { d: 32.0, r0: 1.5, n1: 12, n2: 4 });
        let c = WallModel::Collision { r0: 1.0, d_p: 2.0, approach_only: true, form: CollisionForm::Literal };
        assert_eq!(
            c.scaled(2.0, 1.0),
            WallModel::Collision { r0: 0.5, d_p: 1.0, approach_only: true, form: CollisionForm::Literal }
        );
        assert_eq!(WallModel::None.scaled(2.0, 1.0), WallModel::None);
    }

    #[test]
    fn collision_impulse_matches_closed_form() {
        // SPEC §3: ΔK = -m (v_i - v_j) / (1 + 5 r²/d_p²), a = ΔK/(m dt).
        let (dt, dp) = (5e-5, 2.5e-5);
        let w = WallConsts::<f64>::new(
            &WallModel::Collision {
                r0: 2.5e-5,
                d_p: dp,
                approach_only: false,
                form: CollisionForm::Literal,
            },
            dt,
            Params::DEFAULT.wall_guard,
        );
        let (x, y) = (1.0e-5, -0.5e-5);
        let r2 = x * x + y * y;
        let (vx, vy) = (-1e-3, 2e-4);
        let k = w.acceleration(x, y, r2, vx, vy);
        let expect = -1.0 / (dt * (1.0 + 5.0 * r2 / (dp * dp)));
        assert!((k.ax - expect * vx).abs() < 1e-12);
        assert!((k.ay - expect * vy).abs() < 1e-12);
        // beyond r0: nothing
        let far = w.acceleration(3e-5, 0.0, 9e-10, vx, vy);
        assert_eq!((far.ax, far.ay), (0.0, 0.0));
    }

    #[test]
    fn approach_only_ignores_separating_pairs() {
        let w = WallConsts::<f64>::new(
            &WallModel::Collision {
                r0: 1.0,
                d_p: 1.0,
                approach_only: true,
                form: CollisionForm::Literal,
            },
            0.1,
            Params::DEFAULT.wall_guard,
        );
        // i at +x of j moving +x: separating
        assert_eq!(w.acceleration(0.5, 0.0, 0.25, 1.0, 0.0).ax, 0.0);
        assert!(w.acceleration(0.5, 0.0, 0.25, -1.0, 0.0).ax > 0.0);
    }

    #[test]
    fn lennard_jones_repels_and_is_bounded_at_zero() {
        let w = WallConsts::<f64>::new(
            &WallModel::LennardJones {
                d: 1e-2,
                r0: 1.25e-5,
                n1: 12,
                n2: 4,
            },
            5e-5,
            Params::DEFAULT.wall_guard,
        );
        let k = w.acceleration(1e-5, 0.0, 1e-10, 0.0, 0.0);
        let s: f64 = 1.25e-5 / 1e-5;
        let expect = 1e-2 * (s.powi(12) - s.powi(4)) * 1e-5 / 1e-10;
        assert!((k.ax - expect).abs() < 1e-9 * expect);
        let z = w.acceleration(0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(z.coincident && z.ax == 0.0);
    }
}

