//! Re-sorting the fluid particles into cell order.

use super::WorldIn;
use crate::storage::Storage;
use crate::grid::{self, NO_CELL};
use crate::error::WorldError;
use crate::particle::Kind;
use crate::real::Real;

impl<R: Real, St: Storage> WorldIn<R, St> {
    /// Reorders the fluid particles into cell order, so that a cell's neighbours lie close
    /// together in memory. Wall particles keep their indices (and so does a measured wall
    /// range); the fluid particles are redistributed over the fluid slots in the order of the
    /// grid cells (row by row), particles of one cell in their current index order, fluid
    /// outside the domain last. `ids` (one entry per particle) is permuted alongside, so a
    /// caller that starts with `ids[i] = i` always knows each particle's original index.
    ///
    /// The new order is a function of the state alone, so a run that sorts at the same steps
    /// stays deterministic; its digest differs from an unsorted run's (sums meet neighbours in
    /// another order), and the sort interval is part of a scene's numerics. Allocates nothing:
    /// the permutation is built in the grid's index array and applied in place by cycles.
    pub fn sort_by_cell(&mut self, ids: &mut [u32]) -> Result<(), WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let n = self.n;
        if ids.len() != n {
            return Err(WorldError::StateMismatch);
        }
        let binned =
            grid::bin(&self.grid, &self.x[..n], &self.y[..n], &mut self.start, &mut self.sorted[..n])
                as usize;
        // fluid particles in cell order, then fluid outside the grid, compacted in `sorted`
        let mut nf = 0;
        for k in 0..binned {
            let j = self.sorted[k];
            if self.kind[j as usize] == Kind::Fluid {
                self.sorted[nf] = j;
                nf += 1;
            }
        }
        for i in 0..n {
            if self.kind[i] == Kind::Fluid && self.grid.cell_of(self.x[i], self.y[i]) == NO_CELL {
                self.sorted[nf] = i as u32;
                nf += 1;
            }
        }
        // gather list: the k-th fluid slot receives the k-th entry; walls stay. Filled from the
        // back, which never overwrites an entry still to be read (slot >= k).
        let mut k = nf;
        for slot in (0..n).rev() {
            if self.kind[slot] == Kind::Fluid {
                k -= 1;
                self.sorted[slot] = self.sorted[k];
            } else {
                self.sorted[slot] = slot as u32;
            }
        }
        let na = self.na();
        let ns = self.ns();
        let WorldIn {
            sorted, x, y, vx, vy, vpx, vpy, ax, ay, rho, rhoe, drho, p, m, exx, exy, eyy, xsx,
            xsy, u, ue, du, fbx, fby, ..
        } = self;
        let mut main: [&mut [R]; 17] = [
            &mut x[..n], &mut y[..n], &mut vx[..n], &mut vy[..n], &mut vpx[..n], &mut vpy[..n],
            &mut ax[..n], &mut ay[..n], &mut rho[..n], &mut rhoe[..n], &mut drho[..n],
            &mut p[..n], &mut m[..n], &mut exx[..ns], &mut exy[..ns], &mut eyy[..ns],
            &mut xsx[..na],
        ];
        let mut aux: [&mut [R]; 6] =
            [&mut xsy[..na], &mut u[..na], &mut ue[..na], &mut du[..na], &mut fbx[..na], &mut fby[..na]];
        // new[slot] = old[order[slot]], cycle by cycle; the top bit marks a finished slot
        const DONE: u32 = 1 << 31;
        let order = &mut sorted[..n];
        for first in 0..n {
            if order[first] & DONE != 0 {
                continue;
            }
            let mut saved_main = [R::ZERO; 17];
            let mut saved_aux = [R::ZERO; 6];
            for (v, a) in saved_main.iter_mut().zip(main.iter()) {
                *v = a.get(first).copied().unwrap_or(R::ZERO);
            }
            for (v, a) in saved_aux.iter_mut().zip(aux.iter()) {
                *v = a.get(first).copied().unwrap_or(R::ZERO);
            }
            let saved_id = ids[first];
            let mut slot = first;
            loop {
                let from = (order[slot] & !DONE) as usize;
                order[slot] |= DONE;
                if from == first {
                    for (a, v) in main.iter_mut().zip(saved_main) {
                        if let Some(dst) = a.get_mut(slot) {
                            *dst = v;
                        }
                    }
                    for (a, v) in aux.iter_mut().zip(saved_aux) {
                        if let Some(dst) = a.get_mut(slot) {
                            *dst = v;
                        }
                    }
                    ids[slot] = saved_id;
                    break;
                }
                for a in main.iter_mut().chain(aux.iter_mut()) {
                    if from < a.len() {
                        a[slot] = a[from];
                    }
                }
                ids[slot] = ids[from];
                slot = from;
            }
        }
        for o in order.iter_mut() {
            *o &= !DONE;
        }
        Ok(())
    }
}
