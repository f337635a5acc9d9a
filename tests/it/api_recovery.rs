//! Nothing accepted is lost: the `tbis` binary as a child process, killed
//! with SIGKILL mid-job or stopped with SIGTERM, then restarted on the same
//! database. A killed process's job runs again once its lease (2 s here)
//! has expired.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use crate::common::{eventually, fast_spec, long_spec, submit, wait_for};
use reqwest::Client;
use serde_json::Value;

/// `tbis serve` on a free loopback port; returns once it listens.
fn start(db: &Path, workers: u32) -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tbis"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--workers",
            &workers.to_string(),
            "--lease-seconds",
            "2",
        ])
        .arg("--database-url")
        .arg(format!("sqlite://{}", db.display()))
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn tbis");
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut tx = Some(tx);
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(addr) = line
                .split("addr=")
                .nth(1)
                .filter(|_| line.contains("listening"))
            {
                let addr: SocketAddr = addr.split_whitespace().next().unwrap().parse().unwrap();
                if let Some(tx) = tx.take() {
                    let _ = tx.send(addr);
                }
            }
            // Keep draining so the child never blocks on a full pipe.
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("tbis listens");
    (child, addr)
}

async fn get_json(client: &Client, url: String) -> Value {
    let resp = client.get(&url).send().await.unwrap();
    assert_eq!(resp.status(), 200, "{url}");
    resp.json().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_survives_kill_9_and_earlier_results_stay_intact() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tbis.db");
    let client = Client::new();

    let (mut child, addr) = start(&db, 1);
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
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    let (mut child, addr) = start(&db, 1);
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
    child.kill().unwrap();
    child.wait().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_gives_running_jobs_back_to_the_queue() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tbis.db");
    let client = Client::new();

    let (mut child, addr) = start(&db, 1);
    let long = submit(&client, addr, &long_spec()).await;
    let id = long["id"].as_str().unwrap().to_owned();
    wait_for(&client, addr, &id, "running", |j| j["status"] == "running").await;
    let term = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(term.success());
    let exit = eventually("tbis exits", || {
        let status = child.try_wait().unwrap();
        async move { status }
    })
    .await;
    assert!(exit.success(), "exit status {exit:?}");

    // Restarted with no workers: the job is queued again, its interrupted
    // attempt not counted.
    let (mut child, addr) = start(&db, 0);
    let job = get_json(&client, format!("http://{addr}/v1/jobs/{id}")).await;
    assert_eq!(job["status"], "queued", "{job}");
    assert_eq!(job["attempts"], 0, "{job}");
    assert_eq!(job["progress"], 0.0);
    child.kill().unwrap();
    child.wait().unwrap();
}
