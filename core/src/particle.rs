//! What a particle is.

/// Particle kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Kind {
    /// Integrated fluid particle.
    #[default]
    Fluid = 0,
    /// Fixed wall (dummy) particle.
    Wall = 1,
}

