//! Every client mistake gets its status and a problem+json body; never a 500.

use crate::common::{TestApp, expect_problem, fast_spec};
use serde_json::{Value, json};

const NOBODY: &str = "00000000-0000-4000-8000-000000000000";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_json_is_400() {
    let app = TestApp::spawn_with(0).await;
    for body in [
        "{not json",
        "",
        "[1, 2",
        "{\"bridge\": {\"model\": \"beam\"}} trailing",
    ] {
        let p = expect_problem(app.post_raw("/v1/jobs", body).await, 400).await;
        assert_eq!(
            p["type"], "urn:tbis:problem:malformed-json",
            "{body:?}: {p}"
        );
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_invalid_spec_is_422_with_pointers() {
    let app = TestApp::spawn_with(0).await;
    // A misspelt field must not silently run with the default.
    let resp = app
        .post_json(
            "/v1/jobs",
            &json!({"bridge": {"model": "beam", "damping_ratoi": 0.02}}),
        )
        .await;
    let p = expect_problem(resp, 422).await;
    let errors = p["errors"].as_array().expect("errors list");
    assert!(!errors.is_empty(), "{p}");
    assert!(
        errors
            .iter()
            .any(|e| e["pointer"].as_str().unwrap().starts_with("/bridge")),
        "{p}"
    );
    for e in errors {
        assert!(e["detail"].is_string());
    }
    // Out of range.
    let resp = app
        .post_json(
            "/v1/jobs",
            &json!({"bridge": {"model": "beam", "spans": 0}}),
        )
        .await;
    let p = expect_problem(resp, 422).await;
    assert!(
        p["errors"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["pointer"] == "/bridge/spans"),
        "{p}"
    );
    // Not an object at all, or no bridge.
    for body in [
        json!([1, 2]),
        json!({}),
        json!({"bridge": {"model": "suspension"}}),
    ] {
        let resp = app.post_json("/v1/jobs", &body).await;
        expect_problem(resp, 422).await;
    }
    // Nothing was queued.
    let list: Value = app.get("/v1/jobs").await.json().await.unwrap();
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_over_the_limit_is_413() {
    let app = TestApp::spawn_with(0).await;
    // A valid-looking profile of about 9 MiB.
    let mut body = String::from(
        r#"{"bridge":{"model":"beam"},"irregularity":{"kind":"profile","start":-200,"spacing":0.001,"values":["#,
    );
    while body.len() < 9 * 1024 * 1024 {
        body.push_str("0.000123,");
    }
    body.push_str("0]}}");
    let p = expect_problem(app.post_raw("/v1/jobs", body).await, 413).await;
    assert_eq!(p["type"], "urn:tbis:problem:payload-too-large");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_and_malformed_ids() {
    let app = TestApp::spawn_with(0).await;
    for path in [
        format!("/v1/jobs/{NOBODY}"),
        format!("/v1/jobs/{NOBODY}/results"),
        format!("/v1/jobs/{NOBODY}/results/bridge_displacement"),
        format!("/v1/jobs/{NOBODY}/envelopes"),
    ] {
        expect_problem(app.get(&path).await, 404).await;
    }
    expect_problem(app.delete(&format!("/v1/jobs/{NOBODY}")).await, 404).await;
    let resp = app
        .client
        .post(app.url(&format!("/v1/jobs/{NOBODY}/cancel")))
        .send()
        .await
        .unwrap();
    expect_problem(resp, 404).await;

    for path in [
        "/v1/jobs/not-a-uuid",
        "/v1/jobs/123/results",
        "/v1/jobs/x/envelopes",
    ] {
        let p = expect_problem(app.get(path).await, 400).await;
        assert_eq!(p["type"], "urn:tbis:problem:malformed-path");
    }
    expect_problem(app.delete("/v1/jobs/zzz").await, 400).await;

    // Unknown paths and methods are problems too.
    expect_problem(app.get("/v2/everything").await, 404).await;
    let resp = app.client.put(app.url("/v1/jobs")).send().await.unwrap();
    expect_problem(resp, 405).await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn state_conflicts_are_409() {
    let app = TestApp::spawn_with(0).await;
    let job = app.submit(&fast_spec()).await;
    let id = job["id"].as_str().unwrap();
    // Queued: no results yet, and it cannot be deleted.
    for path in [
        format!("/v1/jobs/{id}/results"),
        format!("/v1/jobs/{id}/envelopes"),
        format!("/v1/jobs/{id}/results/bridge_displacement"),
    ] {
        let p = expect_problem(app.get(&path).await, 409).await;
        assert!(p["detail"].as_str().unwrap().contains("queued"), "{p}");
    }
    expect_problem(app.delete(&format!("/v1/jobs/{id}")).await, 409).await;
    // Cancelled: cancelling again is a conflict; deleting is fine.
    let cancel = |id: String| {
        let c = app.client.clone();
        let url = app.url(&format!("/v1/jobs/{id}/cancel"));
        async move { c.post(url).send().await.unwrap() }
    };
    assert_eq!(cancel(id.to_owned()).await.status(), 202);
    expect_problem(cancel(id.to_owned()).await, 409).await;
    assert_eq!(app.delete(&format!("/v1/jobs/{id}")).await.status(), 204);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_queries_are_422() {
    let app = TestApp::spawn().await;
    let id = app.submit(&fast_spec()).await["id"]
        .as_str()
        .unwrap()
        .to_owned();
    app.wait_status(&id, "succeeded").await;
    let series = format!("/v1/jobs/{id}/results/bridge_displacement");
    for query in [
        "every=0",
        "every=-1",
        "every=ten",
        "from=2&to=1",
        "format=xml",
        "from=abc",
        "to=NaN",
    ] {
        let p = expect_problem(app.get(&format!("{series}?{query}")).await, 422).await;
        assert_eq!(p["type"], "urn:tbis:problem:invalid-query", "{query}: {p}");
    }
    // An unknown series of a succeeded job.
    expect_problem(
        app.get(&format!("/v1/jobs/{id}/results/no_such_series"))
            .await,
        404,
    )
    .await;
    for query in [
        "status=sleeping",
        "limit=0",
        "limit=101",
        "limit=x",
        "cursor=garbage",
    ] {
        expect_problem(app.get(&format!("/v1/jobs?{query}")).await, 422).await;
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_and_cors() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("t.db").display());
    let mut config = tbis::config::ServeConfig::new("127.0.0.1:0".parse().unwrap(), url);
    config.workers = 0;
    config.cors_origin = vec!["http://localhost:5173".to_owned()];
    let server = tbis::app::Server::start(&config).await.unwrap();
    let base = format!("http://{}", server.local_addr());
    let client = reqwest::Client::new();

    let resp = client.get(format!("{base}/healthz")).send().await.unwrap();
    assert_eq!(resp.status(), 200);
    assert_eq!(resp.json::<Value>().await.unwrap()["status"], "ok");

    // A browser preflight from the allowed origin...
    let resp = client
        .request(reqwest::Method::OPTIONS, format!("{base}/v1/jobs"))
        .header("origin", "http://localhost:5173")
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "content-type")
        .send()
        .await
        .unwrap();
    assert!(resp.status().is_success());
    assert_eq!(
        resp.headers()["access-control-allow-origin"],
        "http://localhost:5173"
    );
    // ...sees Location on the 202.
    let resp = client
        .post(format!("{base}/v1/jobs"))
        .header("origin", "http://localhost:5173")
        .json(&fast_spec())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let exposed = resp.headers()["access-control-expose-headers"]
        .to_str()
        .unwrap()
        .to_lowercase();
    assert!(exposed.contains("location"));
    // Another origin gets no CORS grant.
    let resp = client
        .get(format!("{base}/healthz"))
        .header("origin", "http://evil.example")
        .send()
        .await
        .unwrap();
    assert!(resp.headers().get("access-control-allow-origin").is_none());
    server.shutdown().await.unwrap();
}

/// The job list is empty: nothing was queued.
async fn assert_nothing_queued(app: &TestApp) {
    let list: Value = app.get("/v1/jobs").await.json().await.unwrap();
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0, "{list}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn array_shaped_specs_are_422_with_a_pointer() {
    let app = TestApp::spawn_with(0).await;
    // serde's positional form of a struct: accepted and run before.
    for (body, pointer) in [
        (json!(["job", {"model": "beam"}]), ""),
        (json!({"bridge": ["beam"]}), "/bridge"),
        (
            json!({"bridge": {"model": "beam"}, "analysis": [0.5]}),
            "/analysis",
        ),
        (
            json!({"bridge": {"model": "beam"}, "train": {"cars": [["motor"]]}}),
            "/train/cars/0",
        ),
    ] {
        let p = expect_problem(app.post_json("/v1/jobs", &body).await, 422).await;
        assert_eq!(p["errors"][0]["pointer"], pointer, "{body}: {p}");
        let detail = p["errors"][0]["detail"].as_str().unwrap();
        assert!(
            detail.contains("object") && detail.contains("array"),
            "{body}: {p}"
        );
    }
    assert_nothing_queued(&app).await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_not_sent_as_json_is_415() {
    let app = TestApp::spawn_with(0).await;
    let spec = fast_spec().to_string();
    // The types a web page may POST cross-origin without a preflight, and none.
    for content_type in [
        Some("text/plain"),
        Some("text/plain; charset=utf-8"),
        Some("application/x-www-form-urlencoded"),
        Some("multipart/form-data; boundary=x"),
        Some("application/vnd.tbis+json"),
        None,
    ] {
        let mut request = app.client.post(app.url("/v1/jobs")).body(spec.clone());
        if let Some(t) = content_type {
            request = request.header("content-type", t);
        }
        let p = expect_problem(request.send().await.unwrap(), 415).await;
        assert_eq!(p["type"], "urn:tbis:problem:unsupported-media-type");
        assert!(
            p["detail"].as_str().unwrap().contains("application/json"),
            "{p}"
        );
    }
    assert_nothing_queued(&app).await;
    // JSON with parameters, in any case, is JSON.
    let resp = app
        .client
        .post(app.url("/v1/jobs"))
        .header("content-type", "Application/JSON; charset=utf-8")
        .body(spec)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn spec_errors_say_what_the_field_needs() {
    let app = TestApp::spawn_with(0).await;
    for (body, pointer, detail) in [
        (
            json!({"bridge": {"model": "beam", "span_length": "long"}}),
            "/bridge/span_length",
            r#"must be a number, got "long""#,
        ),
        (
            json!(3),
            "",
            r#"must be a job spec object, e.g. {"bridge": {"model": "beam"}}, got 3"#,
        ),
        (
            json!({"bridge": {"model": "arch"}}),
            "/bridge/model",
            r#"must be "plate" or "beam", got "arch""#,
        ),
        (
            json!({"bridge": {"model": "beam", "youngs_modulus": 34.5}}),
            "/bridge/youngs_modulus",
            "is in Pa and must be >= 1e6, got 34.5",
        ),
    ] {
        let p = expect_problem(app.post_json("/v1/jobs", &body).await, 422).await;
        assert_eq!(p["errors"][0]["pointer"], pointer, "{body}: {p}");
        assert!(
            p["errors"][0]["detail"].as_str().unwrap().contains(detail),
            "{body}: {p}"
        );
    }
    assert_nothing_queued(&app).await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_query_parameters_are_400_and_values_speak_plainly() {
    let app = TestApp::spawn().await;
    let id = app.submit(&fast_spec()).await["id"]
        .as_str()
        .unwrap()
        .to_owned();
    app.wait_status(&id, "succeeded").await;
    let series = format!("/v1/jobs/{id}/results/bridge_displacement");
    // Unknown (a typo would otherwise silently give the default) or repeated.
    for path in [
        "/v1/jobs?limt=5".to_owned(),
        format!("/v1/jobs/{id}?verbose=1"),
        format!("/v1/jobs/{id}/results?x=1"),
        format!("/v1/jobs/{id}/envelopes?x=1"),
        format!("{series}?evry=10"),
        format!("{series}?every=1&every=2"),
        format!("/v1/jobs/{id}/plots/bridge_displacement.svg?colums=0"),
    ] {
        let p = expect_problem(app.get(&path).await, 400).await;
        assert_eq!(p["type"], "urn:tbis:problem:malformed-query", "{path}: {p}");
    }
    let p = expect_problem(app.get(&format!("{series}?evry=10")).await, 400).await;
    assert_eq!(
        p["detail"],
        "unknown query parameter \"evry\": this resource takes format, every, from, to"
    );
    let resp = app
        .client
        .delete(app.url(&format!("/v1/jobs/{id}?force=1")))
        .send()
        .await
        .unwrap();
    expect_problem(resp, 400).await;
    // A value that does not parse says which parameter needs what.
    for (query, detail) in [
        ("every=ten", "every must be a whole number"),
        ("from=abc", "from must be a finite number, got \"abc\""),
        ("format=xml", "format must be one of json, csv, got \"xml\""),
    ] {
        let p = expect_problem(app.get(&format!("{series}?{query}")).await, 422).await;
        let text = p["detail"].as_str().unwrap();
        assert!(text.contains(detail), "{query}: {p}");
        assert!(!text.contains("invalid digit"), "{query}: {p}");
    }
    // format in any case.
    let resp = app.get(&format!("{series}?format=CSV&every=5")).await;
    assert_eq!(resp.status(), 200);
    assert!(
        resp.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    // An unknown series lists the ones there are.
    let p = expect_problem(
        app.get(&format!("/v1/jobs/{id}/results/bridge_displacment"))
            .await,
        404,
    )
    .await;
    let index: Value = app
        .get(&format!("/v1/jobs/{id}/results"))
        .await
        .json()
        .await
        .unwrap();
    let names: Vec<&str> = index["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(names.len() >= 2, "{index}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .ends_with(&format!("its series are {}", names.join(", "))),
        "{p}"
    );
    app.shutdown().await;
}
