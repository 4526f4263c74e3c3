//! The paper's cavity comparison (Wang & Wang 2018, §5.1, Table 1, Figs. 4-8).
//!
//! Runs the shear cavity (Re = 1, 40 × 40, t = 0.15 s) with both wall models, in the paper's
//! literal set-up (`cases/cavity_paper.toml`: one wall layer at dx) and with three wall layers
//! (`cases/cavity_paper_3layer.toml`), plus the Liu & Liu variant (`cases/cavity_liu.toml`),
//! and the no-wall-model run of Fig. 4. σ(v_y) on the horizontal centreline and σ(v_x) on the
//! vertical (39 interior probe points, velocities over U) are against our grid reference at
//! the same Re and time (128², [`crate::reference::cavity`]). Prints our Table 1 beside the
//! paper's and writes `table1.csv` and PNGs to `--out` (default `out/paper`): particle maps
//! (Figs. 4-5, `fig4_*.png`, `fig5_*.png`), velocity vectors (Fig. 6, `fig6_*.png`) and the
//! centrelines against the grid reference (Figs. 7-8, `paper_all_fig7_*.png`, `..._fig8_*.png`).
//! A run that blows up is reported with the step it stopped at; its figures show the last state.
//!
//! With `--cylinder DIR` (repeatable: the output directories of `wcsph cylinder` runs, e.g. one
//! per wall model) and `--channel-reference DIR` (a `wcsph reference channel` output), it also
//! prints the square cylinder's Tables 2-3 beside the paper's (§5.2): the log fit
//! `v/U = a + b ln(x/L - c)` of the recovery along y/L = 2.5 with its adjusted R², mean square
//! error and residual (Table 2), and the σ of the recovery for x/L > 13 against the grid
//! reference (Table 3), with St, mean Cd and Cl_rms beside the reference's; `table2.csv` and
//! `table3.csv`. The paper's fits are of `v/v_τ` (Eqs. 29-30), ours of `v/U`: the coefficients
//! and σ are on different scales, R² is not. `--skip-cavity` prints only the cylinder tables.



use crate::analysis::signal::LogFit;

/// The paper's Table 2 (adjusted R², mean square error, residual of the fits of Eqs. 29-30)
/// and Table 3 (σ of the recovery for x/L > 13), by wall model.
pub const PAPER_TABLES_2_3: [(&str, f64, f64, f64, f64); 2] = [
    ("collision", 0.93721, 7.1032e-6, 1.06548e-4, 0.000273),
    ("lennard-jones", 0.85914, 1.86126e-5, 2.60577e-4, 0.000522),
];

/// One cylinder run read back: wall model, St / Cd / Cl_rms, fit, σ (x/L > 13).
pub struct CylinderRow {
    /// Wall model.
    pub wall: String,
    /// St, mean Cd, Cl_rms.
    pub forces: [f64; 3],
    /// The recovery fit (Eqs. 29-30).
    pub fit: Option<LogFit>,
    /// σ of the recovery for x/L > 13 against the grid.
    pub sigma: f64,
    /// Run status.
    pub status: String,
}
