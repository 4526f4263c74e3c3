//! Cutting a domain into slabs across x for a decomposed run ([`crate::engine::distributed`],
//! `--features mpi`): who owns a particle and who holds it in a halo. Plain geometry, built
//! and tested in every configuration.

use wcsph_core::Params;

/// Width of the halo, in kernel supports: the longest chain of neighbour passes in one step.
/// A value reaches one support further with each pass that reads the neighbours' results of
/// an earlier pass of the same step; the longest chain is a summation density (1), the
/// generalised wall's pressure from it (2), the forces (3) and the collision impulse, whose
/// contacts reach at most one support (4). Every other pass (strain rate, δ-SPH gradient,
/// free surface, shift, transport velocity) is shorter. Particles in the halo's outer four
/// supports miss neighbours and come out wrong; they are thrown away after the step.
pub const HALO_SUPPORTS: f64 = 4.0;

/// The x-cuts of the slabs and the halo width.
#[derive(Clone, Debug)]
pub struct Slabs {
    /// `ranks + 1` cuts; slab q is `[cuts[q], cuts[q + 1])`, the first and last open-ended
    /// unless x is periodic.
    pub cuts: Vec<f64>,
    /// Domain extent in x (the period when x is periodic).
    lo: f64,
    hi: f64,
    periodic: bool,
    /// Halo width (m).
    pub halo: f64,
}

impl Slabs {
    /// Cuts at the quantiles of `xs` (about as many particles per slab).
    pub fn balanced(xs: &mut [f64], ranks: usize, params: &Params) -> Slabs {
        let b = params.domain.bounds;
        xs.sort_by(f64::total_cmp);
        let mut cuts = vec![b.min[0]];
        for q in 1..ranks {
            let k = (xs.len() * q) / ranks;
            let c = xs.get(k).copied().unwrap_or(b.max[0]);
            cuts.push(if c.is_finite() { c.clamp(b.min[0], b.max[0]) } else { b.max[0] });
        }
        cuts.push(b.max[0]);
        Slabs {
            cuts,
            lo: b.min[0],
            hi: b.max[0],
            periodic: params.domain.periodic[0],
            halo: HALO_SUPPORTS * params.support(),
        }
    }

    pub fn ranks(&self) -> usize {
        self.cuts.len() - 1
    }

    /// The owner of a particle at `x` (out-of-domain positions go to the nearest slab, NaN to
    /// rank 0).
    pub fn owner(&self, x: f64) -> usize {
        if x.is_nan() {
            return 0;
        }
        let r = self.ranks();
        (1..r).take_while(|&q| x >= self.cuts[q]).count().min(r - 1)
    }

    /// Does rank q hold a particle at `x` (owned or in its halo)?
    pub fn holds(&self, q: usize, x: f64) -> bool {
        if self.owner(x) == q {
            return true;
        }
        if !x.is_finite() {
            return false;
        }
        let r = self.ranks();
        // the end slabs reach out of the domain, unless x is periodic (then x wraps into it)
        let a = if q == 0 && !self.periodic { f64::NEG_INFINITY } else { self.cuts[q] };
        let b = if q + 1 == r && !self.periodic { f64::INFINITY } else { self.cuts[q + 1] };
        let dist = |x: f64| {
            if x < a {
                a - x
            } else if x >= b {
                x - b
            } else {
                0.0
            }
        };
        let mut d = dist(x);
        if self.periodic {
            let l = self.hi - self.lo;
            d = d.min(dist(x - l)).min(dist(x + l));
        }
        d <= self.halo
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    fn slabs(cuts: &[f64], periodic: bool, halo: f64) -> Slabs {
        Slabs { cuts: cuts.to_vec(), lo: cuts[0], hi: cuts[cuts.len() - 1], periodic, halo }
    }

    #[test]
    fn each_position_has_one_owner() {
        let s = slabs(&[0.0, 1.0, 2.0, 4.0], false, 0.25);
        assert_eq!(s.ranks(), 3);
        assert_eq!(s.owner(-5.0), 0, "left of the domain: the first slab");
        assert_eq!(s.owner(0.999), 0);
        assert_eq!(s.owner(1.0), 1, "a cut belongs to the slab on its right");
        assert_eq!(s.owner(3.9), 2);
        assert_eq!(s.owner(9.0), 2, "right of the domain: the last slab");
        assert_eq!(s.owner(f64::NAN), 0);
        for q in 0..3 {
            assert_eq!(s.holds(q, f64::NAN), q == 0, "a NaN position is only its owner's");
        }
    }

    #[test]
    fn the_halo_reaches_one_width_past_each_cut() {
        let s = slabs(&[0.0, 1.0, 2.0, 4.0], false, 0.25);
        assert!(s.holds(1, 0.75) && !s.holds(1, 0.74));
        assert!(s.holds(1, 2.25) && !s.holds(1, 2.26));
        assert!(s.holds(0, -3.0), "the end slabs reach out of the domain");
        assert!(!s.holds(0, 3.9) && !s.holds(2, 0.1), "no wrap without periodicity");
    }

    #[test]
    fn a_periodic_halo_wraps_and_the_end_slabs_do_not_cover_everything() {
        let s = slabs(&[0.0, 1.0, 2.0, 4.0], true, 0.25);
        assert!(s.holds(0, 3.8), "x = 3.8 is 0.2 left of the first slab across the period");
        assert!(!s.holds(0, 3.7));
        assert!(s.holds(2, 0.2), "x = 0.2 is 0.2 right of the last slab across the period");
        assert!(!s.holds(2, 0.3));
        assert!(!s.holds(0, 2.5) && !s.holds(2, 0.5));
    }

    #[test]
    fn balanced_cuts_split_the_particles_evenly() {
        let mut p = Params::DEFAULT;
        p.domain.bounds.min = [0.0, 0.0];
        p.domain.bounds.max = [10.0, 1.0];
        p.h = 0.1;
        // three quarters of the particles in the left fifth of the domain
        let mut xs: Vec<f64> = (0..300).map(|k| 2.0 * k as f64 / 300.0).chain((0..100).map(|k| 2.0 + 8.0 * k as f64 / 100.0)).collect();
        let s = Slabs::balanced(&mut xs, 4, &p);
        let mut count = [0usize; 4];
        for &x in &xs {
            count[s.owner(x)] += 1;
        }
        assert_eq!(count, [100; 4]);
        assert_eq!((s.cuts[0], s.cuts[4]), (0.0, 10.0));
        assert!((s.halo - HALO_SUPPORTS * p.support()).abs() < 1e-12);
    }
}
