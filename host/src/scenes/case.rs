//! TOML case files, parsed and validated into a [`Scene`].
//!
//! A case file describes one scene: the neighbour-grid domain, the fluid and SPH parameters,
//! the time step, the wall model, and the particles (fluid blocks, wall lines, wall boxes),
//! probes and output settings. SI units throughout, coordinates in metres. Every table denies
//! unknown keys, so a misspelt key is an error, not a silently ignored line.
//!
//! # API
//!
//! - [`load`] reads a file and parses it; its errors start with the file path.
//! - [`parse`] parses text; `origin` (a file name) is used in messages and, when the case has
//!   no `name`, gives the scene name (its file stem).
//! - Errors are [`CaseError`]s naming the file, the key as a dotted path (`time.dt`,
//!   `wall_line[2].spacing`; array indices count from 0 in file order) and the line and column,
//!   in the form `FILE:LINE:COLUMN: \`KEY\`: MESSAGE`, followed by the offending source line.
//!   Syntax errors, unknown keys and wrong types are found by the `toml` crate; the key is then
//!   recovered from the error's position in the spanned document. Validation errors look up the
//!   position of the key they concern; a key that the file does not contain (a default) is
//!   reported at the table that would hold it, or without a line at the top level.
//!
//! # Format (`version = 1`)
//!
//! ```toml
//! version = 1                       # required; any other version is refused
//! name = "cavity_paper"             # optional, default: the file stem
//!
//! [domain]                          # required: the fixed neighbour-grid domain
//! min = [-2e-4, -2e-4]
//! max = [1.2e-3, 1.2e-3]
//! periodic = [false, false]         # optional; on a periodic axis the extent is the period
//!
//! [fluid]                           # required
//! rho0 = 1000.0                     # reference density, default 1000
//! c = 0.01                          # required, artificial sound speed
//! nu = 1e-6                         # kinematic viscosity, default 0
//! eos = "linear"                    # "linear" (Eq. 17, p = c² ρ, default) | "tait" (Eq. 16)
//!                                   # | "affine" (p = p0 + c² (ρ - ρ0))
//! gamma = 7                         # tait only (an error otherwise), default 7
//! p0 = 0.0                          # affine only (an error otherwise), default 0
//! dx = 2.5e-5                       # required: lattice spacing of fluid blocks
//!
//! [sph]                             # required
//! kernel = "quintic"                # "quintic" (default) | "cubic-spline" | "wendland-c2"
//! h = 2.5e-5                        # required
//! density = "continuity"            # "continuity" (default) | "summation" | "summation-normalised"
//! viscosity = "stress"              # "stress" (default) | "morris" | "artificial" | "none"
//! alpha = 0.02                      # artificial only: required with it, an error otherwise
//! beta = 0.0                        # artificial only: default 0, an error otherwise
//! energy = false                    # integrate the internal energy, default false
//! xsph = 0.0                        # XSPH ε, default 0
//! density_diffusion = 0.0           # δ of the density diffusion (0.1 usual), default 0 (off);
//!                                   # needs density = "continuity"
//! diffusion_form = "molteni-colagrossi" # "molteni-colagrossi" (default; with the hydrostatic
//!                                   # correction) | "delta-sph" (Antuono et al. 2010 with the
//!                                   # renormalised density gradient); needs density_diffusion > 0
//! shifting = 0.0                    # δ⁺-SPH particle shifting (Sun et al. 2017) with free-
//!                                   # surface detection: the multiple of their shift, default 0
//!                                   # (off), 1 = theirs; W(Δx) uses fluid.dx
//! transport_pressure = 0.0          # background pressure p_b (Pa) of the transport-velocity
//!                                   # formulation (Adami et al. 2013), default 0 (off)
//! body_force = [0.0, 0.0]           # m/s², default 0
//!
//! [time]                            # required
//! dt = 5e-5                         # required
//! steps = 3000                      # required, >= 1
//! sort_every = 0                    # re-sort the fluid into cell order every N steps, default
//!                                   # 0 (never); keeps a long run's memory order (part of the
//!                                   # numerics: the digest depends on it; `--sort-every` overrides)
//!
//! [wall]                            # optional
//! model = "collision"               # "none" (default) | "lennard-jones" | "collision"
//! sources = true                    # walls take part in the SPH sums, default true
//! sums = "fixed"                    # "fixed" (default): walls carry ρ0, EOS(ρ0) and their
//!                                   # velocity; "generalised": pressure, density and viscous
//!                                   # velocity extrapolated from the fluid (Adami et al. 2012)
//! slip = "no-slip"                  # generalised only: "no-slip" (default) | "free-slip"
//! [wall.collision]                  # optional; defaults r0 = fluid.dx, d_p = sph.h
//! r0 = 2.5e-5
//! d_p = 2.5e-5
//! form = "impulse"                  # "impulse" (default): a capped velocity impulse before the
//!                                   # drift, with the wall's tangential velocity, and the drift
//!                                   # guard; "impulse-unguarded": the same without the guard;
//!                                   # "impulse-normal": the guarded impulse along the line of
//!                                   # centres only (frictionless; not the paper's Eq. 25);
//!                                   # "literal": the paper's acceleration in the predicted state
//!                                   # (unstable where the contact weights add up past about 1.2)
//! approach_only = true              # collide only approaching pairs; default true for the
//!                                   # impulse form, false for the literal one
//! guard = 0.25                      # the drift guard's bound, as a fraction of the wall
//!                                   # spacing s from the wall particles' line (default 0.25);
//!                                   # 0.5 holds it on the face of walls whose particles sit
//!                                   # s/2 outside the container (the penetration count's line)
//! [wall.lennard_jones]              # optional; defaults (Liu & Liu): d = 1e-2, r0 = fluid.dx/2
//! d = 1e-2
//! r0 = 1.25e-5
//! n1 = 12                           # default 12
//! n2 = 4                            # default 4
//!
//! [container]                       # optional: the fluid must stay inside this box
//! min = [0.0, 0.0]
//! max = [1e-3, 1e-3]
//!
//! [[fluid_block]]                   # a rectangle filled at cell centres x = min + (i + 1/2) dx
//! min = [0.0, 0.0]
//! max = [1e-3, 1e-3]
//! velocity = [0.0, 0.0]             # optional, default 0
//! dx = 2.5e-5                       # optional, default fluid.dx
//! rho = 1000.0                      # optional, default fluid.rho0
//! mass = 6.25e-7                    # optional, default rho dx²
//!
//! [[wall_line]]                     # wall particles along a segment
//! from = [0.0, 1e-3]
//! to = [1e-3, 1e-3]
//! spacing = 2.5e-5                  # the length must be a whole number of spacings
//! velocity = [1e-3, 0.0]            # optional prescribed velocity, default 0
//! endpoints = "both"                # "both" (default) | "none" | "start" | "end"
//! mass = 6.25e-7                    # optional, default fluid.rho0 spacing²
//!
//! [[wall_box]]                      # a filled lattice of wall particles, boundary included
//! min = [7.5e-3, 2e-3]
//! max = [8.5e-3, 3e-3]
//! spacing = 1.25e-4                 # both extents must be whole numbers of spacings
//! velocity = [0.0, 0.0]             # optional, default 0
//! mass = 1.5625e-5                  # optional, default fluid.rho0 spacing²
//! solid = true                      # optional, default true: a penetration solid
//! measure = false                   # optional: report the fluid's force on this box (one box)
//!
//! [[probe]]                         # line probe, written as line_NAME.csv
//! name = "vertical"                 # letters, digits, `_`, `-`; unique
//! from = [5e-4, 0.0]
//! to = [5e-4, 1e-3]
//! points = 41                       # >= 2, ends included
//! average_from = 60.0               # optional: time-average from this time (s) instead of
//! sample_every = 50                 #   the final state, sampling every this many steps (default 1)
//!
//! [output]                          # optional
//! every = 500                       # default 0: final state only
//! vtk = false                       # default false
//! u_ref = 1e-3                      # velocity scale of probe output, default 1
//! forces = false                    # wall_force.csv: the force on the measured wall box, every step
//!
//! [control]                         # optional: hold the fluid's mean x-velocity with a PI body
//! mean_speed = 1.0                  #   force (m/s); sph.body_force's x part is the feed-forward
//! time_constant = 1.0               # s
//! ramp = 5.0                        # s: the target ramps from 0 (default 0: no ramp)
//!
//! [initial]                         # optional
//! hydrostatic = false               # start the fluid at the hydrostatic density of its own
//!                                   #   column (gravity -sph.body_force[1] > 0; the surface at
//!                                   #   the highest fluid particle + dx/2), masses kept at ρ V
//!
//! [fringe]                          # optional: relax the fluid's velocity to a target profile
//! from = 17.0                       #   in from <= x <= to (m) at the rate
//! to = 20.0                         #   rate (4 ξ (1 − ξ))², ξ across the zone (1/s; rate dt <= 1)
//! rate = 10.0                       #   (Nordström et al. 1999): in a periodic channel the wake
//! speed = 1.0                       #   is wiped before it re-enters; mean target speed (m/s)
//! profile = "poiseuille"            # "uniform" (speed, 0) (default) or "poiseuille" between
//! channel = [0.0, 5.0]              #   the walls at these heights (m; poiseuille only)
//! ```
//!
//! # Decisions where the physics leaves a choice
//!
//! - **Whole numbers of spacings.** A fluid block's extent must be a whole number of its dx on
//!   each axis, a wall line's length a whole number of its spacing, a wall box's extents whole
//!   numbers of its spacing, all within a relative 1e-9 of the length; anything else is an
//!   error naming the nearest whole count (no silent rounding). Lattice points are computed
//!   from the start point and the whole count (`min + (i + 1/2) dx` for blocks,
//!   `from + (k/n)(to - from)` for lines and `min + (i/n)(max - min)` for boxes), so the end
//!   points are exact.
//! - **Particle order.** All fluid blocks in file order, then all wall lines, then all wall
//!   boxes. Inside a fluid block x is the outer loop and y the inner one (Liu & Liu's
//!   `shear_cavity` order, `k = j + (i-1) np`); wall boxes likewise; a line runs from `from`
//!   to `to`.
//! - **Particle state.** Fluid particles get the block's `rho` (default ρ0) and velocity; wall
//!   particles density ρ0 and their prescribed velocity.
//! - **Where particles may sit.** Every particle must lie in `[domain.min, domain.max)` on
//!   each axis (on a periodic axis that is the period). Fluid particles must start inside the
//!   container (closed box, non-periodic axes) and not strictly inside a solid wall box, since
//!   they would count as penetrations from step 0. Two particles (fluid or wall) closer than
//!   `1e-3 fluid.dx` (minimum image on periodic axes) are an error; the check sorts the
//!   particles into cells of that size, `O(N log N)`.
//! - **Limits.** At most 10 million particles (counted before any is generated), at most
//!   [`MAX_SOLIDS`] solid boxes, at least one fluid particle.
//! - **Options that do not apply** (`fluid.gamma` with `eos = "linear"`, `sph.alpha`/`beta`
//!   without artificial viscosity) are errors rather than silently ignored.
//! - **Wall choices.** Both `[wall.collision]` and `[wall.lennard_jones]` are always turned into
//!   [`WallChoices`] (with the defaults above), so `--wall` can switch model;
//!   `Scene.params.wall` is the one `wall.model` names. The selected model, and any model whose
//!   block the file writes, are validated; a defaulted, unselected choice is not (a switch to
//!   it is checked again when the world is configured).
//! - **Core validation.** [`Params::validate`] runs on the assembled parameters (and once more
//!   for each wall choice); its errors are reported at the key of the case file they concern.

