//! Wall reaction-force models (SPEC §3).
//!
//! Wall ("dummy") particles sit on the wall, are never integrated, and carry the wall's
//! prescribed velocity. On top of their part in the SPH sums, a wall model adds an acceleration
//! to fluid particle i from every wall particle j closer than the model's range `r0`.
//! Adding a model means adding a variant here and its arm in [`WallConsts::acceleration`].

use crate::params::{Param, ParamError};
use crate::real::{powi, Real};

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
    /// The paper does not say whether separating pairs collide; the literal form (default)
    /// applies to every pair inside r0, `approach_only` only to pairs with
    /// `(v_i - v_j)·x_ij < 0`.
    Collision {
        /// Range r0 (m); the paper: "about the initial particle distance".
        r0: f64,
        /// Particle diameter d_p (m); the paper: about h.
        d_p: f64,
        /// Collide only approaching pairs.
        approach_only: bool,
    },
}

impl WallModel {
    /// Range of the model (m), 0 for `None`.
    pub fn range(&self) -> f64 {
        match *self {
            WallModel::None => 0.0,
            WallModel::LennardJones { r0, .. } | WallModel::Collision { r0, .. } => r0,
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
    },
}

/// What one wall pair contributes.
pub(crate) struct WallKick<R> {
    pub ax: R,
    pub ay: R,
    pub coincident: bool,
}

impl<R: Real> WallConsts<R> {
    pub(crate) fn new(model: &WallModel, dt: f64) -> Self {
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
            } => WallConsts::Collision {
                r0sq: R::from_f64(r0 * r0),
                five_over_dp2: R::from_f64(5.0 / (d_p * d_p)),
                inv_dt: R::from_f64(1.0 / dt),
                approach_only,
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

    pub(crate) fn is_none(&self) -> bool {
        matches!(self, WallConsts::None)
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
            } => {
                if r2 >= r0sq {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collision_impulse_matches_closed_form() {
        // SPEC §3: ΔK = -m (v_i - v_j) / (1 + 5 r²/d_p²), a = ΔK/(m dt).
        let (dt, dp) = (5e-5, 2.5e-5);
        let w = WallConsts::<f64>::new(
            &WallModel::Collision {
                r0: 2.5e-5,
                d_p: dp,
                approach_only: false,
            },
            dt,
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
            },
            0.1,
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
        );
        let k = w.acceleration(1e-5, 0.0, 1e-10, 0.0, 0.0);
        let s: f64 = 1.25e-5 / 1e-5;
        let expect = 1e-2 * (s.powi(12) - s.powi(4)) * 1e-5 / 1e-10;
        assert!((k.ax - expect).abs() < 1e-9 * expect);
        let z = w.acceleration(0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(z.coincident && z.ax == 0.0);
    }
}
