//! A world's state as arrays of exact bit patterns (what a checkpoint stores).

use anyhow::{ensure, Result};
use wcsph_core::{Kind, Params, Real, State, Storage, WorldIn};

/// Serialises a world's state.
pub fn state_arrays<R: Real>(s: &State<'_, R>) -> Vec<Vec<u64>> {
    let b = |a: &[R]| a.iter().map(|v| v.to_bits64()).collect::<Vec<u64>>();
    vec![
        s.kind.iter().map(|k| *k as u64).collect(),
        b(s.x),
        b(s.y),
        b(s.vx),
        b(s.vy),
        b(s.rho),
        b(s.drho),
        b(s.ax),
        b(s.ay),
        b(s.u),
        b(s.du),
        b(s.mass),
    ]
}

/// Restores a world from serialised state arrays.
pub fn restore<R: Real, St: Storage>(
    w: &mut WorldIn<R, St>,
    params: &Params,
    step: u64,
    arrays: &[Vec<u64>],
) -> Result<()> {
    with_state::<R, _>(step, arrays, |state| {
        w.restore(params, state).map_err(|e| anyhow::anyhow!("restoring the checkpoint: {e}"))
    })
}

/// The digest ([`wcsph_core::World::digest`]) of the state in serialised arrays.
pub fn digest_of<R: Real>(step: u64, arrays: &[Vec<u64>]) -> Result<u64> {
    with_state::<R, _>(step, arrays, |state| Ok(wcsph_core::digest_state(state)))
}

fn with_state<R: Real, T>(step: u64, arrays: &[Vec<u64>], f: impl FnOnce(&State<'_, R>) -> Result<T>) -> Result<T> {
    ensure!(arrays.len() == 12, "checkpoint holds {} state arrays, expected 12", arrays.len());
    let kind: Vec<Kind> = arrays[0]
        .iter()
        .map(|&k| if k == Kind::Wall as u64 { Kind::Wall } else { Kind::Fluid })
        .collect();
    let r = |a: &Vec<u64>| a.iter().map(|&b| R::from_bits64(b)).collect::<Vec<R>>();
    let v: Vec<Vec<R>> = arrays[1..].iter().map(r).collect();
    let state = State {
        step,
        kind: &kind,
        x: &v[0],
        y: &v[1],
        vx: &v[2],
        vy: &v[3],
        rho: &v[4],
        drho: &v[5],
        ax: &v[6],
        ay: &v[7],
        u: &v[8],
        du: &v[9],
        mass: &v[10],
    };
    f(&state)
}