use std::fmt;
use std::ops::Range;
use std::path::Path;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use toml::de::{DeTable, DeValue};
use wcsph_core::{
    Aabb, Barriers, CollisionForm, DensityMethod, DiffusionForm, Domain, Eos, KernelKind, ParamError,
    Params, Shifting, Viscosity, WallModel, WallSums, MAX_SOLIDS,
};

use crate::scenes::{Average, Control, Kind, LineProbe, Output, ParticleSpec, Scene, WallChoices};

/// The case-file version this build reads.
pub const VERSION: i64 = 1;

/// Most particles a case may generate.
pub const MAX_PARTICLES: u64 = 10_000_000;

/// Relative tolerance for "a whole number of spacings".
const WHOLE_TOL: f64 = 1e-9;

/// Two particles closer than this many `fluid.dx` overlap.
const OVERLAP_FRACTION: f64 = 1e-3;

/// Reads a case file's text; the error starts with the file path.
pub fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read the case file: {e}", path.display()))
}

/// Reads and parses a case file. Errors start with the file path.
pub fn load(path: &Path) -> anyhow::Result<Scene> {
    Ok(parse(&read(path)?, &path.display().to_string())?)
}

/// Parses and validates the text of a case file. `origin` names the file in messages and
/// gives the scene name (its file stem) when the case has no `name`.
pub fn parse(text: &str, origin: &str) -> Result<Scene, CaseError> {
    let doc = Doc::parse(text, origin)?;
    doc.check_version()?;
    let raw: RawCase = RawCase::deserialize(toml::de::Deserializer::from(doc.root.clone()))
        .map_err(|e| doc.serde_error(&e))?;
    Builder { doc: &doc, raw }.build()
}

/// Why a case file was refused: the file, the key, the line and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CaseError(Box<ErrorInfo>);

#[derive(Clone, Debug, PartialEq, Eq)]
struct ErrorInfo {
    origin: String,
    key: Option<String>,
    line: Option<usize>,
    column: Option<usize>,
    source_line: Option<String>,
    message: String,
}

impl CaseError {
    fn new(origin: &str, key: Option<String>, message: String) -> Self {
        CaseError(Box::new(ErrorInfo {
            origin: origin.to_string(),
            key,
            line: None,
            column: None,
            source_line: None,
            message,
        }))
    }
    /// The file (as given to [`parse`]).
    pub fn origin(&self) -> &str {
        &self.0.origin
    }
    /// The key concerned, as a dotted path such as `wall_line[2].spacing`.
    pub fn key(&self) -> Option<&str> {
        self.0.key.as_deref()
    }
    /// 1-based line number, where the problem has a place in the file.
    pub fn line(&self) -> Option<usize> {
        self.0.line
    }
    /// 1-based column (in characters).
    pub fn column(&self) -> Option<usize> {
        self.0.column
    }
    /// What is wrong, without the location.
    pub fn message(&self) -> &str {
        &self.0.message
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.0;
        write!(f, "{}", e.origin)?;
        if let Some(line) = e.line {
            write!(f, ":{line}")?;
            if let Some(col) = e.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": ")?;
        if let Some(key) = &e.key {
            write!(f, "`{key}`: ")?;
        }
        write!(f, "{}", e.message)?;
        if let (Some(line), Some(src)) = (e.line, &e.source_line) {
            let gutter = line.to_string().len();
            let col = e.column.unwrap_or(1);
            write!(
                f,
                "\n{:gutter$} |\n{line} | {src}\n{:gutter$} | {:>col$}",
                "", "", "^"
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for CaseError {}

// ---------------------------------------------------------------------------------------------
// The spanned document: positions of keys, keys of positions.

/// A parsed document with the spans of every key and value.
struct Doc<'a> {
    text: &'a str,
    origin: &'a str,
    root: serde_spanned::Spanned<DeTable<'a>>,
}

/// One step of a key path.
enum Seg<'p> {
    Key(&'p str),
    Index(usize),
}

fn split_path(path: &str) -> Vec<Seg<'_>> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            segs.push(Seg::Key(name));
        }
        while let Some(end) = rest.find(']') {
            if let Ok(i) = rest[1..end].parse() {
                segs.push(Seg::Index(i));
            }
            rest = &rest[end + 1..];
        }
    }
    segs
}

impl<'a> Doc<'a> {
    fn parse(text: &'a str, origin: &'a str) -> Result<Self, CaseError> {
        match DeTable::parse(text) {
            Ok(root) => Ok(Doc { text, origin, root }),
            Err(e) => {
                let span = e.span();
                let mut err =
                    CaseError::new(origin, None, format!("TOML syntax error: {}", e.message()));
                if let Some(s) = span {
                    locate_into(text, s.start, &mut err);
                }
                Err(err)
            }
        }
    }

    /// An error about `key`, located at the key's value (or at the nearest enclosing table
    /// the file has).
    fn err(&self, key: &str, message: impl Into<String>) -> CaseError {
        let mut err = CaseError::new(self.origin, Some(key.to_string()), message.into());
        if let Some(span) = self.span_of(key) {
            locate_into(self.text, span.start, &mut err);
        }
        err
    }

    /// Whether the file contains `key` itself (not only a table above it).
    fn has(&self, key: &str) -> bool {
        self.lookup(key).1
    }

    fn span_of(&self, key: &str) -> Option<Range<usize>> {
        self.lookup(key).0
    }

    /// The span of `key`'s value, or of its deepest ancestor present in the file (never the
    /// root); and whether the key itself was found.
    fn lookup(&self, key: &str) -> (Option<Range<usize>>, bool) {
        let segs = split_path(key);
        let mut found: Option<Range<usize>> = None;
        let mut value: Option<&DeValue<'a>> = None;
        for (depth, seg) in segs.iter().enumerate() {
            let next = match (seg, value) {
                (Seg::Key(k), None) if depth == 0 => self.root.get_ref().get(*k),
                (Seg::Key(k), Some(DeValue::Table(t))) => t.get(*k),
                (Seg::Index(i), Some(DeValue::Array(a))) => a.get(*i),
                _ => None,
            };
            match next {
                Some(v) => {
                    found = Some(v.span());
                    value = Some(v.get_ref());
                }
                None => return (found, false),
            }
        }
        (found, true)
    }

    /// The dotted path of the deepest key or value whose span contains `pos`.
    fn path_at(&self, pos: usize) -> Option<String> {
        fn in_table(t: &DeTable<'_>, pos: usize, prefix: &str) -> Option<String> {
            for (k, v) in t.iter() {
                let path = if prefix.is_empty() {
                    k.get_ref().to_string()
                } else {
                    format!("{prefix}.{}", k.get_ref())
                };
                if let Some(deeper) = in_value(v.get_ref(), pos, &path) {
                    return Some(deeper);
                }
                if k.span().contains(&pos) || v.span().contains(&pos) {
                    return Some(path);
                }
            }
            None
        }
        fn in_value(v: &DeValue<'_>, pos: usize, path: &str) -> Option<String> {
            match v {
                DeValue::Table(t) => in_table(t, pos, path),
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        let p = format!("{path}[{i}]");
                        if let Some(deeper) = in_value(e.get_ref(), pos, &p) {
                            return Some(deeper);
                        }
                        if e.span().contains(&pos) {
                            return Some(p);
                        }
                    }
                    None
                }
                _ => None,
            }
        }
        in_table(self.root.get_ref(), pos, "")
    }

    /// A `toml` deserialisation error (unknown key, wrong type, missing key), with its key.
    fn serde_error(&self, e: &toml::de::Error) -> CaseError {
        let message = e.message().to_string();
        let mut err = CaseError::new(self.origin, None, message.clone());
        // an empty span is the document root (a missing top-level key)
        let path = e.span().filter(|s| !s.is_empty()).and_then(|s| {
            let p = self.path_at(s.start);
            if p.is_some() {
                locate_into(self.text, s.start, &mut err);
            }
            p
        });
        let missing = message
            .strip_prefix("missing field `")
            .and_then(|m| m.split('`').next())
            .map(str::to_string);
        err.0.key = match (path, missing) {
            (Some(p), Some(m)) => Some(format!("{p}.{m}")),
            (None, Some(m)) => Some(m),
            (p, None) => p,
        };
        if let Some(m) = message.strip_prefix("missing field") {
            err.0.message = format!("missing required key{m}");
        }
        err
    }

    fn check_version(&self) -> Result<(), CaseError> {
        let Some(v) = self.root.get_ref().get("version") else {
            let mut e = self.err(
                "version",
                "missing required key `version` (this build reads `version = 1`)",
            );
            e.0.line = None;
            e.0.column = None;
            return Err(e);
        };
        let version = v
            .get_ref()
            .as_integer()
            .and_then(|i| i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok());
        match version {
            Some(VERSION) => Ok(()),
            Some(other) => Err(self.err(
                "version",
                format!(
                    "unsupported case-file version {other}: this build reads version {VERSION}"
                ),
            )),
            None => Err(self.err(
                "version",
                format!(
                    "`version` must be the integer {VERSION}, got a {}",
                    v.get_ref().type_str()
                ),
            )),
        }
    }
}

