//! Command-line values the commands share, checked by clap as the line is parsed.

use clap::builder::{PossibleValue, PossibleValuesParser};
use wcsph_core::WallModel;

/// The values of `--wall`: the core's [`WallModel::NAMES`] (`lj` is an alias of
/// `lennard-jones`), so a new wall model is offered as soon as the core names it.
pub fn wall_names() -> PossibleValuesParser {
    PossibleValuesParser::new(WallModel::NAMES.map(|n| {
        let v = PossibleValue::new(n);
        if n == "lennard-jones" {
            v.alias("lj")
        } else {
            v
        }
    }))
}
