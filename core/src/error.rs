//! Why a scene or a world was refused: every error type of the core.

/// Names a parameter in a [`ParamError`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Param {
    H,
    Dt,
    Rho0,
    SoundSpeed,
    Nu,
    Xsph,
    DensityDiffusion,
    BodyForce,
    Gamma,
    Alpha,
    Beta,
    WallD,
    WallR0,
    WallDp,
    WallExponents,
    P0,
    TransportPressure,
    WallGuard,
    Shifting,
    ShiftingDx,
    Fringe,
    FringeRate,
}

impl Param {
    /// The name used in case files.
    pub const fn name(self) -> &'static str {
        match self {
            Param::H => "h",
            Param::Dt => "dt",
            Param::Rho0 => "rho0",
            Param::SoundSpeed => "c",
            Param::Nu => "nu",
            Param::Xsph => "xsph",
            Param::DensityDiffusion => "density_diffusion",
            Param::BodyForce => "body_force",
            Param::Gamma => "gamma",
            Param::Alpha => "alpha",
            Param::Beta => "beta",
            Param::WallD => "wall.d",
            Param::WallR0 => "wall.r0",
            Param::WallDp => "wall.d_p",
            Param::WallExponents => "wall.n1/n2",
            Param::P0 => "p0",
            Param::TransportPressure => "transport_pressure",
            Param::WallGuard => "wall.collision.guard",
            Param::Shifting => "shifting",
            Param::ShiftingDx => "dx",
            Param::Fringe => "fringe",
            Param::FringeRate => "fringe.rate",
        }
    }
}

/// Why a set of parameters was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// Must be finite and > 0.
    NotPositive {
        /// Which.
        what: Param,
        /// Value given.
        value: f64,
    },
    /// Must be finite, > 0 and < 1.
    NotAFraction {
        /// Which.
        what: Param,
        /// Value given.
        value: f64,
    },
    /// Must be finite and >= 0.
    Negative {
        /// Which.
        what: Param,
        /// Value given.
        value: f64,
    },
    /// Must be finite.
    NotFinite {
        /// Which.
        what: Param,
        /// Component.
        index: u8,
        /// Value given.
        value: f64,
    },
    /// An integer exponent out of range.
    BadExponent {
        /// Which.
        what: Param,
        /// Value given.
        value: u32,
    },
    /// The domain has no extent on an axis.
    EmptyDomain {
        /// 0 = x, 1 = y.
        axis: u8,
    },
    /// A periodic axis shorter than three support radii (the 3-cell stencil would see a
    /// particle twice).
    PeriodTooShort {
        /// 0 = x, 1 = y.
        axis: u8,
        /// Period (m).
        period: f64,
        /// Support radius (m).
        support: f64,
    },
    /// A container or solid box with no extent.
    EmptyBarrier,
    /// A term that acts on the continuity rate, asked for with another density method.
    NeedsContinuity {
        /// Which.
        what: Param,
    },
    /// The generalised wall gives wall particles their pressure for the fluid's sums, which
    /// needs wall particles in the sums.
    GeneralisedNeedsSources,
    /// The wall model reaches further than the kernel support (the grid would miss pairs).
    WallRangeTooLarge {
        /// Wall model range r0 (m).
        range: f64,
        /// Support radius (m).
        support: f64,
    },
    /// The fringe's relaxation over one step exceeds the velocity difference (`rate · dt > 1`).
    FringeTooStiff {
        /// Peak rate (1/s).
        rate: f64,
        /// Time step (s).
        dt: f64,
    },
    /// A fringe zone with no extent (`to <= from`).
    EmptyFringe {
        /// Start of the zone (m).
        from: f64,
        /// End of the zone (m).
        to: f64,
    },
    /// A Poiseuille fringe profile whose channel has no height (`y1 <= y0`).
    EmptyFringeChannel {
        /// Lower wall (m).
        y0: f64,
        /// Upper wall (m).
        y1: f64,
    },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            ParamError::NotPositive { what, value } => {
                write!(f, "`{}` must be a finite number > 0, got {value}", what.name())
            }
            ParamError::NotAFraction { what, value } => {
                write!(f, "`{}` must be a finite number > 0 and < 1, got {value}", what.name())
            }
            ParamError::Negative { what, value } => {
                write!(f, "`{}` must be a finite number >= 0, got {value}", what.name())
            }
            ParamError::NotFinite { what, index, value } => {
                write!(f, "`{}[{index}]` must be finite, got {value}", what.name())
            }
            ParamError::BadExponent { what, value } => {
                write!(f, "`{}` must be an integer in 1..=16, got {value}", what.name())
            }
            ParamError::EmptyDomain { axis } => {
                write!(f, "the domain has no extent along {}", axis_name(axis))
            }
            ParamError::PeriodTooShort { axis, period, support } => write!(
                f,
                "periodic axis {} is {period} m long, shorter than 3 support radii (3 × {support} m)",
                axis_name(axis)
            ),
            ParamError::EmptyBarrier => write!(f, "a container or solid box has no extent"),
            ParamError::NeedsContinuity { what } => write!(
                f,
                "`{}` acts on the continuity rate and needs `density = \"continuity\"`",
                what.name()
            ),
            ParamError::GeneralisedNeedsSources => write!(
                f,
                "the generalised wall (`wall.sums = \"generalised\"`) needs `wall.sources = true`"
            ),
            ParamError::WallRangeTooLarge { range, support } => write!(
                f,
                "`wall.r0` = {range} m reaches beyond the kernel support {support} m"
            ),
            ParamError::FringeTooStiff { rate, dt } => write!(
                f,
                "the fringe's rate × dt = {rate} × {dt} = {} > 1: the relaxation would overshoot (lower the rate or dt)",
                rate * dt
            ),
            ParamError::EmptyFringe { from, to } => {
                write!(f, "the fringe zone's `to` must be > `from` = {from}, got {to}")
            }
            ParamError::EmptyFringeChannel { y0, y1 } => write!(
                f,
                "the Poiseuille channel's `channel[1]` must be > `channel[0]`, got [{y0}, {y1}]"
            ),
        }
    }
}

