//! δ-SPH density diffusion (Antuono et al. 2010, Marrone et al. 2011) and δ⁺-SPH particle
//! shifting (Sun et al. 2017), each against what it must do exactly.

use wcsph_core::{Aabb, DiffusionForm, Domain, Eos, Params, ParticleInit, Shifting, Viscosity, World};

const DX: f64 = 0.025;
const RHO0: f64 = 1.0;
const C: f64 = 10.0;

type W = World<f64, 4096, 4096, 4096>;

/// An open box (no walls, no container), quintic kernel h = dx, Morris viscosity.
fn open(side: f64) -> Params {
    let mut p = Params::DEFAULT;
    p.h = DX;
    p.c = C;
    p.dt = 0.2 * DX / C;
    p.rho0 = RHO0;
    p.nu = 0.01;
    p.eos = Eos::Affine { p0: 0.0 };
    p.viscosity = Viscosity::Morris;
    p.domain = Domain { bounds: Aabb::new([-side, -side], [2.0 * side, 2.0 * side]), periodic: [false, false] };
    p
}

/// An `nx × ny` block of fluid at spacing dx from the origin with density `rho(x, y)` (masses
/// `rho dx²`) and velocity `v(x, y)`; `jitter` moves particle k by a fixed pseudo-random
/// fraction of dx.
fn block(
    w: &mut W,
    nx: usize,
    ny: usize,
    rho: impl Fn(f64, f64) -> f64,
    v: impl Fn(f64, f64) -> [f64; 2],
    jitter: f64,
) {
    for ix in 0..nx {
        for iy in 0..ny {
            let k = (ix * ny + iy) as f64;
            let (jx, jy) = ((k * 0.618_034).fract() - 0.5, (k * 0.414_214).fract() - 0.5);
            let (x, y) = ((ix as f64 + 0.5 + jitter * jx) * DX, (iy as f64 + 0.5 + jitter * jy) * DX);
            let r = rho(x, y);
            let init = ParticleInit { x: [x, y], v: v(x, y), rho: r, mass: r * DX * DX };
            w.push_fluid(&init).expect("push");
        }
    }
}

/// The diffusion rate of every particle in the first step of a world at rest: the first kick
/// is half a step, and with no velocity the continuity rate is 0, so `Δρ = (dt/2) D`.
fn diffusion_rates(p: &Params, fill: impl Fn(&mut W)) -> (Box<W>, Vec<f64>) {
    let mut w = Box::new(W::new());
    w.configure(p).expect("configure");
    fill(&mut w);
    let rho0: Vec<f64> = w.rho().to_vec();
    w.step().expect("step");
    let d = w.rho().iter().zip(&rho0).map(|(a, b)| (a - b) / (0.5 * p.dt)).collect();
    (w, d)
}

/// On a linear density field the renormalised gradient is the field's gradient at every
/// particle, edges and corners included, and the δ-SPH term vanishes there pair by pair, while
/// the Molteni–Colagrossi term (without gravity, so without its hydrostatic correction) does
/// not vanish at the block's edges.
#[test]
fn delta_sph_leaves_a_linear_density_field_alone() {
    let (nx, ny) = (16, 12);
    let (gx, gy) = (0.3, -0.7);
    let rho = |x: f64, y: f64| RHO0 * (1.0 + gx * x + gy * y);
    let mut p = open(nx as f64 * DX);
    p.density_diffusion = 0.1;
    let fill = |w: &mut W| block(w, nx, ny, rho, |_, _| [0.0, 0.0], 0.3);
    p.diffusion_form = DiffusionForm::MolteniColagrossi;
    let (_, mc) = diffusion_rates(&p, fill);
    p.diffusion_form = DiffusionForm::DeltaSph;
    let (w, ds) = diffusion_rates(&p, fill);
    let max = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mc_max, ds_max) = (max(&mc), max(&ds));
    // the scale of a diffusion rate: δ h c |∇ρ| / h
    let scale = 0.1 * C * RHO0 * (gx * gx + gy * gy as f64).sqrt();
    assert!(mc_max > 0.1 * scale, "Molteni–Colagrossi at the edges: {mc_max:e} (scale {scale:e})");
    assert!(ds_max < 1e-9 * scale, "δ-SPH on a linear field: {ds_max:e} (scale {scale:e})");
    let (grx, gry) = w.density_gradient();
    for i in 0..w.len() {
        let e = ((grx[i] - RHO0 * gx).powi(2) + (gry[i] - RHO0 * gy).powi(2)).sqrt();
        assert!(e < 1e-10, "particle {i}: gradient ({}, {}), error {e:e}", grx[i], gry[i]);
    }
}

