//! Measures where each wall model stops a particle: bisects the largest head-on approach speed
//! `u dt / h` that does not penetrate, for a lone fluid particle (walls not sources, no
//! viscosity, Tait EOS so a lone particle feels no pressure), over spacing, range and d_p.
//!
//! `cargo run --release --example envelope_scan -- [collision|lj|corner]`

use wcsph_core::{Eos, KernelKind, Viscosity};
use wcsph_fuzz::walls::{run, Geometry, Model, Spec};

fn spec(model: Model, s: f64, pos: [f64; 2], vel: [f64; 2], geometry: Geometry) -> Spec {
    Spec {
        geometry,
        s,
        model,
        sources: false,
        kernel: KernelKind::Quintic,
        eos: Eos::Tait { gamma: 7 },
        viscosity: Viscosity::None,
        cfl: 0.01,
        body: [0.0, 0.0],
        steps: 200,
        scale: (1.0, 1.0),
        double: false,
        fluid: vec![(pos, vel)],
    }
}

fn penetrates(sp: &Spec) -> bool {
    let o = run(&sp.scene()).expect("scene runs");
    o.first_penetration.is_some()
}

/// Largest speed (log bisection in 1e-4..2) that does not penetrate.
fn critical(f: impl Fn(f64) -> Spec) -> f64 {
    let (mut lo, mut hi) = (1e-4f64, 2.0f64);
    if penetrates(&f(lo)) {
        return 0.0;
    }
    if !penetrates(&f(hi)) {
        return hi;
    }
    for _ in 0..30 {
        let mid = (lo * hi).sqrt();
        if penetrates(&f(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// xorshift64*.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[(self.next() * v.len() as f64) as usize % v.len()]
    }
}

/// Random scenes pushed to a fraction of the envelope's speed limit, towards the wall: counts
/// the runs that stayed inside the envelope and penetrated (violations) and prints them.
fn stress(n: usize, seed: u64) {
    use wcsph_fuzz::walls::{initial_distance, inside_with, Limits};
    let env = |k: &str, d: f64| std::env::var(k).map_or(d, |v| v.parse().expect("number"));
    let lim = Limits {
        collision_speed: env("COLLISION_SPEED", Limits::DEFAULT.collision_speed),
        collision_factor: env("COLLISION_FACTOR", Limits::DEFAULT.collision_factor),
        lj_energy: env("LJ_ENERGY", Limits::DEFAULT.lj_energy),
        lj_speed: env("LJ_SPEED", Limits::DEFAULT.lj_speed),
        min_distance: env("MIN_DISTANCE", Limits::DEFAULT.min_distance),
    };
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let (mut inside_runs, mut violations, mut pen_outside) = (0, 0, 0);
    let mut worst: Vec<(f64, String)> = Vec::new();
    let only = std::env::var("ONLY").unwrap_or_default();
    let mut table: std::collections::BTreeMap<String, (u32, u32)> = Default::default();
    for trial in 0..n {
        let geometry = match (rng.next() * 4.0) as u32 {
            0 => Geometry::Straight {
                layers: (rng.next() * 3.0) as u8,
            },
            1 => Geometry::Corner {
                layers: (rng.next() * 2.0) as u8,
            },
            2 => Geometry::Box {
                layers: (rng.next() * 2.0) as u8,
            },
            _ => Geometry::Solid {
                size: (rng.next() * 255.0) as u8,
            },
        };
        let kernel = rng.pick(&[
            KernelKind::Quintic,
            KernelKind::CubicSpline,
            KernelKind::WendlandC2,
        ]);
        let sup = kernel.support();
        let collision = match only.as_str() {
            "lj" => false,
            "collision" | "literal" | "approach" => true,
            _ => rng.next() < 0.6,
        };
        let model = if collision {
            Model::Collision {
                r0: rng.range(0.25, 2.0f64.min(sup)),
                dp: rng.range(0.25, 2.0),
                approach_only: match only.as_str() {
                    "literal" => false,
                    "approach" => true,
                    _ => rng.next() < 0.5,
                },
                form: scan_form(),
            }
        } else {
            let (n1, n2) = if rng.next() < 0.7 {
                (12, 4)
            } else {
                let n2 = 1 + (rng.next() * 6.0) as u32;
                (n2 + 1 + (rng.next() * 12.0) as u32, n2)
            };
            Model::LennardJones {
                r0: rng.range(0.25, 1.5),
                d: 10f64.powf(rng.range(-8.0, -1.0)),
                n1,
                n2,
            }
        };
        let s = rng.range(0.25, 2.0);
        let nf = match std::env::var("NF") {
            Ok(v) => v.parse().expect("NF"),
            Err(_) => 1 + (rng.next() * 8.0) as usize,
        };
        let mut sp = Spec {
            geometry,
            s,
            model,
            sources: match std::env::var("SOURCES").as_deref() {
                Ok("true") => true,
                Ok("false") => false,
                _ => rng.next() < 0.5,
            },
            kernel,
            eos: if rng.next() < 0.5 {
                Eos::Linear
            } else {
                Eos::Tait { gamma: 7 }
            },
            viscosity: rng.pick(&[
                Viscosity::None,
                Viscosity::Stress,
                Viscosity::Morris,
                Viscosity::Artificial {
                    alpha: 0.1,
                    beta: 0.0,
                },
            ]),
            cfl: 10f64.powf(rng.range(-3.0, -0.3)),
            body: if collision || rng.next() < 0.5 {
                [0.0, 0.0]
            } else {
                [rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3)]
            },
            steps: 200,
            scale: rng.pick(&wcsph_fuzz::walls::SCALES),
            double: rng.next() < 0.3,
            fluid: Vec::new(),
        };
        for _ in 0..nf {
            let pos = match geometry {
                Geometry::Straight { .. } => [rng.next(), rng.range(0.0, 3.0)],
                Geometry::Corner { .. } => [rng.range(0.0, 3.0), rng.range(0.0, 3.0)],
                Geometry::Box { .. } => [rng.next(), rng.next()],
                Geometry::Solid { .. } => [rng.range(0.0, 4.0), rng.range(0.0, 3.0)],
            };
            sp.fluid.push((pos, [0.0, 0.0]));
        }
        // the speed limit at these positions, then velocities towards the wall at a fraction of it
        let d0 = initial_distance(&sp);
        if d0 < lim.min_distance {
            continue;
        }
        let limit = sp.speed_limit(&lim);
        if limit <= 0.0 {
            continue;
        }
        let ratio = rng.range(0.3, 1.0);
        let u = ratio * limit;
        for f in sp.fluid.iter_mut() {
            // towards the wall line nearest in the geometry's frame, with some angle
            let ang = rng.range(-1.2, 1.2);
            let (nx, ny) = match geometry {
                Geometry::Straight { .. } => (0.0, -1.0),
                Geometry::Corner { .. } => {
                    if f.0[0] < f.0[1] {
                        (-1.0, 0.0)
                    } else {
                        (0.0, -1.0)
                    }
                }
                Geometry::Box { .. } => {
                    let (x, y) = (f.0[0], f.0[1]);
                    let m = x.min(y).min(1.0 - x).min(1.0 - y);
                    if m == x {
                        (-1.0, 0.0)
                    } else if m == y {
                        (0.0, -1.0)
                    } else if m == 1.0 - x {
                        (1.0, 0.0)
                    } else {
                        (0.0, 1.0)
                    }
                }
                Geometry::Solid { .. } => match f.0[0].floor() as u32 {
                    0 => (0.0, 1.0),
                    1 => (-1.0, 0.0),
                    2 => (0.0, -1.0),
                    _ => (1.0, 0.0),
                },
            };
            let (c, sn) = (f64::cos(ang), f64::sin(ang));
            f.1 = [u * (c * nx - sn * ny), u * (sn * nx + c * ny)];
        }
        let Some(out) = run(&sp.scene()) else {
            continue;
        };
        match inside_with(&sp, &out, &lim) {
            Ok(why) => {
                inside_runs += 1;
                let key = format!(
                    "{:<28} fluid {} sources {:5}",
                    match model {
                        Model::Collision {
                            approach_only: true,
                            ..
                        } => "collision approach_only",
                        Model::Collision { .. } => "collision literal",
                        _ => "lennard-jones",
                    },
                    if nf == 1 { "1 " } else { "2+" },
                    sp.sources
                );
                let e = table.entry(key).or_default();
                e.0 += 1;
                e.1 += u32::from(out.first_penetration.is_some());
                if out.first_penetration.is_some() {
                    violations += 1;
                    println!("VIOLATION trial {trial}: {why}\n  {sp:?}\n  {out:?}");
                    if std::env::var("TRACE").is_ok_and(|t| t == trial.to_string()) {
                        trace(&sp);
                    }
                }
            }
            Err(why) => {
                if out.first_penetration.is_some() {
                    pen_outside += 1;
                    worst.push((ratio, why));
                }
            }
        }
    }
    println!("trials {n}: inside the envelope {inside_runs}, violations {violations}, penetrations outside {pen_outside}");
    let mut reasons = std::collections::BTreeMap::new();
    for (_, w) in &worst {
        let key: String = w
            .split(|c: char| c.is_ascii_digit())
            .next()
            .unwrap_or("")
            .to_string();
        *reasons.entry(key).or_insert(0) += 1;
    }
    for (k, (n, v)) in &table {
        println!("  {k}: inside {n:5}, violations {v}");
    }
    for (k, v) in reasons {
        println!("  left the envelope by {k}…: {v}");
    }
}

fn main() {
    let what = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "collision".into());
    let straight = Geometry::Straight { layers: 0 };
    match what.as_str() {
        "collision" => {
            println!("model  r0/h dp/h  s/h  x/s   y0/h   u_crit*dt/h  u_crit*dt/r0");
            for &ao in &[false, true] {
                for &r0 in &[0.5, 1.0, 1.5, 2.0] {
                    for &dp in &[0.5, 1.0, 2.0] {
                        for &s in &[0.25, 0.5, 1.0, 1.5, 2.0] {
                            for &xo in &[0.0, 0.5] {
                                let y0 = r0 + 0.5;
                                let m = Model::Collision {
                                    r0,
                                    dp,
                                    approach_only: ao,
                                    form: scan_form(),
                                };
                                // x as a fraction of the period: wall particle i sits at i s
                                let u = critical(|u| {
                                    let sp = spec(m, s, [0.0, y0], [0.0, -u], straight);
                                    let period = sp.scene().params.domain.bounds.max[0];
                                    spec(m, s, [xo * s / period, y0], [0.0, -u], straight)
                                });
                                println!(
                                    "col{} {r0:4.2} {dp:4.2} {s:4.2} {xo:4.2} {y0:5.2}   {u:9.4}   {:9.4}",
                                    if ao { "A" } else { " " },
                                    u / r0
                                );
                            }
                        }
                    }
                }
            }
        }
        "lj" => {
            println!("r0/h  s/h  x/s  D*dt2/h2   u_crit*dt/h  u_crit^2/(2D)");
            for &r0 in &[0.5, 1.0, 1.5] {
                for &s in &[0.25, 0.5, 1.0, 1.5, 2.0] {
                    for &d in &[1e-6, 1e-4, 1e-2, 1e-1] {
                        for &xo in &[0.0, 0.5] {
                            let y0 = r0 + 0.5;
                            let m = Model::LennardJones {
                                r0,
                                d,
                                n1: 12,
                                n2: 4,
                            };
                            let u = critical(|u| {
                                let sp = spec(m, s, [0.0, y0], [0.0, -u], straight);
                                let period = sp.scene().params.domain.bounds.max[0];
                                spec(m, s, [xo * s / period, y0], [0.0, -u], straight)
                            });
                            println!(
                                "{r0:4.2} {s:4.2} {xo:4.2} {d:9.1e}   {u:9.4}   {:9.3}",
                                u * u / (2.0 * d)
                            );
                        }
                    }
                }
            }
        }
        "trace-lj" => {
            let a: Vec<f64> = std::env::args()
                .skip(2)
                .map(|v| v.parse().expect("number"))
                .collect();
            let (r0, s, xo, d, u) = (a[0], a[1], a[2], a[3], a[4]);
            let m = Model::LennardJones {
                r0,
                d,
                n1: 12,
                n2: 4,
            };
            let sp = spec(m, s, [0.0, r0 + 0.5], [0.0, -u], straight);
            let period = sp.scene().params.domain.bounds.max[0];
            trace(&spec(
                m,
                s,
                [xo * s / period, r0 + 0.5],
                [0.0, -u],
                straight,
            ));
        }
        "factor" => {
            // a lone particle sent diagonally into the concave corner of the box: summed
            // factor met vs what happened (literal collision model, walls not sources)
            println!(
                "  s/h  r0/h  dp/h   u*dt/h   F_max   penetrated  speed_end/speed_0  non_finite"
            );
            for &s in &[0.25, 0.4, 0.5, 0.7, 1.0] {
                for &r0 in &[0.5, 1.0, 1.5, 2.0] {
                    for &dp in &[0.5, 1.0, 2.0] {
                        for &u in &[0.001, 0.01, 0.05] {
                            let m = Model::Collision {
                                r0,
                                dp,
                                approach_only: false,
                                form: scan_form(),
                            };
                            let sp = spec(
                                m,
                                s,
                                [1.0, 1.0],
                                [-u, -u * 0.9],
                                Geometry::Corner { layers: 0 },
                            );
                            let o = run(&sp.scene()).expect("runs");
                            let end = o.last.map_or(0.0, |r| r.max_speed) * sp.scale.1 / sp.scale.0;
                            println!(
                                "{s:5.2} {r0:5.2} {dp:5.2} {u:8.3} {:7.3} {:>6} {:12.3e} {}",
                                o.factor,
                                o.first_penetration
                                    .map_or("-".to_string(), |k| k.to_string()),
                                end / (u * 1.345),
                                o.non_finite
                            );
                        }
                    }
                }
            }
        }
        "table" => {
            use wcsph_fuzz::walls::{
                approach_only_stopping_length, collision_stopping_length, lj_barrier,
            };
            println!("collision: s/h r0/h dp/h -> Λ/h (literal), Λ_ao/h (approach_only), speed limits 0.5 Λ");
            for &(s, r0, dp) in &[
                (1.0, 1.0, 1.0),
                (0.5, 1.0, 1.0),
                (1.0, 1.5, 1.0),
                (1.0, 2.0, 2.0),
                (0.5, 0.5, 0.5),
                (1.0, 0.5, 1.0),
            ] {
                let l = collision_stopping_length(s, r0, dp, r0);
                let la = approach_only_stopping_length(s, r0, dp, r0);
                println!(
                    "  {s:4.2} {r0:4.2} {dp:4.2}  Λ {l:.4}  Λ_ao {la:.4}  |v|dt/h <= {:.4} / {:.4}",
                    0.5 * l,
                    0.5 * la
                );
            }
            println!("lennard-jones (12, 4): s/h r0/h D dt²/h² -> barrier Φ_min (h²/dt²), largest |v| dt/h");
            for &(s, r0, d) in &[
                (1.0, 0.5, 0.04),
                (1.0, 0.75, 0.04),
                (1.0, 1.0, 0.04),
                (0.5, 0.5, 0.04),
                (1.0, 1.0, 1e-4),
            ] {
                let b = lj_barrier(s, r0, d, 12, 4);
                println!(
                    "  {s:4.2} {r0:4.2} {d:8.1e}  Φ_min {b:.3e}  |v|dt/h <= {:.4}",
                    (b).sqrt().min(0.1)
                );
            }
        }
        "growth" => {
            // a lone particle with a tiny velocity at a fixed place: the summed factor there
            // against the growth of its speed over 200 steps (literal collision model)
            println!("   F     growth/step   (s/h, r0/h, dp/h, place)");
            let mut rows = Vec::new();
            for &s in &[0.25, 0.5, 1.0] {
                for &(r0, dp) in &[(1.0, 1.0), (2.0, 2.0), (1.5, 1.0), (1.0, 2.0)] {
                    for k in 0..=20 {
                        let t = 0.05 + 1.5 * k as f64 / 20.0;
                        for (place, g) in [
                            ("corner diagonal", Geometry::Corner { layers: 0 }),
                            ("straight", Geometry::Straight { layers: 0 }),
                        ] {
                            let m = Model::Collision {
                                r0,
                                dp,
                                approach_only: false,
                                form: scan_form(),
                            };
                            let pos = match g {
                                Geometry::Corner { .. } => [t, t],
                                _ => [0.5, t],
                            };
                            let mut sp = spec(m, s, pos, [1e-7, 0.7e-7], g);
                            sp.double = true;
                            let o = run(&sp.scene()).expect("runs");
                            let end = o.last.map_or(0.0, |r| r.max_speed);
                            let growth = (end / 1.22e-7).powf(1.0 / 200.0);
                            rows.push((
                                o.factor,
                                growth,
                                format!("({s}, {r0}, {dp}, {place} {t:.2})"),
                            ));
                        }
                    }
                }
            }
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (f, g, w) in rows {
                println!("{f:6.3} {g:10.4}   {w}");
            }
        }
        "stress" => {
            let n: usize = std::env::args()
                .nth(2)
                .map_or(2000, |v| v.parse().expect("count"));
            let seed: u64 = std::env::args()
                .nth(3)
                .map_or(1, |v| v.parse().expect("seed"));
            stress(n, seed);
        }
        _ => eprintln!("unknown scan {what}"),
    }
}