impl core::error::Error for ParamError {}

pub(crate) fn axis_name(axis: u8) -> &'static str {
    if axis == 0 {
        "x"
    } else {
        "y"
    }
}

/// What ran out of room.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resource {
    /// Particle slots (`N`).
    Particles,
    /// Grid cell slots (`C`; the grid needs its cell count + 1).
    Cells,
    /// Auxiliary slots (`A`) for the energy equation, XSPH, a measured wall, the generalised
    /// wall and the transport velocity.
    Auxiliary,
    /// Strain-rate slots (`E`) for the stress viscosity.
    Strain,
}

/// A compile-time capacity was too small.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CapacityError {
    /// What ran out.
    pub what: Resource,
    /// How many were needed.
    pub needed: usize,
    /// How many there are.
    pub capacity: usize,
}

impl core::fmt::Display for CapacityError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let what = match self.what {
            Resource::Particles => "particles",
            Resource::Cells => "grid cells",
            Resource::Strain => "strain-rate (stress viscosity) slots",
            Resource::Auxiliary => "auxiliary (energy, XSPH, measured wall, generalised wall, transport velocity) slots",
        };
        write!(
            f,
            "capacity exceeded: {} {what} needed, capacity {}",
            self.needed, self.capacity
        )
    }
}

impl core::error::Error for CapacityError {}

/// Why a world could not be set up or stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WorldError {
    /// Invalid parameters.
    Param(ParamError),
    /// A capacity is too small.
    Capacity(CapacityError),
    /// A particle value is not finite (index of the particle being added).
    NonFiniteInput {
        /// Index the particle would have had.
        index: u32,
    },
    /// A mass or density that is not > 0.
    NonPositiveInput {
        /// Index the particle would have had.
        index: u32,
    },
    /// `step` or `push_*` before `configure`.
    NotConfigured,
    /// A [`State`] whose arrays have different lengths.
    StateMismatch,
    /// A parameter, or a constant derived from the parameters (c², the kernel normalisation,
    /// the grid's cells per metre, ...), is not finite in the world's scalar type.
    NotRepresentable,
}

impl From<ParamError> for WorldError {
    fn from(e: ParamError) -> Self {
        WorldError::Param(e)
    }
}
impl From<CapacityError> for WorldError {
    fn from(e: CapacityError) -> Self {
        WorldError::Capacity(e)
    }
}

impl core::fmt::Display for WorldError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WorldError::Param(e) => write!(f, "{e}"),
            WorldError::Capacity(e) => write!(f, "{e}"),
            WorldError::NonFiniteInput { index } => {
                write!(
                    f,
                    "particle {index}: position, velocity, density or mass is not finite"
                )
            }
            WorldError::NonPositiveInput { index } => {
                write!(f, "particle {index}: mass and density must be > 0")
            }
            WorldError::NotConfigured => {
                write!(f, "the world has no parameters yet (configure first)")
            }
            WorldError::StateMismatch => write!(f, "a saved state's arrays differ in length"),
            WorldError::NotRepresentable => write!(
                f,
                "a parameter or a constant derived from it is out of range of the scalar type \
                 (rescale the scene)"
            ),
        }
    }
}

impl core::error::Error for WorldError {}