/// The δ-SPH term conserves mass: its pair terms are antisymmetric, so `Σ_i V_i D_i = 0` to
/// round-off on a disordered block with a non-linear density field, where the term is not 0.
#[test]
fn delta_sph_conserves_mass() {
    let (nx, ny) = (14, 14);
    let rho = |x: f64, y: f64| RHO0 * (1.0 + 0.02 * (17.0 * x).sin() * (11.0 * y).cos() + 2.0 * x * x);
    let mut p = open(nx as f64 * DX);
    p.density_diffusion = 0.1;
    p.diffusion_form = DiffusionForm::DeltaSph;
    let (w, d) = diffusion_rates(&p, |w| block(w, nx, ny, rho, |_, _| [0.0, 0.0], 0.4));
    // V_i = m_i / ρ_i of the evaluation (the first step evaluates at the start density); a
    // rate read back from Δρ is exact to about 2 ε ρ / (dt/2), which bounds what the sum can show
    let (mut sum, mut abs, mut resolution) = (0.0, 0.0, 0.0);
    for i in 0..w.len() {
        let rho_i = w.rho()[i] - 0.5 * p.dt * d[i];
        let v = w.mass()[i] / rho_i;
        sum += v * d[i];
        abs += v * d[i].abs();
        resolution += v * 4.0 * f64::EPSILON * rho_i / (0.5 * p.dt);
    }
    assert!(resolution < 1e-6 * abs, "the test cannot resolve the sum");
    assert!(sum.abs() < resolution, "Σ V D = {sum:e} against Σ V |D| = {abs:e} (resolution {resolution:e})");
}

/// Shifting on a uniformly moving lattice (periodic) does nothing: every particle keeps its
/// place relative to the others to round-off. One displaced particle is shifted back towards its
/// site, by a displacement of the order of U dt.
#[test]
fn shifting_keeps_a_lattice_and_restores_a_displaced_particle() {
    let n = 20;
    let l = n as f64 * DX;
    let mut p = open(l);
    p.domain = Domain { bounds: Aabb::new([0.0, 0.0], [l, l]), periodic: [true, true] };
    p.shifting = Shifting { factor: 1.0, dx: DX };
    let u = [0.3, 0.1];
    let mut w = Box::new(W::new());
    w.configure(&p).expect("configure");
    block(&mut w, n, n, |_, _| RHO0, |_, _| u, 0.0);
    w.step().expect("step");
    let (shx, shy) = w.shift();
    let most = shx.iter().chain(shy).fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(most < 1e-12 * DX, "largest shift on a lattice: {most:e}");

    let moved = 10 * n + 10;
    let mut w = Box::new(W::new());
    w.configure(&p).expect("configure");
    for ix in 0..n {
        for iy in 0..n {
            let d = if ix * n + iy == moved { [0.2 * DX, -0.1 * DX] } else { [0.0, 0.0] };
            let (x, y) = ((ix as f64 + 0.5) * DX + d[0], (iy as f64 + 0.5) * DX + d[1]);
            w.push_fluid(&ParticleInit { x: [x, y], v: u, rho: RHO0, mass: RHO0 * DX * DX }).expect("push");
        }
    }
    w.step().expect("step");
    let (shx, shy) = w.shift();
    let (sx, sy) = (shx[moved], shy[moved]);
    let udt = (u[0] * u[0] + u[1] * u[1]).sqrt() * p.dt;
    let along = sx * 0.2 + sy * -0.1;
    assert!(along < 0.0, "shift ({sx:e}, {sy:e}) does not point back to the site");
    let size = (sx * sx + sy * sy).sqrt();
    assert!(size > 0.01 * udt && size < 10.0 * udt, "shift {size:e} against U dt = {udt:e}");
}

