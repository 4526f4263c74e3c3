//! What a run ends with: why it stopped and its statistics.

use serde::{Deserialize, Serialize};
use wcsph_core::{DtLimits, StepReport};

/// Why a run stopped. A run's `summary.json` carries it as `stop` beside the `status` text.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "stop", rename_all = "snake_case")]
pub enum Stop {
    /// Every step ran.
    Completed,
    /// The time step exceeds a stability limit at the start (nothing was stepped).
    RefusedDt {
        /// The case's dt (s).
        dt: f64,
        /// The limit it exceeds (s).
        limit: f64,
        /// Which limit: `cfl`, `viscous`, `force`, or a command's own (e.g. the developed
        /// flow's CFL limit).
        name: String,
    },
    /// Non-finite values after a step.
    NonFinite {
        /// The step.
        step: u64,
        /// How many values.
        count: u32,
        /// The first particle with one.
        first: Option<u32>,
    },
    /// Fluid particles at density ≤ 0 after a step.
    NonPositiveDensity {
        /// The step.
        step: u64,
        /// How many particles.
        count: u32,
    },
    /// The core refused the step (a capacity exceeded, a value it cannot bin); the state is
    /// the previous step's.
    StepFailed {
        /// The step that was refused.
        step: u64,
        /// The core's error.
        error: String,
    },
}

impl Stop {
    /// The stop recorded in a run's `summary.json` (its `stop` object). A summary written
    /// before the stop was recorded has only the `status` text: `completed` is read as
    /// [`Stop::Completed`], any other text gives `None` (the run did not complete; the text says
    /// why).
    pub fn from_summary(summary: &serde_json::Value) -> Option<Stop> {
        match summary.get("stop") {
            Some(v) => Stop::deserialize(v).ok(),
            None => (summary.get("status").and_then(|v| v.as_str()) == Some("completed"))
                .then_some(Stop::Completed),
        }
    }
    /// Whether the run completed.
    pub fn completed(&self) -> bool {
        *self == Stop::Completed
    }
    /// Whether the run blew up (as opposed to completing or being refused).
    pub fn blew_up(&self) -> bool {
        matches!(self, Stop::NonFinite { .. } | Stop::NonPositiveDensity { .. })
    }
    /// The step the run stopped at (`None` when it completed or never started).
    pub fn step(&self) -> Option<u64> {
        match self {
            Stop::NonFinite { step, .. }
            | Stop::NonPositiveDensity { step, .. }
            | Stop::StepFailed { step, .. } => Some(*step),
            _ => None,
        }
    }
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Completed => write!(f, "completed"),
            Stop::RefusedDt { dt, limit, name } => write!(
                f,
                "time step dt = {dt:e} s exceeds the {name} stability limit {limit:e} s by a factor {:.3} \
                 (use a smaller dt, or --allow-unstable to run anyway)",
                dt / limit
            ),
            Stop::NonFinite { step, count, first: Some(i) } => write!(
                f,
                "the run blew up: stopped at step {step} with {count} non-finite values (first at particle {i})"
            ),
            Stop::NonFinite { step, .. } => write!(
                f,
                "the run blew up: stopped at step {step}: the speeds are finite but their squares overflow \
                 (the kinetic energy is infinite)"
            ),
            Stop::NonPositiveDensity { step, count } => write!(
                f,
                "the run blew up: stopped at step {step} with {count} fluid particles at density <= 0"
            ),
            Stop::StepFailed { step, error } => write!(f, "stopped at step {step}: {error}"),
        }
    }
}

