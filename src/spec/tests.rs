//! Unit tests of parsing, validation, normalisation and the derived helpers
//! (openapi.yaml, `JobSpec`; docs/MODEL.md, Time integration).

use super::*;
use crate::model::train::{CarParameters, Train};

fn parse(json: &str) -> Result<Spec, SpecError> {
    Spec::parse(json.as_bytes())
}

fn ok(json: &str) -> Spec {
    parse(json).unwrap_or_else(|e| panic!("{json} should parse: {e:?}"))
}

/// The problems of an invalid (422) document.
fn problems(json: &str) -> Vec<Problem> {
    match parse(json) {
        Err(SpecError::Invalid(problems)) => problems,
        other => panic!("{json} should be invalid, got {other:?}"),
    }
}

/// Asserts a problem at `pointer` whose detail contains `text`.
fn assert_problem(problems: &[Problem], pointer: &str, text: &str) {
    assert!(
        problems
            .iter()
            .any(|p| p.pointer == pointer && p.detail.contains(text)),
        "no problem at {pointer:?} containing {text:?} in {problems:#?}"
    );
}

/// The single problem of a document with one shape error.
fn only_problem(json: &str) -> Problem {
    let problems = problems(json);
    assert_eq!(problems.len(), 1, "{problems:#?}");
    problems.into_iter().next().unwrap()
}

fn assert_only(json: &str, pointer: &str, text: &str) {
    let problem = only_problem(json);
    assert_eq!(problem.pointer, pointer, "{problem:?}");
    assert!(problem.detail.contains(text), "{problem:?} lacks {text:?}");
}

const BEAM: &str = r#"{"bridge":{"model":"beam"}}"#;

