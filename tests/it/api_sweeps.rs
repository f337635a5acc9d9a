//! Sweeps over HTTP with the built binary on a SQLite file: two workers
//! share one, its report agrees with its own rows and with its kept run,
//! a cancel stops every run, and a `kill -9` loses only the runs in flight.

use std::collections::BTreeSet;

use reqwest::Client;
use serde_json::{Value, json};

use crate::common::{
    Process, TestApp, eventually, expect_problem, fast_spec, get_json, job, postgres_database,
    serve_api_only, serve_on_sqlite, submit,
};

/// HSLM-A1 and A2 over a coarse beam, `speeds` km/h apart from 250: `2 *
/// speeds` runs and two static crawls. On the direct solver a run takes
/// tens of milliseconds, long enough to share, cancel and kill a sweep
/// mid-way; on the modal one about a millisecond.
fn sweep_spec(speeds: usize, step: f64, solver: &str) -> Value {
    json!({
        "name": "sweep test",
        "bridge": {"model": "beam", "beam": {"elements_per_span": 16}, "damping_ratio": 0.01},
        "irregularity": {"kind": "none"},
        "analysis": {"solver": solver},
        "sweep": {
            "trains": [{"kind": "preset", "name": "HSLM-A1"}, {"kind": "preset", "name": "HSLM-A2"}],
            "speeds_kmh": {"from": 250, "to": 250.0 + step * (speeds - 1) as f64, "step": step}
        },
        "design": {"track": "ballasted", "line_speed_kmh": 250}
    })
}

fn peak(values: &Value) -> f64 {
    values
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().abs())
        .fold(0.0, f64::max)
}

