//! Test harness: a real server on 127.0.0.1 port 0 with a fresh SQLite file
//! per test, real HTTP through reqwest, the real solver. Waiting is polling
//! with a deadline, never a fixed sleep.

use std::future::Future;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use reqwest::{Client, Response, StatusCode};
use serde_json::{Value, json};
use tbis::app::Server;
use tbis::config::ServeConfig;
use tempfile::TempDir;

/// A small beam job that finishes in well under a second.
pub fn fast_spec() -> Value {
    json!({
        "bridge": {"model": "beam", "beam": {"elements_per_span": 16}},
        "irregularity": {"kind": "none"},
        "train": {"cars": 2},
        "analysis": {"dx": 0.5, "lead_in": 10, "lead_out": 10}
    })
}

/// A beam job that runs for a few seconds (cancel and crash tests): about
/// 10^6 small steps, every 50th kept.
pub fn long_spec() -> Value {
    json!({
        "bridge": {"model": "beam", "beam": {"elements_per_span": 16}},
        "irregularity": {"kind": "none"},
        "train": {"cars": 2},
        "analysis": {"dx": 0.002, "lead_in": 1000, "lead_out": 1000},
        "outputs": {"every": 50}
    })
}

/// How long any wait may take before the test fails.
pub const PATIENCE: Duration = Duration::from_secs(120);

/// A running in-process server.
pub struct TestApp {
    pub addr: SocketAddr,
    pub client: Client,
    server: Option<Server>,
    _dir: TempDir,
}

impl TestApp {
    /// A server with two workers.
    pub async fn spawn() -> TestApp {
        TestApp::spawn_with(2).await
    }

    /// A server with `workers` workers (0: jobs stay queued).
    pub async fn spawn_with(workers: u16) -> TestApp {
        if std::env::var_os("RUST_LOG").is_some() {
            tbis::app::init_telemetry();
        }
        let dir = tempfile::tempdir().expect("temp dir");
        let database_url = format!("sqlite://{}", dir.path().join("tbis.db").display());
        let mut config = ServeConfig::new("127.0.0.1:0".parse().unwrap(), database_url);
        config.workers = workers;
        config.queue.poll_interval_ms = 200;
        let server = Server::start(&config).await.expect("server starts");
        TestApp {
            addr: server.local_addr(),
            client: Client::new(),
            server: Some(server),
            _dir: dir,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.addr, path)
    }

