//! The life of a job over real HTTP: submit, run, results; the pool bound;
//! cancellation; listing.

use std::collections::HashSet;

use crate::common::{TestApp, expect_problem, fast_spec, long_spec};
use chrono::{DateTime, Utc};
use serde_json::Value;

/// Equal up to a few ulps (JSON floats parsed by serde_json).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

fn id_of(job: &Value) -> String {
    job["id"].as_str().unwrap().to_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_runs_from_submit_to_results() {
    let app = TestApp::spawn().await;
    let submitted = app.submit(&fast_spec()).await;
    let id = id_of(&submitted);
    assert!(
        ["queued", "running"].contains(&submitted["status"].as_str().unwrap()),
        "{submitted}"
    );
    assert_eq!(submitted["progress"], 0.0);
    assert!(submitted["error"].is_null());
    // The spec as run: defaults filled in.
    assert_eq!(submitted["spec"]["bridge"]["model"], "beam");
    assert_eq!(submitted["spec"]["bridge"]["beam"]["elements_per_span"], 16);
    assert!(
        submitted["spec"]["analysis"]["dt"].as_f64().unwrap() > 0.0,
        "{submitted}"
    );
    assert!(
        submitted["spec"]["train"]["cars"].is_array(),
        "defaults filled in: {submitted}"
    );

    let done = app.wait_status(&id, "succeeded").await;
    assert_eq!(done["progress"], 1.0);
    assert_eq!(done["attempts"], 1);
    let created: DateTime<Utc> = done["created_at"].as_str().unwrap().parse().unwrap();
    let started: DateTime<Utc> = done["started_at"].as_str().unwrap().parse().unwrap();
    let finished: DateTime<Utc> = done["finished_at"].as_str().unwrap().parse().unwrap();
    assert!(created <= started && started <= finished);

    let index: Value = app
        .get(&format!("/v1/jobs/{id}/results"))
        .await
        .json()
        .await
        .unwrap();
    let steps = index["steps"].as_u64().unwrap();
    assert!(steps > 10, "{index}");
    let names: Vec<&str> = index["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(names.contains(&"bridge_displacement"), "{index}");

    // One series as JSON: t and one column per probe, all the same length.
    let resp = app
        .get(&format!("/v1/jobs/{id}/results/bridge_displacement"))
        .await;
    assert_eq!(resp.status(), 200);
    let series: Value = resp.json().await.unwrap();
    assert_eq!(series["name"], "bridge_displacement");
    assert_eq!(series["unit"], "m");
    let t = series["t"].as_array().unwrap();
    let n = t.len();
    assert!(n > 10);
    let columns = series["columns"].as_array().unwrap();
    assert!(!columns.is_empty());
    for c in columns {
        assert_eq!(c["values"].as_array().unwrap().len(), n);
        assert!(c["label"].is_string());
    }
    // A beam under a train deflects downwards somewhere.
    let min = columns[0]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(min < 0.0, "no deflection: {min}");

    // CSV with every=10: header, then ceil(n / 10) rows, every 10th step.
    let resp = app
        .get(&format!(
            "/v1/jobs/{id}/results/bridge_displacement?format=csv&every=10"
        ))
        .await;
    assert_eq!(resp.status(), 200);
    assert!(
        resp.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let csv = resp.text().await.unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t");
    assert_eq!(header.len(), columns.len() + 1);
    assert_eq!(header[1], columns[0]["label"].as_str().unwrap());
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), n.div_ceil(10));
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        // The CSV text is exact; serde_json's float parsing may be 1 ulp off.
        assert!(
            close(row[0], t[10 * k].as_f64().unwrap()),
            "row {k} is step {}",
            10 * k
        );
        assert!(close(
            row[1],
            columns[0]["values"][10 * k].as_f64().unwrap()
        ));
    }

    // A time window: only from <= t <= to, in order (bounds between samples).
    let at = |i: usize| t[i].as_f64().unwrap();
    let (t0, t1) = (
        (at(n / 4 - 1) + at(n / 4)) / 2.0,
        (at(n / 2) + at(n / 2 + 1)) / 2.0,
    );
    let window: Value = app
        .get(&format!(
            "/v1/jobs/{id}/results/bridge_displacement?from={t0}&to={t1}"
        ))
        .await
        .json()
        .await
        .unwrap();
    let wt: Vec<f64> = window["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(wt.len(), n / 2 - n / 4 + 1);
    assert!(wt.iter().all(|&x| (t0..=t1).contains(&x)));
    assert_eq!(
        window["columns"][0]["values"].as_array().unwrap().len(),
        wt.len()
    );

    // Envelopes: one per probe, the minimum no larger than the maximum.
    let resp = app.get(&format!("/v1/jobs/{id}/envelopes")).await;
    assert_eq!(resp.status(), 200);
    let env: Value = resp.json().await.unwrap();
    let probes = env["probes"].as_array().unwrap();
    assert_eq!(probes.len(), columns.len());
    for p in probes {
        assert!(
            p["displacement"]["min"].as_f64().unwrap()
                <= p["displacement"]["max"].as_f64().unwrap()
        );
    }
    assert!(env["contact"]["min_force"].is_number());

    // Finished jobs can be deleted, with their results.
    assert_eq!(app.delete(&format!("/v1/jobs/{id}")).await.status(), 204);
    expect_problem(app.get(&format!("/v1/jobs/{id}")).await, 404).await;
    expect_problem(
        app.get(&format!("/v1/jobs/{id}/results/bridge_displacement"))
            .await,
        404,
    )
    .await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn never_more_jobs_run_than_workers() {
    const WORKERS: usize = 2;
    let app = TestApp::spawn_with(WORKERS as u16).await;
    let mut ids = Vec::new();
    for _ in 0..6 {
        ids.push(id_of(&app.submit(&fast_spec()).await));
    }
    // Sample the running set through the API while the queue drains...
    let mut max_seen = 0;
    let deadline = std::time::Instant::now() + crate::common::PATIENCE;
    loop {
        let list: Value = app
            .get("/v1/jobs?status=running&limit=100")
            .await
            .json()
            .await
            .unwrap();
        max_seen = max_seen.max(list["jobs"].as_array().unwrap().len());
        let done: Value = app
            .get("/v1/jobs?status=succeeded&limit=100")
            .await
            .json()
            .await
            .unwrap();
        if done["jobs"].as_array().unwrap().len() == ids.len() {
            break;
        }
        assert!(std::time::Instant::now() < deadline, "queue did not drain");
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    assert!(max_seen <= WORKERS, "saw {max_seen} running at once");
    // ...and check it exactly from the recorded intervals: at no instant
    // were more than WORKERS runs open.
    let mut events = Vec::new();
    for id in &ids {
        let j = app.job(id).await;
        assert_eq!(j["attempts"], 1);
        let start: DateTime<Utc> = j["started_at"].as_str().unwrap().parse().unwrap();
        let end: DateTime<Utc> = j["finished_at"].as_str().unwrap().parse().unwrap();
        events.push((start, 1));
        events.push((end, -1));
    }
    events.sort(); // at a tie an end (-1) sorts before a start (+1)
    let mut open = 0;
    for (_, d) in events {
        open += d;
        assert!(open <= WORKERS as i32, "{open} runs overlapped");
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_queued_job_is_cancelled_at_once() {
    let app = TestApp::spawn_with(0).await;
    let id = id_of(&app.submit(&fast_spec()).await);
    let resp = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let job: Value = resp.json().await.unwrap();
    assert_eq!(job["status"], "cancelled");
    assert!(job["finished_at"].is_string());
    // Cancelling again: it has finished.
    let again = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    expect_problem(again, 409).await;
    // Its results never existed.
    expect_problem(app.get(&format!("/v1/jobs/{id}/results")).await, 409).await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_job_stops_within_a_second_of_cancel() {
    let app = TestApp::spawn_with(1).await;
    let id = id_of(&app.submit(&long_spec()).await);
    app.wait_for(&id, "running with progress", |j| {
        j["status"] == "running" && j["progress"].as_f64().unwrap() > 0.0
    })
    .await;
    // A running job can be neither deleted nor read for results.
    expect_problem(app.delete(&format!("/v1/jobs/{id}")).await, 409).await;
    expect_problem(app.get(&format!("/v1/jobs/{id}/envelopes")).await, 409).await;

    let asked = std::time::Instant::now();
    let resp = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let job: Value = resp.json().await.unwrap();
    assert!(["running", "cancelled"].contains(&job["status"].as_str().unwrap()));
    let cancelled = app.wait_status(&id, "cancelled").await;
    let took = asked.elapsed();
    assert!(took.as_secs_f64() < 1.5, "cancel took {took:?}");
    assert!(cancelled["progress"].as_f64().unwrap() < 1.0);
    assert_eq!(cancelled["cancel_requested"], false);

    // The worker lives on: the next job runs.
    let next = id_of(&app.submit(&crate::common::fast_spec()).await);
    app.wait_status(&next, "succeeded").await;
    // A cancelled job can be deleted.
    assert_eq!(app.delete(&format!("/v1/jobs/{id}")).await.status(), 204);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lists_are_newest_first_and_paginate_with_a_cursor() {
    let app = TestApp::spawn_with(0).await;
    let mut ids = Vec::new();
    for i in 0..7 {
        let mut spec = fast_spec();
        spec["name"] = format!("job {i}").into();
        ids.push(id_of(&app.submit(&spec).await));
    }
    let cancelled = ids[2].clone();
    app.client
        .post(app.url(&format!("/v1/jobs/{cancelled}/cancel")))
        .send()
        .await
        .unwrap();

    let mut seen = Vec::new();
    let mut cursor: Option<String> = None;
    loop {
        let path = match &cursor {
            Some(c) => format!("/v1/jobs?limit=3&cursor={c}"),
            None => "/v1/jobs?limit=3".to_owned(),
        };
        let page: Value = app.get(&path).await.json().await.unwrap();
        let jobs = page["jobs"].as_array().unwrap();
        assert!(jobs.len() <= 3);
        for j in jobs {
            assert!(j.get("spec").is_none(), "list items leave out the spec");
            seen.push(id_of(j));
        }
        match page["next_cursor"].as_str() {
            Some(c) => cursor = Some(c.to_owned()),
            None => break,
        }
    }
    let newest_first: Vec<String> = ids.iter().rev().cloned().collect();
    assert_eq!(seen, newest_first);
    assert_eq!(seen.iter().collect::<HashSet<_>>().len(), 7);

    let queued: Value = app
        .get("/v1/jobs?status=queued")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(queued["jobs"].as_array().unwrap().len(), 6);
    assert!(queued["next_cursor"].is_null());
    let only: Value = app
        .get("/v1/jobs?status=cancelled")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(only["jobs"][0]["id"], cancelled.as_str());
    assert_eq!(only["jobs"][0]["name"], "job 2");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn implausible_values_run_with_warnings_the_job_and_results_share() {
    let app = TestApp::spawn().await;
    // A deck of steel-and-a-half stiffness (1e12 Pa) and a 0.5 m step at
    // 300 km/h (dt = 6e-3 s), coarser than a tenth of the period of the
    // deck's 30 Hz acceleration band.
    let mut spec = fast_spec();
    spec["bridge"]["youngs_modulus"] = 1e12.into();
    let submitted = app.submit(&spec).await;
    let id = id_of(&submitted);
    let pointers: Vec<&str> = submitted["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .map(|w| w["pointer"].as_str().unwrap())
        .collect();
    assert_eq!(
        pointers,
        ["/bridge/youngs_modulus", "/analysis/dt"],
        "{submitted}"
    );
    let done = app.wait_status(&id, "succeeded").await;
    assert_eq!(done["warnings"], submitted["warnings"]);
    let index: Value = app
        .get(&format!("/v1/jobs/{id}/results"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(index["warnings"], submitted["warnings"], "{index}");
    // List items leave them out, like the spec.
    let list: Value = app.get("/v1/jobs").await.json().await.unwrap();
    assert!(list["jobs"][0].get("warnings").is_none(), "{list}");

    // The paper's step on a plausible deck: none.
    let mut fine = fast_spec();
    fine["analysis"]["dx"] = 0.05.into();
    let job = app.submit(&fine).await;
    assert_eq!(job["warnings"], serde_json::json!([]), "{job}");
    app.shutdown().await;
}
