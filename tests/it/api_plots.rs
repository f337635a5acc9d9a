//! Plots and the web page over real HTTP: every plot route gives well-formed
//! SVG with the expected axes and one data path per requested column, its
//! errors are problems, and the page's files are served with their types.

use crate::common::{TestApp, expect_problem, fast_spec};
use reqwest::Response;
use serde_json::{Value, json};

const UNKNOWN_ID: &str = "00000000-0000-4000-8000-000000000000";

/// A coarse plate job: 9 × 5 nodes, two cars, a short run.
fn plate_spec() -> Value {
    json!({
        "bridge": {"model": "plate", "plate": {"nodes_x": 9, "nodes_y": 5}},
        "irregularity": {"kind": "none"},
        "train": {"cars": 2},
        "analysis": {"dx": 0.5, "lead_in": 5, "lead_out": 5}
    })
}

fn id_of(job: &Value) -> String {
    job["id"].as_str().unwrap().to_owned()
}

fn content_type(resp: &Response) -> String {
    resp.headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default()
}

/// Expects a 200 SVG document and returns its text.
async fn svg(app: &TestApp, path: &str) -> String {
    let resp = app.get(path).await;
    let status = resp.status();
    let kind = content_type(&resp);
    let text = resp.text().await.unwrap();
    assert_eq!(status, 200, "{path}: {text}");
    assert_eq!(kind, "image/svg+xml", "{path}");
    text
}

fn parse(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not well-formed: {e}"));
    assert!(doc.root_element().has_tag_name("svg"));
    doc
}

fn has_class(node: &roxmltree::Node<'_, '_>, class: &str) -> bool {
    node.attribute("class")
        .is_some_and(|c| c.split_whitespace().any(|c| c == class))
}

/// Text of every element with the class token.
fn texts(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
    doc.descendants()
        .filter(|n| has_class(n, class))
        .map(|n| {
            n.descendants()
                .filter(|d| d.is_text())
                .filter_map(|d| d.text())
                .collect()
        })
        .collect()
}

/// The data curves of a time history.
fn series_paths<'a>(doc: &'a roxmltree::Document<'a>) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.has_tag_name("path") && has_class(n, "series"))
        .collect()
}