    pub async fn get(&self, path: &str) -> Response {
        self.client.get(self.url(path)).send().await.expect("GET")
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> Response {
        self.client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .expect("POST")
    }

    pub async fn post_raw(&self, path: &str, body: impl Into<reqwest::Body>) -> Response {
        self.client
            .post(self.url(path))
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .expect("POST")
    }

    pub async fn delete(&self, path: &str) -> Response {
        self.client
            .delete(self.url(path))
            .send()
            .await
            .expect("DELETE")
    }

    /// Submits a spec, expects 202, returns the job resource.
    pub async fn submit(&self, spec: &Value) -> Value {
        submit(&self.client, self.addr, spec).await
    }

    /// The job resource.
    pub async fn job(&self, id: &str) -> Value {
        job(&self.client, self.addr, id).await
    }

    /// Polls the job until `done` holds.
    pub async fn wait_for(&self, id: &str, what: &str, done: impl Fn(&Value) -> bool) -> Value {
        wait_for(&self.client, self.addr, id, what, done).await
    }

    /// Polls until the job has `status`.
    pub async fn wait_status(&self, id: &str, status: &str) -> Value {
        self.wait_for(id, status, |j| j["status"] == status).await
    }

    /// Graceful shutdown.
    pub async fn shutdown(mut self) {
        if let Some(server) = self.server.take() {
            server.shutdown().await.expect("clean shutdown");
        }
    }
}

pub async fn submit(client: &Client, addr: SocketAddr, spec: &Value) -> Value {
    let resp = client
        .post(format!("http://{addr}/v1/jobs"))
        .json(spec)
        .send()
        .await
        .expect("POST /v1/jobs");
    let status = resp.status();
    let location = resp.headers().get("location").cloned();
    let body: Value = resp.json().await.expect("JSON body");
    assert_eq!(status, StatusCode::ACCEPTED, "submit: {body}");
    let id = body["id"].as_str().expect("id").to_owned();
    assert_eq!(
        location.expect("Location header").to_str().unwrap(),
        format!("/v1/jobs/{id}")
    );
    body
}

pub async fn job(client: &Client, addr: SocketAddr, id: &str) -> Value {
    let resp = client
        .get(format!("http://{addr}/v1/jobs/{id}"))
        .send()
        .await
        .expect("GET job");
    assert_eq!(resp.status(), StatusCode::OK);
    resp.json().await.expect("JSON job")
}

pub async fn wait_for(
    client: &Client,
    addr: SocketAddr,
    id: &str,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let j = job(client, addr, id).await;
        if done(&j) {
            return j;
        }
        let status = j["status"].as_str().unwrap_or_default().to_owned();
        if ["succeeded", "failed", "cancelled"].contains(&status.as_str())
            && !what.contains(&status)
        {
            panic!("waiting for {what}, but job {id} ended {status}: {j}");
        }
        assert!(
            Instant::now() < deadline,
            "job {id} not {what} in time: {j}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Polls `check` until it gives `Some`, within [`PATIENCE`].
pub async fn eventually<T, F, Fut>(what: &str, mut check: F) -> T
where
    F: FnMut() -> Fut,
    Fut: Future<Output = Option<T>>,
{
    let deadline = Instant::now() + PATIENCE;
    loop {
        if let Some(v) = check().await {
            return v;
        }
        assert!(Instant::now() < deadline, "not {what} in time");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Asserts a problem+json response with `status` and returns its body.
pub async fn expect_problem(resp: Response, status: u16) -> Value {
    assert_eq!(resp.status().as_u16(), status, "status of {}", resp.url());
    let content_type = resp
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    assert_eq!(content_type, "application/problem+json");
    let body: Value = resp.json().await.expect("problem JSON");
    assert_eq!(body["status"], status, "{body}");
    for field in ["type", "title", "detail"] {
        assert!(body[field].is_string(), "problem without {field}: {body}");
    }
    body
}

/// A fresh database on the test cluster `TBIS_TEST_POSTGRES_URL` names
/// (`.ci/postgres.sh` starts one), as a URL. `None`, said loudly, when the
/// variable is unset outside CI; under CI (`CI=true`) that is a failure.
pub async fn postgres_database(test: &str) -> Option<String> {
    let Ok(admin) = std::env::var("TBIS_TEST_POSTGRES_URL") else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI must run the PostgreSQL tests: set TBIS_TEST_POSTGRES_URL (.ci/postgres.sh)"
        );
        eprintln!(
            "SKIPPED: {test} needs PostgreSQL: TBIS_TEST_POSTGRES_URL is not set \
             (start a cluster with .ci/postgres.sh)"
        );
        return None;
    };
    let name = format!("tbis_test_{}", uuid::Uuid::new_v4().simple());
    let mut conn = <sqlx::PgConnection as sqlx::Connection>::connect(&admin)
        .await
        .expect("the test cluster answers");
    sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
        .execute(&mut conn)
        .await
        .expect("create a test database");
    let (base, _) = admin.rsplit_once('/').expect("a URL with a database");
    Some(format!("{base}/{name}"))
}

/// A child `tbis` whose stderr lines are collected (and never block it).
pub struct Process {
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
}

impl Process {
    pub fn spawn(args: &[&str]) -> Process {
        let mut child = Command::new(env!("CARGO_BIN_EXE_tbis"))
            .args(args)
            .env("RUST_LOG", "info,tbis::jobs::worker=debug")
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn tbis");
        let stderr = child.stderr.take().unwrap();
        let lines = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&lines);
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Process { child, lines }
    }

    pub fn lines(&self) -> Vec<String> {
        self.lines.lock().unwrap().clone()
    }

    /// Job ids of the log lines that contain `what`.
    pub fn jobs_logged(&self, what: &str) -> Vec<String> {
        self.lines()
            .iter()
            .filter(|l| l.contains(what))
            .filter_map(|l| l.split("job_id=").nth(1))
            .map(|rest| rest.chars().take(36).collect())
            .collect()
    }
}

impl Process {
    /// The address `tbis serve` logged it listens on.
    pub async fn addr(&self) -> SocketAddr {
        eventually("tbis listens", || {
            let addr = self
                .lines()
                .iter()
                .filter(|l| l.contains("listening"))
                .find_map(|l| l.split("addr=").nth(1))
                .and_then(|a| a.split_whitespace().next())
                .and_then(|a| a.parse().ok());
            async move { addr }
        })
        .await
    }

    /// Stops it at once (SIGKILL) and waits for it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Its exit status, once it has exited.
    pub fn try_wait(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().expect("the child's status")
    }
}

/// `tbis serve` on a free loopback port over the SQLite file `db`, with
/// `workers` workers and 2 s leases (a killed process's work runs again
/// soon).
pub fn serve_on_sqlite(db: &std::path::Path, workers: u32) -> Process {
    Process::spawn(&[
        "serve",
        "--addr",
        "127.0.0.1:0",
        "--workers",
        &workers.to_string(),
        "--lease-seconds",
        "2",
        "--poll-interval-ms",
        "200",
        "--database-url",
        &format!("sqlite://{}", db.display()),
    ])
}

/// `tbis serve --workers 0` (the API alone) on a free loopback port over
/// `database_url`.
pub fn serve_api_only(database_url: &str) -> Process {
    Process::spawn(&[
        "serve",
        "--addr",
        "127.0.0.1:0",
        "--workers",
        "0",
        "--database-url",
        database_url,
    ])
}

/// GETs `url`, expects 200, returns the JSON body.
pub async fn get_json(client: &Client, url: String) -> Value {
    let resp = client.get(&url).send().await.expect("GET");
    assert_eq!(resp.status(), 200, "{url}");
    resp.json().await.expect("a JSON body")
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One server-sent event.
#[derive(Debug, Clone, PartialEq)]
pub struct SseEvent {
    pub event: String,
    pub id: Option<String>,
    pub data: Value,
}

/// Reads an event stream to its end (within [`PATIENCE`]); `on_event` sees
/// each event as it arrives.
pub async fn read_events(mut resp: Response, mut on_event: impl FnMut(&SseEvent)) -> Vec<SseEvent> {
    assert_eq!(resp.status(), StatusCode::OK);
    let content_type = resp.headers()["content-type"].to_str().unwrap().to_owned();
    assert!(
        content_type.starts_with("text/event-stream"),
        "{content_type}"
    );
    let deadline = Instant::now() + PATIENCE;
    let mut buffer = String::new();
    let mut events = Vec::new();
    while let Some(chunk) = tokio::time::timeout_at(deadline.into(), resp.chunk())
        .await
        .expect("the stream ends in time")
        .expect("the stream reads")
    {
        buffer.push_str(std::str::from_utf8(&chunk).expect("UTF-8 events"));
        while let Some(end) = buffer.find("\n\n") {
            let block: String = buffer.drain(..end + 2).collect();
            let (mut event, mut id, mut data) = (String::from("message"), None, None);
            for line in block.lines() {
                if let Some(v) = line.strip_prefix("event:") {
                    event = v.trim().to_owned();
                } else if let Some(v) = line.strip_prefix("id:") {
                    id = Some(v.trim().to_owned());
                } else if let Some(v) = line.strip_prefix("data:") {
                    data = Some(serde_json::from_str(v.trim()).expect("JSON data"));
                }
            }
            // A block of comments only is a keep-alive.
            if let Some(data) = data {
                let e = SseEvent { event, id, data };
                on_event(&e);
                events.push(e);
            }
        }
    }
    events
}
