//! Sorting fluid particles into cell order is a pure permutation, keeps walls in place, and a
//! run that sorts stays deterministic and close to one that does not.

use wcsph_core::scenes::{build_paper_cavity, PAPER_COLLISION};
use wcsph_core::{Kind, World};

type W = World<f64, 2048, 4096>;

fn cavity() -> Box<W> {
    let mut w = Box::new(W::new());
    build_paper_cavity(&mut *w, 40, PAPER_COLLISION).expect("scene");
    w
}

#[test]
fn sort_is_a_permutation_that_keeps_walls() {
    let mut w = cavity();
    for _ in 0..200 {
        w.step().expect("step");
    }
    let before: Vec<(f64, f64, f64, f64, f64)> =
        (0..w.len()).map(|i| (w.x()[i], w.y()[i], w.vx()[i], w.vy()[i], w.rho()[i])).collect();
    let kinds: Vec<Kind> = w.kinds().to_vec();
    let mut ids: Vec<u32> = (0..w.len() as u32).collect();
    w.sort_by_cell(&mut ids).expect("sort");
    let mut seen = vec![false; w.len()];
    for i in 0..w.len() {
        let o = ids[i] as usize;
        assert!(!seen[o], "id {o} twice");
        seen[o] = true;
        assert_eq!(before[o], (w.x()[i], w.y()[i], w.vx()[i], w.vy()[i], w.rho()[i]));
        assert_eq!(w.kinds()[i], kinds[i]);
        if kinds[i] == Kind::Wall {
            assert_eq!(o, i, "walls keep their slot");
        }
    }
    // the order actually changed, and sorting again changes nothing
    assert!(ids.iter().enumerate().any(|(i, &o)| i as u32 != o));
    let mut again = ids.clone();
    let d = w.digest();
    w.sort_by_cell(&mut again).expect("sort");
    assert_eq!(again, ids);
    assert_eq!(w.digest(), d);
}

#[test]
fn sorted_run_is_repeatable_and_close_to_unsorted() {
    let run = |sort: bool| {
        let mut w = cavity();
        let mut ids: Vec<u32> = (0..w.len() as u32).collect();
        for s in 0..400 {
            if sort && s % 25 == 0 {
                w.sort_by_cell(&mut ids).expect("sort");
            }
            w.step().expect("step");
        }
        let mut vx = vec![0.0; w.len()];
        for i in 0..w.len() {
            vx[ids[i] as usize] = w.vx()[i];
        }
        (w.digest(), vx)
    };
    let (d1, a) = run(true);
    let (d2, _) = run(true);
    assert_eq!(d1, d2);
    let (_, b) = run(false);
    let worst = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9 * 1e-3 * 1e3, "sorted and unsorted differ by {worst:e} m/s");
}
