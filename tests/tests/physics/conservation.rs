//! Pair forces are antisymmetric: in a periodic box without walls or body force, total momentum
//! is conserved to round-off; and the same scene twice gives the same digest.

use wcsph_core::{Aabb, CollisionForm, Domain, KernelKind, ParticleInit, Params, Viscosity, World};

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

/// The force reported on measured walls balances the fluid's momentum change from them: with
/// only measured walls and no body force, `Σ m_i a_i + F_body = 0` to round-off.
#[test]
fn measured_wall_force_balances_the_fluid() {
    use wcsph_core::WallModel;
    for wall in [
        WallModel::None,
        WallModel::Collision { r0: 0.06, d_p: 0.07, approach_only: false, form: CollisionForm::Literal },
        WallModel::LennardJones { d: 0.5, r0: 0.03, n1: 12, n2: 4 },
    ] {
        let (mut p, parts) = periodic_box(KernelKind::Quintic, Viscosity::Stress);
        p.wall = wall;
        let dx = 1.0 / 16.0;
        // a 3 × 3 block of wall particles in the middle, the fluid particles there removed
        let inside = |q: &ParticleInit| (q.x[0] - 0.5).abs() < 1.6 * dx && (q.x[1] - 0.5).abs() < 1.6 * dx;
        let fluid: Vec<_> = parts.iter().filter(|q| !inside(q)).copied().collect();
        p.measured_walls = Some((fluid.len() as u32, fluid.len() as u32 + 9));
        let mut w = World::<f64, 512, 512, 512>::new();
        w.configure(&p).expect("configure");
        for q in &fluid {
            w.push_fluid(q).expect("push");
        }
        for a in -1..=1 {
            for b in -1..=1 {
                let x = [0.5 + a as f64 * dx, 0.5 + b as f64 * dx];
                w.push_wall(&ParticleInit { x, v: [0.0, 0.0], rho: 1.0, mass: dx * dx }).expect("wall");
            }
        }
        let r = w.step().expect("step");
        let (ax, ay) = w.acceleration();
        let (mut sx, mut sy, mut scale) = (0.0, 0.0, 0.0);
        for i in 0..fluid.len() {
            sx += w.mass()[i] * ax[i];
            sy += w.mass()[i] * ay[i];
            scale += w.mass()[i] * (ax[i].abs() + ay[i].abs());
        }
        let f = r.wall_force;
        assert!(f[0].abs() + f[1].abs() > 1e-6 * scale, "{wall:?}: no force measured {f:?}");
        assert!((sx + f[0]).abs() < 1e-10 * scale, "{wall:?}: x {sx} + {} ", f[0]);
        assert!((sy + f[1]).abs() < 1e-10 * scale, "{wall:?}: y {sy} + {} ", f[1]);
    }
}

/// The collision wall's impulse (and its drift guard) is in the measured force too: with only
/// measured walls and no body force, the fluid's momentum change over a full step is `-F dt`.
#[test]
fn measured_wall_force_includes_the_impulse() {
    use wcsph_core::WallModel;
    for form in [CollisionForm::Impulse, CollisionForm::ImpulseUnguarded] {
        for approach_only in [false, true] {
            let (mut p, parts) = periodic_box(KernelKind::Quintic, Viscosity::Stress);
            p.wall = WallModel::Collision { r0: 0.06, d_p: 0.07, approach_only, form };
            let dx = 1.0 / 16.0;
            let inside =
                |q: &ParticleInit| (q.x[0] - 0.5).abs() < 1.6 * dx && (q.x[1] - 0.5).abs() < 1.6 * dx;
            let fluid: Vec<_> = parts.iter().filter(|q| !inside(q)).copied().collect();
            p.measured_walls = Some((fluid.len() as u32, fluid.len() as u32 + 9));
            let mut w = World::<f64, 512, 512, 512>::new();
            w.configure(&p).expect("configure");
            for (k, q) in fluid.iter().enumerate() {
                // a swirl toward the block, so that particles hit it
                let mut q = *q;
                q.v = [0.5 - q.x[0] + 0.1 * (k % 3) as f64, 0.5 - q.x[1]];
                w.push_fluid(&q).expect("push");
            }
            for a in -1..=1 {
                for b in -1..=1 {
                    let x = [0.5 + a as f64 * dx, 0.5 + b as f64 * dx];
                    w.push_wall(&ParticleInit { x, v: [0.0, 0.0], rho: 1.0, mass: dx * dx }).expect("wall");
                }
            }
            let momentum = |w: &World<f64, 512, 512, 512>| {
                let (mut px, mut py) = (0.0, 0.0);
                for i in 0..fluid.len() {
                    px += w.mass()[i] * w.vx()[i];
                    py += w.mass()[i] * w.vy()[i];
                }
                (px, py)
            };
            w.step().expect("step");
            for _ in 0..3 {
                let (p0x, p0y) = momentum(&w);
                let r = w.step().expect("step");
                let (p1x, p1y) = momentum(&w);
                let f = r.wall_force;
                let scale = p0x.abs() + p0y.abs() + 1e-30;
                assert!(f[0].abs() + f[1].abs() > 0.0, "{form:?}: no force measured");
                assert!((p1x - p0x + f[0] * p.dt).abs() < 1e-9 * scale, "{form:?} x: {} vs {}", p1x - p0x, -f[0] * p.dt);
                assert!((p1y - p0y + f[1] * p.dt).abs() < 1e-9 * scale, "{form:?} y: {} vs {}", p1y - p0y, -f[1] * p.dt);
            }
        }
    }
}

/// A fluid and a wall particle at exactly the same point: Lennard-Jones has no direction
/// there, so the pair is skipped and counted, and nothing becomes non-finite.
#[test]
fn coincident_lennard_jones_pairs_are_counted() {
    use wcsph_core::WallModel;
    let (mut p, _) = periodic_box(KernelKind::Quintic, Viscosity::None);
    p.wall = WallModel::LennardJones { d: 1.0, r0: 0.03, n1: 12, n2: 4 };
    let mut w = World::<f64, 512, 512>::new();
    w.configure(&p).expect("configure");
    w.push_fluid(&ParticleInit { x: [0.5, 0.5], v: [0.0, 0.0], rho: 1.0, mass: 0.004 }).expect("fluid");
    w.push_wall(&ParticleInit { x: [0.5, 0.5], v: [0.0, 0.0], rho: 1.0, mass: 0.004 }).expect("wall");
    let r = w.step().expect("step");
    assert_eq!(r.coincident_pairs, 1, "{r:?}");
    assert_eq!(r.non_finite, 0);
}
