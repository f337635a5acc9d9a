//! Nothing accepted is lost: the `tbis` binary as a child process, killed
//! with SIGKILL mid-job or stopped with SIGTERM, then restarted on the same
//! database. A killed process's job runs again once its lease (2 s here)
//! has expired.

use std::net::SocketAddr;
use std::process::Command;

use crate::common::{
    eventually, fast_spec, get_json, long_spec, serve_on_sqlite, submit, wait_for,
};
use reqwest::Client;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_survives_kill_9_and_earlier_results_stay_intact() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tbis.db");
    let client = Client::new();

    let mut child = serve_on_sqlite(&db, 1);
    let addr = child.addr().await;
    let done = submit(&client, addr, &fast_spec()).await;
    let done_id = done["id"].as_str().unwrap().to_owned();
    wait_for(&client, addr, &done_id, "succeeded", |j| {
        j["status"] == "succeeded"
    })
    .await;
    let series_url = |a: SocketAddr| format!("http://{a}/v1/jobs/{done_id}/results/contact_force");
    let before = get_json(&client, series_url(addr)).await;
    let envelopes_before = get_json(
        &client,
        format!("http://{addr}/v1/jobs/{done_id}/envelopes"),
    )
    .await;

    let long = submit(&client, addr, &long_spec()).await;
    let long_id = long["id"].as_str().unwrap().to_owned();
    wait_for(&client, addr, &long_id, "running with progress", |j| {
        j["status"] == "running" && j["progress"].as_f64().unwrap() > 0.0
    })
    .await;
    child.kill(); // SIGKILL

    let child = serve_on_sqlite(&db, 1);
    let addr = child.addr().await;
    let job = wait_for(&client, addr, &long_id, "succeeded", |j| {
        j["status"] == "succeeded"
    })
    .await;
    assert_eq!(job["attempts"], 2, "{job}");
    assert_eq!(job["progress"], 1.0);
    assert_eq!(get_json(&client, series_url(addr)).await, before);
    assert_eq!(
        get_json(
            &client,
            format!("http://{addr}/v1/jobs/{done_id}/envelopes")
        )
        .await,
        envelopes_before
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_gives_running_jobs_back_to_the_queue() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tbis.db");
    let client = Client::new();

    let mut child = serve_on_sqlite(&db, 1);
    let addr = child.addr().await;
    let long = submit(&client, addr, &long_spec()).await;
    let id = long["id"].as_str().unwrap().to_owned();
    wait_for(&client, addr, &id, "running", |j| j["status"] == "running").await;
    let term = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(term.success());
    let exit = eventually("tbis exits", || {
        let status = child.try_wait();
        async move { status }
    })
    .await;
    assert!(exit.success(), "exit status {exit:?}");

    // Restarted with no workers: the job is queued again, its interrupted
    // attempt not counted.
    let child = serve_on_sqlite(&db, 0);
    let addr = child.addr().await;
    let job = get_json(&client, format!("http://{addr}/v1/jobs/{id}")).await;
    assert_eq!(job["status"], "queued", "{job}");
    assert_eq!(job["attempts"], 0, "{job}");
    assert_eq!(job["progress"], 0.0);
}
