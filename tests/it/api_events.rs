//! `GET /v1/jobs/{id}/events`: live progress of a real run, its end, and
//! `Last-Event-ID` (SQLite, in-process server). The same stream across
//! processes on PostgreSQL is in `scale_out.rs`.

use std::time::{Duration, Instant};

use crate::common::{TestApp, expect_problem, fast_spec, long_spec, read_events};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stream_shows_rising_progress_and_ends_with_succeeded() {
    let app = TestApp::spawn_with(1).await;
    // Long enough (several seconds here, a second or more on a 3x faster
    // machine) for the 250 ms progress writes and polls to show it moving.
    let mut spec = long_spec();
    spec["bridge"]["beam"]["elements_per_span"] = 64.into();
    spec["analysis"]["lead_in"] = 1900.into();
    spec["analysis"]["lead_out"] = 1900.into();
    let job = app.submit(&spec).await;
    let id = job["id"].as_str().unwrap();
    let resp = app.get(&format!("/v1/jobs/{id}/events")).await;
    let events = read_events(resp, |_| {}).await;

    let (last, progress) = events.split_last().expect("events");
    assert_eq!(last.event, "status", "{events:?}");
    assert_eq!(last.data["status"], "succeeded");
    assert_eq!(last.data["progress"], 1.0);
    assert!(progress.iter().all(|e| e.event == "progress"), "{events:?}");
    // Within the running attempt progress never falls, and the stream shows it
    // moving (several distinct values strictly between 0 and 1).
    let running: Vec<f64> = progress
        .iter()
        .filter(|e| e.data["status"] == "running")
        .map(|e| e.data["progress"].as_f64().unwrap())
        .collect();
    assert!(running.windows(2).all(|w| w[0] < w[1]), "{running:?}");
    let between = running.iter().filter(|p| **p > 0.0 && **p < 1.0).count();
    assert!(between >= 3, "{running:?}");
    // Ids rise.
    let ids: Vec<i64> = events
        .iter()
        .map(|e| e.id.as_deref().unwrap().parse().unwrap())
        .collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "{ids:?}");

    // A client that saw the final event and reconnects gets nothing more.
    let again = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/events")))
        .header("last-event-id", ids.last().unwrap().to_string())
        .send()
        .await
        .unwrap();
    assert!(read_events(again, |_| {}).await.is_empty());
    // One that saw an earlier event gets the final one.
    let again = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/events")))
        .header("last-event-id", ids[0].to_string())
        .send()
        .await
        .unwrap();
    let rest = read_events(again, |_| {}).await;
    assert_eq!(rest.len(), 1, "{rest:?}");
    assert_eq!(rest[0].data["status"], "succeeded");
    app.shutdown().await;
}

/// A status change made in this process reaches the stream at once, not
/// at the stream's next read of the store (every 250 ms, the first one
/// 250 ms after the stream opened: 200 ms after the cancel below).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_in_this_process_reaches_the_stream_at_once() {
    let app = TestApp::spawn_with(0).await;
    let job = app.submit(&fast_spec()).await;
    let id = job["id"].as_str().unwrap().to_owned();
    let resp = app.get(&format!("/v1/jobs/{id}/events")).await;
    let reader = tokio::spawn(async move {
        let mut received = Vec::new();
        read_events(resp, |e| received.push((e.clone(), Instant::now()))).await;
        received
    });
    tokio::time::sleep(Duration::from_millis(50)).await;
    let cancelled = Instant::now();
    let resp = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &serde_json::json!({}))
        .await;
    assert_eq!(resp.status(), 202);
    let received = reader.await.unwrap();
    let (last, at) = received.last().expect("events");
    assert_eq!(last.event, "status", "{received:?}");
    assert_eq!(last.data["status"], "cancelled");
    let latency = at.duration_since(cancelled);
    assert!(latency < Duration::from_millis(100), "{latency:?}");
    app.shutdown().await;
}

#[tokio::test]
async fn a_finished_job_streams_its_status_and_an_unknown_one_is_404() {
    let app = TestApp::spawn_with(1).await;
    let job = app.submit(&fast_spec()).await;
    let id = job["id"].as_str().unwrap();
    app.wait_status(id, "succeeded").await;
    let events = read_events(app.get(&format!("/v1/jobs/{id}/events")).await, |_| {}).await;
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].event, "status");
    assert_eq!(events[0].data["status"], "succeeded");
    expect_problem(
        app.get("/v1/jobs/00000000-0000-4000-8000-000000000000/events")
            .await,
        404,
    )
    .await;
    app.shutdown().await;
}

#[tokio::test]
async fn healthz_reports_the_database_size_and_the_queue() {
    let app = TestApp::spawn_with(0).await;
    for _ in 0..2 {
        app.submit(&fast_spec()).await;
    }
    let health: serde_json::Value = app.get("/healthz").await.json().await.unwrap();
    assert_eq!(health["status"], "ok");
    assert_eq!(health["database"]["backend"], "sqlite");
    // An SQLite database of four tables and five indexes is several pages.
    assert!(
        health["database"]["size_bytes"].as_i64().unwrap() >= 4096,
        "{health}"
    );
    assert_eq!(health["queue"]["queued"], 2);
    assert_eq!(health["queue"]["running"], 0);
    app.shutdown().await;
}
