//! Pair forces are antisymmetric: in a periodic box without walls or body force, total momentum
//! is conserved to round-off; and the same scene twice gives the same digest.

use wcsph_core::{Aabb, Domain, KernelKind, ParticleInit, Params, Viscosity, World};

fn periodic_box(kernel: KernelKind, viscosity: Viscosity) -> (Params, Vec<ParticleInit>) {
    let n = 16;
    let dx = 1.0 / n as f64;
    let mut p = Params::DEFAULT;
    p.kernel = kernel;
    p.h = dx * 1.1;
    p.c = 10.0;
    p.nu = 0.01;
    p.viscosity = viscosity;
    p.dt = 1e-4;
    p.rho0 = 1.0;
    p.domain = Domain { bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]), periodic: [true, true] };
    let mut parts = Vec::new();
    let mut s = 12345u64;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for j in 0..n {
        for i in 0..n {
            let x = (i as f64 + 0.5 + 0.2 * rnd()) * dx;
            let y = (j as f64 + 0.5 + 0.2 * rnd()) * dx;
            parts.push(ParticleInit { x: [x, y], v: [rnd(), rnd()], rho: 1.0 + 0.01 * rnd(), mass: dx * dx });
        }
    }
    (p, parts)
}

fn momentum(w: &World<f64, 512, 512>) -> [f64; 2] {
    let mut m = [0.0; 2];
    for i in 0..w.len() {
        m[0] += w.mass()[i] * w.vx()[i];
        m[1] += w.mass()[i] * w.vy()[i];
    }
    m
}

#[test]
fn momentum_is_conserved_without_walls() {
    for (k, v) in [
        (KernelKind::Quintic, Viscosity::Stress),
        (KernelKind::CubicSpline, Viscosity::Morris),
        (KernelKind::WendlandC2, Viscosity::Artificial { alpha: 0.1, beta: 0.0 }),
    ] {
        let (p, parts) = periodic_box(k, v);
        let mut w = World::<f64, 512, 512>::new();
        w.configure(&p).expect("configure");
        for q in &parts {
            w.push_fluid(q).expect("push");
        }
        let m0 = momentum(&w);
        let scale: f64 = parts.iter().map(|q| q.mass * (q.v[0].abs() + q.v[1].abs())).sum();
        for _ in 0..200 {
            let r = w.step().expect("step");
            assert_eq!(r.non_finite, 0);
        }
        let m1 = momentum(&w);
        for a in 0..2 {
            let drift = (m1[a] - m0[a]).abs() / scale;
            assert!(drift < 1e-12, "{k:?} {v:?}: momentum drift {drift:e} on axis {a}");
        }
    }
}

#[test]
fn same_scene_twice_same_digest() {
    let (p, parts) = periodic_box(KernelKind::Quintic, Viscosity::Stress);
    let run = || {
        let mut w = World::<f32, 512, 512>::new();
        w.configure(&p).expect("configure");
        for q in &parts {
            w.push_fluid(q).expect("push");
        }
        let mut digests = Vec::new();
        for _ in 0..50 {
            w.step().expect("step");
            digests.push(w.digest());
        }
        digests
    };
    let a = run();
    let b = run();
    assert_eq!(a, b);
    // and the digest does change as the state evolves
    assert_ne!(a[0], a[49]);
}

#[test]
fn capacity_errors_are_values() {
    let (p, parts) = periodic_box(KernelKind::Quintic, Viscosity::Stress);
    let mut w = World::<f32, 8, 512>::new();
    w.configure(&p).expect("configure");
    for q in &parts[..8] {
        w.push_fluid(q).expect("push");
    }
    let e = w.push_fluid(&parts[8]).expect_err("full");
    assert_eq!(e.to_string(), "capacity exceeded: 9 particles needed, capacity 8");
    let mut small = World::<f32, 8, 4>::new();
    let e = small.configure(&p).expect_err("too few cells");
    assert!(e.to_string().contains("grid cells needed"), "{e}");
}

/// A world restored from a mid-run state continues bit for bit.
#[test]
fn restore_continues_bit_for_bit() {
    let (p, parts) = periodic_box(KernelKind::Quintic, Viscosity::Stress);
    let mut a = World::<f32, 512, 512>::new();
    a.configure(&p).expect("configure");
    for q in &parts {
        a.push_fluid(q).expect("push");
    }
    for _ in 0..20 {
        a.step().expect("step");
    }
    let mut b = World::<f32, 512, 512>::new();
    b.restore(&p, &a.state()).expect("restore");
    assert_eq!(a.digest(), b.digest());
    for _ in 0..30 {
        a.step().expect("step");
        b.step().expect("step");
    }
    assert_eq!(a.digest(), b.digest());
}
