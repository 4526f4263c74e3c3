//! The scalar backends on the Liu & Liu cavity: fixed point tracks f64 closely, f32 within its
//! rounding, micromath's approximate square root visibly perturbs the flow.

use wcsph::studies::backends::run_backend;
use wcsph::analysis::compare::sigma;
use wcsph::scenes::natural_units;
use wcsph_core::real::{Approx32, Fix};
use wcsph_tests::repo;

#[test]
fn backends_against_f64() {
    let mut scene = wcsph::scenes::case::load(&repo("cases/cavity_liu.toml")).expect("case");
    scene.steps = 300;
    let units = natural_units(&scene);
    let u = scene.u_ref;
    let lines = |o: wcsph::studies::backends::Outcome| o.lines.expect("finished");
    let (bv, bh) = lines(run_backend::<f64>("f64", &scene, units).expect("f64"));
    let d = |(v, h): (Vec<_>, Vec<_>)| (sigma(&v, &bv, false, u, true), sigma(&h, &bh, true, u, true));
    let f32s = d(lines(run_backend::<f32>("f32", &scene, units).expect("f32")));
    let fixed = d(lines(run_backend::<Fix>("fixed", &scene, units).expect("fixed")));
    let approx = d(lines(run_backend::<Approx32>("micromath", &scene, units).expect("micromath")));
    assert!(f32s.0 < 1e-4 && f32s.1 < 1e-4, "f32 {f32s:?}");
    assert!(fixed.0 < 1e-6 && fixed.1 < 1e-6, "fixed {fixed:?}");
    assert!(fixed.0 < f32s.0, "I32F32 in natural units is finer than f32: {fixed:?} {f32s:?}");
    assert!(approx.0 > 10.0 * f32s.0, "micromath sqrt should show: {approx:?} vs {f32s:?}");
}
