//! Wall penetration under each wall model (see fuzz/README.md for the envelope).
#![no_main]

use libfuzzer_sys::fuzz_target;
use wcsph_fuzz::walls::{self, WallInput};

fuzz_target!(|inp: WallInput| {
    let Some(spec) = inp.spec() else { return };
    let sc = spec.scene();
    let Some(out) = walls::run(&sc) else { return };
    if let Err(e) = walls::envelope_holds(&spec, &out) {
        panic!("{e}\nspec: {spec:?}\noutcome: {out:?}");
    }
});
