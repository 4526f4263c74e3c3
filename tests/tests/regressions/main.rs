//! Regressions: one module per fixed issue, the grid oracle and property tests.

mod grid_oracle;
mod issue_barrier_f32_rounding;
mod issue_case_overlap_cell_overflow;
mod issue_case_overlap_quadratic_on_huge_domains;
mod issue_configure_accepts_params_unrepresentable_in_r;
mod issue_periodic_wrap_rounding;
mod issue_push_accepts_values_unrepresentable_in_r;
mod layers;
mod properties;
