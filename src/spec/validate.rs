//! Parsing and validation of the job document (openapi.yaml, `JobSpec`, and the
//! problem+json errors).
//!
//! Three stages, each reporting with JSON Pointers (RFC 6901) into the
//! submitted document:
//! 1. syntax: not JSON at all is [`SpecError::Malformed`] (400);
//! 2. shape: types, unknown fields and the missing `bridge.model`, from serde
//!    (the first such problem only: serde stops there);
//! 3. values: every field rule below, all problems collected; then, on a spec
//!    whose fields are each valid (they are computed with), the rules that
//!    combine many fields: irregularity coverage and the job size limits
//!    (`limits.rs`).

use serde::de::IgnoredAny;

use super::de::ObjectsOnly;
use super::{
    BridgeModelKind, CarSpec, CarsSpec, DampingModel, IrregularitySpec, ModulationSpec,
    ShearIntegration, SolverKind, Spec, TrainSpec,
};
use super::{limits, plausible};

/// One invalid field: a JSON Pointer into the submitted document and why.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Problem {
    /// RFC 6901, e.g. `/train/cars/2/k_p`; `""` is the whole document.
    pub pointer: String,
    /// What is wrong and what is allowed, e.g. "must be >= 4, got 3".
    pub detail: String,
}

/// Why a job document was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// Not JSON at all (HTTP 400).
    #[error("malformed JSON: {0}")]
    Malformed(String),
    /// Well-formed but invalid (HTTP 422): every problem found.
    #[error("invalid job spec: {} problem(s)", .0.len())]
    Invalid(Vec<Problem>),
}

/// Longest accepted `name`, characters.
const MAX_NAME_CHARS: usize = 200;
/// Most spans of one bridge.
const MAX_SPANS: usize = 10;
/// Most cars of one train (the longest real formations have about 20).
const MAX_CARS: usize = 30;
/// Most axles of a moving-force train (HSLM trains have up to about 100).
const MAX_AXLES: usize = 200;
/// Most probes (each is two series).
const MAX_PROBES: usize = 200;
/// Fastest accepted train, km/h.
pub(super) const MAX_SPEED_KMH: f64 = 1000.0;
/// Largest harmonic irregularity amplitude, m (10 cm is far beyond any track).
const MAX_HARMONIC_AMPLITUDE: f64 = 0.1;
/// Most modes the modal solver keeps.
const MAX_MODES: usize = 500;
/// Most bands of the German series.
const MAX_BANDS: usize = 20_000;

impl Spec {
    /// Parses, fills in defaults, validates and normalises a job document.
    pub fn parse(bytes: &[u8]) -> Result<Spec, SpecError> {
        // Syntax first and on its own, so that a document that is both badly
        // typed and malformed is a 400, whichever comes first in the text.
        serde_json::from_slice::<IgnoredAny>(bytes)
            .map_err(|e| SpecError::Malformed(e.to_string()))?;
        // From the bytes, not a `Value`: keys then come in document order,
        // which the tagged objects' errors rely on (`de.rs`).
        let mut deserializer = serde_json::Deserializer::from_slice(bytes);
        let spec: Spec = serde_path_to_error::deserialize(ObjectsOnly(&mut deserializer))
            .map_err(|e| SpecError::Invalid(vec![shape_problem(&e)]))?;
        if spec.sweep.is_some() && given_train(bytes) {
            return Err(SpecError::Invalid(vec![Problem {
                pointer: "/train".to_owned(),
                detail: "a sweep takes its trains from /sweep/trains and its speeds from \
                         /sweep/speeds_kmh: remove `train`"
                    .to_owned(),
            }]));
        }
        spec.validated()
    }

    /// Validates and normalises a spec, e.g. one built in code from
    /// [`Spec::paper`]. Pointers name the fields as serialised. A normalised
    /// spec is returned unchanged.
    pub fn validated(self) -> Result<Spec, SpecError> {
        if self.sweep.is_some() || self.design.is_some() {
            return self.validated_sweep();
        }
        let mut check = Checker::default();
        check_fields(&self, &mut check);
        if !check.problems.is_empty() {
            return Err(SpecError::Invalid(check.problems));
        }
        // The pointer for a time step that turns out too small or too large
        // is the field the user gave; normalisation clears `dx`.
        let step_pointer = if self.analysis.dt.is_some() {
            "/analysis/dt"
        } else {
            "/analysis/dx"
        };
        let spec = self.normalise();
        check_coverage(&spec, &mut check);
        limits::check(&spec, step_pointer, &mut check);
        if check.problems.is_empty() {
            Ok(spec)
        } else {
            Err(SpecError::Invalid(check.problems))
        }
    }
}

