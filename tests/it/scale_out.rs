//! Scale-out on PostgreSQL with the built binary: one API process
//! (`serve --workers 0`) and three `tbis worker` processes of one slot each,
//! 30 jobs (27 short, 3 of several seconds), one worker killed with SIGKILL
//! in the middle of the longest job once the others are done (so a free
//! worker is waiting for it). Every job succeeds, the killed job runs
//! again soon after its 2 s lease expires, no job's results are written
//! twice, and never more jobs run than there are slots.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicI64, Ordering};
use std::time::Duration;

use crate::common::{
    Process, eventually, fast_spec, job, long_spec, postgres_database, read_events, serve_api_only,
    submit,
};
use reqwest::Client;
use serde_json::Value;

const LEASE_SECONDS: u64 = 2;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_workers_survive_a_kill_9_without_losing_or_repeating_work() {
    let Some(url) = postgres_database("scale_out").await else {
        return;
    };
    let client = Client::new();
    let api = serve_api_only(&url);
    let addr = api.addr().await;
    let lease = LEASE_SECONDS.to_string();
    let mut workers: Vec<Process> = (0..3)
        .map(|_| {
            Process::spawn(&[
                "worker",
                "--workers",
                "1",
                "--lease-seconds",
                &lease,
                "--poll-interval-ms",
                "200",
                "--database-url",
                &url,
            ])
        })
        .collect();

    // Never more running than slots, sampled while everything happens.
    let most_running = Arc::new(AtomicI64::new(0));
    let sampler = {
        let (client, most) = (client.clone(), Arc::clone(&most_running));
        tokio::spawn(async move {
            loop {
                if let Ok(resp) = client.get(format!("http://{addr}/healthz")).send().await
                    && let Ok(h) = resp.json::<Value>().await
                {
                    let running = h["queue"]["running"].as_i64().unwrap_or(0);
                    most.fetch_max(running, Ordering::Relaxed);
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        })
    };

    // The first job is the longest: its worker is killed once every other
    // job has finished, so the survivors are idle when its lease expires.
    let mut longest = long_spec();
    longest["analysis"]["lead_in"] = 1900.into();
    longest["analysis"]["lead_out"] = 1900.into();
    let mut medium = long_spec();
    medium["analysis"]["lead_in"] = 400.into();
    medium["analysis"]["lead_out"] = 400.into();
    let mut ids = Vec::new();
    let mut long_ids = Vec::new();
    for n in 0..30 {
        let spec = match n {
            0 => longest.clone(),
            10 | 20 => medium.clone(),
            _ => fast_spec(),
        };
        let id = submit(&client, addr, &spec).await["id"]
            .as_str()
            .unwrap()
            .to_owned();
        if n % 10 == 0 {
            long_ids.push(id.clone());
        }
        ids.push(id);
    }
    // The events of the first long job, read from the API process while a
    // worker process runs it.
    let events = tokio::spawn(read_events(
        client
            .get(format!("http://{addr}/v1/jobs/{}/events", long_ids[0]))
            .send()
            .await
            .unwrap(),
        |_| {},
    ));

    // Kill the worker of the longest job in the middle of it.
    let killed_job = long_ids[0].clone();
    let victim = eventually("the others done, the longest under way", || {
        let victim = workers
            .iter()
            .position(|w| w.jobs_logged("job started").contains(&killed_job));
        let (client, ids, killed_job) = (client.clone(), ids.clone(), killed_job.clone());
        async move {
            for id in ids.iter().filter(|id| **id != killed_job) {
                if job(&client, addr, id).await["status"] != "succeeded" {
                    return None;
                }
            }
            let j = job(&client, addr, &killed_job).await;
            let progress = j["progress"].as_f64().unwrap();
            assert!(
                j["status"] == "running" && progress < 0.95,
                "too late to kill: {j}"
            );
            victim
        }
    })
    .await;
    workers[victim].kill();
    let killed_at = chrono::Utc::now();

    for id in &ids {
        let done = eventually("every job finished", || {
            let client = client.clone();
            async move {
                let j = job(&client, addr, id).await;
                ["succeeded", "failed", "cancelled"]
                    .contains(&j["status"].as_str().unwrap())
                    .then_some(j)
            }
        })
        .await;
        assert_eq!(done["status"], "succeeded", "{done}");
    }
    sampler.abort();

    // The killed job ran again, on another worker, soon after its lease
    // expired (within a poll interval and a second of slack), and not
    // before: the last heartbeat came at most lease/4 before the kill.
    let again = job(&client, addr, &killed_job).await;
    assert_eq!(again["attempts"], 2, "{again}");
    let restarted: chrono::DateTime<chrono::Utc> =
        again["started_at"].as_str().unwrap().parse().unwrap();
    let delay = (restarted - killed_at).to_std().unwrap_or_default();
    let lease = Duration::from_secs(LEASE_SECONDS);
    assert!(
        delay >= lease * 3 / 4 - Duration::from_millis(100)
            && delay <= lease + Duration::from_millis(1200),
        "restarted {delay:?} after the kill, with a lease of {lease:?}"
    );
    let survivors: Vec<&Process> = workers
        .iter()
        .enumerate()
        .filter(|(n, _)| *n != victim)
        .map(|(_, w)| w)
        .collect();
    assert!(
        survivors
            .iter()
            .any(|w| w.jobs_logged("job started").contains(&killed_job))
    );

    // Each job's results were written exactly once, by exactly one worker.
    let mut written: HashMap<String, usize> = HashMap::new();
    for w in &workers {
        for id in w.jobs_logged("job succeeded") {
            *written.entry(id).or_default() += 1;
        }
    }
    for id in &ids {
        assert_eq!(written.get(id), Some(&1), "job {id} written {written:?}");
    }
    assert_eq!(written.len(), ids.len());
    assert!(
        most_running.load(Ordering::Relaxed) <= 3,
        "{} jobs running at once on 3 slots",
        most_running.load(Ordering::Relaxed)
    );

    let events = events.await.unwrap();
    let last = events.last().expect("events of the long job");
    assert_eq!(
        (last.event.as_str(), &last.data["status"]),
        ("status", &Value::from("succeeded"))
    );
    assert!(events.iter().any(|e| e.data["status"] == "running"));
}