/// Statistics of a run, carried across checkpoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Most penetrations at a step.
    pub max_penetrations: u32,
    /// Most out-of-domain particles at a step.
    pub max_out_of_domain: u32,
    /// Largest neighbour count.
    pub max_neighbours: u32,
    /// Most coincident fluid–wall pairs skipped by Lennard-Jones in one step.
    #[serde(default)]
    pub max_coincident_pairs: u32,
    /// Steps over a stability limit.
    pub unstable_steps: u64,
    /// Smallest limits: cfl, viscous, force.
    pub min_limits: [f64; 3],
    /// Seconds spent stepping.
    pub stepping_seconds: f64,
    /// Smallest and largest fluid density over all steps.
    #[serde(default = "empty_range")]
    pub rho_range: [f64; 2],
    /// Largest fluid speed over all steps.
    #[serde(default)]
    pub max_speed: f64,
    /// Neighbour pairs summed over all steps.
    #[serde(default)]
    pub pairs: u64,
    /// The first step that ended with a fluid particle through a wall (outside the container
    /// or inside a solid wall box).
    #[serde(default)]
    pub first_penetration: Option<u64>,
}

fn empty_range() -> [f64; 2] {
    [f64::INFINITY, f64::NEG_INFINITY]
}

impl Default for RunStats {
    fn default() -> Self {
        RunStats {
            max_penetrations: 0,
            max_out_of_domain: 0,
            max_neighbours: 0,
            max_coincident_pairs: 0,
            unstable_steps: 0,
            min_limits: [f64::INFINITY; 3],
            stepping_seconds: 0.0,
            rho_range: empty_range(),
            max_speed: 0.0,
            pairs: 0,
            first_penetration: None,
        }
    }
}

impl RunStats {
    /// Statistics before the first step, with the initial limits.
    pub fn start(initial: &DtLimits) -> Self {
        RunStats { min_limits: [initial.cfl, initial.viscous, initial.force], ..Default::default() }
    }
    /// What a stopped run adds to its reason: since when fluid had been through a wall (often
    /// the start of a blow-up), or nothing.
    pub fn penetration_note(&self) -> String {
        match self.first_penetration {
            Some(step) => format!(
                "; fluid had been through a wall since step {step} (at most {} particles at one step)",
                self.max_penetrations
            ),
            None => String::new(),
        }
    }
    /// The smallest limits as [`DtLimits`].
    pub fn limits(&self) -> DtLimits {
        let [cfl, viscous, force] = self.min_limits;
        DtLimits { cfl, viscous, force }
    }
    pub(super) fn add(&mut self, r: &StepReport, dt: f64) {
        self.min_limits[0] = self.min_limits[0].min(r.limits.cfl);
        self.min_limits[1] = self.min_limits[1].min(r.limits.viscous);
        self.min_limits[2] = self.min_limits[2].min(r.limits.force);
        if r.limits.min().0 < dt {
            self.unstable_steps += 1;
        }
        self.max_penetrations = self.max_penetrations.max(r.penetrations);
        if r.penetrations > 0 && self.first_penetration.is_none() {
            self.first_penetration = Some(r.step);
        }
        self.max_out_of_domain = self.max_out_of_domain.max(r.out_of_domain);
        self.max_neighbours = self.max_neighbours.max(r.max_neighbours);
        self.max_coincident_pairs = self.max_coincident_pairs.max(r.coincident_pairs);
        self.pairs += r.pairs;
    }
    pub(super) fn add_state(&mut self, r: &StepReport) {
        self.rho_range[0] = self.rho_range[0].min(r.rho_min);
        self.rho_range[1] = self.rho_range[1].max(r.rho_max);
        self.max_speed = self.max_speed.max(r.max_speed);
    }
}

/// What [`drive`] returns.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Why it stopped.
    pub stop: Stop,
    /// The statistics (of the whole run, a resumed part included).
    pub stats: RunStats,
    /// The last step's report (the default when no step ran).
    pub last: StepReport,
    /// The step the loop started from (0, or a checkpoint's step).
    pub first_step: u64,
    /// Seconds spent stepping in this process (for the rate).
    pub session_seconds: f64,
    /// `ids[i]`: original index of the particle stored at i (sorting permutes the storage).
    pub ids: Vec<u32>,
}

impl RunOutcome {
    /// Particle-steps per second of this process's steps.
    pub fn rate(&self, particles: usize, steps: u64) -> f64 {
        let done = steps.saturating_sub(self.first_step);
        if self.session_seconds > 0.0 {
            particles as f64 * done as f64 / self.session_seconds.max(1e-12)
        } else {
            0.0
        }
    }
}
