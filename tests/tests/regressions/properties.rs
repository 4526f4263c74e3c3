//! Property tests of the core (proptest): pair antisymmetry, kernels, the collision impulse,
//! and what particle order does to a run.
//!
//! Runtime: a few seconds in the opt-level-3 test profile (`cargo test --release -p
//! wcsph-tests --test regressions properties`); the case counts below are sized for that.

use proptest::prelude::*;
use wcsph_core::kernel::eval_f64;
use wcsph_core::{
    Aabb, CollisionForm, DensityMethod, Domain, Eos, KernelKind, Params, ParticleInit, Viscosity, WallModel, World,
};

/// One fluid and one wall particle at the paper's scale (h = r0 = 2.5e-5 m, dt = 5e-5 s), walls
/// not sources, no viscosity: only the collision wall acts.
fn one_pair_params(kernel: KernelKind, approach_only: bool, form: CollisionForm, dp: f64) -> Params {
    let h = 2.5e-5;
    let mut p = Params::DEFAULT;
    p.kernel = kernel;
    p.h = h;
    p.dt = 5e-5;
    p.c = 0.01;
    p.viscosity = Viscosity::None;
    p.walls_are_sources = false;
    p.wall = WallModel::Collision { r0: h, d_p: dp, approach_only, form };
    p.domain = Domain {
        bounds: Aabb::new([-10.0 * h, -10.0 * h], [10.0 * h, 10.0 * h]),
        periodic: [false, false],
    };
    p
}

const KERNELS: [KernelKind; 3] = [
    KernelKind::Quintic,
    KernelKind::CubicSpline,
    KernelKind::WendlandC2,
];

fn kernel() -> impl Strategy<Value = KernelKind> {
    prop::sample::select(KERNELS.to_vec())
}

fn viscosity() -> impl Strategy<Value = Viscosity> {
    prop_oneof![
        Just(Viscosity::None),
        Just(Viscosity::Stress),
        Just(Viscosity::Morris),
        (0.0f64..1.0, 0.0f64..2.0).prop_map(|(alpha, beta)| Viscosity::Artificial { alpha, beta }),
    ]
}

fn eos() -> impl Strategy<Value = Eos> {
    prop_oneof![
        Just(Eos::Linear),
        (1u32..=7).prop_map(|gamma| Eos::Tait { gamma })
    ]
}

fn density() -> impl Strategy<Value = DensityMethod> {
    prop_oneof![
        Just(DensityMethod::Continuity),
        any::<bool>().prop_map(|normalise| DensityMethod::Summation { normalise }),
    ]
}

/// A fluid particle in the unit box: position, velocity, density factor, mass factor.
fn particles(
    n: std::ops::Range<usize>,
) -> impl Strategy<Value = Vec<([f64; 2], [f64; 2], f64, f64)>> {
    prop::collection::vec(
        (
            [0.0f64..1.0, 0.0f64..1.0],
            [-1.0f64..1.0, -1.0f64..1.0],
            0.95f64..1.05,
            0.5f64..2.0,
        ),
        n,
    )
}

/// A periodic unit box, no walls, no body force.
fn periodic_params(
    kernel: KernelKind,
    viscosity: Viscosity,
    eos: Eos,
    density: DensityMethod,
    h: f64,
    xsph: f64,
) -> Params {
    let mut p = Params::DEFAULT;
    p.kernel = kernel;
    p.h = h;
    p.c = 10.0;
    p.nu = 1e-3;
    p.viscosity = viscosity;
    p.eos = eos;
    p.density = density;
    p.xsph = xsph;
    p.dt = 2e-4;
    p.rho0 = 1.0;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]),
        periodic: [true, true],
    };
    p
}

type W = World<f64, 128, 1024, 128>;

fn world(p: &Params, parts: &[ParticleInit]) -> Box<W> {
    let mut w = Box::new(W::new());
    w.configure(p).expect("configure");
    for q in parts {
        w.push_fluid(q).expect("push");
    }
    w
}