/// Whether the document has a top-level `train` (the parsed spec cannot
/// tell: an absent train is the default).
fn given_train(bytes: &[u8]) -> bool {
    #[derive(serde::Deserialize)]
    struct TopLevel {
        train: Option<IgnoredAny>,
    }
    serde_json::from_slice::<TopLevel>(bytes).is_ok_and(|t| t.train.is_some())
}

/// A serde error as a problem: its path as a pointer, its message without
/// serde_json's "at line L column C" (the pointer says where) and in the
/// words of the document ([`field_words`]). A missing field points at the
/// field itself, so a form can highlight what to fill in.
fn shape_problem(e: &serde_path_to_error::Error<serde_json::Error>) -> Problem {
    let mut pointer = String::new();
    for segment in e.path() {
        use serde_path_to_error::Segment;
        match segment {
            Segment::Seq { index } => push_token(&mut pointer, &index.to_string()),
            Segment::Map { key } => push_token(&mut pointer, key),
            // Not produced by JSON documents (no externally tagged enums in a spec).
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    let message = e.inner().to_string();
    let message = match message.rfind(" at line ") {
        Some(i) if e.inner().line() > 0 => message[..i].to_owned(),
        _ => message,
    };
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.strip_suffix('`'));
    match missing {
        Some(field) => {
            push_token(&mut pointer, field);
            let detail = match field {
                "model" | "bridge" => r#"is required: "plate" or "beam""#.to_owned(),
                _ => "is required".to_owned(),
            };
            Problem { pointer, detail }
        }
        None => Problem {
            pointer,
            detail: field_words(&message),
        },
    }
}

/// serde's messages (the formats of the default methods of
/// `serde::de::Error`: "invalid type: string \"x\", expected f64") said as
/// what the field needs and what it got ("must be a number, got \"x\"").
/// Any other message (the hand-written ones of `de.rs`) is kept.
fn field_words(message: &str) -> String {
    let invalid = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "));
    if let Some((got, expected)) = invalid.and_then(|rest| rest.split_once(", expected ")) {
        return format!("must be {}, got {}", needs(expected), given(got));
    }
    if let Some((got, expected)) = message
        .strip_prefix("invalid length ")
        .and_then(|rest| rest.split_once(", expected "))
    {
        return format!("must be {}, got {got} items", needs(expected));
    }
    if let Some((got, expected)) = message
        .strip_prefix("unknown variant ")
        .and_then(|rest| rest.split_once(", expected "))
    {
        let expected = expected.strip_prefix("one of ").unwrap_or(expected);
        return format!("must be {}, got {}", expected, got).replace('`', "\"");
    }
    if let Some((field, expected)) = message
        .strip_prefix("unknown field ")
        .and_then(|rest| rest.split_once(", expected "))
    {
        let expected = expected.strip_prefix("one of ").unwrap_or(expected);
        return format!("unknown field {field}; the fields here are {expected}");
    }
    if let Some(field) = message.strip_prefix("duplicate field ") {
        return format!("the field {field} is given more than once");
    }
    message.to_owned()
}

/// A serde `expected` (a Rust type or a visitor's `expecting`) in the
/// document's words.
fn needs(expected: &str) -> &str {
    match expected {
        "f64" | "f32" => "a number",
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number >= 0",
        "isize" | "i64" | "i32" | "i16" | "i8" => "a whole number",
        "a boolean" => "true or false",
        "a sequence" => "an array",
        "struct Spec" => r#"a job spec object, e.g. {"bridge": {"model": "beam"}}"#,
        e if e.starts_with("struct ") => "an object",
        e => e,
    }
}

/// A serde `Unexpected` as the JSON it came from.
fn given(got: &str) -> &str {
    let literal = ["integer `", "floating point `", "boolean `"]
        .iter()
        .find_map(|prefix| got.strip_prefix(prefix)?.strip_suffix('`'));
    match got {
        "unit value" => "null",
        "sequence" => "an array",
        "map" => "an object",
        g => literal.or_else(|| g.strip_prefix("string ")).unwrap_or(g),
    }
}

/// Appends one reference token, escaped as RFC 6901 says (`~` then `/`).
fn push_token(pointer: &mut String, token: &str) {
    pointer.push('/');
    pointer.push_str(&token.replace('~', "~0").replace('/', "~1"));
}

/// Collects problems; the helpers word what is allowed and what was given.
#[derive(Default)]
pub(super) struct Checker {
    pub(super) problems: Vec<Problem>,
}

impl Checker {
    pub(super) fn fail(&mut self, pointer: impl Into<String>, detail: impl Into<String>) {
        self.problems.push(Problem {
            pointer: pointer.into(),
            detail: detail.into(),
        });
    }

    /// `ok`, else a problem with the lazily built message.
    fn require(&mut self, ok: bool, pointer: &str, detail: impl FnOnce() -> String) -> bool {
        if !ok {
            self.fail(pointer, detail());
        }
        ok
    }

    fn finite(&mut self, pointer: &str, v: f64) -> bool {
        self.require(v.is_finite(), pointer, || {
            format!("must be a finite number, got {v}")
        })
    }

    fn positive(&mut self, pointer: &str, v: f64) -> bool {
        self.require(v.is_finite() && v > 0.0, pointer, || {
            format!("must be > 0, got {v}")
        })
    }

    fn non_negative(&mut self, pointer: &str, v: f64) -> bool {
        self.require(v.is_finite() && v >= 0.0, pointer, || {
            format!("must be >= 0, got {v}")
        })
    }

    /// `lo <= v <= hi`, or `lo <= v < hi` when `!hi_closed`.
    fn within(&mut self, pointer: &str, v: f64, lo: f64, hi: f64, hi_closed: bool) -> bool {
        let ok = v >= lo && if hi_closed { v <= hi } else { v < hi };
        let close = if hi_closed { ']' } else { ')' };
        self.require(ok, pointer, || {
            format!("must be in [{lo}, {hi}{close}, got {v}")
        })
    }

    pub(super) fn count(&mut self, pointer: &str, n: usize, lo: usize, hi: usize) -> bool {
        self.require((lo..=hi).contains(&n), pointer, || {
            format!("must be between {lo} and {hi}, got {n}")
        })
    }

    fn at_least(&mut self, pointer: &str, n: usize, lo: usize) -> bool {
        self.require(n >= lo, pointer, || format!("must be >= {lo}, got {n}"))
    }
}

/// Every rule on one field or a few neighbouring ones (openapi.yaml, `JobSpec`).
fn check_fields(spec: &Spec, c: &mut Checker) {
    if let Some(name) = &spec.name {
        let chars = name.chars().count();
        c.require(chars <= MAX_NAME_CHARS, "/name", || {
            format!("must be at most {MAX_NAME_CHARS} characters, got {chars}")
        });
    }
    check_bridge(spec, c);
    check_train(spec, c);
    check_irregularity(&spec.irregularity, c);
    check_analysis(spec, c);
    check_solver(spec, c);
    check_outputs(spec, c);
    plausible::refuse_unmeant(spec, c);
}

fn check_bridge(spec: &Spec, c: &mut Checker) {
    let b = &spec.bridge;
    c.count("/bridge/spans", b.spans, 1, MAX_SPANS);
    c.positive("/bridge/span_length", b.span_length);
    let width_ok = c.positive("/bridge/width", b.width);
    match (b.thickness, b.width_thickness_ratio) {
        (Some(_), Some(_)) => c.fail(
            "/bridge/width_thickness_ratio",
            "give either thickness or width_thickness_ratio, not both",
        ),
        (Some(h), None) => {
            c.positive("/bridge/thickness", h);
        }
        (None, Some(ratio)) => {
            c.positive("/bridge/width_thickness_ratio", ratio);
        }
        (None, None) => {}
    }
    c.positive("/bridge/youngs_modulus", b.youngs_modulus);
    c.within("/bridge/poisson_ratio", b.poisson_ratio, 0.0, 0.5, false);
    c.positive("/bridge/density", b.density);
    c.within("/bridge/damping_ratio", b.damping_ratio, 0.0, 1.0, false);

    let p = &b.plate;
    c.at_least("/bridge/plate/nodes_x", p.nodes_x, 4);
    c.at_least("/bridge/plate/nodes_y", p.nodes_y, 3);
    c.within(
        "/bridge/plate/support_factor",
        p.support_factor,
        1.5,
        4.0,
        true,
    );
    c.positive("/bridge/plate/rbf_alpha", p.rbf_alpha);
    // An integer q turns the multiquadric into a polynomial whose moment
    // matrix is singular (MODEL.md, RPIM shape functions).
    if c.positive("/bridge/plate/rbf_q", p.rbf_q) {
        c.require(
            (p.rbf_q - p.rbf_q.round()).abs() > 1e-6,
            "/bridge/plate/rbf_q",
            || format!("must not be an integer (e.g. 1.03), got {}", p.rbf_q),
        );
    }
    if c.count("/bridge/plate/gauss_points", p.gauss_points, 1, 8)
        && p.shear_integration == ShearIntegration::Reduced
    {
        // Reduced shear integration uses one point per cell: selective only
        // if bending keeps more.
        c.require(p.gauss_points >= 2, "/bridge/plate/gauss_points", || {
            "must be >= 2 with reduced shear integration, got 1".to_owned()
        });
    }
    if b.model == BridgeModelKind::Plate {
        limits::check_plate_nodes(p, c);
    }
    c.count(
        "/bridge/beam/elements_per_span",
        b.beam.elements_per_span,
        2,
        2000,
    );

    for (i, &y) in spec.track.rail_y.iter().enumerate() {
        let pointer = format!("/track/rail_y/{i}");
        if width_ok {
            c.within(&pointer, y, 0.0, b.width, true);
        } else {
            c.finite(&pointer, y);
        }
    }
}

fn check_train(spec: &Spec, c: &mut Checker) {
    let speed = spec.train.speed_kmh();
    c.require(
        speed.is_finite() && speed > 0.0 && speed <= MAX_SPEED_KMH,
        "/train/speed_kmh",
        || format!("must be in (0, {MAX_SPEED_KMH}], got {speed}"),
    );
    match &spec.train {
        TrainSpec::Sprung(t) => {
            let length_ok = c.positive("/train/car_length", t.car_length);
            match &t.cars {
                CarsSpec::Count(n) => {
                    // Presets are valid on their own, so only `car_length` can
                    // be at fault; say it once, not for every car.
                    if c.count("/train/cars", *n, 1, MAX_CARS) && length_ok {
                        let needed = t
                            .cars
                            .resolve()
                            .iter()
                            .map(|(_, p)| 2.0 * (p.l_c + p.l_t))
                            .fold(0.0, f64::max);
                        c.require(needed <= t.car_length, "/train/car_length", || {
                            format!(
                                "must be >= 2 (l_c + l_t) = {needed} m of the preset cars, got {}",
                                t.car_length
                            )
                        });
                    }
                }
                CarsSpec::List(cars) => {
                    c.count("/train/cars", cars.len(), 1, MAX_CARS);
                    for (i, car) in cars.iter().enumerate() {
                        if check_car_overrides(i, car, c) && length_ok {
                            check_car_geometry(i, car, t.car_length, c);
                        }
                    }
                }
            }
        }
        TrainSpec::MovingForces(t) => {
            c.count("/train/axles", t.axles.len(), 1, MAX_AXLES);
            let mut offsets_ok = true;
            for (i, axle) in t.axles.iter().enumerate() {
                offsets_ok &= c.non_negative(&format!("/train/axles/{i}/offset"), axle.offset);
                c.finite(&format!("/train/axles/{i}/force"), axle.force);
            }
            let first = t
                .axles
                .iter()
                .map(|a| a.offset)
                .fold(f64::INFINITY, f64::min);
            if offsets_ok && !t.axles.is_empty() {
                c.require(first == 0.0, "/train/axles", || {
                    format!(
                        "offsets are measured from the first axle, so the smallest must be 0, \
                         got {first}"
                    )
                });
            }
        }
    }
}

/// The parameters a list item overrides (the preset fills the rest); whether
/// they are all valid.
fn check_car_overrides(i: usize, car: &CarSpec, c: &mut Checker) -> bool {
    let mut ok = true;
    let positive = [
        ("m_c", car.m_c),
        ("j_c", car.j_c),
        ("m_t", car.m_t),
        ("j_t", car.j_t),
        ("m_w", car.m_w),
        ("k_s", car.k_s),
        ("k_p", car.k_p),
        ("l_c", car.l_c),
        ("l_t", car.l_t),
    ];
    for (field, value) in positive {
        if let Some(v) = value {
            ok &= c.positive(&format!("/train/cars/{i}/{field}"), v);
        }
    }
    for (field, value) in [("c_s", car.c_s), ("c_p", car.c_p)] {
        if let Some(v) = value {
            ok &= c.non_negative(&format!("/train/cars/{i}/{field}"), v);
        }
    }
    ok
}

/// MODEL.md, Geometry of the axles: a bogie's wheelsets lie within the bogie
/// spacing, and a car's axles within its length (so the axles of consecutive
/// cars keep their order and the first axle of the train is at offset 0).
fn check_car_geometry(i: usize, car: &CarSpec, car_length: f64, c: &mut Checker) {
    let p = car.parameters();
    c.require(p.l_t < p.l_c, &format!("/train/cars/{i}/l_t"), || {
        format!("must be < l_c = {}, got {}", p.l_c, p.l_t)
    });
    let needed = 2.0 * (p.l_c + p.l_t);
    c.require(needed <= car_length, &format!("/train/cars/{i}"), || {
        format!("2 (l_c + l_t) = {needed} m must be <= car_length = {car_length} m")
    });
}

fn check_irregularity(irregularity: &IrregularitySpec, c: &mut Checker) {
    let modulation = match irregularity {
        IrregularitySpec::German(g) => {
            c.positive("/irregularity/length", g.length);
            if c.positive("/irregularity/omega_min", g.omega_min) {
                c.require(
                    g.omega_max.is_finite() && g.omega_max > g.omega_min,
                    "/irregularity/omega_max",
                    || format!("must be > omega_min = {}, got {}", g.omega_min, g.omega_max),
                );
            }
            c.count("/irregularity/bands", g.bands, 1, MAX_BANDS);
            g.modulation
        }
        IrregularitySpec::None => None,
        IrregularitySpec::Harmonic(h) => {
            c.within(
                "/irregularity/amplitude",
                h.amplitude,
                0.0,
                MAX_HARMONIC_AMPLITUDE,
                true,
            );
            c.positive("/irregularity/wavelength", h.wavelength);
            c.finite("/irregularity/phase", h.phase);
            h.modulation
        }
        IrregularitySpec::Profile(p) => {
            c.finite("/irregularity/start", p.start);
            c.positive("/irregularity/spacing", p.spacing);
            c.at_least("/irregularity/values", p.values.len(), 4);
            for (i, &v) in p.values.iter().enumerate() {
                c.finite(&format!("/irregularity/values/{i}"), v);
            }
            p.modulation
        }
    };
    if let Some(ModulationSpec {
        c: factor,
        transition,
    }) = modulation
    {
        c.within("/irregularity/modulation/c", factor, 0.0, 1.0, true);
        c.positive("/irregularity/modulation/transition", transition);
    }
}

fn check_analysis(spec: &Spec, c: &mut Checker) {
    let a = &spec.analysis;
    match (a.dx, a.dt) {
        (Some(_), Some(_)) => c.fail("/analysis/dt", "give either dx or dt, not both"),
        (Some(dx), None) => {
            c.positive("/analysis/dx", dx);
        }
        (None, Some(dt)) => {
            c.positive("/analysis/dt", dt);
        }
        (None, None) => {}
    }
    c.require(
        a.lead_in.is_finite() && a.lead_in >= 0.0,
        "/analysis/lead_in",
        || {
            format!(
                "must be >= 0 (the train starts off the bridge), got {}",
                a.lead_in
            )
        },
    );
    c.non_negative("/analysis/lead_out", a.lead_out);
    c.non_negative("/analysis/tail", a.tail);
    // Unconditional stability of Newmark's method: gamma >= 1/2 and
    // (gamma + 1/2)^2 / 4 <= beta <= 1/2.
    let gamma = a.newmark_gamma;
    if c.require(
        gamma.is_finite() && gamma >= 0.5,
        "/analysis/newmark_gamma",
        || format!("must be >= 0.5 (unconditional stability), got {gamma}"),
    ) {
        let lo = (gamma + 0.5).powi(2) / 4.0;
        c.require(
            a.newmark_beta >= lo && a.newmark_beta <= 0.5,
            "/analysis/newmark_beta",
            || {
                format!(
                    "must be in [(gamma + 0.5)^2 / 4, 0.5] = [{lo}, 0.5] for unconditional \
                     stability, got {}",
                    a.newmark_beta
                )
            },
        );
    }
}

/// `analysis.solver`, `analysis.modal` and `bridge.damping_model` together.
fn check_solver(spec: &Spec, c: &mut Checker) {
    let a = &spec.analysis;
    if spec.bridge.damping_model == DampingModel::Modal && a.solver == SolverKind::Direct {
        c.fail(
            "/bridge/damping_model",
            "\"modal\" damping (the same ratio in every mode) needs analysis.solver \"modal\": \
             the direct solver has no such damping matrix; use \"rayleigh\"",
        );
    }
    match (a.modal.max_frequency_hz, a.modal.modes) {
        (Some(_), Some(_)) => c.fail(
            "/analysis/modal/modes",
            "give either max_frequency_hz or modes, not both",
        ),
        (Some(hz), None) => {
            c.positive("/analysis/modal/max_frequency_hz", hz);
        }
        (None, Some(n)) => {
            c.count("/analysis/modal/modes", n, 1, MAX_MODES);
        }
        (None, None) => {}
    }
}

fn check_outputs(spec: &Spec, c: &mut Checker) {
    let o = &spec.outputs;
    c.at_least("/outputs/every", o.every, 1);
    let Some(probes) = &o.probes else { return };
    c.require(
        (1..=MAX_PROBES).contains(&probes.len()),
        "/outputs/probes",
        || {
            format!(
                "must list between 1 and {MAX_PROBES} probes (omit it for the default), got {}",
                probes.len()
            )
        },
    );
    let b = &spec.bridge;
    for (i, probe) in probes.iter().enumerate() {
        c.require(
            probe.span < b.spans,
            &format!("/outputs/probes/{i}/span"),
            || format!("must be < spans = {}, got {}", b.spans, probe.span),
        );
        c.within(
            &format!("/outputs/probes/{i}/x"),
            probe.x,
            0.0,
            b.span_length,
            true,
        );
        c.within(
            &format!("/outputs/probes/{i}/y"),
            probe.y,
            0.0,
            b.width,
            true,
        );
    }
}

/// The irregularity must be defined wherever a wheel goes (MODEL.md, Rail
/// irregularity): the German profile is generated over `length` centred on
/// the bridge, a measured one covers `[start, start + spacing (n - 1)]`.
fn check_coverage(spec: &Spec, c: &mut Checker) {
    // Constant moving forces never read the rails (MODEL.md, Moving forces).
    if matches!(spec.train, TrainSpec::MovingForces(_)) {
        return;
    }
    let (from, to) = spec.contact_range();
    match &spec.irregularity {
        IrregularitySpec::German(g) => {
            let centre = spec.bridge_length() / 2.0;
            let (lo, hi) = (centre - g.length / 2.0, centre + g.length / 2.0);
            if from < lo || to > hi {
                let needed = 2.0 * (centre - from).max(to - centre);
                c.fail(
                    "/irregularity/length",
                    format!(
                        "the profile covers x in [{lo}, {hi}] m (centred on the bridge) but the \
                         wheels run over [{from}, {to}] m: length must be >= {needed} m \
                         (or shorten lead_in, lead_out or tail)"
                    ),
                );
            }
        }
        IrregularitySpec::Profile(p) => {
            let (lo, hi) = (p.start, p.start + p.spacing * (p.values.len() - 1) as f64);
            if from < lo || to > hi {
                c.fail(
                    "/irregularity/values",
                    format!(
                        "the samples cover x in [{lo}, {hi}] m but the wheels run over \
                         [{from}, {to}] m: start must be <= {from} and start + spacing \
                         (n - 1) >= {to}"
                    ),
                );
            }
        }
        IrregularitySpec::None | IrregularitySpec::Harmonic(_) => {}
    }
}