/// Prints the trajectory of one run (debugging aid): `trace r0 s xo d u` for LJ.
#[allow(dead_code)]
pub fn trace(sp: &Spec) {
    use wcsph_core::World;
    let sc = sp.scene();
    let mut w = World::<f32, 256, 1024>::new();
    w.configure(&sc.params).expect("configure");
    for q in &sc.walls {
        w.push_wall(q).expect("wall");
    }
    for q in &sc.fluid {
        w.push_fluid(q).expect("fluid");
    }
    let nw = sc.walls.len();
    let vs = (sc.h / sc.params.dt) as f32;
    let acc = (sc.h / (sc.params.dt * sc.params.dt)) as f32;
    for _ in 0..sc.steps {
        let r = w.step().expect("step");
        for i in nw..w.len() {
            println!(
                "step {:3} #{} x {:9.5} y {:9.5} v ({:9.5}, {:9.5}) a ({:10.3e}, {:10.3e}) pen {}",
                r.step,
                i - nw,
                w.x()[i] / sc.h as f32,
                w.y()[i] / sc.h as f32,
                w.vx()[i] / vs,
                w.vy()[i] / vs,
                w.acceleration().0[i] / acc,
                w.acceleration().1[i] / acc,
                r.penetrations
            );
        }
        if r.penetrations > 0 {
            break;
        }
    }
}

/// The collision form the scan measures: `COLLISION_FORM` = `literal` (default: the constants of
/// the stated envelope were measured for it), `impulse` or `impulse-unguarded`.
fn scan_form() -> wcsph_core::CollisionForm {
    match std::env::var("COLLISION_FORM").as_deref() {
        Ok("impulse") => wcsph_core::CollisionForm::Impulse,
        Ok("impulse-unguarded") => wcsph_core::CollisionForm::ImpulseUnguarded,
        _ => wcsph_core::CollisionForm::Literal,
    }
}