fn inits(raw: &[([f64; 2], [f64; 2], f64, f64)], h: f64) -> Vec<ParticleInit> {
    raw.iter()
        .map(|&(x, v, rho, m)| ParticleInit {
            x,
            v,
            rho,
            mass: m * h * h,
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Pair forces are antisymmetric: in a periodic box without walls or body force, the total
    /// momentum `Σ m v` is conserved to round-off, for any particle set, kernel, viscosity,
    /// EOS, density method and XSPH factor. The tolerance is relative to the momentum that
    /// moved: `Σ m |v|` initially plus `Σ_steps Σ_i m_i |Δv_i|`.
    #[test]
    fn momentum_is_conserved_in_a_periodic_box(
        raw in particles(8..96),
        k in kernel(),
        v in viscosity(),
        e in eos(),
        d in density(),
        h in 0.04f64..0.1,
        xsph in prop_oneof![Just(0.0), 0.0f64..0.5],
        steps in 1usize..20,
    ) {
        let h = h.min(1.0 / (3.0 * k.support()));
        let p = periodic_params(k, v, e, d, h, xsph);
        let parts = inits(&raw, h);
        let mut w = world(&p, &parts);
        let momentum = |w: &W| {
            let mut m = [0.0; 2];
            for i in 0..w.len() {
                m[0] += w.mass()[i] * w.vx()[i];
                m[1] += w.mass()[i] * w.vy()[i];
            }
            m
        };
        let m0 = momentum(&w);
        let mut scale: f64 = parts.iter().map(|q| q.mass * (q.v[0].abs() + q.v[1].abs())).sum();
        for _ in 0..steps {
            let (vx0, vy0) = (w.vx().to_vec(), w.vy().to_vec());
            let r = w.step().expect("step");
            prop_assert_eq!(r.non_finite, 0);
            for i in 0..w.len() {
                scale += w.mass()[i] * ((w.vx()[i] - vx0[i]).abs() + (w.vy()[i] - vy0[i]).abs());
            }
        }
        let m1 = momentum(&w);
        for a in 0..2 {
            let drift = (m1[a] - m0[a]).abs();
            prop_assert!(
                drift <= 1e-13 * scale,
                "axis {}: drift {:e} of scale {:e}", a, drift, scale
            );
        }
    }

    /// Kernels: `W(r) >= 0` and non-increasing inside the support, `W = dW/dr = 0` beyond it,
    /// `dW/dr = 0` at `r = 0`, and the gradient `(x/r) dW/dr` antisymmetric.
    ///
    /// At `r = κh` itself the kernel is evaluated at `q = r (1/h)`, which can round to just
    /// below κ (e.g. the cubic spline at h = 4.716 gives W ≈ 6e-50): only "negligible" holds
    /// there (`|W| <= 1e-12 W(0)`). The step never sees it: pairs are cut at `r² < (κh)²`
    /// before the kernel is evaluated.
    #[test]
    fn kernel_is_nonnegative_decreasing_and_compact(
        k in kernel(),
        h in 1e-6f64..10.0,
        q in 0.0f64..4.0,
        dq in 1e-6f64..0.1,
        dir in 0.0f64..std::f64::consts::TAU,
    ) {
        let s = k.support();
        let (w, dw) = eval_f64(k, q * h, h);
        let (w2, _) = eval_f64(k, (q + dq) * h, h);
        let w0 = eval_f64(k, 0.0, h).0;
        if q < s {
            prop_assert!(w >= 0.0, "W({q}) = {w}");
            prop_assert!(w2 <= w * (1.0 + 1e-12), "W not non-increasing at q = {q}: {w} -> {w2}");
            prop_assert!(dw <= 0.0, "dW/dr({q}) = {dw}");
        } else if q > s * (1.0 + 1e-12) {
            prop_assert_eq!((w, dw), (0.0, 0.0));
        }
        let (ws, dws) = eval_f64(k, s * h, h);
        prop_assert!(
            ws.abs() <= 1e-12 * w0 && dws.abs() <= 1e-12 * w0 / h,
            "W(κh) = {ws}, dW/dr = {dws}"
        );
        prop_assert_eq!(eval_f64(k, 0.0, h).1, 0.0);
        // ∇_i W(x_ij) = -∇_j W(x_ji)
        let (x, y) = (q * h * dir.cos(), q * h * dir.sin());
        let r = (x * x + y * y).sqrt();
        let g = |x: f64, y: f64| if r > 0.0 { (x / r * dw, y / r * dw) } else { (0.0, 0.0) };
        let (a, b) = (g(x, y), g(-x, -y));
        prop_assert_eq!((a.0, a.1), (-b.0, -b.1));
    }

    /// Discrete normalisation: on a square lattice of spacing dx with `h/dx` in 1..3 and a
    /// random offset, `Σ W dx² = 1` and `Σ x ∂W/∂x dx² = -1`, within a tolerance per kernel
    /// set from the measured worst case over offsets (×1.5): the quintic (support 3h) is within
    /// 2e-4 / 9e-4 from h/dx = 1, the cubic spline within 0.4 % / 1.9 %, the Wendland C2
    /// (support 2h, the widest error) within 3.5 % / 4.6 % at h/dx = 1 and 1 % / 2.8 % from 1.3.
    #[test]
    fn kernel_sums_to_one_on_lattices(
        k in kernel(),
        ratio in 1.0f64..3.0,
        h in 1e-5f64..1.0,
        off in [0.0f64..1.0, 0.0f64..1.0],
    ) {
        let (tol0, tol1) = match k {
            KernelKind::Quintic => (5e-4, 1.5e-3),
            KernelKind::CubicSpline => (6e-3, 3e-2),
            KernelKind::WendlandC2 => if ratio < 1.3 { (5.5e-2, 7e-2) } else { (1.5e-2, 4.5e-2) },
        };
        let dx = h / ratio;
        let n = (k.support() * ratio).ceil() as i64 + 2;
        let (mut sum, mut first) = (0.0, 0.0);
        for i in -n..=n {
            for j in -n..=n {
                let x = (i as f64 + off[0]) * dx;
                let y = (j as f64 + off[1]) * dx;
                let r = (x * x + y * y).sqrt();
                let (w, dw) = eval_f64(k, r, h);
                sum += w * dx * dx;
                if r > 0.0 {
                    first += x * (x / r) * dw * dx * dx;
                }
            }
        }
        prop_assert!((sum - 1.0).abs() < tol0, "{k:?} h/dx {ratio}: Σ W dx² = {sum}");
        prop_assert!(
            (first + 1.0).abs() < tol1,
            "{k:?} h/dx {ratio}: Σ x ∂W/∂x dx² = {first}"
        );
    }

    /// The collision impulse of one fluid–wall pair (SPEC §3): with walls not sources, no
    /// viscosity, no body force and a single fluid particle, only the wall model acts (the
    /// fluid particle's pressure sum has no partner), so the first step's acceleration is
    /// `a = ΔK/(m dt)` with `ΔK = -m (v_i - v_j)/(1 + 5 r²/d_p²)` for `r < r0` (zero beyond,
    /// and zero for separating pairs under `approach_only`), and the first half kick gives
    /// `v = v_i + (dt/2) a`.
    #[test]
    fn collision_impulse_of_one_pair_is_the_closed_form(
        r_frac in 0.0f64..1.5,
        dir in 0.0f64..std::f64::consts::TAU,
        vi in [-1.0f64..1.0, -1.0f64..1.0],
        vj in [-1.0f64..1.0, -1.0f64..1.0],
        dp_frac in 0.3f64..3.0,
        approach_only in any::<bool>(),
        k in kernel(),
        e in eos(),
    ) {
        let (h, dt) = (2.5e-5, 5e-5);
        let (r0, dp) = (h, dp_frac * h);
        let mut p = one_pair_params(k, approach_only, CollisionForm::Literal, dp);
        p.eos = e;
        let (xij, yij) = (r_frac * r0 * dir.cos(), r_frac * r0 * dir.sin());
        let scale = 1e-3;
        let (vi, vj) = ([vi[0] * scale, vi[1] * scale], [vj[0] * scale, vj[1] * scale]);
        let m = 1000.0 * h * h;
        let mut w = World::<f64, 4, 128>::new();
        w.configure(&p).expect("configure");
        w.push_wall(&ParticleInit { x: [0.0, 0.0], v: vj, rho: 1000.0, mass: m }).expect("wall");
        w.push_fluid(&ParticleInit { x: [xij, yij], v: vi, rho: 1000.0, mass: m }).expect("fluid");
        w.step().expect("step");
        let r2 = xij * xij + yij * yij;
        let dv = [vi[0] - vj[0], vi[1] - vj[1]];
        let approaching = dv[0] * xij + dv[1] * yij < 0.0;
        let acts = r2 < r0 * r0 && (!approach_only || approaching);
        let expect: Vec<f64> = dv
            .iter()
            .map(|d| if acts { -m * d / (1.0 + 5.0 * r2 / (dp * dp)) / (m * dt) } else { 0.0 })
            .collect();
        let (ax, ay) = w.acceleration();
        let tol = 1e-12 * (expect[0].abs() + expect[1].abs()) + 1e-300;
        prop_assert!((ax[1] - expect[0]).abs() <= tol && (ay[1] - expect[1]).abs() <= tol,
            "a = ({}, {}), closed form ({}, {})", ax[1], ay[1], expect[0], expect[1]);
        let v = [w.vx()[1], w.vy()[1]];
        for a in 0..2 {
            let want = vi[a] + 0.5 * dt * expect[a];
            prop_assert!(
                (v[a] - want).abs() <= 1e-12 * (want.abs() + vi[a].abs()) + 1e-300,
                "v[{}] = {} != {}", a, v[a], want
            );
        }
        // the wall did not move
        prop_assert_eq!((w.x()[0], w.y()[0], w.vx()[0], w.vy()[0]), (0.0, 0.0, vj[0], vj[1]));
    }

    /// The impulse form of one pair (`wcsph_core::wall`): nothing enters the acceleration, and
    /// after the first half kick (no other force: `v* = v_i`) the velocity that drifts the
    /// particle is `v* - w (v* - ṽ_j)` with `w = 1/(1 + 5 r²/d_p²)` and the wall's surface
    /// velocity `ṽ_j = v_j - (v_j·e) e`, for `r < r0` (and approaching pairs under
    /// `approach_only`); the position moves by `dt` times it.
    #[test]
    fn collision_impulse_form_of_one_pair_is_the_closed_form(
        r_frac in 0.0f64..1.5,
        dir in 0.0f64..std::f64::consts::TAU,
        vi in [-1.0f64..1.0, -1.0f64..1.0],
        vj in [-1.0f64..1.0, -1.0f64..1.0],
        dp_frac in 0.3f64..3.0,
        approach_only in any::<bool>(),
        k in kernel(),
    ) {
        let (h, dt) = (2.5e-5, 5e-5);
        let (r0, dp) = (h, dp_frac * h);
        let p = one_pair_params(k, approach_only, CollisionForm::ImpulseUnguarded, dp);
        let (xij, yij) = (r_frac * r0 * dir.cos(), r_frac * r0 * dir.sin());
        let scale = 1e-3;
        let (vi, vj) = ([vi[0] * scale, vi[1] * scale], [vj[0] * scale, vj[1] * scale]);
        let m = 1000.0 * h * h;
        let mut w = World::<f64, 4, 128>::new();
        w.configure(&p).expect("configure");
        w.push_wall(&ParticleInit { x: [0.0, 0.0], v: vj, rho: 1000.0, mass: m }).expect("wall");
        w.push_fluid(&ParticleInit { x: [xij, yij], v: vi, rho: 1000.0, mass: m }).expect("fluid");
        w.step().expect("step");
        let r2 = xij * xij + yij * yij;
        let s = if r2 > 0.0 { (vj[0] * xij + vj[1] * yij) / r2 } else { 0.0 };
        let vt = [vj[0] - s * xij, vj[1] - s * yij];
        let approaching = (vi[0] - vt[0]) * xij + (vi[1] - vt[1]) * yij < 0.0;
        let acts = r2 < r0 * r0 && (!approach_only || approaching);
        let wgt = if acts { 1.0 / (1.0 + 5.0 * r2 / (dp * dp)) } else { 0.0 };
        let (ax, ay) = w.acceleration();
        prop_assert_eq!((ax[1], ay[1]), (0.0, 0.0));
        let v = [w.vx()[1], w.vy()[1]];
        let pos = [w.x()[1], w.y()[1]];
        let start = [xij, yij];
        for a in 0..2 {
            let want = vi[a] - wgt * (vi[a] - vt[a]);
            let tol = 1e-12 * (vi[a].abs() + vj[0].abs() + vj[1].abs()) + 1e-300;
            prop_assert!((v[a] - want).abs() <= tol, "v[{}] = {} != {}", a, v[a], want);
            prop_assert!((pos[a] - (start[a] + dt * v[a])).abs() <= 1e-12 * h, "x[{}]", a);
        }
        prop_assert_eq!((w.x()[0], w.y()[0], w.vx()[0], w.vy()[0]), (0.0, 0.0, vj[0], vj[1]));
    }

    /// The normal impulse of one pair (`CollisionForm::ImpulseNormal`): only the relative
    /// velocity along the line of centres is damped, `v = v* - w ((v* - v_j)·e) e`, the
    /// tangential velocity passes unchanged (one wall particle: the drift guard has no wall line).
    #[test]
    fn collision_normal_impulse_of_one_pair_is_the_closed_form(
        r_frac in 0.01f64..1.5,
        dir in 0.0f64..std::f64::consts::TAU,
        vi in [-1.0f64..1.0, -1.0f64..1.0],
        vj in [-1.0f64..1.0, -1.0f64..1.0],
        dp_frac in 0.3f64..3.0,
        approach_only in any::<bool>(),
        k in kernel(),
    ) {
        let h = 2.5e-5;
        let (r0, dp) = (h, dp_frac * h);
        let p = one_pair_params(k, approach_only, CollisionForm::ImpulseNormal, dp);
        let (xij, yij) = (r_frac * r0 * dir.cos(), r_frac * r0 * dir.sin());
        let scale = 1e-3;
        let (vi, vj) = ([vi[0] * scale, vi[1] * scale], [vj[0] * scale, vj[1] * scale]);
        let m = 1000.0 * h * h;
        let mut w = World::<f64, 4, 128>::new();
        w.configure(&p).expect("configure");
        w.push_wall(&ParticleInit { x: [0.0, 0.0], v: vj, rho: 1000.0, mass: m }).expect("wall");
        w.push_fluid(&ParticleInit { x: [xij, yij], v: vi, rho: 1000.0, mass: m }).expect("fluid");
        w.step().expect("step");
        let r2 = xij * xij + yij * yij;
        let e = [xij / r2.sqrt(), yij / r2.sqrt()];
        let vn = (vi[0] - vj[0]) * e[0] + (vi[1] - vj[1]) * e[1];
        let acts = r2 < r0 * r0 && (!approach_only || vn < 0.0);
        let wgt = if acts { 1.0 / (1.0 + 5.0 * r2 / (dp * dp)) } else { 0.0 };
        let v = [w.vx()[1], w.vy()[1]];
        for a in 0..2 {
            let want = vi[a] - wgt * vn * e[a];
            let tol = 1e-12 * (vi[a].abs() + vj[0].abs() + vj[1].abs()) + 1e-300;
            prop_assert!((v[a] - want).abs() <= tol, "v[{}] = {} != {}", a, v[a], want);
        }
        // the tangential velocity is untouched
        let t = [-e[1], e[0]];
        let (vt0, vt1) = (vi[0] * t[0] + vi[1] * t[1], v[0] * t[0] + v[1] * t[1]);
        prop_assert!((vt0 - vt1).abs() <= 1e-12 * (vi[0].abs() + vi[1].abs()) + 1e-300);
    }

    /// Against walls at rest the normal impulse never adds energy, however many contacts add up
    /// (`|v| ≤ |v*|`: `I - A/max(1, F)` has eigenvalues in [0, 1], and each drift-guard
    /// reflection `v += 1.5 (lim - v_n) n` with `v_n < lim ≤ 0` shortens v).
    #[test]
    fn collision_normal_impulse_never_adds_energy(
        walls in proptest::collection::vec([-1.0f64..1.0, -1.0f64..1.0], 1..8),
        vi in [-1.0f64..1.0, -1.0f64..1.0],
        dp_frac in 0.3f64..3.0,
    ) {
        let mut p = Params::DEFAULT;
        p.h = 1.0;
        p.dt = 0.1;
        p.c = 1.0;
        p.viscosity = Viscosity::None;
        p.walls_are_sources = false;
        p.wall = WallModel::Collision { r0: 1.0, d_p: dp_frac, approach_only: false, form: CollisionForm::ImpulseNormal };
        p.domain = Domain { bounds: Aabb::new([-10.0, -10.0], [10.0, 10.0]), periodic: [false, false] };
        let mut w = World::<f64, 16, 128>::new();
        w.configure(&p).expect("configure");
        for x in &walls {
            w.push_wall(&ParticleInit { x: [0.7 * x[0], 0.7 * x[1]], v: [0.0, 0.0], rho: 1000.0, mass: 1.0 }).expect("wall");
        }
        w.push_fluid(&ParticleInit { x: [0.0, 0.0], v: vi, rho: 1000.0, mass: 1.0 }).expect("fluid");
        w.step().expect("step");
        let i = walls.len();
        let v = [w.vx()[i], w.vy()[i]];
        let (before, after) = (vi[0].hypot(vi[1]), v[0].hypot(v[1]));
        prop_assert!(after <= before * (1.0 + 1e-12) + 1e-300, "|v| {} > |v*| {}", after, before);
    }

    /// Simultaneous contacts: however many wall particles a fluid particle touches and however
    /// close, the impulse never overshoots. The new velocity is `(1 - c) v* + c v̄` with
    /// `c = min(F, 1)` and `v̄` the contacts' mean surface velocity, so its distance to `v̄`
    /// does not grow and, for `F ≥ 1`, it is `v̄` itself.
    #[test]
    fn collision_impulse_never_overshoots(
        walls in proptest::collection::vec(([-1.0f64..1.0, -1.0f64..1.0], [-1.0f64..1.0, -1.0f64..1.0]), 1..8),
        vi in [-1.0f64..1.0, -1.0f64..1.0],
        dp_frac in 0.3f64..3.0,
    ) {
        let h = 1.0;
        let dt = 0.1;
        let r0 = h;
        let dp = dp_frac * h;
        let mut p = Params::DEFAULT;
        p.h = h;
        p.dt = dt;
        p.c = 1.0;
        p.viscosity = Viscosity::None;
        p.walls_are_sources = false;
        p.wall = WallModel::Collision { r0, d_p: dp, approach_only: false, form: CollisionForm::ImpulseUnguarded };
        p.domain = Domain { bounds: Aabb::new([-10.0, -10.0], [10.0, 10.0]), periodic: [false, false] };
        let mut w = World::<f64, 16, 128>::new();
        w.configure(&p).expect("configure");
        let (mut f, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for (x, v) in &walls {
            let x = [0.7 * x[0], 0.7 * x[1]];
            w.push_wall(&ParticleInit { x, v: *v, rho: 1000.0, mass: 1.0 }).expect("wall");
            let (xij, yij) = (-x[0], -x[1]);
            let r2 = xij * xij + yij * yij;
            if r2 < r0 * r0 {
                let s = if r2 > 0.0 { (v[0] * xij + v[1] * yij) / r2 } else { 0.0 };
                let wgt = 1.0 / (1.0 + 5.0 * r2 / (dp * dp));
                f += wgt;
                sx += wgt * (v[0] - s * xij);
                sy += wgt * (v[1] - s * yij);
            }
        }
        w.push_fluid(&ParticleInit { x: [0.0, 0.0], v: vi, rho: 1000.0, mass: 1.0 }).expect("fluid");
        w.step().expect("step");
        let i = walls.len();
        let v = [w.vx()[i], w.vy()[i]];
        if f > 0.0 {
            let mean = [sx / f, sy / f];
            let c = f.min(1.0);
            let before = (vi[0] - mean[0]).hypot(vi[1] - mean[1]);
            let after = (v[0] - mean[0]).hypot(v[1] - mean[1]);
            prop_assert!((after - (1.0 - c) * before).abs() <= 1e-12, "|v - v̄| {} != (1 - {}) {}", after, c, before);
            if f >= 1.0 {
                prop_assert!(after <= 1e-12, "F = {}: v = {:?}, v̄ = {:?}", f, v, mean);
            }
        } else {
            prop_assert_eq!(v, vi);
        }
    }
}

/// Particle order and the digest.
///
/// What holds: the digest hashes the state in index order, so it is a function of the order;
/// a permuted scene generally has another digest. The physics does not depend on the order up
/// to round-off: after K steps the permuted world's state, mapped back through the
/// permutation, equals the original's to a relative `1e-9` (f64).
///
/// What does not hold: bit-for-bit equality after mapping. Each particle's sums run over its
/// neighbours in the grid's fixed order, cells in stencil order and, within a cell, increasing
/// particle index (`grid::bin` is a stable counting sort). A permutation changes the order of
/// the particles within a cell, hence the order of the terms of every sum that visits that
/// cell, and floating-point addition is not associative: the last bits differ, and the
/// differences then propagate. `order_changes_the_bits` below shows it on a fixed scene;
/// bitwise equality does hold for a permutation that keeps the relative order of the
/// particles within every cell at every step (only then are all sums the same sequence of
/// operations), which is why the test of the grid (`binning_keeps_index_order_within_cells`)
/// pins that order.
mod reordering {
    use super::*;

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    fn scene(seed: u64, n: usize) -> Vec<ParticleInit> {
        let mut s = seed;
        (0..n)
            .map(|_| ParticleInit {
                x: [lcg(&mut s), lcg(&mut s)],
                v: [lcg(&mut s) - 0.5, lcg(&mut s) - 0.5],
                rho: 1.0 + 0.02 * (lcg(&mut s) - 0.5),
                mass: 0.01 * (0.5 + lcg(&mut s)),
            })
            .collect()
    }

    /// Runs `parts` and `parts` permuted by `perm` (`permuted[k] = parts[perm[k]]`); returns
    /// the largest relative difference after mapping back, whether every value is equal bit
    /// for bit, and whether the digests differ.
    fn compare(
        p: &Params,
        parts: &[ParticleInit],
        perm: &[usize],
        steps: usize,
    ) -> (f64, bool, bool) {
        let permuted: Vec<ParticleInit> = perm.iter().map(|&i| parts[i]).collect();
        let mut a = world(p, parts);
        let mut b = world(p, &permuted);
        for _ in 0..steps {
            a.step().expect("step");
            b.step().expect("step");
        }
        let mut worst = 0.0f64;
        let mut bitwise = true;
        for (k, &i) in perm.iter().enumerate() {
            let pairs = [
                (a.x()[i], b.x()[k]),
                (a.y()[i], b.y()[k]),
                (a.vx()[i], b.vx()[k]),
                (a.vy()[i], b.vy()[k]),
                (a.rho()[i], b.rho()[k]),
            ];
            for (u, v) in pairs {
                bitwise &= u.to_bits() == v.to_bits();
                worst = worst.max((u - v).abs() / (u.abs() + v.abs()).max(1e-300));
            }
        }
        (worst, bitwise, a.digest() != b.digest())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// A permuted scene gives the same physical state, permuted, to round-off.
        #[test]
        fn permuted_scene_gives_the_permuted_state_to_round_off(
            seed in any::<u64>(),
            n in 8usize..80,
            perm_seed in any::<u64>(),
            k in kernel(),
            v in viscosity(),
            steps in 1usize..15,
        ) {
            let h = 0.08f64.min(1.0 / (3.0 * k.support()));
            let tait = Eos::Tait { gamma: 7 };
            let p = periodic_params(k, v, tait, DensityMethod::Continuity, h, 0.0);
            let parts = scene(seed, n);
            let mut perm: Vec<usize> = (0..n).collect();
            let mut s = perm_seed;
            for i in (1..n).rev() {
                let j = (lcg(&mut s) * (i + 1) as f64) as usize;
                perm.swap(i, j.min(i));
            }
            let (worst, _, _) = compare(&p, &parts, &perm, steps);
            prop_assert!(worst < 1e-9, "largest relative difference {worst:e}");
        }
    }

    /// On a fixed scene, reversing the order changes the digest and the last bits of the
    /// state (see the module doc): the run is order-independent only to round-off.
    #[test]
    fn order_changes_the_bits() {
        let p = periodic_params(
            KernelKind::Quintic,
            Viscosity::Stress,
            Eos::Tait { gamma: 7 },
            DensityMethod::Continuity,
            0.08,
            0.0,
        );
        let parts = scene(7, 100);
        let perm: Vec<usize> = (0..parts.len()).rev().collect();
        let (worst, bitwise, digest_differs) = compare(&p, &parts, &perm, 10);
        assert!(digest_differs, "the digest is over index order");
        assert!(
            !bitwise,
            "reversed order gave identical bits: the sums became order-independent; update the doc"
        );
        assert!(worst < 1e-9, "{worst:e}");
    }

    /// A permutation that keeps the relative order of the particles within every cell gives
    /// identical bits: two clusters that never share a cell or come within a support of each
    /// other (periodic images included), stored A then B or B then A.
    #[test]
    fn permutation_keeping_the_order_within_cells_keeps_the_bits() {
        let p = periodic_params(
            KernelKind::Quintic,
            Viscosity::Stress,
            Eos::Tait { gamma: 7 },
            DensityMethod::Continuity,
            0.08,
            0.0,
        );
        let mut s = 99u64;
        let mut cluster = |lo: f64| -> Vec<ParticleInit> {
            (0..30)
                .map(|_| ParticleInit {
                    x: [lo + 0.2 * lcg(&mut s), lo + 0.2 * lcg(&mut s)],
                    v: [0.02 * (lcg(&mut s) - 0.5), 0.02 * (lcg(&mut s) - 0.5)],
                    rho: 1.0 + 0.02 * (lcg(&mut s) - 0.5),
                    mass: 0.002,
                })
                .collect()
        };
        // cells are 0.25 wide (support 0.24): A in cells 0-1, B in cells 2-3, 0.3 apart
        let mut parts = cluster(0.1);
        parts.extend(cluster(0.6));
        let perm: Vec<usize> = (30..60).chain(0..30).collect();
        let (worst, bitwise, digest_differs) = compare(&p, &parts, &perm, 10);
        assert!(bitwise, "largest relative difference {worst:e}");
        assert!(digest_differs);
    }
}

/// The collision wall's drift guard ([`Params::wall_guard`]) against a lattice wall: a row of
/// wall particles at spacing s, s/2 below the face y = 0, and one fluid particle above it
/// approaching. The drift may bring the particle no closer than `guard · s` to the wall
/// particles' line, so with the default 1/4 a particle can end up to s/4 past the face, and
/// with 1/2 it never crosses the face.
mod drift_guard {
    use super::*;

    /// The fluid particle's y after one step, starting at `y0` with vertical velocity `vy`.
    fn landing(guard: f64, y0: f64, vx: f64, vy: f64) -> f64 {
        let s = 1.0;
        let mut p = Params::DEFAULT;
        p.h = s;
        p.dt = 0.1;
        p.c = 1.0;
        p.viscosity = Viscosity::None;
        p.walls_are_sources = false;
        p.wall = WallModel::Collision { r0: s, d_p: s, approach_only: true, form: CollisionForm::Impulse };
        p.wall_guard = guard;
        p.domain = Domain { bounds: Aabb::new([-10.0, -10.0], [10.0, 10.0]), periodic: [false, false] };
        let mut w = World::<f64, 32, 256>::new();
        w.configure(&p).expect("configure");
        for k in -6..=6 {
            w.push_wall(&ParticleInit { x: [f64::from(k) * s, -0.5 * s], v: [0.0, 0.0], rho: 1000.0, mass: 1.0 })
                .expect("wall");
        }
        w.push_fluid(&ParticleInit { x: [0.1 * s, y0], v: [vx, vy], rho: 1000.0, mass: 1.0 }).expect("fluid");
        w.step().expect("step");
        w.y()[13]
    }

    /// A particle at 0.3 s above the face (0.8 s from the wall particles' line, in contact)
    /// whose drift would end 0.15 s past the face: the default guard leaves it there, within
    /// its s/4 band; the guard at 1/2 holds it on the fluid side.
    #[test]
    fn the_default_band_lies_past_the_face_and_half_a_spacing_holds_it() {
        // the impulse (one contact at r = 0.8 s, weight 1/(1 + 5 · 0.64)) leaves 76 % of v
        let vy = -(0.3 + 0.15) / (0.1 * (1.0 - 1.0 / (1.0 + 5.0 * 0.8f64.hypot(0.1).powi(2))));
        let y_default = landing(0.25, 0.3, 0.0, vy);
        assert!(y_default < 0.0 && y_default > -0.25, "default guard: y = {y_default}");
        let y_face = landing(0.5, 0.3, 0.0, vy);
        assert!(y_face > 0.0, "guard 1/2: y = {y_face}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// However fast and from wherever in contact it approaches, with the guard at 1/2 the
        /// particle does not end the step past the face.
        #[test]
        fn half_a_spacing_keeps_the_fluid_off_the_face(
            y0 in 0.0f64..0.45,
            vx in -5.0f64..5.0,
            vy in -20.0f64..0.0,
        ) {
            let y = landing(0.5, y0, vx, vy);
            prop_assert!(y >= 0.0, "y0 {} v ({}, {}): ended at y = {}", y0, vx, vy, y);
        }
    }
}

/// `wall.collision.guard` must lie strictly between 0 and 1.
#[test]
fn wall_guard_outside_zero_one_is_refused() {
    for g in [0.0, -0.1, 1.0, 1.5, f64::NAN, f64::INFINITY] {
        let mut p = one_pair_params(KernelKind::Quintic, true, CollisionForm::Impulse, 2.5e-5);
        p.wall_guard = g;
        let e = p.validate().expect_err("refused");
        assert!(e.to_string().contains("wall.collision.guard"), "{g}: {e}");
    }
    let mut p = one_pair_params(KernelKind::Quintic, true, CollisionForm::Impulse, 2.5e-5);
    p.wall_guard = 0.5;
    p.validate().expect("0.5 is valid");
}

/// `Barriers::beyond_container`, the distance the dam break's `pen_depth_dx` reports, and the
/// penetration count's container test agree: a point is through exactly where it is a positive
/// distance away, that distance is the farther axis's overshoot, and a periodic axis is never
/// checked.
mod beyond_container {
    use super::*;
    use wcsph_core::{Barriers, MAX_SOLIDS};

    fn unit_box() -> Barriers {
        Barriers { container: Some(Aabb::new([0.0, 0.0], [1.0, 2.0])), solids: [None; MAX_SOLIDS] }
    }

    #[test]
    fn lines_nan_and_no_container() {
        let b = unit_box();
        let open = [false, false];
        // on the lines and at the corners: inside
        for (x, y) in [(0.0, 0.0), (1.0, 2.0), (0.5, 2.0), (0.0, 1.3)] {
            assert_eq!(b.beyond_container(open, x, y), 0.0, "({x}, {y})");
            assert!(!b.penetrated(open, x, y));
        }
        // the smallest step past a line is through
        let x = 1.0f64.next_up();
        assert!(b.beyond_container(open, x, 1.0) > 0.0);
        assert!(b.penetrated(open, x, 1.0));
        // NaN on a checked axis is infinitely far (and through); on a periodic axis it is not checked
        assert_eq!(b.beyond_container(open, f64::NAN, 1.0), f64::INFINITY);
        assert!(b.penetrated(open, 0.5, f64::NAN));
        assert_eq!(b.beyond_container([true, false], f64::NAN, 1.0), 0.0);
        let none = Barriers::default();
        assert_eq!(none.beyond_container(open, -5.0, 9.0), 0.0);
        assert!(!none.penetrated(open, -5.0, 9.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn the_distance_is_the_larger_overshoot_and_positive_exactly_when_through(
            x in -3.0f64..4.0,
            y in -3.0f64..5.0,
            px in any::<bool>(),
            py in any::<bool>(),
        ) {
            let b = unit_box();
            let periodic = [px, py];
            let over = |v: f64, lo: f64, hi: f64, p: bool| if p { 0.0 } else { (lo - v).max(v - hi).max(0.0) };
            let want = over(x, 0.0, 1.0, px).max(over(y, 0.0, 2.0, py));
            let d = b.beyond_container(periodic, x, y);
            prop_assert_eq!(d, want);
            prop_assert_eq!(b.penetrated(periodic, x, y), d > 0.0);
        }
    }
}
