//! Physics: the solver against analytic solutions, references and the paper's cases, quick versions of the validation and stability suites.

mod accuracy_ingredients;
mod cavity;
mod conservation;
mod cylinder;
mod dambreak;
mod delta_sph;
mod density_diffusion;
mod envelope;
mod paper_cylinder;
mod scenes;
mod stability;
mod validate_suite;
mod validation;