/// Fills line, column and source line for byte offset `pos`.
fn locate_into(text: &str, pos: usize, err: &mut CaseError) {
    let pos = pos.min(text.len());
    let start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[..start].matches('\n').count() + 1;
    let column = text[start..pos].chars().count() + 1;
    err.0.line = Some(line);
    err.0.column = Some(column);
    err.0.source_line = Some(text[start..end].trim_end_matches('\r').to_string());
}

// ---------------------------------------------------------------------------------------------
// Raw schema.

/// `[x, y]`: exactly two numbers (the `toml` crate would accept longer arrays into `[f64; 2]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct V2([f64; 2]);

impl<'de> Deserialize<'de> for V2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        <[f64; 2]>::try_from(v.as_slice()).map(V2).map_err(|_| {
            D::Error::custom(format!(
                "expected an array of 2 numbers [x, y], got {} of them",
                v.len()
            ))
        })
    }
}

impl Serialize for V2 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// `[bool, bool]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct B2([bool; 2]);

impl<'de> Deserialize<'de> for B2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<bool>::deserialize(d)?;
        <[bool; 2]>::try_from(v.as_slice()).map(B2).map_err(|_| {
            D::Error::custom(format!(
                "expected an array of 2 booleans [x, y], got {} of them",
                v.len()
            ))
        })
    }
}

impl Serialize for B2 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// The case file as written: every table and key of the schema (`Serialize` writes it back, so
/// edits such as `--refine` change fields of this struct, not text).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    version: i64,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    domain: RawDomain,
    fluid: RawFluid,
    sph: RawSph,
    time: RawTime,
    #[serde(default)]
    wall: RawWall,
    #[serde(skip_serializing_if = "Option::is_none")]
    container: Option<RawBox>,
    #[serde(default)]
    fluid_block: Vec<RawFluidBlock>,
    #[serde(default)]
    wall_line: Vec<RawWallLine>,
    #[serde(default)]
    wall_box: Vec<RawWallBox>,
    #[serde(default)]
    probe: Vec<RawProbe>,
    #[serde(default)]
    output: RawOutput,
    #[serde(skip_serializing_if = "Option::is_none")]
    control: Option<RawControl>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fringe: Option<RawFringe>,
    #[serde(skip_serializing_if = "Option::is_none")]
    initial: Option<RawInitial>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    #[serde(default)]
    hydrostatic: bool,
}

