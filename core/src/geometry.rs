//! Boxes and the domain the neighbour grid covers.

/// An axis-aligned box `[x0, x1] × [y0, y1]` (metres).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Aabb {
    /// A box from its corners.
    pub const fn new(min: [f64; 2], max: [f64; 2]) -> Self {
        Self { min, max }
    }
}

/// The fixed domain the neighbour grid covers, with its periodic axes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Domain {
    /// The domain box. On a periodic axis its extent is the period.
    pub bounds: Aabb,
    /// Periodic in x, in y.
    pub periodic: [bool; 2],
}