/// At a free surface the shift keeps only its tangential part (or none): a block moving along
/// its top surface is not shifted out of it, although the unprojected shift there points out of
/// the fluid.
#[test]
fn shifting_does_not_push_particles_out_of_a_free_surface() {
    let (nx, ny) = (30, 12);
    let mut p = open(nx as f64 * DX);
    p.shifting = Shifting { factor: 1.0, dx: DX };
    let mut w = Box::new(W::new());
    w.configure(&p).expect("configure");
    block(&mut w, nx, ny, |_, _| RHO0, |_, _| [0.5, 0.0], 0.0);
    w.step().expect("step");
    let (shx, shy) = w.shift();
    let lam = w.surface_lambda();
    let most = shx.iter().chain(shy).fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(most > 0.0, "the edges are shifted somewhere");
    // λ: about 0.5 on the surface row, about 1 three rows in
    let top = |row: usize| lam[(nx / 2) * ny + row];
    assert!((0.35..0.65).contains(&top(ny - 1)), "λ on the surface: {}", top(ny - 1));
    assert!(top(ny - 4) > 0.95, "λ three rows in: {}", top(ny - 4));
    for ix in 4..nx - 4 {
        for iy in ny - 4..ny {
            let i = ix * ny + iy;
            assert!(
                shy[i].abs() < 1e-9 * most,
                "particle at row {iy} of {ny}, column {ix}: normal shift {:e} (largest {most:e})",
                shy[i]
            );
        }
    }
}

/// A scene rewritten in natural units (`Scene::scaled`) computes the same flow with every
/// ingredient on — the affine EOS's rest pressure, the transport velocity's background pressure,
/// δ-SPH and shifting's Δx scale with it: a Taylor–Green vortex (periodic, no walls, whose
/// contact tests would branch on round-off at lattice distances) in h = 0.01 m units against the
/// same in natural units, after 40 steps in f64, agrees to 1e-9 of the flow speed.
#[test]
fn a_scaled_scene_with_the_ingredients_computes_the_same_flow() {
    let form = wcsph::scenes::gen::Form::DeltaPlus { delta: 0.1, shift: 1.0 };
    let text = wcsph::scenes::gen::taylor_green_form(20, 0.1, form)
        .replace("rho0 = 1.0\n", "rho0 = 1000.0\n")
        .replace("eos = \"affine\"\n", "eos = \"affine\"\np0 = 50.0\n")
        .replace("[sph]\n", "[sph]\ntransport_pressure = 2e4\n");
    // ρ0 = 1000 so that the unit of pressure, ρ0 U², is not 1
    assert!(text.contains("rho0 = 1000.0") && text.contains("p0 = 50.0") && text.contains("shifting = "), "the generated case has changed");
    let mut si = wcsph::scenes::case::parse(&text, "taylor-green").expect("case");
    wcsph::studies::validate::taylor_green_init(&mut si);
    let units = wcsph::scenes::natural_units(&si);
    assert!((units.length - si.params.h).abs() < 1e-15 && units.length != 1.0);
    let nat = si.scaled(units);
    let run = |s: &wcsph::scenes::Scene| {
        let mut w = Box::new(World::<f64, 4096, 8192, 4096>::new());
        w.configure(&s.params).expect("configure");
        for p in &s.particles {
            let init = ParticleInit { x: p.x, v: p.v, rho: p.rho, mass: p.mass };
            w.push_fluid(&init).expect("push");
        }
        for _ in 0..40 {
            w.step().expect("step");
        }
        (w.vx().to_vec(), w.vy().to_vec(), w.shift().0.iter().map(|v| v.abs()).fold(0.0f64, f64::max))
    };
    let (a, b) = (run(&si), run(&nat));
    assert!(a.2 > 0.0, "the shift acts");
    let vel = units.length / units.time;
    let worst = (0..a.0.len())
        .map(|i| ((a.0[i] - b.0[i] * vel).abs()).max((a.1[i] - b.1[i] * vel).abs()))
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "largest velocity difference {worst:e} (U = 1)");
}