/// The largest value of the kept run's history over its probes is its
/// row's `field`, to `tolerance` relative.
fn assert_peak_is_the_rows(series: &Value, row: &Value, field: &str, tolerance: f64) {
    let history_peak = series["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| peak(&c["values"]))
        .fold(0.0, f64::max);
    let stored = row[field].as_f64().unwrap();
    assert!(
        (history_peak - stored).abs() <= tolerance * stored,
        "{history_peak} vs {stored}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_workers_share_a_sweep_and_its_report_agrees_with_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let server = serve_on_sqlite(&dir.path().join("t.db"), 2);
    let addr = server.addr().await;
    let client = Client::new();
    let base = format!("http://{addr}");

    let queued = submit(&client, addr, &sweep_spec(6, 10.0, "direct")).await;
    assert_eq!(
        queued["sweep"],
        json!({"runs": 14, "runs_done": 0, "eta_seconds": null}),
        "{queued}"
    );
    let id = queued["id"].as_str().unwrap().to_owned();
    let done = eventually("the sweep succeeded", || {
        let (client, id) = (client.clone(), id.clone());
        async move {
            let j = job(&client, addr, &id).await;
            assert!(j["status"] != "failed" && j["status"] != "cancelled", "{j}");
            (j["status"] == "succeeded").then_some(j)
        }
    })
    .await;
    assert_eq!(
        done["sweep"],
        json!({"runs": 14, "runs_done": 14, "eta_seconds": null})
    );
    assert_eq!(done["progress"], 1.0);

    // Both workers ran tasks of it (14 runs are two tasks of 8 and 6).
    let tasks: Vec<String> = server
        .lines()
        .into_iter()
        .filter(|l| l.contains("sweep task started") && l.contains(&id))
        .collect();
    assert_eq!(tasks.len(), 2, "{tasks:#?}");
    assert!(
        tasks.iter().any(|l| l.contains("worker{worker=0}")),
        "{tasks:#?}"
    );
    assert!(
        tasks.iter().any(|l| l.contains("worker{worker=1}")),
        "{tasks:#?}"
    );

    let report = get_json(&client, format!("{base}/v1/jobs/{id}/sweep")).await;
    assert_eq!(
        (report["runs"].as_u64(), report["runs_done"].as_u64()),
        (Some(14), Some(14))
    );
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    for row in rows {
        assert!(row["max_deck_twist"].is_null() && row["min_contact_force"].is_null());
        let phi = row["dynamic_factor"]
            .as_f64()
            .expect("every static crawl is done");
        assert!(phi.is_finite() && phi > -1.0, "{row}");
    }
    // The envelope is the largest row at each speed.
    let envelope = report["envelope"].as_array().unwrap();
    assert_eq!(envelope.len(), 6);
    for e in envelope {
        let at: Vec<&Value> = rows
            .iter()
            .filter(|r| r["speed_kmh"] == e["speed_kmh"])
            .collect();
        assert_eq!(at.len(), 2);
        for q in [
            "max_deck_displacement",
            "max_deck_acceleration",
            "dynamic_factor",
        ] {
            let max = at
                .iter()
                .map(|r| r[q].as_f64().unwrap())
                .fold(f64::MIN, f64::max);
            assert_eq!(e[q].as_f64().unwrap(), max, "{q} at {}", e["speed_kmh"]);
        }
    }
    // The deck-acceleration verdict is the largest row against 3.5 m/s^2.
    let checks = report["checks"].as_array().unwrap();
    let deck = checks
        .iter()
        .find(|c| c["check"] == "deck_acceleration")
        .unwrap();
    let worst = rows
        .iter()
        .max_by(|a, b| {
            let q = |r: &Value| r["max_deck_acceleration"].as_f64().unwrap();
            q(a).total_cmp(&q(b))
        })
        .unwrap();
    assert_eq!(deck["value"], worst["max_deck_acceleration"]);
    assert_eq!(
        (&deck["train"], &deck["speed_kmh"]),
        (&worst["train"], &worst["speed_kmh"])
    );
    assert_eq!(deck["limit"], 3.5);
    assert_eq!(deck["passed"], deck["value"].as_f64().unwrap() <= 3.5);

    // The job's results are the run that decided, rerun with every output:
    // its displacement peak over the probes is that row's.
    let kept = &report["results_run"];
    let decided = checks
        .iter()
        .find(|c| c["passed"] == false && c["train"].is_string())
        .unwrap_or(deck);
    assert_eq!(
        (&kept["train"], &kept["speed_kmh"]),
        (&decided["train"], &decided["speed_kmh"])
    );
    let row = rows
        .iter()
        .find(|r| r["train"] == kept["train"] && r["speed_kmh"] == kept["speed_kmh"])
        .unwrap();
    let series = get_json(
        &client,
        format!("{base}/v1/jobs/{id}/results/bridge_displacement"),
    )
    .await;
    assert_peak_is_the_rows(&series, row, "max_deck_displacement", 1e-12);

    // Resonance speeds v_i = n0 D / i inside 250..300 km/h, n0 from the kept run.
    let index = get_json(&client, format!("{base}/v1/jobs/{id}/results")).await;
    // Every run of the process shares its prepared deck, the rerun too.
    assert_eq!(index["timing"]["bridge"], "reused", "{}", index["timing"]);
    let n0 = index["frequencies_hz"][0].as_f64().unwrap();
    let mut expected = Vec::new();
    for (train, d) in [("HSLM-A1", 18.0), ("HSLM-A2", 19.0)] {
        for i in 1..=4 {
            let v = n0 * d / i as f64 * 3.6;
            if (250.0..=300.0).contains(&v) {
                expected.push((train.to_owned(), i, v));
            }
        }
    }
    let listed: Vec<(String, u64, f64)> = report["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["train"].as_str().unwrap().to_owned(),
                r["i"].as_u64().unwrap(),
                r["speed_kmh"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(listed.len(), expected.len(), "{listed:?} vs {expected:?}");
    for ((t, i, v), (et, ei, ev)) in listed.iter().zip(&expected) {
        assert_eq!((t, *i), (et, *ei as u64));
        assert!((v - ev).abs() < 1e-9 * ev, "{v} vs {ev}");
    }

    // The design summary: n0 of the deck, a dynamic analysis required above
    // 200 km/h, the enhancement at the largest dynamic factor of the rows.
    let design = &report["design"];
    assert_eq!(design["n0_hz"].as_f64(), Some(n0));
    assert_eq!(design["dynamic_analysis"]["reason"], "required_by_speed");
    let allowance = design["irregularity_allowance"]["value"].as_f64().unwrap();
    let largest = rows
        .iter()
        .map(|r| r["dynamic_factor"].as_f64().unwrap())
        .fold(f64::MIN, f64::max);
    let enhancement = design["dynamic_enhancement"]["value"].as_f64().unwrap();
    assert!((enhancement - (1.0 + largest + allowance / 2.0)).abs() < 1e-12);
    assert!(design["comfort"].is_null(), "no sprung train: {design}");

    // The plot: a curve per train over the envelope, the check's limit.
    let plot = client
        .get(format!(
            "{base}/v1/jobs/{id}/plots/sweep.svg?quantity=max_deck_acceleration"
        ))
        .send()
        .await
        .unwrap();
    assert_eq!(plot.headers()["content-type"], "image/svg+xml");
    let plot = plot.text().await.unwrap();
    let doc = roxmltree::Document::parse(&plot).unwrap();
    let labels: Vec<&str> = doc
        .descendants()
        .filter(|n| {
            n.has_tag_name("path") && n.attribute("class").is_some_and(|c| c.contains("series"))
        })
        .filter_map(|n| n.attribute("data-label"))
        .collect();
    assert_eq!(labels, ["envelope", "HSLM-A1", "HSLM-A2"], "{plot}");
    let limit = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("limit"))
        .expect("a limit line");
    assert_eq!(limit.attribute("data-value"), Some("3.5"));
    let unknown = client
        .get(format!(
            "{base}/v1/jobs/{id}/plots/sweep.svg?quantity=speed"
        ))
        .send()
        .await
        .unwrap();
    expect_problem(unknown, 422).await;
    let twist = client
        .get(format!(
            "{base}/v1/jobs/{id}/plots/sweep.svg?quantity=max_deck_twist"
        ))
        .send()
        .await
        .unwrap();
    expect_problem(twist, 422).await;

    // The rows as CSV: a header and one line per row, in the same order.
    let csv = client
        .get(format!("{base}/v1/jobs/{id}/sweep?format=csv"))
        .send()
        .await
        .unwrap();
    assert_eq!(csv.headers()["content-type"], "text/csv; charset=utf-8");
    let csv = csv.text().await.unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 13);
    assert!(lines[0].starts_with("train,speed_kmh,max_deck_displacement,"));
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(first[0], rows[0]["train"]);
    assert_eq!(
        first[1].parse::<f64>().unwrap(),
        rows[0]["speed_kmh"].as_f64().unwrap()
    );
    assert_eq!(
        first[2].parse::<f64>().unwrap(),
        rows[0]["max_deck_displacement"].as_f64().unwrap()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancelled_sweep_stops_every_run() {
    let app = TestApp::spawn_with(2).await;
    let queued = app.submit(&sweep_spec(40, 1.0, "direct")).await;
    let id = queued["id"].as_str().unwrap().to_owned();
    app.wait_for(&id, "some runs done", |j| {
        j["sweep"]["runs_done"].as_u64() >= Some(2)
    })
    .await;
    let resp = app
        .post_json(&format!("/v1/jobs/{id}/cancel"), &json!({}))
        .await;
    assert_eq!(resp.status(), 202);
    let cancelled: Value = resp.json().await.unwrap();
    assert_eq!(cancelled["status"], "cancelled", "{cancelled}");
    // Both running tasks hear it within a heartbeat and store nothing more.
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    let then = app.job(&id).await;
    tokio::time::sleep(std::time::Duration::from_millis(1000)).await;
    let later = app.job(&id).await;
    assert_eq!(then["sweep"], later["sweep"]);
    assert!(
        later["sweep"]["runs_done"].as_u64().unwrap() < 82,
        "{later}"
    );
    let health: Value = app.get("/healthz").await.json().await.unwrap();
    assert_eq!(
        health["queue"],
        json!({"queued": 0, "running": 0}),
        "{health}"
    );
    // The rows done so far still make a report; a single run has none.
    let partial: Value = app
        .get(&format!("/v1/jobs/{id}/sweep"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(partial["runs_done"], later["sweep"]["runs_done"]);
    assert!(partial["results_run"].is_null());
    let single = app.submit(&fast_spec()).await;
    let single = single["id"].as_str().unwrap();
    expect_problem(app.get(&format!("/v1/jobs/{single}/sweep")).await, 404).await;
    app.shutdown().await;
}

/// On the modal solver the rows and the kept run's histories both come from
/// the exact modal recursion: its peaks are its row's, and every row's
/// dynamic increment `φ'_dyn = w / y_stat - 1` comes from one static peak
/// `y_stat` per train.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_modal_sweep_keeps_the_deciding_run_that_its_row_reports() {
    let app = TestApp::spawn_with(2).await;
    let queued = app.submit(&sweep_spec(6, 10.0, "modal")).await;
    let id = queued["id"].as_str().unwrap().to_owned();
    app.wait_status(&id, "succeeded").await;
    let report: Value = app
        .get(&format!("/v1/jobs/{id}/sweep"))
        .await
        .json()
        .await
        .unwrap();
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 12, "{report}");
    for train in ["HSLM-A1", "HSLM-A2"] {
        let statics: Vec<f64> = rows
            .iter()
            .filter(|r| r["train"] == train)
            .map(|r| {
                let phi = r["dynamic_factor"].as_f64().unwrap();
                r["max_deck_displacement"].as_f64().unwrap() / (1.0 + phi)
            })
            .collect();
        assert_eq!(statics.len(), 6);
        assert!(
            statics
                .iter()
                .all(|s| (s - statics[0]).abs() <= 1e-12 * statics[0]),
            "{train}: {statics:?}"
        );
    }
    let kept = &report["results_run"];
    let row = rows
        .iter()
        .find(|r| r["train"] == kept["train"] && r["speed_kmh"] == kept["speed_kmh"])
        .unwrap();
    // The kept run is the row's own computation (the modal recursion), its
    // accelerations in the row's EN band.
    for (name, field) in [
        ("bridge_displacement", "max_deck_displacement"),
        ("bridge_acceleration", "max_deck_acceleration"),
    ] {
        let series: Value = app
            .get(&format!("/v1/jobs/{id}/results/{name}"))
            .await
            .json()
            .await
            .unwrap();
        assert_peak_is_the_rows(&series, row, field, 1e-12);
    }
    app.shutdown().await;
}

/// Runs stored by a process, from its `sweep run stored` debug lines.
fn stored_runs(process: &Process, id: &str) -> Vec<u64> {
    process
        .lines()
        .iter()
        .filter(|l| l.contains("sweep run stored") && l.contains(id))
        .filter_map(|l| l.split("run=").nth(1))
        .map(|r| r.trim().parse().unwrap())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweep_survives_kill_9_without_losing_or_repeating_a_finished_run() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("t.db");
    let mut first = serve_on_sqlite(&db, 1);
    let addr = first.addr().await;
    let client = Client::new();
    let queued = submit(&client, addr, &sweep_spec(20, 2.0, "direct")).await;
    let id = queued["id"].as_str().unwrap().to_owned();
    eventually("some runs stored", || {
        let runs = stored_runs(&first, &id).len();
        async move { (runs >= 3).then_some(()) }
    })
    .await;
    first.kill();
    let before = stored_runs(&first, &id);

    let second = serve_on_sqlite(&db, 1);
    let addr = second.addr().await;
    let after_kill = job(&client, addr, &id).await;
    assert_eq!(
        after_kill["sweep"]["runs_done"].as_u64().unwrap(),
        before.len() as u64
    );
    eventually("the sweep succeeded after the restart", || {
        let (client, id) = (client.clone(), id.clone());
        async move { (job(&client, addr, &id).await["status"] == "succeeded").then_some(()) }
    })
    .await;
    let after = stored_runs(&second, &id);
    let (a, b): (BTreeSet<u64>, BTreeSet<u64>) = (
        before.iter().copied().collect(),
        after.iter().copied().collect(),
    );
    assert_eq!(a.len(), before.len(), "no run stored twice before the kill");
    assert_eq!(b.len(), after.len(), "no run stored twice after it");
    assert!(
        a.is_disjoint(&b),
        "finished runs were recomputed: {a:?} and {b:?}"
    );
    assert_eq!(a.union(&b).count(), 42, "every run stored once");
    let report = get_json(&client, format!("http://{addr}/v1/jobs/{id}/sweep")).await;
    assert_eq!(report["rows"].as_array().unwrap().len(), 40);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn worker_processes_on_postgres_share_a_sweep() {
    let Some(url) = postgres_database("worker_processes_on_postgres_share_a_sweep").await else {
        return;
    };
    let api = serve_api_only(&url);
    let addr = api.addr().await;
    let workers: Vec<Process> = (0..2)
        .map(|_| {
            Process::spawn(&[
                "worker",
                "--workers",
                "1",
                "--poll-interval-ms",
                "200",
                "--database-url",
                &url,
            ])
        })
        .collect();
    let client = Client::new();
    let queued = submit(&client, addr, &sweep_spec(6, 10.0, "direct")).await;
    let id = queued["id"].as_str().unwrap().to_owned();
    eventually("the sweep succeeded", || {
        let (client, id) = (client.clone(), id.clone());
        async move { (job(&client, addr, &id).await["status"] == "succeeded").then_some(()) }
    })
    .await;
    let stored: Vec<Vec<u64>> = workers.iter().map(|w| stored_runs(w, &id)).collect();
    assert!(
        stored.iter().all(|runs| !runs.is_empty()),
        "each process ran part of the sweep: {stored:?}"
    );
    let all: BTreeSet<u64> = stored.iter().flatten().copied().collect();
    assert_eq!(all.len(), 14, "every run once: {stored:?}");
    assert_eq!(stored.iter().map(Vec::len).sum::<usize>(), 14);
    let report = get_json(&client, format!("http://{addr}/v1/jobs/{id}/sweep")).await;
    assert_eq!(report["rows"].as_array().unwrap().len(), 12);
    assert!(report["results_run"]["train"].is_string(), "{report}");
}