/// A beam document with `extra` merged in at the top level.
fn beam_with(extra: &str) -> String {
    format!(r#"{{"bridge":{{"model":"beam"}},{extra}}}"#)
}

// ---------------------------------------------------------------- defaults

#[test]
fn minimal_documents_are_the_papers_cases() {
    for (json, model) in [
        (BEAM, BridgeModelKind::Beam),
        (r#"{"bridge":{"model":"plate"}}"#, BridgeModelKind::Plate),
    ] {
        let expected = Spec::paper(model).validated().unwrap();
        assert_eq!(ok(json), expected);
    }
}

#[test]
fn normalised_form_is_explicit() {
    let spec = ok(BEAM);
    assert_eq!(spec.bridge.thickness, Some(2.6));
    assert_eq!(spec.bridge.width_thickness_ratio, None);
    assert_eq!(spec.analysis.dx, None);
    let dt = spec.analysis.dt.unwrap();
    assert!((dt - 6e-4).abs() < 1e-12, "{dt}");
    let TrainSpec::Sprung(train) = &spec.train else {
        panic!("default train is sprung")
    };
    let CarsSpec::List(cars) = &train.cars else {
        panic!("normalised cars are a list")
    };
    let types: Vec<_> = cars.iter().map(|c| c.car_type).collect();
    use CarType::{Motor, Trailer};
    assert_eq!(
        types,
        [Some(Motor), Some(Trailer), Some(Trailer), Some(Motor)]
    );
    assert_eq!(cars[0], CarSpec::explicit(Motor, CarParameters::MOTOR));
    assert_eq!(cars[1], CarSpec::explicit(Trailer, CarParameters::TRAILER));
    assert_eq!(spec.outputs.probes, None);
    assert!(matches!(
        spec.irregularity,
        IrregularitySpec::German(GermanSpec {
            modulation: Some(ModulationSpec { c: 0.7, .. }),
            ..
        })
    ));
}

#[test]
fn partial_nested_objects_fill_the_rest() {
    let spec = ok(r#"{"bridge":{"model":"beam","plate":{"nodes_x":33}}}"#);
    assert_eq!(spec.bridge.plate.nodes_x, 33);
    assert_eq!(
        spec.bridge.plate,
        PlateSpec {
            nodes_x: 33,
            ..PlateSpec::default()
        }
    );
    assert_eq!(spec.bridge.span_length, 32.0);

    let spec = ok(&beam_with(
        r#""train":{"speed_kmh":200},"irregularity":{"seed":7,"modulation":{"c":0.5}},
           "analysis":{"tail":1.5},"outputs":{"every":3}"#,
    ));
    let TrainSpec::Sprung(train) = &spec.train else {
        panic!("no kind is sprung")
    };
    assert_eq!(train.speed_kmh, 200.0);
    assert_eq!(train.car_length, 25.0);
    let IrregularitySpec::German(g) = &spec.irregularity else {
        panic!("no kind is german")
    };
    assert_eq!(g.seed, 7);
    assert_eq!(g.length, 1000.0);
    assert_eq!(
        g.modulation,
        Some(ModulationSpec {
            c: 0.5,
            transition: 20.0
        })
    );
    assert_eq!(spec.analysis.tail, 1.5);
    assert_eq!(spec.analysis.newmark_beta, 0.25);
    assert_eq!(spec.outputs.every, 3);
}

#[test]
fn null_modulation_is_none_and_absent_is_the_kinds_default() {
    let spec = ok(&beam_with(r#""irregularity":{"modulation":null}"#));
    assert!(matches!(
        spec.irregularity,
        IrregularitySpec::German(GermanSpec {
            modulation: None,
            ..
        })
    ));
    let spec = ok(&beam_with(r#""irregularity":{"kind":"harmonic"}"#));
    assert_eq!(
        spec.irregularity,
        IrregularitySpec::Harmonic(HarmonicSpec::default())
    );
    assert_eq!(
        ok(&beam_with(r#""irregularity":{"kind":"none"}"#)).irregularity,
        IrregularitySpec::None
    );
}

#[test]
fn cars_by_count_and_by_list() {
    let cars = |json: &str| match ok(json).train {
        TrainSpec::Sprung(SprungTrainSpec {
            cars: CarsSpec::List(cars),
            ..
        }) => cars,
        other => panic!("{other:?}"),
    };
    let one = cars(&beam_with(r#""train":{"cars":1}"#));
    assert_eq!(
        one,
        [CarSpec::explicit(CarType::Motor, CarParameters::MOTOR)]
    );
    let two = cars(&beam_with(r#""train":{"cars":2}"#));
    assert_eq!(two.len(), 2);
    assert!(two.iter().all(|c| c.car_type == Some(CarType::Motor)));

    let list = cars(&beam_with(
        r#""train":{"cars":[{"type":"motor"},{"k_p":2.0e6},{"type":"trailer","m_c":5e4}]}"#,
    ));
    assert_eq!(list.len(), 3);
    assert_eq!(
        list[0],
        CarSpec::explicit(CarType::Motor, CarParameters::MOTOR)
    );
    // `type` defaults to trailer in a list, and is kept.
    let k_p = CarParameters {
        k_p: 2.0e6,
        ..CarParameters::TRAILER
    };
    assert_eq!(list[1], CarSpec::explicit(CarType::Trailer, k_p));
    assert_eq!(list[2].m_c, Some(5e4));
    assert_eq!(list[2].k_s, Some(CarParameters::TRAILER.k_s));
}

// ------------------------------------------------------------ shape errors

#[test]
fn unknown_fields_are_errors_everywhere() {
    let cases = [
        (beam_with(r#""nmae":"x""#), "/nmae"),
        (
            r#"{"bridge":{"model":"beam","damping_ratoi":0.02}}"#.to_owned(),
            "/bridge/damping_ratoi",
        ),
        (
            r#"{"bridge":{"model":"plate","plate":{"nodex_x":3}}}"#.to_owned(),
            "/bridge/plate/nodex_x",
        ),
        (
            r#"{"bridge":{"model":"beam","beam":{"elements":3}}}"#.to_owned(),
            "/bridge/beam/elements",
        ),
        (beam_with(r#""track":{"rail":[1,2]}"#), "/track/rail"),
        (
            beam_with(r#""train":{"cars":4,"speed":300}"#),
            "/train/speed",
        ),
        (
            beam_with(r#""train":{"kind":"sprung","carz":4}"#),
            "/train/carz",
        ),
        (
            beam_with(r#""train":{"kind":"moving_forces","axels":[]}"#),
            "/train/axels",
        ),
        (
            beam_with(r#""train":{"cars":[{"type":"motor"},{"k_pp":1}]}"#),
            "/train/cars/1/k_pp",
        ),
        (
            beam_with(r#""train":{"kind":"moving_forces","axles":[{"offset":0,"forec":1}]}"#),
            "/train/axles/0/forec",
        ),
        (
            beam_with(r#""irregularity":{"sed":3}"#),
            "/irregularity/sed",
        ),
        (
            beam_with(r#""irregularity":{"modulation":{"c":0.5,"l0":20}}"#),
            "/irregularity/modulation/l0",
        ),
        (beam_with(r#""analysis":{"dxx":0.1}"#), "/analysis/dxx"),
        (
            beam_with(r#""outputs":{"probes":[{"span":0,"x":1,"y":1,"z":0}]}"#),
            "/outputs/probes/0/z",
        ),
    ];
    for (json, pointer) in cases {
        let field = pointer.rsplit('/').next().unwrap();
        assert_only(&json, pointer, &format!("unknown field `{field}`"));
    }
}

#[test]
fn fields_of_another_kind_are_refused_whatever_the_key_order() {
    // `kind` first: the foreign field is refused where it is.
    assert_only(
        &beam_with(r#""train":{"kind":"moving_forces","cars":4}"#),
        "/train/cars",
        "for a train of kind `moving_forces`",
    );
    assert_only(
        &beam_with(r#""irregularity":{"kind":"german","amplitude":0.001}"#),
        "/irregularity/amplitude",
        "of kind `german`",
    );
    assert_only(
        &beam_with(r#""irregularity":{"kind":"none","seed":1}"#),
        "/irregularity/seed",
        "no other fields",
    );
    // `kind` after the field: `kind` is refused, naming the field.
    assert_only(
        &beam_with(r#""train":{"cars":4,"kind":"moving_forces"}"#),
        "/train/kind",
        "does not take the field `cars`",
    );
    // No `kind`: the default kind does not take it.
    assert_only(
        &beam_with(r#""train":{"axles":[{"offset":0,"force":1}]}"#),
        "/train",
        "field `axles` needs an explicit `kind`",
    );
    assert_only(
        &beam_with(r#""irregularity":{"wavelength":20}"#),
        "/irregularity",
        "without one the irregularity is `german`",
    );
}

#[test]
fn type_errors_point_at_the_value() {
    let cases = [
        (
            r#"{"bridge":{"model":"plate","plate":{"nodes_x":"many"}}}"#.to_owned(),
            "/bridge/plate/nodes_x",
            r#"must be a whole number >= 0, got "many""#,
        ),
        (
            beam_with(r#""train":{"cars":[{},{},{"k_p":"stiff"}]}"#),
            "/train/cars/2/k_p",
            r#"must be a number, got "stiff""#,
        ),
        (
            beam_with(r#""train":{"cars":4.5}"#),
            "/train/cars",
            "must be a number of cars or a list of cars, got 4.5",
        ),
        (
            beam_with(r#""train":{"cars":-1}"#),
            "/train/cars",
            "must be a number of cars or a list of cars, got -1",
        ),
        (
            beam_with(r#""train":{"kind":"maglev"}"#),
            "/train/kind",
            "unknown train kind `maglev`",
        ),
        (
            beam_with(r#""irregularity":{"kind":5}"#),
            "/irregularity/kind",
            "got 5",
        ),
        (
            beam_with(r#""train":4"#),
            "/train",
            "must be a train object, got 4",
        ),
        (
            r#"{"bridge":{"model":"truss"}}"#.to_owned(),
            "/bridge/model",
            r#"must be "plate" or "beam", got "truss""#,
        ),
        (
            r#"{"bridge":{"model":"beam","spans":-1}}"#.to_owned(),
            "/bridge/spans",
            "must be a whole number >= 0, got -1",
        ),
        (
            r#"{"bridge":{"model":"beam","spans":null}}"#.to_owned(),
            "/bridge/spans",
            "must be a whole number >= 0, got null",
        ),
        (
            beam_with(r#""track":{"rail_y":[1]}"#),
            "/track/rail_y",
            "must be an array of length 2, got 1 items",
        ),
        (
            beam_with(r#""irregularity":{"kind":"profile","values":[0,0,"x"]}"#),
            "/irregularity/values/2",
            r#"must be a number, got "x""#,
        ),
        (
            beam_with(r#""analysis":{"solver":true}"#),
            "/analysis/solver",
            r#"must be one of "direct", "modal", got true"#,
        ),
        (
            r#"{"bridge":{"model":"beam","plate":{"rbf_q":[1]}}}"#.to_owned(),
            "/bridge/plate/rbf_q",
            "must be a number, got an array",
        ),
        (
            "3".to_owned(),
            "",
            r#"must be a job spec object, e.g. {"bridge": {"model": "beam"}}, got 3"#,
        ),
        (
            r#"{"bridge":"beam"}"#.to_owned(),
            "/bridge",
            r#"must be an object, got "beam""#,
        ),
    ];
    for (json, pointer, text) in cases {
        assert_only(&json, pointer, text);
        let detail = only_problem(&json).detail;
        assert!(!detail.contains(" at line "), "{json}: {detail}");
        // None of serde's words for Rust types.
        for rust in [
            "f64",
            "usize",
            "u64",
            "struct ",
            "sequence",
            "unit value",
            "invalid type",
            "invalid value",
            "variant",
        ] {
            assert!(!detail.contains(rust), "{json}: {detail:?} says {rust:?}");
        }
    }
}

#[test]
fn unknown_and_repeated_fields_are_said_plainly() {
    assert_only(
        r#"{"bridge":{"model":"beam","damping_ratoi":0.02}}"#,
        "/bridge/damping_ratoi",
        "unknown field `damping_ratoi`; the fields here are `model`, `spans`",
    );
    assert_only(
        r#"{"bridge":{"model":"beam","spans":1,"spans":2}}"#,
        "/bridge",
        "the field `spans` is given more than once",
    );
}

#[test]
fn objects_only_never_serdes_positional_form() {
    // Each array stands where an object is expected, and would otherwise be
    // read as that struct's fields in order.
    let cases = [
        (r#"["job", {"model": "beam"}]"#.to_owned(), ""),
        (r#"{"bridge": ["beam"]}"#.to_owned(), "/bridge"),
        (
            r#"{"bridge": {"model": "beam", "beam": [16]}}"#.to_owned(),
            "/bridge/beam",
        ),
        (
            r#"{"bridge": {"model": "plate", "plate": [10, 5]}}"#.to_owned(),
            "/bridge/plate",
        ),
        (beam_with(r#""track": [[2.5, 4.0]]"#), "/track"),
        (beam_with(r#""analysis": [0.05]"#), "/analysis"),
        (beam_with(r#""outputs": [null, 2]"#), "/outputs"),
        (
            beam_with(r#""outputs": {"probes": [[0, 16.0, 0.0]]}"#),
            "/outputs/probes/0",
        ),
        (
            beam_with(r#""train": {"cars": [{"type": "motor"}, ["trailer"]]}"#),
            "/train/cars/1",
        ),
        (
            beam_with(r#""train": {"kind": "moving_forces", "axles": [[0, 1e5]]}"#),
            "/train/axles/0",
        ),
        (
            beam_with(r#""irregularity": {"modulation": [0.7, 20]}"#),
            "/irregularity/modulation",
        ),
        (beam_with(r#""train": ["sprung"]"#), "/train"),
    ];
    for (json, pointer) in cases {
        let problem = only_problem(&json);
        assert_eq!(problem.pointer, pointer, "{json}: {problem:?}");
        assert!(
            problem.detail.contains("object") && problem.detail.contains("array"),
            "{json}: {problem:?}"
        );
    }
    // Arrays where the document has arrays are still arrays.
    let spec = ok(&beam_with(
        r#""track": {"rail_y": [2.0, 5.0]}, "outputs": {"probes": [{"span": 0, "x": 16, "y": 6.5}]}"#,
    ));
    assert_eq!(spec.track.rail_y, [2.0, 5.0]);
}

#[test]
fn missing_model_points_at_it() {
    assert_only(
        r#"{"bridge":{"spans":2}}"#,
        "/bridge/model",
        r#"is required: "plate" or "beam""#,
    );
    assert_only("{}", "/bridge", "is required");
    assert_only(
        &beam_with(r#""outputs":{"probes":[{"span":0,"x":1}]}"#),
        "/outputs/probes/0/y",
        "is required",
    );
}

#[test]
fn pointer_tokens_are_escaped() {
    assert_only(&beam_with(r#""a/b~c":1"#), "/a~1b~0c", "unknown field");
}

#[test]
fn malformed_json_is_not_invalid() {
    for json in [
        "",
        "not json",
        r#"{"bridge":"#,
        r#"{"bridge":{"model":"beam"}} trailing"#,
        // A type error before the syntax error is still a 400.
        r#"{"bridge":{"model":"beam","spans":"x"},}"#,
    ] {
        assert!(
            matches!(parse(json), Err(SpecError::Malformed(_))),
            "{json:?}: {:?}",
            parse(json)
        );
    }
}

// ---------------------------------------------------------- value problems

#[test]
fn every_problem_is_reported() {
    let problems = problems(
        r#"{"name":"x","bridge":{"model":"plate","spans":0,"poisson_ratio":0.5,
            "plate":{"nodes_x":3,"rbf_q":2.0}},
            "train":{"speed_kmh":0},
            "analysis":{"dx":-1,"newmark_gamma":0.4},
            "outputs":{"every":0}}"#,
    );
    assert_problem(
        &problems,
        "/bridge/spans",
        "must be between 1 and 10, got 0",
    );
    assert_problem(&problems, "/bridge/poisson_ratio", "must be in [0, 0.5)");
    assert_problem(&problems, "/bridge/plate/nodes_x", "must be >= 4, got 3");
    assert_problem(&problems, "/bridge/plate/rbf_q", "must not be an integer");
    assert_problem(&problems, "/train/speed_kmh", "must be in (0, 1000]");
    assert_problem(&problems, "/analysis/dx", "must be > 0, got -1");
    assert_problem(&problems, "/analysis/newmark_gamma", "must be >= 0.5");
    assert_problem(&problems, "/outputs/every", "must be >= 1, got 0");
    assert_eq!(problems.len(), 8, "{problems:#?}");
}

#[test]
fn field_rules() {
    let cases: [(String, &str, &str); 24] = [
        (beam_with(&format!(r#""name":"{}""#, "n".repeat(201))), "/name", "at most 200"),
        (
            r#"{"bridge":{"model":"beam","damping_ratio":1}}"#.into(),
            "/bridge/damping_ratio",
            "must be in [0, 1)",
        ),
        (
            r#"{"bridge":{"model":"beam","width":0}}"#.into(),
            "/bridge/width",
            "must be > 0",
        ),
        (
            r#"{"bridge":{"model":"plate","plate":{"nodes_y":2}}}"#.into(),
            "/bridge/plate/nodes_y",
            "must be >= 3",
        ),
        (
            r#"{"bridge":{"model":"plate","plate":{"support_factor":4.5}}}"#.into(),
            "/bridge/plate/support_factor",
            "must be in [1.5, 4]",
        ),
        (
            r#"{"bridge":{"model":"plate","plate":{"gauss_points":1,"shear_integration":"reduced"}}}"#
                .into(),
            "/bridge/plate/gauss_points",
            "must be >= 2 with reduced shear integration",
        ),
        (
            r#"{"bridge":{"model":"plate","plate":{"gauss_points":9}}}"#.into(),
            "/bridge/plate/gauss_points",
            "between 1 and 8",
        ),
        (
            r#"{"bridge":{"model":"beam","beam":{"elements_per_span":1}}}"#.into(),
            "/bridge/beam/elements_per_span",
            "between 2 and 2000",
        ),
        (beam_with(r#""track":{"rail_y":[2.5,14]}"#), "/track/rail_y/1", "must be in [0, 13]"),
        (beam_with(r#""train":{"cars":31}"#), "/train/cars", "between 1 and 30"),
        (beam_with(r#""train":{"cars":[]}"#), "/train/cars", "between 1 and 30, got 0"),
        (beam_with(r#""train":{"cars":[{},{"c_p":-1}]}"#), "/train/cars/1/c_p", "must be >= 0"),
        (beam_with(r#""train":{"cars":[{"m_w":0}]}"#), "/train/cars/0/m_w", "must be > 0"),
        (
            beam_with(r#""train":{"cars":[{"l_t":9}]}"#),
            "/train/cars/0/l_t",
            "must be < l_c = 8.6875",
        ),
        (
            beam_with(r#""train":{"cars":[{"l_c":12}]}"#),
            "/train/cars/0",
            "2 (l_c + l_t) = 26.5 m must be <= car_length = 25 m",
        ),
        (
            beam_with(r#""train":{"car_length":15}"#),
            "/train/car_length",
            "must be >= 2 (l_c + l_t) = 19.875 m",
        ),
        (
            beam_with(r#""train":{"kind":"moving_forces","axles":[]}"#),
            "/train/axles",
            "between 1 and 200, got 0",
        ),
        (
            beam_with(r#""train":{"kind":"moving_forces","axles":[{"offset":-1,"force":1}]}"#),
            "/train/axles/0/offset",
            "must be >= 0",
        ),
        (
            beam_with(r#""train":{"kind":"moving_forces","axles":[{"offset":3,"force":1}]}"#),
            "/train/axles",
            "the smallest must be 0, got 3",
        ),
        (
            beam_with(r#""irregularity":{"omega_min":0.3,"omega_max":0.1}"#),
            "/irregularity/omega_max",
            "must be > omega_min = 0.3",
        ),
        (beam_with(r#""irregularity":{"bands":0}"#), "/irregularity/bands", "between 1 and 20000"),
        (
            beam_with(r#""irregularity":{"kind":"harmonic","amplitude":0.2,"modulation":{"c":1.5}}"#),
            "/irregularity/amplitude",
            "must be in [0, 0.1]",
        ),
        (
            beam_with(r#""analysis":{"newmark_beta":0.2}"#),
            "/analysis/newmark_beta",
            "[0.25, 0.5] for unconditional stability",
        ),
        (
            beam_with(r#""outputs":{"probes":[{"span":1,"x":16,"y":0}]}"#),
            "/outputs/probes/0/span",
            "must be < spans = 1",
        ),
    ];
    for (json, pointer, text) in cases {
        assert_problem(&problems(&json), pointer, text);
    }
    let more = [
        (
            r#""irregularity":{"modulation":{"c":1.5}}"#,
            "/irregularity/modulation/c",
            "[0, 1]",
        ),
        (
            r#""irregularity":{"kind":"profile","values":[0,0,0]}"#,
            "/irregularity/values",
            "must be >= 4, got 3",
        ),
        (
            r#""analysis":{"lead_in":-1}"#,
            "/analysis/lead_in",
            "starts off the bridge",
        ),
        (
            r#""outputs":{"probes":[]}"#,
            "/outputs/probes",
            "omit it for the default",
        ),
        (
            r#""outputs":{"probes":[{"span":0,"x":33,"y":0}]}"#,
            "/outputs/probes/0/x",
            "[0, 32]",
        ),
    ];
    for (extra, pointer, text) in more {
        assert_problem(&problems(&beam_with(extra)), pointer, text);
    }
}

#[test]
fn non_finite_values_built_in_code_are_refused() {
    let mut spec = Spec::paper(BridgeModelKind::Beam);
    spec.bridge.width = f64::NAN;
    spec.analysis.lead_out = f64::INFINITY;
    let Err(SpecError::Invalid(problems)) = spec.validated() else {
        panic!("NaN width must be refused")
    };
    assert_problem(&problems, "/bridge/width", "must be > 0, got NaN");
    assert_problem(&problems, "/analysis/lead_out", "must be >= 0, got inf");
    assert_eq!(problems.len(), 2, "{problems:#?}");
}

#[test]
fn thickness_or_ratio() {
    let spec = ok(r#"{"bridge":{"model":"plate","width_thickness_ratio":4}}"#);
    assert_eq!(spec.bridge.thickness, Some(13.0 / 4.0));
    assert_eq!(spec.bridge.width_thickness_ratio, None);
    let spec = ok(r#"{"bridge":{"model":"plate","thickness":1.5}}"#);
    assert_eq!(spec.bridge.thickness, Some(1.5));
    assert_only(
        r#"{"bridge":{"model":"plate","thickness":2,"width_thickness_ratio":5}}"#,
        "/bridge/width_thickness_ratio",
        "either thickness or width_thickness_ratio, not both",
    );
    assert_only(
        r#"{"bridge":{"model":"plate","width_thickness_ratio":0}}"#,
        "/bridge/width_thickness_ratio",
        "must be > 0",
    );
}

#[test]
fn dx_or_dt() {
    let spec = ok(&beam_with(r#""analysis":{"dt":1e-3}"#));
    assert_eq!((spec.analysis.dx, spec.analysis.dt), (None, Some(1e-3)));
    let spec = ok(&beam_with(
        r#""analysis":{"dx":0.1},"train":{"speed_kmh":360}"#,
    ));
    assert!((spec.analysis.dt.unwrap() - 1e-3).abs() < 1e-15);
    assert_eq!(spec.analysis.dx, None);
    assert_only(
        &beam_with(r#""analysis":{"dx":0.1,"dt":1e-3}"#),
        "/analysis/dt",
        "either dx or dt, not both",
    );
}

#[test]
fn irregularity_must_cover_every_wheel() {
    // Wheels visit [-150 - 94.875, 32 + 150 + 94.875]; centred on x = 16
    // that needs 2 * 260.875 m of profile.
    assert_only(
        &beam_with(r#""irregularity":{"length":500}"#),
        "/irregularity/length",
        "length must be >= 521.75 m",
    );
    ok(&beam_with(r#""irregularity":{"length":521.75}"#));
    // A tail keeps the train running: 2 s at 300 km/h is 166.7 m more.
    assert_problem(
        &problems(&beam_with(
            r#""irregularity":{"length":600},"analysis":{"tail":2}"#,
        )),
        "/irregularity/length",
        "the wheels run over [-244.875, 443.54",
    );
    let profile = |start: f64, n: usize| {
        beam_with(&format!(
            r#""irregularity":{{"kind":"profile","start":{start},"spacing":0.5,"values":{:?}}}"#,
            vec![0.0; n]
        ))
    };
    // [-250, -250 + 0.5 * 1099] = [-250, 299.5] covers the run.
    ok(&profile(-250.0, 1100));
    assert_only(
        &profile(-200.0, 1100),
        "/irregularity/values",
        "start must be <= -244.875",
    );
    assert_only(
        &profile(-250.0, 1000),
        "/irregularity/values",
        "(n - 1) >= 276.875",
    );
    // No range to cover.
    ok(&beam_with(r#""irregularity":{"kind":"harmonic"}"#));
    ok(&beam_with(
        r#""irregularity":{"kind":"none"},"analysis":{"lead_in":5000}"#,
    ));
}

#[test]
fn job_size_limits() {
    // 426.875 m in 1e-4 m steps.
    assert_only(
        &beam_with(r#""analysis":{"dx":1e-4}"#),
        "/analysis/dx",
        "gives 4268750 steps, more than 2000000",
    );
    assert_only(
        &beam_with(r#""analysis":{"dt":1e-6}"#),
        "/analysis/dt",
        "more than 2000000",
    );
    assert_only(
        r#"{"bridge":{"model":"plate","plate":{"nodes_x":200,"nodes_y":60}}}"#,
        "/bridge/plate",
        "nodes_x * nodes_y = 12000 nodes per span exceeds 10000",
    );
    // Not a plate: its nodes cost nothing.
    ok(r#"{"bridge":{"model":"beam","plate":{"nodes_x":200,"nodes_y":60}}}"#);
    // 3 * 9900 DOFs * 10 spans * 14,298 steps = 4.2e9.
    let work = problems(
        r#"{"bridge":{"model":"plate","spans":10,"plate":{"nodes_x":100,"nodes_y":99}},
            "irregularity":{"kind":"none"}}"#,
    );
    assert_problem(
        &work,
        "",
        "exceeds 2e9: reduce nodes (or elements), spans, or increase dx",
    );
    // 200 probes: (400 + 4 + 32) * 85,375 steps = 3.7e7 stored values.
    let probes: Vec<String> = (0..200)
        .map(|i| format!(r#"{{"span":0,"x":{},"y":0}}"#, f64::from(i) * 0.16))
        .collect();
    let many = |every: usize| {
        beam_with(&format!(
            r#""analysis":{{"dx":0.005}},"outputs":{{"every":{every},"probes":[{}]}}"#,
            probes.join(",")
        ))
    };
    assert_only(&many(1), "/outputs", "exceeds 3e7: increase outputs.every");
    ok(&many(2));
}

#[test]
fn estimated_size_of_the_paper_plate() {
    let spec = ok(r#"{"bridge":{"model":"plate"}}"#);
    let size = spec.estimated_size();
    assert_eq!(size.steps, 8538);
    assert_eq!(size.plate_nodes_per_span, 65 * 27);
    assert_eq!(size.bridge_dofs, 3 * 65 * 27);
    // 27 default probes, 4 cars, 16 axles.
    assert_eq!(size.stored_values, ((2 * 27 + 4 + 2 * 16) * 8538) as f64);
    assert_eq!(spec.default_probe_count(), 27);
}

// ------------------------------------------------------------ derived values

#[test]
fn time_grid_of_the_paper_case() {
    let spec = ok(BEAM);
    let grid = spec.time_grid();
    assert!((grid.dt - 6e-4).abs() < 1e-12, "{}", grid.dt);
    assert!((grid.speed - 300.0 / 3.6).abs() < 1e-12);
    assert_eq!(grid.start_position, -150.0);
    // The formula of MODEL.md: 150 + 32 + 150 m plus the 4-car axle span.
    let axle_span = Train::sprung(&Train::paper_formation(4), 25.0).axle_span();
    assert!((axle_span - 94.875).abs() < 1e-12);
    let distance = 150.0 + 32.0 + 150.0 + axle_span;
    let expected = (distance / (grid.speed * grid.dt) - 1e-9).ceil();
    assert!(
        (grid.steps as f64 - expected).abs() <= 1.0,
        "{}",
        grid.steps
    );
    assert_eq!(grid.steps, 8538);
    // A tail adds ceil(tail / dt) steps.
    let with_tail = ok(&beam_with(r#""analysis":{"tail":1.0}"#)).time_grid();
    assert_eq!(with_tail.steps, 8538 + 1667);
    // The paper's spec as built in code gives the same grid without normalising.
    assert_eq!(Spec::paper(BridgeModelKind::Beam).time_grid(), grid);
}

#[test]
fn contact_range_and_train_of_the_paper_case() {
    let spec = ok(BEAM);
    let (from, to) = spec.contact_range();
    assert!((from + 244.875).abs() < 1e-9 && (to - 276.875).abs() < 1e-9);
    assert_eq!(spec.bridge_length(), 32.0);
    assert_eq!(
        spec.train(),
        Train::sprung(&Train::paper_formation(4), 25.0)
    );
}

#[test]
fn moving_forces_are_sorted() {
    let spec = ok(&beam_with(
        r#""train":{"kind":"moving_forces","speed_kmh":180,
            "axles":[{"offset":18,"force":2e5},{"offset":0,"force":1.7e5},{"offset":3,"force":1.7e5}]}"#,
    ));
    let TrainSpec::MovingForces(t) = &spec.train else {
        panic!("moving forces")
    };
    let offsets: Vec<f64> = t.axles.iter().map(|a| a.offset).collect();
    assert_eq!(offsets, [0.0, 3.0, 18.0]);
    assert_eq!(spec.speed(), 50.0);
    assert_eq!(spec.train().axle_span(), 18.0);
    assert!(matches!(spec.train(), Train::MovingForces { ref axles } if axles[2].force == 2e5));
    // Contact forces of 3 axles, no cars, one beam probe.
    let size = spec.estimated_size();
    assert_eq!(size.stored_values, ((2 + 6) * size.steps) as f64);
}

// ------------------------------------------------------------ round trips

#[test]
fn normalised_specs_round_trip() {
    let documents = [
        BEAM.to_owned(),
        r#"{"bridge":{"model":"plate","width_thickness_ratio":6,"spans":2}}"#.to_owned(),
        beam_with(
            r#""name":"a ~/ name","train":{"kind":"moving_forces",
               "axles":[{"offset":2.5,"force":1e5},{"offset":0,"force":1e5}]},
               "irregularity":{"kind":"harmonic","amplitude":0.002,"modulation":{"c":0.5}},
               "analysis":{"dt":7e-4,"tail":0.3},
               "outputs":{"probes":[{"span":0,"x":16,"y":3.25}],"every":2}"#,
        ),
        beam_with(
            r#""train":{"cars":[{"type":"motor","k_p":1.5e6},{}],"speed_kmh":250.3},
               "irregularity":{"modulation":null,"rails":"independent","level":"high"}"#,
        ),
        beam_with(
            r#""irregularity":{"kind":"profile","start":-110,"spacing":50,"values":[0,1e-3,0,-1e-3,0,0]},
               "analysis":{"lead_in":10,"lead_out":10}"#,
        ),
        beam_with(r#""irregularity":{"kind":"none"},"analysis":{"dx":0.0333}"#),
    ];
    for json in documents {
        let spec = ok(&json);
        let bytes = serde_json::to_vec(&spec).unwrap();
        let again = Spec::parse(&bytes).unwrap();
        assert_eq!(again, spec, "{}", String::from_utf8_lossy(&bytes));
        // Deserialising the stored spec directly gives it too.
        assert_eq!(serde_json::from_slice::<Spec>(&bytes).unwrap(), spec);
        assert_eq!(spec.clone().validated().unwrap(), spec);
    }
}

#[test]
fn serialised_form_is_tagged_and_explicit() {
    let value = serde_json::to_value(ok(BEAM)).unwrap();
    assert_eq!(value["train"]["kind"], "sprung");
    assert_eq!(value["train"]["cars"][0]["type"], "motor");
    assert_eq!(value["train"]["cars"][3]["l_t"], 1.25);
    assert_eq!(value["irregularity"]["kind"], "german");
    assert_eq!(value["bridge"]["thickness"], 2.6);
    assert!(value["bridge"].get("width_thickness_ratio").is_none());
    assert!(value["analysis"].get("dx").is_none());
    assert!(value["outputs"].get("probes").is_none());
    let none = serde_json::to_value(IrregularitySpec::None).unwrap();
    assert_eq!(none, serde_json::json!({"kind": "none"}));
}

// ------------------------------------------------------------ plausibility

fn warnings_of(json: &str) -> Vec<Warning> {
    ok(json).warnings()
}

fn assert_warning(warnings: &[Warning], pointer: &str, text: &str) {
    assert!(
        warnings
            .iter()
            .any(|w| w.pointer == pointer && w.detail.contains(text)),
        "no warning at {pointer:?} containing {text:?} in {warnings:#?}"
    );
}

#[test]
fn the_papers_cases_have_no_warnings() {
    for model in [BridgeModelKind::Beam, BridgeModelKind::Plate] {
        let spec = Spec::paper(model).validated().unwrap();
        assert_eq!(spec.warnings(), [], "{model:?}");
    }
}

#[test]
fn a_modulus_or_density_in_the_wrong_unit_is_refused() {
    // GPa typed as Pa, and t/m³ typed as kg/m³.
    assert_only(
        r#"{"bridge":{"model":"beam","youngs_modulus":34.5}}"#,
        "/bridge/youngs_modulus",
        "is in Pa and must be >= 1e6, got 34.5",
    );
    assert_only(
        r#"{"bridge":{"model":"beam","density":2.65}}"#,
        "/bridge/density",
        "is in kg/m³ and must be >= 10, got 2.65",
    );
    // The bounds themselves run.
    ok(&format!(
        r#"{{"bridge":{{"model":"beam","youngs_modulus":{MIN_YOUNGS_MODULUS},"density":{MIN_DENSITY}}}}}"#
    ));
}

#[test]
fn values_outside_engineering_ranges_are_warned_about() {
    let w = warnings_of(
        r#"{"bridge":{"model":"beam","youngs_modulus":3.451e12,"density":2e4,"poisson_ratio":0.45,
            "damping_ratio":0.3,"span_length":200,"width":50}}"#,
    );
    for pointer in [
        "/bridge/youngs_modulus",
        "/bridge/density",
        "/bridge/poisson_ratio",
        "/bridge/damping_ratio",
        "/bridge/span_length",
        "/bridge/width",
    ] {
        assert_warning(&w, pointer, "is outside the usual range");
    }
    assert_warning(&w, "/bridge/youngs_modulus", "3451000000000 Pa");
    // span / thickness: 200 / 2.6 = 76.9.
    assert_warning(&w, "/bridge/thickness", "76.923");
    let w = warnings_of(&beam_with(
        r#""train":{"kind":"moving_forces","speed_kmh":500,"axles":[{"offset":0,"force":170},{"offset":3,"force":1.7e5}]}"#,
    ));
    assert_warning(&w, "/train/speed_kmh", "500 km/h");
    // kN typed as N, on the first axle only.
    assert_warning(&w, "/train/axles/0/force", "170 N");
    assert!(
        w.iter().all(|w| w.pointer != "/train/axles/1/force"),
        "{w:#?}"
    );
    let w = warnings_of(&beam_with(
        r#""irregularity":{"kind":"harmonic","amplitude":0.05}"#,
    ));
    assert_warning(&w, "/irregularity/amplitude", "0.05 m");
}

#[test]
fn the_acceleration_band_of_the_paper_deck() {
    // f1 = pi / (2 L^2) sqrt(E I / m), I = w h^3 / 12, m = rho w h, for the
    // 32 m span, 13 m x 2.6 m section: 4.15482 Hz by hand; f3 = 9 f1 =
    // 37.393 Hz is above 30 Hz and 1.5 f1.
    let spec = Spec::paper(BridgeModelKind::Beam);
    let (w, h, l) = (13.0_f64, 2.6_f64, 32.0_f64);
    let ei = 3.451e10 * w * h.powi(3) / 12.0;
    let m = 2650.0 * w * h;
    let f1 = std::f64::consts::PI / (2.0 * l * l) * (ei / m).sqrt();
    let band = plausible::AccelerationBand::of(&spec);
    assert!((band.f1 - 4.15482).abs() < 1e-5, "{band:?}");
    assert!((band.f1 - f1).abs() < 1e-12 * f1, "{band:?}");
    assert!((band.upper - 9.0 * f1).abs() < 1e-12 * f1, "{band:?}");
    // A longer, softer span: f3 = 9 f1 < 30 Hz, so the band is 30 Hz.
    let mut soft = spec.clone();
    soft.bridge.span_length = 64.0;
    assert_eq!(plausible::AccelerationBand::of(&soft).upper, 30.0);
}

#[test]
fn a_time_step_too_coarse_for_the_band_is_warned_about() {
    // Band 37.393 Hz: dt must be <= 1 / (10 * 37.393) = 2.6743e-3 s.
    let w = warnings_of(&beam_with(r#""analysis":{"dt":0.1}"#));
    assert_eq!(w.len(), 1, "{w:#?}");
    assert_warning(
        &w,
        "/analysis/dt",
        "give dt <= 2.6743e-3 s, or dx <= 2.2286e-1 m",
    );
    assert_warning(&w, "/analysis/dt", "37.3934 Hz");
    assert!(warnings_of(&beam_with(r#""analysis":{"dt":2.67e-3}"#)).is_empty());
    assert_eq!(
        warnings_of(&beam_with(r#""analysis":{"dt":2.68e-3}"#)).len(),
        1
    );
    // The same limit for a step given as a distance: dx = v dt.
    assert!(warnings_of(&beam_with(r#""analysis":{"dx":0.22}"#)).is_empty());
    assert_warning(
        &warnings_of(&beam_with(r#""analysis":{"dx":0.23}"#)),
        "/analysis/dt",
        "coarser than a tenth of the period",
    );
}

// ------------------------------------------------------------ properties

mod properties {
    use super::*;
    use proptest::prelude::*;

    /// Plausible values and the edge cases validation must catch.
    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            16 => 0.01..500.0f64,
            1 => -10.0..0.01f64,
            1 => Just(0.0),
            1 => 1e-300..1e-290f64,
            1 => 1e290..1e300f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
        ]
    }

    fn spec() -> impl Strategy<Value = Spec> {
        (
            (any::<bool>(), 0usize..12, number(), number()),
            (number(), number(), any::<bool>()),
            (number(), number(), number()),
            (
                0usize..33,
                any::<bool>(),
                prop::collection::vec(number(), 0..4),
            ),
        )
            .prop_map(
                |(
                    (plate, spans, span_length, speed_kmh),
                    (step, car_length, step_is_dt),
                    (lead_in, lead_out, tail),
                    (cars, moving, offsets),
                )| {
                    let model = if plate {
                        BridgeModelKind::Plate
                    } else {
                        BridgeModelKind::Beam
                    };
                    let mut spec = Spec::paper(model);
                    spec.bridge.spans = spans;
                    spec.bridge.span_length = span_length;
                    spec.irregularity = IrregularitySpec::None;
                    spec.outputs.probes = Some(vec![ProbeSpec {
                        span: 0,
                        x: 0.0,
                        y: 0.0,
                    }]);
                    spec.train = if moving {
                        let mut axles: Vec<AxleSpec> = offsets
                            .into_iter()
                            .map(|offset| AxleSpec { offset, force: 1e5 })
                            .collect();
                        axles.push(AxleSpec {
                            offset: 0.0,
                            force: 1e5,
                        });
                        TrainSpec::MovingForces(MovingForcesSpec { speed_kmh, axles })
                    } else {
                        TrainSpec::Sprung(SprungTrainSpec {
                            cars: CarsSpec::Count(cars),
                            car_length,
                            speed_kmh,
                        })
                    };
                    (spec.analysis.dx, spec.analysis.dt) = if step_is_dt {
                        (None, Some(step))
                    } else {
                        (Some(step), None)
                    };
                    spec.analysis.lead_in = lead_in;
                    spec.analysis.lead_out = lead_out;
                    spec.analysis.tail = tail;
                    spec
                },
            )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn valid_specs_have_a_usable_time_grid(spec in spec()) {
            // About one generated spec in eight is valid.
            if let Ok(spec) = spec.validated() {
                let grid = spec.time_grid();
                prop_assert!(grid.dt.is_finite() && grid.dt > 0.0, "{grid:?}");
                prop_assert!(grid.steps >= 1 && grid.steps <= MAX_STEPS, "{grid:?}");
                prop_assert_eq!(Some(grid.dt), spec.analysis.dt);
                let (from, to) = spec.contact_range();
                prop_assert!(from.is_finite() && to.is_finite() && from < to);
            }
        }
    }
}

#[test]
fn a_sweeps_step_is_checked_at_its_slowest_speed() {
    // dx = 0.2 m: dt = 0.2 / (300 / 3.6) = 2.4e-3 s resolves the 37.4 Hz
    // band (<= 2.6743e-3 s), dt = 0.2 / (200 / 3.6) = 3.6e-3 s does not.
    let sweep = |speeds: &str| {
        format!(
            r#"{{"bridge": {{"model": "beam"}}, "analysis": {{"dx": 0.2}},
                "sweep": {{"trains": [{{"kind": "preset", "name": "HSLM-A1"}}], "speeds_kmh": {speeds}}}}}"#
        )
    };
    assert!(warnings_of(&sweep("[300]")).is_empty());
    let w = warnings_of(&sweep("[300, 200]"));
    assert_eq!(w.len(), 1, "{w:#?}");
    assert_warning(&w, "/analysis/dx", "dt = 3.6000e-3 s");
}

#[test]
fn the_modal_solver_carries_no_warning_on_a_plate_or_a_beam() {
    // The plate's modal accelerations and contact forces agree with direct
    // within the band its results report (tests/it/solver_modal.rs).
    for model in ["plate", "beam"] {
        let w = warnings_of(&format!(
            r#"{{"bridge": {{"model": "{model}"}}, "analysis": {{"solver": "modal"}}}}"#
        ));
        assert!(w.iter().all(|w| w.pointer != "/analysis/solver"), "{w:?}");
    }
}