#[derive(Serialize, Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawFringeProfile {
    #[default]
    Uniform,
    Poiseuille,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFringe {
    from: f64,
    to: f64,
    rate: f64,
    speed: f64,
    #[serde(default)]
    profile: RawFringeProfile,
    #[serde(skip_serializing_if = "Option::is_none")]
    channel: Option<V2>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    mean_speed: f64,
    #[serde(default)]
    ramp: f64,
    time_constant: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDomain {
    min: V2,
    max: V2,
    #[serde(default)]
    periodic: B2,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    min: V2,
    max: V2,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(rename_all = "kebab-case")]
enum RawEos {
    Linear,
    Tait,
    Affine,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFluid {
    #[serde(skip_serializing_if = "Option::is_none")]
    rho0: Option<f64>,
    c: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    nu: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    eos: Option<RawEos>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gamma: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    p0: Option<f64>,
    dx: f64,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
enum RawKernel {
    #[serde(rename = "quintic")]
    Quintic,
    #[serde(rename = "cubic-spline")]
    CubicSpline,
    #[serde(rename = "wendland-c2")]
    WendlandC2,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(rename_all = "kebab-case")]
enum RawDensity {
    Continuity,
    Summation,
    SummationNormalised,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawViscosity {
    Stress,
    Morris,
    Artificial,
    None,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSph {
    #[serde(skip_serializing_if = "Option::is_none")]
    kernel: Option<RawKernel>,
    h: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    density: Option<RawDensity>,
    #[serde(skip_serializing_if = "Option::is_none")]
    viscosity: Option<RawViscosity>,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    beta: Option<f64>,
    #[serde(default)]
    energy: bool,
    #[serde(default)]
    xsph: f64,
    #[serde(default)]
    density_diffusion: f64,
    #[serde(default)]
    transport_pressure: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    diffusion_form: Option<RawDiffusionForm>,
    #[serde(default)]
    shifting: f64,
    #[serde(default)]
    body_force: V2,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawDiffusionForm {
    MolteniColagrossi,
    DeltaSph,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    dt: f64,
    steps: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    sort_every: Option<u64>,
}

#[derive(Serialize, Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "kebab-case")]
enum RawWallModel {
    #[default]
    None,
    LennardJones,
    Collision,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWall {
    #[serde(default)]
    model: RawWallModel,
    #[serde(default = "yes")]
    sources: bool,
    #[serde(default)]
    sums: RawWallSums,
    #[serde(skip_serializing_if = "Option::is_none")]
    slip: Option<RawSlip>,
    #[serde(skip_serializing_if = "Option::is_none")]
    collision: Option<RawCollision>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lennard_jones: Option<RawLj>,
}

#[derive(Serialize, Deserialize, Clone, Copy, Default, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawWallSums {
    #[default]
    Fixed,
    Generalised,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawSlip {
    NoSlip,
    FreeSlip,
}

impl Default for RawWall {
    fn default() -> Self {
        RawWall {
            model: RawWallModel::None,
            sources: true,
            sums: RawWallSums::Fixed,
            slip: None,
            collision: None,
            lennard_jones: None,
        }
    }
}

fn yes() -> bool {
    true
}

#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCollision {
    #[serde(skip_serializing_if = "Option::is_none")]
    r0: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_p: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    approach_only: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    guard: Option<f64>,
    #[serde(default)]
    form: RawCollisionForm,
}

#[derive(Serialize, Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "kebab-case")]
enum RawCollisionForm {
    #[default]
    Impulse,
    ImpulseUnguarded,
    ImpulseNormal,
    Literal,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLj {
    #[serde(skip_serializing_if = "Option::is_none")]
    d: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    r0: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    n1: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    n2: Option<u32>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFluidBlock {
    min: V2,
    max: V2,
    #[serde(default)]
    velocity: V2,
    #[serde(skip_serializing_if = "Option::is_none")]
    dx: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rho: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "kebab-case")]
enum RawEndpoints {
    #[default]
    Both,
    None,
    Start,
    End,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWallLine {
    from: V2,
    to: V2,
    spacing: f64,
    #[serde(default)]
    velocity: V2,
    #[serde(default)]
    endpoints: RawEndpoints,
    #[serde(skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWallBox {
    min: V2,
    max: V2,
    spacing: f64,
    #[serde(default)]
    velocity: V2,
    #[serde(skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
    #[serde(default = "yes")]
    solid: bool,
    /// Report the force of the fluid on this box (at most one box).
    #[serde(default)]
    measure: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProbe {
    name: String,
    from: V2,
    to: V2,
    points: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    average_from: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sample_every: Option<u64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default)]
    every: u64,
    #[serde(default)]
    vtk: bool,
    #[serde(default = "one")]
    u_ref: f64,
    #[serde(default)]
    forces: bool,
}

impl Default for RawOutput {
    fn default() -> Self {
        RawOutput {
            every: 0,
            vtk: false,
            u_ref: 1.0,
            forces: false,
        }
    }
}

fn one() -> f64 {
    1.0
}

impl RawCase {
    /// Divides every spacing by `k` (`scenes::refine`): `fluid.dx`, `sph.h`, the wall models'
    /// `r0` and `d_p`, the `dx` of fluid blocks and the `spacing` of wall lines and boxes by
    /// `k`, explicit masses by `k²`; `time.dt` by `k`, or by `k²` where the viscous limit
    /// `0.125 h²/ν` of the refined `h` needs it, with `time.steps` and `output.every` grown by
    /// the same factor.
    fn refine(&mut self, k: u32) {
        let kf = f64::from(k);
        let (l, m) = (1.0 / kf, 1.0 / (kf * kf));
        let scale = |v: &mut Option<f64>, f: f64| {
            if let Some(x) = v.as_mut() {
                *x *= f;
            }
        };
        self.fluid.dx *= l;
        self.sph.h *= l;
        if let Some(c) = self.wall.collision.as_mut() {
            scale(&mut c.r0, l);
            scale(&mut c.d_p, l);
        }
        if let Some(lj) = self.wall.lennard_jones.as_mut() {
            scale(&mut lj.r0, l);
        }
        for b in &mut self.fluid_block {
            scale(&mut b.dx, l);
            scale(&mut b.mass, m);
        }
        for w in &mut self.wall_line {
            w.spacing *= l;
            scale(&mut w.mass, m);
        }
        for w in &mut self.wall_box {
            w.spacing *= l;
            scale(&mut w.mass, m);
        }
        let (h, nu) = (self.sph.h, self.fluid.nu.unwrap_or(0.0));
        let mut factor = kf;
        if nu > 0.0 && self.time.dt / kf > 0.125 * h * h / nu {
            factor = kf * kf;
        }
        self.time.dt /= factor;
        self.time.steps = (self.time.steps as f64 * factor).round() as u64;
        self.output.every = (self.output.every as f64 * factor).round() as u64;
    }
}

/// The case text with every spacing divided by `k` ([`crate::scenes::refine`]), written back
/// from the schema. The text must parse as a case.
pub fn refine_text(text: &str, k: u32) -> anyhow::Result<String> {
    use anyhow::Context;
    let mut raw: RawCase = toml::from_str(text).context("reading the case for refinement")?;
    raw.refine(k);
    toml::to_string(&raw).context("writing the refined case")
}

// ---------------------------------------------------------------------------------------------
// Validation and particle generation.

struct Builder<'d, 'a> {
    doc: &'d Doc<'a>,
    raw: RawCase,
}

/// A group of particles from one table of the file.
struct Source {
    key: String,
    first: usize,
}

impl Builder<'_, '_> {
    fn positive(&self, key: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self
                .doc
                .err(key, format!("must be a finite number > 0, got {v}")))
        }
    }

    fn finite2(&self, key: &str, v: V2) -> Result<(), CaseError> {
        for (k, c) in v.0.iter().enumerate() {
            if !c.is_finite() {
                return Err(self
                    .doc
                    .err(&format!("{key}[{k}]"), format!("must be finite, got {c}")));
            }
        }
        Ok(())
    }

    fn check_box(&self, key: &str, min: V2, max: V2) -> Result<Aabb, CaseError> {
        self.finite2(&format!("{key}.min"), min)?;
        self.finite2(&format!("{key}.max"), max)?;
        for a in 0..2 {
            if max.0[a] <= min.0[a] {
                return Err(self.doc.err(
                    &format!("{key}.max"),
                    format!(
                        "max must be greater than min along {}: min = {}, max = {}",
                        axis(a),
                        min.0[a],
                        max.0[a]
                    ),
                ));
            }
        }
        Ok(Aabb::new(min.0, max.0))
    }

    /// The whole number of `spacing`s in `len`.
    fn whole(
        &self,
        key: &str,
        what: &str,
        len: f64,
        spacing: f64,
        sname: &str,
    ) -> Result<u64, CaseError> {
        let r = len / spacing;
        if !r.is_finite() || r > MAX_PARTICLES as f64 {
            return Err(self.doc.err(
                key,
                format!("{what} is {len} m = {r} × {sname} = {spacing} m: more than {MAX_PARTICLES} particles"),
            ));
        }
        let n = r.round();
        if n < 1.0 || (n * spacing - len).abs() > WHOLE_TOL * len {
            return Err(self.doc.err(
                key,
                format!(
                    "{what} is {len} m, not a whole number of {sname} = {spacing} m ({r} spacings; \
                     the nearest whole number is {})",
                    n.max(1.0)
                ),
            ));
        }
        Ok(n as u64)
    }

    /// Maps a core parameter error to the case-file key it concerns.
    fn param_error(&self, e: &ParamError, wall_block: &str) -> CaseError {
        let key = match *e {
            ParamError::NotFinite { what: wcsph_core::Param::Fringe, index, value } => {
                let key = ["fringe.from", "fringe.to", "fringe.speed", "fringe.channel[0]", "fringe.channel[1]"]
                    .get(index as usize)
                    .copied()
                    .unwrap_or("fringe");
                return self.doc.err(key, format!("must be finite, got {value}"));
            }
            ParamError::NotPositive { what, .. }
            | ParamError::Negative { what, .. }
            | ParamError::NotAFraction { what, .. }
            | ParamError::BadExponent { what, .. } => param_key(what.name(), wall_block),
            ParamError::NotFinite { what, index, .. } => {
                format!("{}[{index}]", param_key(what.name(), wall_block))
            }
            ParamError::EmptyDomain { .. } => "domain.max".to_string(),
            ParamError::PeriodTooShort { .. } => "domain.periodic".to_string(),
            ParamError::WallRangeTooLarge { .. } => format!("wall.{wall_block}.r0"),
            ParamError::NeedsContinuity { what } => param_key(what.name(), wall_block),
            ParamError::GeneralisedNeedsSources => "wall.sources".to_string(),
            ParamError::FringeTooStiff { .. } => "fringe.rate".to_string(),
            ParamError::EmptyFringe { .. } => "fringe.to".to_string(),
            ParamError::EmptyFringeChannel { .. } => "fringe.channel".to_string(),
            // boxes are checked before, with their keys; anything newer names no key
            _ => return CaseError::new(self.doc.origin, None, e.to_string()),
        };
        let mut msg = e.to_string();
        if key == "fluid.nu"
            && matches!(
                self.raw.sph.viscosity,
                None | Some(RawViscosity::Stress | RawViscosity::Morris)
            )
        {
            msg.push_str(
                " (viscosity = \"stress\" or \"morris\" needs nu > 0; use viscosity = \"none\" \
                 for an inviscid fluid)",
            );
        }
        self.doc.err(&key, msg)
    }

    fn build(self) -> Result<Scene, CaseError> {
        let doc = self.doc;
        let raw = &self.raw;

        // --- parameters
        let rho0 = raw.fluid.rho0.unwrap_or(1000.0);
        self.positive("fluid.rho0", rho0)?;
        self.positive("fluid.dx", raw.fluid.dx)?;
        let dx = raw.fluid.dx;
        let kind = raw.fluid.eos.unwrap_or(RawEos::Linear);
        if raw.fluid.gamma.is_some() && !matches!(kind, RawEos::Tait) {
            return Err(doc.err("fluid.gamma", "`gamma` is only used with eos = \"tait\""));
        }
        if raw.fluid.p0.is_some() && !matches!(kind, RawEos::Affine) {
            return Err(doc.err("fluid.p0", "`p0` is only used with eos = \"affine\""));
        }
        let eos = match kind {
            RawEos::Tait => Eos::Tait {
                gamma: raw.fluid.gamma.unwrap_or(7),
            },
            RawEos::Linear => Eos::Linear,
            RawEos::Affine => Eos::Affine {
                p0: raw.fluid.p0.unwrap_or(0.0),
            },
        };
        if raw.wall.slip.is_some() && raw.wall.sums != RawWallSums::Generalised {
            return Err(doc.err("wall.slip", "`slip` is only used with sums = \"generalised\""));
        }
        let wall_sums = match raw.wall.sums {
            RawWallSums::Fixed => WallSums::Fixed,
            RawWallSums::Generalised => WallSums::Generalised {
                no_slip: raw.wall.slip.unwrap_or(RawSlip::NoSlip) == RawSlip::NoSlip,
            },
        };
        if raw.sph.diffusion_form.is_some() && !(raw.sph.density_diffusion > 0.0) {
            return Err(doc.err(
                "sph.diffusion_form",
                "`diffusion_form` is only used with density_diffusion > 0",
            ));
        }
        let diffusion_form = match raw.sph.diffusion_form.unwrap_or(RawDiffusionForm::MolteniColagrossi) {
            RawDiffusionForm::MolteniColagrossi => DiffusionForm::MolteniColagrossi,
            RawDiffusionForm::DeltaSph => DiffusionForm::DeltaSph,
        };
        let kernel = match raw.sph.kernel.unwrap_or(RawKernel::Quintic) {
            RawKernel::Quintic => KernelKind::Quintic,
            RawKernel::CubicSpline => KernelKind::CubicSpline,
            RawKernel::WendlandC2 => KernelKind::WendlandC2,
        };
        let density = match raw.sph.density.unwrap_or(RawDensity::Continuity) {
            RawDensity::Continuity => DensityMethod::Continuity,
            RawDensity::Summation => DensityMethod::Summation { normalise: false },
            RawDensity::SummationNormalised => DensityMethod::Summation { normalise: true },
        };
        let visc = raw.sph.viscosity.unwrap_or(RawViscosity::Stress);
        if visc != RawViscosity::Artificial {
            for k in ["alpha", "beta"] {
                let given = if k == "alpha" {
                    raw.sph.alpha
                } else {
                    raw.sph.beta
                };
                if given.is_some() {
                    return Err(doc.err(
                        &format!("sph.{k}"),
                        format!("`{k}` is only used with viscosity = \"artificial\""),
                    ));
                }
            }
        }
        let viscosity = match visc {
            RawViscosity::Stress => Viscosity::Stress,
            RawViscosity::Morris => Viscosity::Morris,
            RawViscosity::None => Viscosity::None,
            RawViscosity::Artificial => Viscosity::Artificial {
                alpha: raw.sph.alpha.ok_or_else(|| {
                    doc.err(
                        "sph.alpha",
                        "missing required key `alpha` (viscosity = \"artificial\" needs it)",
                    )
                })?,
                beta: raw.sph.beta.unwrap_or(0.0),
            },
        };
        if raw.time.steps == 0 {
            return Err(doc.err("time.steps", "must be at least 1, got 0"));
        }

        // --- domain and barriers
        let bounds = self.check_box("domain", raw.domain.min, raw.domain.max)?;
        let domain = Domain {
            bounds,
            periodic: raw.domain.periodic.0,
        };
        let container = match &raw.container {
            Some(c) => Some(self.check_box("container", c.min, c.max)?),
            None => None,
        };
        let mut solids = [None; MAX_SOLIDS];
        let mut n_solids = 0;
        for (k, b) in raw.wall_box.iter().enumerate() {
            let key = format!("wall_box[{k}]");
            let bx = self.check_box(&key, b.min, b.max)?;
            if b.solid {
                if n_solids == MAX_SOLIDS {
                    let at = if doc.has(&format!("{key}.solid")) {
                        format!("{key}.solid")
                    } else {
                        key
                    };
                    return Err(doc.err(
                        &at,
                        format!(
                            "too many solids: at most MAX_SOLIDS = {MAX_SOLIDS} wall boxes may be \
                             solid bodies; this is solid number {}; set `solid = false` on boxes \
                             that need no penetration check",
                            n_solids + 1
                        ),
                    ));
                }
                solids[n_solids] = Some(bx);
                n_solids += 1;
            }
        }

        // --- wall models
        let h = raw.sph.h;
        let col = raw.wall.collision.as_ref();
        let lj = raw.wall.lennard_jones.as_ref();
        let form = match col.map(|c| c.form).unwrap_or_default() {
            RawCollisionForm::Impulse => CollisionForm::Impulse,
            RawCollisionForm::ImpulseUnguarded => CollisionForm::ImpulseUnguarded,
            RawCollisionForm::ImpulseNormal => CollisionForm::ImpulseNormal,
            RawCollisionForm::Literal => CollisionForm::Literal,
        };
        let collision = WallModel::Collision {
            r0: col.and_then(|c| c.r0).unwrap_or(dx),
            d_p: col.and_then(|c| c.d_p).unwrap_or(h),
            approach_only: col
                .and_then(|c| c.approach_only)
                .unwrap_or(form != CollisionForm::Literal),
            form,
        };
        let lennard_jones = WallModel::LennardJones {
            d: lj.and_then(|c| c.d).unwrap_or(1e-2),
            r0: lj.and_then(|c| c.r0).unwrap_or(0.5 * dx),
            n1: lj.and_then(|c| c.n1).unwrap_or(12),
            n2: lj.and_then(|c| c.n2).unwrap_or(4),
        };
        let (wall, wall_block) = match raw.wall.model {
            RawWallModel::None => (WallModel::None, ""),
            RawWallModel::LennardJones => (lennard_jones, "lennard_jones"),
            RawWallModel::Collision => (collision, "collision"),
        };

        let fringe = match &raw.fringe {
            None => wcsph_core::Fringe::OFF,
            Some(f) => {
                // a [fringe] table is a zone that acts (the core reads rate 0 as no fringe); the
                // rest of the zone is checked by Params::validate below
                self.positive("fringe.rate", f.rate)?;
                let profile = match (f.profile, f.channel) {
                    (RawFringeProfile::Uniform, None) => wcsph_core::FringeProfile::Uniform,
                    (RawFringeProfile::Uniform, Some(_)) => {
                        return Err(doc.err("fringe.channel", "only a profile = \"poiseuille\" zone has a channel"))
                    }
                    (RawFringeProfile::Poiseuille, None) => {
                        return Err(doc.err(
                            "fringe.profile",
                            "profile = \"poiseuille\" needs channel = [y0, y1], the walls' heights",
                        ))
                    }
                    (RawFringeProfile::Poiseuille, Some(c)) => {
                        wcsph_core::FringeProfile::Poiseuille { y: c.0 }
                    }
                };
                wcsph_core::Fringe { x: [f.from, f.to], rate: f.rate, speed: f.speed, profile }
            }
        };

        let params = Params {
            kernel,
            h,
            dt: raw.time.dt,
            rho0,
            c: raw.fluid.c,
            nu: raw.fluid.nu.unwrap_or(0.0),
            eos,
            density,
            viscosity,
            energy: raw.sph.energy,
            xsph: raw.sph.xsph,
            density_diffusion: raw.sph.density_diffusion,
            diffusion_form,
            // Δx of W(Δx) only where shifting is on (a scene without it has the default)
            shifting: Shifting { factor: raw.sph.shifting, dx: if raw.sph.shifting > 0.0 { dx } else { 0.0 } },
            body_force: raw.sph.body_force.0,
            wall,
            wall_sums,
            wall_guard: col.and_then(|c| c.guard).unwrap_or(Params::DEFAULT.wall_guard),
            transport_pressure: raw.sph.transport_pressure,
            walls_are_sources: raw.wall.sources,
            measured_walls: None,
            fringe,
            domain,
            barriers: Barriers { container, solids },
        };
        params
            .validate()
            .map_err(|e| self.param_error(&e, wall_block))?;
        // The other model's parameters are checked too when the file gives them, so that
        // `--wall` cannot switch to an invalid set the file wrote; defaults are not held
        // against a case that does not use them.
        for (choice, block) in [(collision, "collision"), (lennard_jones, "lennard_jones")] {
            if !doc.has(&format!("wall.{block}")) {
                continue;
            }
            Params {
                wall: choice,
                ..params
            }
            .validate()
            .map_err(|e| self.param_error(&e, block))?;
        }

        // --- output and probes
        self.positive("output.u_ref", raw.output.u_ref)?;
        let mut probes: Vec<LineProbe> = Vec::with_capacity(raw.probe.len());
        for (k, p) in raw.probe.iter().enumerate() {
            let key = format!("probe[{k}]");
            let name_ok = !p.name.is_empty()
                && p.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !name_ok {
                return Err(doc.err(
                    &format!("{key}.name"),
                    format!("probe name {:?} must be non-empty letters, digits, `_` or `-` (it names line_NAME.csv)", p.name),
                ));
            }
            if probes.iter().any(|q| q.name == p.name) {
                return Err(doc.err(
                    &format!("{key}.name"),
                    format!("duplicate probe name {:?}", p.name),
                ));
            }
            self.finite2(&format!("{key}.from"), p.from)?;
            self.finite2(&format!("{key}.to"), p.to)?;
            if p.from == p.to {
                return Err(doc.err(
                    &format!("{key}.to"),
                    "the probe line has zero length (from = to)",
                ));
            }
            if !(2..=1_000_000).contains(&p.points) {
                return Err(doc.err(
                    &format!("{key}.points"),
                    format!("probe points must be in 2..=1000000, got {}", p.points),
                ));
            }
            let average = match (p.average_from, p.sample_every) {
                (None, None) => None,
                (None, Some(_)) => {
                    return Err(doc.err(
                        &format!("{key}.sample_every"),
                        "sample_every needs average_from (the start of the averaging window, s)",
                    ))
                }
                (Some(from), every) => {
                    if !(from.is_finite() && from >= 0.0) {
                        return Err(doc.err(
                            &format!("{key}.average_from"),
                            format!("must be a finite time >= 0 s, got {from}"),
                        ));
                    }
                    let every = every.unwrap_or(1);
                    if every == 0 {
                        return Err(doc.err(&format!("{key}.sample_every"), "must be at least 1 step"));
                    }
                    Some(Average { from, every })
                }
            };
            probes.push(LineProbe {
                name: p.name.clone(),
                from: p.from.0,
                to: p.to.0,
                points: p.points,
                average,
            });
        }

        // --- the mean-speed controller
        let control = match &raw.control {
            None => None,
            Some(c) => {
                self.positive("control.mean_speed", c.mean_speed)?;
                self.positive("control.time_constant", c.time_constant)?;
                if !(c.ramp.is_finite() && c.ramp >= 0.0) {
                    return Err(doc.err("control.ramp", format!("must be a finite time >= 0 s, got {}", c.ramp)));
                }
                Some(Control { mean_speed: c.mean_speed, ramp: c.ramp, time_constant: c.time_constant })
            }
        };

        // --- particles
        let (mut particles, sources) = self.particles(rho0, dx)?;
        if raw.initial.as_ref().is_some_and(|i| i.hydrostatic) {
            let g = -params.body_force[1];
            if !(g > 0.0) {
                return Err(doc.err(
                    "initial.hydrostatic",
                    "a hydrostatic start needs gravity along -y (`sph.body_force[1]` < 0)",
                ));
            }
            crate::scenes::hydrostatic_start(&mut particles, &params, g);
        }
        let mut params = params;
        let mut measured = raw.wall_box.iter().enumerate().filter(|(_, b)| b.measure);
        if let Some((k, _)) = measured.next() {
            if let Some((k2, _)) = measured.next() {
                return Err(doc.err(
                    &format!("wall_box[{k2}].measure"),
                    format!("only one wall box can be measured (wall_box[{k}] already is)"),
                ));
            }
            let key = format!("wall_box[{k}]");
            let first = sources.iter().position(|s| s.key == key).map_or(0, |i| sources[i].first);
            let end = sources
                .iter()
                .find(|s| s.first > first)
                .map_or(particles.len(), |s| s.first);
            params.measured_walls = Some((first as u32, end as u32));
        }
        if raw.output.forces && params.measured_walls.is_none() {
            return Err(doc.err(
                "output.forces",
                "forces = true needs a measured wall box (`measure = true` on one [[wall_box]])",
            ));
        }
        self.check_positions(&particles, &sources, &params)?;
        self.check_overlaps(&particles, &sources, &domain, OVERLAP_FRACTION * dx)?;

        let name = match &raw.name {
            Some(n) if n.trim().is_empty() => return Err(doc.err("name", "must not be empty")),
            Some(n) => n.clone(),
            None => Path::new(doc.origin).file_stem().map_or_else(
                || doc.origin.to_string(),
                |s| s.to_string_lossy().into_owned(),
            ),
        };

        Ok(Scene {
            name,
            params,
            particles,
            steps: raw.time.steps,
            sort_every: raw.time.sort_every.unwrap_or(0),
            probes,
            output: Output {
                every: raw.output.every,
                vtk: raw.output.vtk,
                forces: raw.output.forces,
            },
            u_ref: raw.output.u_ref,
            wall_choices: WallChoices(vec![lennard_jones, collision]),
            control,
            hydrostatic: raw.initial.as_ref().is_some_and(|i| i.hydrostatic),
            pair_list: false,
        })
    }

    /// Generates every particle, after counting them.
    fn particles(&self, rho0: f64, dx: f64) -> Result<(Vec<ParticleSpec>, Vec<Source>), CaseError> {
        let raw = &self.raw;
        let doc = self.doc;
        if raw.fluid_block.is_empty() {
            return Err(doc.err(
                "fluid_block",
                "the case has no fluid: add a [[fluid_block]]",
            ));
        }
        let mut total: u64 = 0;
        let mut add = |key: &str, n: u64| -> Result<(), CaseError> {
            total = total.saturating_add(n);
            if total > MAX_PARTICLES {
                Err(doc.err(
                    key,
                    format!("too many particles: {key} brings the total to {total}, more than {MAX_PARTICLES}"),
                ))
            } else {
                Ok(())
            }
        };

        struct Blk {
            n: [u64; 2],
            dx: f64,
            rho: f64,
            mass: f64,
        }
        let mut blocks = Vec::with_capacity(raw.fluid_block.len());
        for (k, b) in raw.fluid_block.iter().enumerate() {
            let key = format!("fluid_block[{k}]");
            let bx = self.check_box(&key, b.min, b.max)?;
            self.finite2(&format!("{key}.velocity"), b.velocity)?;
            let bdx = b.dx.unwrap_or(dx);
            self.positive(&format!("{key}.dx"), bdx)?;
            let rho = b.rho.unwrap_or(rho0);
            self.positive(&format!("{key}.rho"), rho)?;
            let mass = b.mass.unwrap_or(rho * bdx * bdx);
            if b.mass.is_some() {
                self.positive(&format!("{key}.mass"), mass)?;
            }
            let mut n = [0; 2];
            for (a, na) in n.iter_mut().enumerate() {
                *na = self.whole(
                    &format!("{key}.max"),
                    &format!("the extent along {} (max - min)", axis(a)),
                    bx.max[a] - bx.min[a],
                    bdx,
                    "dx",
                )?;
            }
            add(&key, n[0].saturating_mul(n[1]))?;
            blocks.push(Blk {
                n,
                dx: bdx,
                rho,
                mass,
            });
        }
        let mut lines = Vec::with_capacity(raw.wall_line.len());
        for (k, l) in raw.wall_line.iter().enumerate() {
            let key = format!("wall_line[{k}]");
            self.finite2(&format!("{key}.from"), l.from)?;
            self.finite2(&format!("{key}.to"), l.to)?;
            self.finite2(&format!("{key}.velocity"), l.velocity)?;
            self.positive(&format!("{key}.spacing"), l.spacing)?;
            let mass = l.mass.unwrap_or(rho0 * l.spacing * l.spacing);
            if l.mass.is_some() {
                self.positive(&format!("{key}.mass"), mass)?;
            }
            let len = (l.to.0[0] - l.from.0[0]).hypot(l.to.0[1] - l.from.0[1]);
            if len <= 0.0 {
                return Err(doc.err(&format!("{key}.to"), "the line has zero length (from = to)"));
            }
            let n = self.whole(
                &format!("{key}.spacing"),
                "the line length",
                len,
                l.spacing,
                "spacing",
            )?;
            let (k0, k1) = match l.endpoints {
                RawEndpoints::Both => (0, n),
                RawEndpoints::None => (1, n - 1),
                RawEndpoints::Start => (0, n - 1),
                RawEndpoints::End => (1, n),
            };
            if k1 < k0 {
                return Err(doc.err(
                    &format!("{key}.endpoints"),
                    "the line has a single spacing and no endpoints: it would hold no particle",
                ));
            }
            add(&key, k1 - k0 + 1)?;
            lines.push((n, k0, k1, mass));
        }
        let mut boxes = Vec::with_capacity(raw.wall_box.len());
        for (k, b) in raw.wall_box.iter().enumerate() {
            let key = format!("wall_box[{k}]");
            self.finite2(&format!("{key}.velocity"), b.velocity)?;
            self.positive(&format!("{key}.spacing"), b.spacing)?;
            let mass = b.mass.unwrap_or(rho0 * b.spacing * b.spacing);
            if b.mass.is_some() {
                self.positive(&format!("{key}.mass"), mass)?;
            }
            let mut n = [0; 2];
            for (a, na) in n.iter_mut().enumerate() {
                *na = self.whole(
                    &format!("{key}.spacing"),
                    &format!("the extent along {} (max - min)", axis(a)),
                    b.max.0[a] - b.min.0[a],
                    b.spacing,
                    "spacing",
                )?;
            }
            add(&key, (n[0] + 1).saturating_mul(n[1] + 1))?;
            boxes.push((n, mass));
        }

        let mut particles = Vec::with_capacity(total as usize);
        let mut sources = Vec::new();
        for (k, (b, blk)) in raw.fluid_block.iter().zip(&blocks).enumerate() {
            sources.push(Source {
                key: format!("fluid_block[{k}]"),
                first: particles.len(),
            });
            for i in 0..blk.n[0] {
                for j in 0..blk.n[1] {
                    particles.push(ParticleSpec {
                        kind: Kind::Fluid,
                        x: [
                            b.min.0[0] + (i as f64 + 0.5) * blk.dx,
                            b.min.0[1] + (j as f64 + 0.5) * blk.dx,
                        ],
                        v: b.velocity.0,
                        rho: blk.rho,
                        mass: blk.mass,
                    });
                }
            }
        }
        for (k, (l, &(n, k0, k1, mass))) in raw.wall_line.iter().zip(&lines).enumerate() {
            sources.push(Source {
                key: format!("wall_line[{k}]"),
                first: particles.len(),
            });
            let (a, b) = (l.from.0, l.to.0);
            for s in k0..=k1 {
                let t = s as f64 / n as f64;
                let x = if s == n {
                    b
                } else {
                    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
                };
                particles.push(ParticleSpec {
                    kind: Kind::Wall,
                    x,
                    v: l.velocity.0,
                    rho: rho0,
                    mass,
                });
            }
        }
        for (k, (b, &(n, mass))) in raw.wall_box.iter().zip(&boxes).enumerate() {
            sources.push(Source {
                key: format!("wall_box[{k}]"),
                first: particles.len(),
            });
            let (lo, hi) = (b.min.0, b.max.0);
            let at = |a: usize, i: u64| {
                if i == n[a] {
                    hi[a]
                } else {
                    lo[a] + (i as f64 / n[a] as f64) * (hi[a] - lo[a])
                }
            };
            for i in 0..=n[0] {
                for j in 0..=n[1] {
                    particles.push(ParticleSpec {
                        kind: Kind::Wall,
                        x: [at(0, i), at(1, j)],
                        v: b.velocity.0,
                        rho: rho0,
                        mass,
                    });
                }
            }
        }
        Ok((particles, sources))
    }

    /// Domain, container and solids.
    fn check_positions(
        &self,
        particles: &[ParticleSpec],
        sources: &[Source],
        params: &Params,
    ) -> Result<(), CaseError> {
        let d = params.domain;
        let b = d.bounds;
        for (i, p) in particles.iter().enumerate() {
            for a in 0..2 {
                if !(b.min[a]..b.max[a]).contains(&p.x[a]) {
                    let (key, k) = source_of(sources, i);
                    return Err(self.doc.err(
                        &key,
                        format!(
                            "particle {k} of {key} at ({}, {}) is outside the domain along {}: \
                             it must lie in [domain.min, domain.max) = [{}, {}){}",
                            p.x[0],
                            p.x[1],
                            axis(a),
                            b.min[a],
                            b.max[a],
                            if d.periodic[a] { " (the period)" } else { "" }
                        ),
                    ));
                }
            }
            if p.kind != Kind::Fluid {
                continue;
            }
            if let Some(c) = params.barriers.container {
                for a in 0..2 {
                    if !d.periodic[a] && !(c.min[a]..=c.max[a]).contains(&p.x[a]) {
                        let (key, k) = source_of(sources, i);
                        return Err(self.doc.err(
                            &key,
                            format!(
                                "fluid particle {k} of {key} at ({}, {}) starts outside the \
                                 container along {} ([{}, {}])",
                                p.x[0],
                                p.x[1],
                                axis(a),
                                c.min[a],
                                c.max[a]
                            ),
                        ));
                    }
                }
            }
            for (s, solid) in params.barriers.solids.iter().enumerate() {
                let Some(sb) = solid else { continue };
                if (0..2).all(|a| p.x[a] > sb.min[a] && p.x[a] < sb.max[a]) {
                    let (key, k) = source_of(sources, i);
                    return Err(self.doc.err(
                        &key,
                        format!(
                            "fluid particle {k} of {key} at ({}, {}) starts inside solid {s} \
                             [{:?}, {:?}]",
                            p.x[0], p.x[1], sb.min, sb.max
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// No two particles closer than `tol` (minimum image on periodic axes): particles are sorted
    /// into cells of side >= tol and only the 9 neighbouring cells are searched.
    fn check_overlaps(
        &self,
        particles: &[ParticleSpec],
        sources: &[Source],
        domain: &Domain,
        tol: f64,
    ) -> Result<(), CaseError> {
        let b = domain.bounds;
        let mut size = [tol; 2];
        let mut wrap = [0i64; 2];
        let mut period = [0.0; 2];
        let mut origin = b.min;
        for a in 0..2 {
            period[a] = b.max[a] - b.min[a];
            if domain.periodic[a] {
                let n = (period[a] / tol).floor().clamp(1.0, 1e15);
                wrap[a] = n as i64;
                size[a] = period[a] / n;
            } else {
                // cells over the particles' own extent, not the domain's (a huge domain would
                // otherwise put every particle in one column), at most 1e15 across (each still
                // >= tol, so the 3×3 search stays exact), far from i64 overflow
                let (lo, hi) = particles
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x[a]), hi.max(p.x[a])));
                if lo.is_finite() && hi.is_finite() {
                    origin[a] = lo;
                    size[a] = tol.max((hi - lo) / 1e15);
                } else {
                    size[a] = tol.max(period[a] / 1e15);
                }
            }
        }
        let cell = |x: [f64; 2]| -> [i64; 2] {
            let mut c = [0; 2];
            for a in 0..2 {
                c[a] = ((x[a] - origin[a]) / size[a]).floor() as i64;
                if wrap[a] > 0 {
                    c[a] = c[a].clamp(0, wrap[a] - 1);
                }
            }
            c
        };
        let mut sorted: Vec<([i64; 2], u32)> = particles
            .iter()
            .enumerate()
            .map(|(i, p)| (cell(p.x), i as u32))
            .collect();
        sorted.sort_unstable();
        let tol2 = tol * tol;
        for (i, p) in particles.iter().enumerate() {
            let c = cell(p.x);
            let mut seen = [[i64::MIN; 2]; 9];
            let mut n_seen = 0;
            let mut partner: Option<usize> = None;
            for ox in -1..=1 {
                for oy in -1..=1 {
                    let mut nc = [c[0] + ox, c[1] + oy];
                    for a in 0..2 {
                        if wrap[a] > 0 {
                            nc[a] = nc[a].rem_euclid(wrap[a]);
                        }
                    }
                    if seen[..n_seen].contains(&nc) {
                        continue;
                    }
                    seen[n_seen] = nc;
                    n_seen += 1;
                    let lo = sorted.partition_point(|e| e.0 < nc);
                    for e in sorted[lo..].iter().take_while(|e| e.0 == nc) {
                        let j = e.1 as usize;
                        if j == i {
                            continue;
                        }
                        let q = &particles[j];
                        let mut r2 = 0.0;
                        for (a, &len) in period.iter().enumerate() {
                            let mut d = p.x[a] - q.x[a];
                            if domain.periodic[a] {
                                d -= len * (d / len).round();
                            }
                            r2 += d * d;
                        }
                        if r2 < tol2 && partner.is_none_or(|pj| j < pj) {
                            partner = Some(j);
                        }
                    }
                }
            }
            if let Some(j) = partner {
                let (first, second) = (i.min(j), i.max(j));
                let (k1, _) = source_of(sources, first);
                let (k2, _) = source_of(sources, second);
                let (q, r) = (&particles[second], &particles[first]);
                let dist = (q.x[0] - r.x[0]).hypot(q.x[1] - r.x[1]);
                return Err(self.doc.err(
                    &k2,
                    format!(
                        "overlapping particles at ({}, {}): {k2} and {k1} (particles {dist:.3e} m \
                         apart, closer than 1e-3 fluid.dx = {tol:.3e} m)",
                        q.x[0], q.x[1]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The key of the source that particle `i` belongs to, and its index in that source.
fn source_of(sources: &[Source], i: usize) -> (String, usize) {
    let s = sources.partition_point(|s| s.first <= i).saturating_sub(1);
    sources
        .get(s)
        .map_or_else(|| ("?".to_string(), i), |s| (s.key.clone(), i - s.first))
}

/// The case-file key of a core parameter (by its [`wcsph_core::Param::name`]).
fn param_key(name: &str, wall_block: &str) -> String {
    match name {
        "h" | "xsph" | "density_diffusion" | "transport_pressure" | "shifting" | "body_force" | "alpha"
        | "beta" => {
            format!("sph.{name}")
        }
        "dt" => "time.dt".to_string(),
        "rho0" | "c" | "nu" | "gamma" | "p0" | "dx" => format!("fluid.{name}"),
        "wall.d" => "wall.lennard_jones.d".to_string(),
        "wall.n1/n2" => "wall.lennard_jones.n1".to_string(),
        "wall.d_p" => "wall.collision.d_p".to_string(),
        "wall.r0" => format!("wall.{wall_block}.r0"),
        other => other.to_string(),
    }
}

fn axis(a: usize) -> &'static str {
    if a == 0 {
        "x"
    } else {
        "y"
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    const CORPUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/cases");
    const CASES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases");

    fn toml_files(dir: &str) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.expect("dir entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    }

    fn load_ok(path: &str) -> Scene {
        load(Path::new(path)).unwrap_or_else(|e| panic!("{e:#}"))
    }

    /// The schema writes back everything it reads: every case file, read into `RawCase` and
    /// serialised again, builds the same scene (every parameter and particle bit), and a
    /// refinement by 2 gives the spacing and time step it documents.
    #[test]
    fn the_schema_round_trips_every_case() {
        let mut files = toml_files(CASES);
        files.extend(toml_files(CORPUS));
        assert!(files.len() > 20, "{files:?}");
        for f in files {
            let text = std::fs::read_to_string(&f).expect("case");
            let origin = f.display().to_string();
            let Ok(scene) = parse(&text, &origin) else { continue };
            let raw: RawCase = toml::from_str(&text).unwrap_or_else(|e| panic!("{origin}: {e}"));
            let back = toml::to_string(&raw).unwrap_or_else(|e| panic!("{origin}: {e}"));
            let again = parse(&back, &origin).unwrap_or_else(|e| panic!("{origin}: {e}\n{back}"));
            assert_eq!(again, scene, "{origin}");
            let fine = parse(&refine_text(&text, 2).expect("refine"), &origin).expect("refined");
            assert_eq!(fine.params.h, scene.params.h / 2.0, "{origin}");
            assert_eq!(fine.steps as f64 * fine.params.dt, scene.steps as f64 * scene.params.dt, "{origin}");
        }
    }

    #[test]
    fn case_corpus_good_cases_parse() {
        let mut files = toml_files(&format!("{CORPUS}/good"));
        files.extend(toml_files(CASES));
        assert!(files.len() >= 4, "{files:?}");
        for f in files {
            let s = load(&f).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(s.n_fluid() > 0, "{}", f.display());
        }
    }

    #[test]
    fn case_corpus_bad_cases_fail_with_expected_message() {
        let files = toml_files(&format!("{CORPUS}/bad"));
        assert!(files.len() >= 15, "{}", files.len());
        let mut failures = Vec::new();
        for f in files {
            let exp_path = f.with_extension("expected");
            let expected = std::fs::read_to_string(&exp_path)
                .unwrap_or_else(|e| panic!("{}: {e}", exp_path.display()));
            let expected = expected.trim_end_matches(['\n', '\r']);
            assert!(!expected.is_empty(), "{}", exp_path.display());
            let text = std::fs::read_to_string(&f).expect("read");
            let name = f.file_name().expect("name").to_string_lossy().into_owned();
            let msg = match parse(&text, &name) {
                Ok(_) => {
                    failures.push(format!(
                        "{name}: parsed, expected an error containing {expected:?}"
                    ));
                    continue;
                }
                Err(e) => e.to_string(),
            };
            if std::env::var_os("WCSPH_SHOW_CASE_ERRORS").is_some() {
                eprintln!("{msg}\n");
            }
            if !msg.contains(expected) {
                failures.push(format!("{name}: {msg:?} does not contain {expected:?}"));
            }
            assert!(msg.starts_with(&format!("{name}:")), "{msg}");
            // load() reports the path first
            let via_load = load(&f).expect_err("error").to_string();
            assert!(via_load.starts_with(&f.display().to_string()), "{via_load}");
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }

    #[test]
    fn case_cavity_paper_scene() {
        let s = load_ok(&format!("{CASES}/cavity_paper.toml"));
        let dx = 2.5e-5;
        assert_eq!(s.name, "cavity_paper");
        assert_eq!(s.n_fluid(), 1600);
        assert_eq!(s.n_wall(), 160);
        let p0 = s.particles[0];
        assert_eq!(p0.kind, Kind::Fluid);
        assert!((p0.x[0] - dx / 2.0).abs() < 1e-15 && (p0.x[1] - dx / 2.0).abs() < 1e-15);
        // Liu & Liu's order: y runs fastest
        assert!((s.particles[1].x[1] - 1.5 * dx).abs() < 1e-15);
        for p in &s.particles {
            assert!((p.mass - 1000.0 * dx * dx).abs() < 1e-18, "{p:?}");
            assert_eq!(p.rho, 1000.0);
        }
        let walls: Vec<_> = s
            .particles
            .iter()
            .filter(|p| p.kind == Kind::Wall)
            .collect();
        let top: Vec<_> = walls.iter().filter(|p| p.x[1] == 1e-3).collect();
        assert_eq!(top.len(), 41);
        assert!(top.iter().all(|p| p.v == [1e-3, 0.0]));
        assert!(walls
            .iter()
            .filter(|p| p.x[1] != 1e-3)
            .all(|p| p.v == [0.0, 0.0]));
        assert_eq!(walls.iter().filter(|p| p.x[1] == 0.0).count(), 41);
        assert_eq!(walls.iter().filter(|p| p.x[0] == 0.0).count(), 41);
        let pr = &s.params;
        assert_eq!(pr.kernel, KernelKind::Quintic);
        assert_eq!(
            (pr.h, pr.dt, pr.c, pr.nu, pr.rho0),
            (2.5e-5, 5e-5, 0.01, 1e-6, 1000.0)
        );
        assert_eq!(pr.eos, Eos::Linear);
        assert_eq!(pr.density, DensityMethod::Continuity);
        assert_eq!(pr.viscosity, Viscosity::Stress);
        assert_eq!(
            pr.wall,
            WallModel::Collision {
                r0: dx,
                d_p: 2.5e-5,
                approach_only: true,
                form: CollisionForm::Impulse,
            }
        );
        assert_eq!(
            s.wall_choices.get("lennard-jones").unwrap_or_default(),
            WallModel::LennardJones {
                d: 1e-2,
                r0: 1.25e-5,
                n1: 12,
                n2: 4
            }
        );
        assert!(pr.walls_are_sources);
        assert_eq!(
            pr.barriers.container,
            Some(Aabb::new([0.0, 0.0], [1e-3, 1e-3]))
        );
        assert_eq!(pr.barriers.solids, [None; MAX_SOLIDS]);
        assert!(pr.domain.bounds.min[0] <= -3.0 * pr.h + 1e-18);
        assert!(pr.domain.bounds.max[1] >= 1e-3 + 3.0 * pr.h - 1e-18);
        assert_eq!(s.steps, 3000);
        assert_eq!(
            s.output,
            Output {
                every: 500,
                vtk: false,
                forces: false
            }
        );
        assert_eq!(s.u_ref, 1e-3);
        assert_eq!(s.probes.len(), 2);
        assert_eq!(s.probes[0].name, "vertical");
        assert_eq!(
            (s.probes[0].from, s.probes[0].to),
            ([5e-4, 0.0], [5e-4, 1e-3])
        );
        assert_eq!(s.probes[1].name, "horizontal");
        assert_eq!(
            (s.probes[1].from, s.probes[1].to),
            ([0.0, 5e-4], [1e-3, 5e-4])
        );
        assert!(s.probes.iter().all(|p| p.points == 41));
    }

    #[test]
    fn case_cavity_liu_scene() {
        let s = load_ok(&format!("{CASES}/cavity_liu.toml"));
        assert_eq!(s.n_fluid(), 1600);
        assert_eq!(s.n_wall(), 320);
        let walls: Vec<_> = s
            .particles
            .iter()
            .filter(|p| p.kind == Kind::Wall)
            .collect();
        let top: Vec<_> = walls.iter().filter(|p| p.x[1] == 1e-3).collect();
        assert_eq!(top.len(), 81);
        assert!(top.iter().all(|p| p.v == [1e-3, 0.0]));
        assert_eq!(walls.iter().filter(|p| p.x[1] == 0.0).count(), 81);
        assert_eq!(
            walls
                .iter()
                .filter(|p| p.x[0] == 0.0 && p.x[1] > 0.0 && p.x[1] < 1e-3)
                .count(),
            79
        );
        assert_eq!(
            walls
                .iter()
                .filter(|p| p.x[0] == 1e-3 && p.x[1] > 0.0 && p.x[1] < 1e-3)
                .count(),
            79
        );
        assert!(s.particles.iter().all(|p| (p.mass - 6.25e-7).abs() < 1e-18));
        let pr = &s.params;
        assert_eq!(pr.kernel, KernelKind::CubicSpline);
        assert_eq!(pr.density, DensityMethod::Summation { normalise: true });
        assert_eq!(pr.xsph, 0.3);
        assert_eq!(
            pr.wall,
            WallModel::LennardJones {
                d: 1e-2,
                r0: 1.25e-5,
                n1: 12,
                n2: 4
            }
        );
        let mut s2 = s.clone();
        s2.set_wall("collision").expect("switch");
        assert_eq!(s2.params.wall, s.wall_choices.get("collision").unwrap_or_default());
    }

    #[test]
    fn case_square_cylinder_scene() {
        let s = load_ok(&format!("{CORPUS}/good/square_cylinder.toml"));
        assert_eq!(s.name, "square_cylinder_coarse");
        assert_eq!(s.n_fluid(), 60 * 40 + 92 * 40 + 8 * 16 + 8 * 16);
        assert_eq!(s.n_wall(), 160 + 160 + 81);
        assert_eq!(s.params.domain.periodic, [true, false]);
        let cyl = Aabb::new([0.075, 0.02], [0.085, 0.03]);
        assert_eq!(s.params.barriers.solids, [Some(cyl), None, None, None]);
        // the box lattice includes its boundary, corners exact
        let box_parts = &s.particles[s.particles.len() - 81..];
        assert_eq!(box_parts[0].x, [0.075, 0.02]);
        assert_eq!(box_parts[80].x, [0.085, 0.03]);
        assert!(box_parts
            .iter()
            .all(|p| p.kind == Kind::Wall && p.v == [0.0, 0.0]));
        assert!(s.particles.iter().all(|p| p.x[0] < 0.2));
        assert_eq!(
            s.output,
            Output {
                every: 100,
                vtk: true,
                forces: false
            }
        );
    }

    #[test]
    fn case_periodic_and_tank_scenes() {
        let s = load_ok(&format!("{CORPUS}/good/periodic_box.toml"));
        assert_eq!((s.n_fluid(), s.n_wall()), (400, 0));
        assert_eq!(s.params.kernel, KernelKind::WendlandC2);
        assert_eq!(s.params.body_force, [1e-4, 0.0]);
        assert_eq!(s.name, "periodic_box");
        let s = load_ok(&format!("{CORPUS}/good/tank_tait.toml"));
        assert_eq!(s.params.eos, Eos::Tait { gamma: 7 });
        assert_eq!(
            s.params.viscosity,
            Viscosity::Artificial {
                alpha: 0.02,
                beta: 0.0
            }
        );
        assert_eq!(
            s.params.density,
            DensityMethod::Summation { normalise: false }
        );
        assert!(s.params.energy);
        assert_eq!(s.params.barriers.solids, [None; MAX_SOLIDS]);
        assert_eq!(
            s.params.wall,
            WallModel::LennardJones {
                d: 5.0,
                r0: 0.005,
                n1: 12,
                n2: 4
            }
        );
        assert_eq!(s.n_fluid(), 400);
        assert_eq!(s.n_wall(), 47 * 3 + 2 * 3 * 43);
    }

    /// A minimal valid case; tests splice lines into it.
    const BASE: &str = r#"version = 1
[domain]
min = [-1e-3, -1e-3]
max = [2e-3, 2e-3]
[fluid]
c = 0.01
nu = 1e-6
dx = 1e-4
[sph]
h = 1e-4
[time]
dt = 1e-4
steps = 10
[[fluid_block]]
min = [0.0, 0.0]
max = [1e-3, 1e-3]
"#;

    #[test]
    fn case_minimal_defaults() {
        let s = parse(BASE, "dir/minimal.toml").expect("parses");
        assert_eq!(s.name, "minimal");
        assert_eq!(s.n_fluid(), 100);
        assert_eq!(s.params.wall, WallModel::None);
        assert_eq!(
            s.wall_choices.get("collision").unwrap_or_default(),
            WallModel::Collision {
                r0: 1e-4,
                d_p: 1e-4,
                approach_only: true,
                form: CollisionForm::Impulse,
            }
        );
        // the literal form collides every pair unless told otherwise; the key still wins
        for (block, approach_only, form) in [
            ("form = \"literal\"\n", false, CollisionForm::Literal),
            ("form = \"literal\"\napproach_only = true\n", true, CollisionForm::Literal),
            ("form = \"impulse-unguarded\"\n", true, CollisionForm::ImpulseUnguarded),
            ("form = \"impulse-normal\"\n", true, CollisionForm::ImpulseNormal),
            ("approach_only = false\n", false, CollisionForm::Impulse),
        ] {
            let text = format!("{BASE}[wall]\nmodel = \"collision\"\n[wall.collision]\n{block}");
            let s = parse(&text, "dir/form.toml").expect("parses");
            assert_eq!(
                s.params.wall,
                WallModel::Collision { r0: 1e-4, d_p: 1e-4, approach_only, form },
                "{block}"
            );
        }
        let text = format!("{BASE}[wall]\nmodel = \"collision\"\n[wall.collision]\nform = \"implicit\"\n");
        let e = parse(&text, "dir/form.toml").expect_err("unknown form");
        assert_eq!(e.key(), Some("wall.collision.form"), "{e}");
        // the drift guard's bound: 1/4 by default, the key sets it, and it must lie in (0, 1)
        assert_eq!(s.params.wall_guard, 0.25);
        let text = format!("{BASE}[wall]\nmodel = \"collision\"\n[wall.collision]\nguard = 0.5\n");
        assert_eq!(parse(&text, "dir/guard.toml").expect("parses").params.wall_guard, 0.5);
        let text = format!("{BASE}[wall]\nmodel = \"collision\"\n[wall.collision]\nguard = 1.5\n");
        let e = parse(&text, "dir/guard.toml").expect_err("guard past the wall line");
        assert_eq!(e.key(), Some("wall.collision.guard"), "{e}");
        assert_eq!(
            s.wall_choices.get("lennard-jones").unwrap_or_default(),
            WallModel::LennardJones {
                d: 1e-2,
                r0: 5e-5,
                n1: 12,
                n2: 4
            }
        );
        assert_eq!(
            s.output,
            Output {
                every: 0,
                vtk: false,
                forces: false
            }
        );
        assert_eq!(s.u_ref, 1.0);
        assert!(s.params.walls_are_sources);
    }

    #[test]
    fn case_error_names_file_key_and_line() {
        let text = BASE.replace("dt = 1e-4", "dt = -1e-4");
        let e = parse(&text, "x.toml").expect_err("negative dt");
        assert_eq!(e.key(), Some("time.dt"));
        assert_eq!(e.line(), Some(12));
        assert_eq!(e.column(), Some(6));
        assert!(e.to_string().starts_with("x.toml:12:6: `time.dt`: "), "{e}");
        assert!(e.to_string().contains("12 | dt = -1e-4"), "{e}");

        let text = format!(
            "{BASE}[[wall_line]]\nfrom = [0.0, 1.5e-3]\nto = [1e-3, 1.5e-3]\nspacing = 0.0\n"
        );
        let e = parse(&text, "x.toml").expect_err("zero spacing");
        assert_eq!(e.key(), Some("wall_line[0].spacing"));
        assert_eq!(e.line(), Some(20));

        let text = BASE.replace("steps = 10", "steps = 10\nstepz = 3");
        let e = parse(&text, "x.toml").expect_err("unknown key");
        assert_eq!(e.key(), Some("time.stepz"));
        assert_eq!(e.line(), Some(14));

        let text = BASE.replace("c = 0.01\n", "");
        let e = parse(&text, "x.toml").expect_err("missing c");
        assert_eq!(e.key(), Some("fluid.c"));
        assert_eq!(e.line(), Some(5));
        assert!(e.message().contains("missing required key `c`"), "{e}");
    }

    #[test]
    fn case_core_validation_maps_to_keys() {
        let text = BASE.replace("nu = 1e-6", "nu = 0.0");
        let e = parse(&text, "x.toml").expect_err("nu = 0 with stress viscosity");
        assert_eq!(e.key(), Some("fluid.nu"));
        assert_eq!(e.line(), Some(7));
        let text = format!("{BASE}[wall]\nmodel = \"collision\"\n[wall.collision]\nd_p = 0.0\n");
        let e = parse(&text, "x.toml").expect_err("d_p = 0");
        assert_eq!(e.key(), Some("wall.collision.d_p"));
        // the non-selected model is validated too
        let text = format!("{BASE}[wall.lennard_jones]\nn1 = 2\n");
        let e = parse(&text, "x.toml").expect_err("n1 < n2");
        assert_eq!(e.key(), Some("wall.lennard_jones.n1"));
        assert_eq!(e.line(), Some(18));
    }

    #[test]
    fn case_periodic_overlap_uses_minimum_image() {
        let text = r#"version = 1
[domain]
min = [0.0, 0.0]
max = [1e-3, 1e-3]
periodic = [true, false]
[fluid]
c = 0.01
nu = 1e-6
dx = 1e-4
[sph]
h = 1e-4
[time]
dt = 1e-4
steps = 1
[[fluid_block]]
min = [0.0, 0.0]
max = [1e-3, 1e-3]
[[fluid_block]]
min = [0.9e-3, 0.0]
max = [1.0e-3, 1e-4]
"#;
        // the second block repeats the first block's particle at (9.5e-4, 5e-5)
        let e = parse(text, "p.toml").expect_err("overlap");
        assert!(e.to_string().contains("overlapping particles"), "{e}");
        assert_eq!(e.key(), Some("fluid_block[1]"));
        // a particle exactly at min and one a hair below max overlap through the period
        let wrap = r#"version = 1
[domain]
min = [0.0, 0.0]
max = [1e-3, 1e-3]
periodic = [true, false]
[fluid]
c = 0.01
nu = 1e-6
dx = 1e-4
[sph]
h = 1e-4
[time]
dt = 1e-4
steps = 1
[[fluid_block]]
min = [0.0, 0.0]
max = [1e-4, 1e-4]
[[wall_line]]
from = [0.0, 5e-4]
to = [0.0, 6e-4]
spacing = 1e-4
[[wall_line]]
from = [0.99999999e-3, 5e-4]
to = [0.99999999e-3, 6e-4]
spacing = 1e-4
"#;
        let e = parse(wrap, "w.toml").expect_err("wrap overlap");
        assert!(
            e.to_string().contains("wall_line[1] and wall_line[0]"),
            "{e}"
        );
    }

    #[test]
    fn case_overlap_check_scales() {
        // 250 x 200 = 50k particles: must be fast (no O(N²)).
        let text = BASE
            .replace("max = [2e-3, 2e-3]", "max = [3e-2, 3e-2]")
            .replace("max = [1e-3, 1e-3]", "max = [2.5e-2, 2e-2]");
        let t = std::time::Instant::now();
        let s = parse(&text, "big.toml").expect("parses");
        assert_eq!(s.n_fluid(), 50_000);
        assert!(t.elapsed().as_secs_f64() < 2.0, "{:?}", t.elapsed());
    }

    #[test]
    fn case_too_many_particles_is_refused_before_generation() {
        let text = BASE
            .replace("max = [2e-3, 2e-3]", "max = [2.0, 2.0]")
            .replace("max = [1e-3, 1e-3]", "max = [1.0, 1.0]");
        let e = parse(&text, "huge.toml").expect_err("1e8 particles");
        assert!(e.to_string().contains("too many particles"), "{e}");
        assert_eq!(e.key(), Some("fluid_block[0]"));
    }
}