/// Submits both jobs on one server and waits for them.
async fn finished_jobs(app: &TestApp) -> (String, String) {
    let mut beam = fast_spec();
    beam["name"] = json!("coarse beam");
    let beam = id_of(&app.submit(&beam).await);
    let plate = id_of(&app.submit(&plate_spec()).await);
    app.wait_status(&beam, "succeeded").await;
    app.wait_status(&plate, "succeeded").await;
    (beam, plate)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_plot_of_finished_jobs_is_well_formed_svg() {
    let app = TestApp::spawn().await;
    let (beam, plate) = finished_jobs(&app).await;

    // Time histories: all columns when `columns` is absent, else the chosen
    // ones, titled with the job's name (or its id).
    let series: Value = app
        .get(&format!(
            "/v1/jobs/{plate}/results/bridge_displacement?every=1000000"
        ))
        .await
        .json()
        .await
        .unwrap();
    let count = series["columns"].as_array().unwrap().len();
    assert!(count > 2, "{series}");
    let text = svg(
        &app,
        &format!("/v1/jobs/{plate}/plots/bridge_displacement.svg"),
    )
    .await;
    let doc = parse(&text);
    assert_eq!(series_paths(&doc).len(), count);
    let labels = texts(&doc, "axis-label");
    assert!(labels.contains(&"Time (s)".to_owned()), "{labels:?}");
    assert!(
        labels.contains(&"Vertical displacement (m)".to_owned()),
        "{labels:?}"
    );
    assert_eq!(
        texts(&doc, "title"),
        [format!("{plate} — bridge vertical displacement")]
    );

    let text = svg(
        &app,
        &format!("/v1/jobs/{plate}/plots/bridge_acceleration.svg?columns=0,2&from=0.1&to=1.0"),
    )
    .await;
    let doc = parse(&text);
    let paths = series_paths(&doc);
    let indices: Vec<_> = paths.iter().map(|p| p.attribute("data-index")).collect();
    assert_eq!(indices, [Some("0"), Some("2")]);
    assert!(texts(&doc, "axis-label").contains(&"Vertical acceleration (m/s²)".to_owned()));

    for name in ["carbody_acceleration", "contact_force"] {
        let text = svg(&app, &format!("/v1/jobs/{beam}/plots/{name}.svg?columns=1")).await;
        let doc = parse(&text);
        assert_eq!(series_paths(&doc).len(), 1, "{name}");
        assert!(
            texts(&doc, "title")[0].starts_with("coarse beam — "),
            "{name}"
        );
    }

    // Envelopes: two panels, displacement and acceleration against y
    // across the plate, and against x along the beam (which has no width).
    for (id, position) in [
        (&beam, "Position along the span x (m)"),
        (&plate, "Width coordinate y (m)"),
    ] {
        let text = svg(&app, &format!("/v1/jobs/{id}/plots/envelope.svg")).await;
        let doc = parse(&text);
        assert_eq!(
            texts(&doc, "axis-label"),
            [
                position,
                "Vertical displacement (m)",
                position,
                "Vertical acceleration (m/s²)"
            ]
        );
    }

    // The acceleration map of the plate job; a beam job has one probe
    // across the width, which no map can be drawn from.
    let text = svg(
        &app,
        &format!("/v1/jobs/{plate}/plots/acceleration_map.svg"),
    )
    .await;
    let doc = parse(&text);
    assert_eq!(
        texts(&doc, "axis-label"),
        [
            "Time (s)",
            "Width coordinate y (m)",
            "Vertical acceleration (m/s²)"
        ]
    );
    assert!(doc.descendants().any(|n| has_class(&n, "cells")));
    let problem = expect_problem(
        app.get(&format!("/v1/jobs/{beam}/plots/acceleration_map.svg"))
            .await,
        422,
    )
    .await;
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("two or more positions across"),
        "{problem}"
    );
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_plot_requests_are_problems() {
    let app = TestApp::spawn().await;
    let id = id_of(&app.submit(&fast_spec()).await);
    app.wait_status(&id, "succeeded").await;
    let plot = |rest: &str| format!("/v1/jobs/{id}/plots/{rest}");

    // Unknown job, series or file; malformed id.
    for path in [
        format!("/v1/jobs/{UNKNOWN_ID}/plots/bridge_displacement.svg"),
        format!("/v1/jobs/{UNKNOWN_ID}/plots/envelope.svg"),
        format!("/v1/jobs/{UNKNOWN_ID}/plots/acceleration_map.svg"),
        plot("no_such_series.svg"),
        plot("bridge_displacement"),
        plot("bridge_displacement.png"),
    ] {
        expect_problem(app.get(&path).await, 404).await;
    }
    for path in [
        "/v1/jobs/not-a-uuid/plots/bridge_displacement.svg",
        "/v1/jobs/not-a-uuid/plots/envelope.svg",
        "/v1/jobs/not-a-uuid/plots/acceleration_map.svg",
    ] {
        expect_problem(app.get(path).await, 400).await;
    }

    // Bad columns and windows.
    for query in [
        "columns=",
        "columns=0,x",
        "columns=-1",
        "columns=99",
        "from=2&to=1",
        "from=1&to=1",
        "from=abc",
        "to=inf",
        "from=1000000",
    ] {
        let problem = expect_problem(
            app.get(&plot(&format!("bridge_displacement.svg?{query}")))
                .await,
            422,
        )
        .await;
        assert_eq!(problem["type"], "urn:tbis:problem:invalid-query", "{query}");
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_empty_carbody_series_of_a_moving_force_job_is_unplottable() {
    let app = TestApp::spawn().await;
    let mut spec = fast_spec();
    spec["train"] = json!({
        "kind": "moving_forces",
        "speed_kmh": 300,
        "axles": [{"offset": 0, "force": 170000}, {"offset": 3, "force": 170000}]
    });
    let id = id_of(&app.submit(&spec).await);
    app.wait_status(&id, "succeeded").await;
    let series: Value = app
        .get(&format!("/v1/jobs/{id}/results/carbody_acceleration"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(series["columns"], json!([]), "{series}");
    for query in ["", "?from=0.1&to=0.2"] {
        let problem = expect_problem(
            app.get(&format!(
                "/v1/jobs/{id}/plots/carbody_acceleration.svg{query}"
            ))
            .await,
            422,
        )
        .await;
        assert_eq!(problem["type"], "urn:tbis:problem:unplottable", "{problem}");
        assert!(
            problem["detail"]
                .as_str()
                .unwrap()
                .contains("moving-force train has no carbodies"),
            "{problem}"
        );
    }
    // The series that have data still plot.
    for name in ["bridge_displacement", "contact_force"] {
        let text = svg(&app, &format!("/v1/jobs/{id}/plots/{name}.svg")).await;
        assert!(!series_paths(&parse(&text)).is_empty(), "{name}");
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plots_of_a_job_that_has_not_succeeded_are_conflicts() {
    let app = TestApp::spawn_with(0).await;
    let id = id_of(&app.submit(&fast_spec()).await);
    for file in [
        "bridge_displacement.svg",
        "envelope.svg",
        "acceleration_map.svg",
    ] {
        let problem =
            expect_problem(app.get(&format!("/v1/jobs/{id}/plots/{file}")).await, 409).await;
        assert!(
            problem["detail"].as_str().unwrap().contains("queued"),
            "{problem}"
        );
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_and_its_files_are_served_with_their_types() {
    let app = TestApp::spawn_with(0).await;
    let resp = app.get("/").await;
    assert_eq!(resp.status(), 200);
    assert_eq!(content_type(&resp), "text/html; charset=utf-8");
    let html = resp.text().await.unwrap();
    // The page is HTML, not XML: its references are checked as text.
    for (reference, path, kind, marker) in [
        (
            "<script src=\"/app.js\">",
            "/app.js",
            "text/javascript; charset=utf-8",
            "/v1/jobs",
        ),
        (
            "<link rel=\"stylesheet\" href=\"/style.css\">",
            "/style.css",
            "text/css; charset=utf-8",
            "{",
        ),
    ] {
        assert!(
            html.contains(reference),
            "the page does not reference {path}"
        );
        let resp = app.get(path).await;
        assert_eq!(resp.status(), 200, "{path}");
        assert_eq!(content_type(&resp), kind, "{path}");
        assert!(resp.text().await.unwrap().contains(marker), "{path}");
    }
    app.shutdown().await;
}
