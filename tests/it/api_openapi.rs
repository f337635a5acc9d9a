//! The OpenAPI document and the router agree: every route served is
//! described, every described route is served, and the document is OpenAPI 3.

use std::collections::BTreeSet;

use crate::common::TestApp;
use serde_json::Value;

const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

fn document() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
        .expect("openapi.yaml");
    serde_norway::from_str(&text).expect("openapi.yaml parses as YAML")
}

fn documented(doc: &Value) -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for (key, _) in item.as_object().unwrap() {
            if METHODS.contains(&key.as_str()) {
                out.insert((key.to_uppercase(), path.clone()));
            }
        }
    }
    out
}

#[test]
fn the_document_is_openapi_3() {
    let doc = document();
    let version = doc["openapi"].as_str().expect("openapi version");
    assert!(version.starts_with("3."), "{version}");
    assert!(doc["info"]["title"].is_string() && doc["info"]["version"].is_string());
    // Every operation answers something, has an id, and every $ref resolves.
    let mut ids = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            if !METHODS.contains(&method.as_str()) {
                continue;
            }
            assert!(
                op["responses"].as_object().is_some_and(|r| !r.is_empty()),
                "{method} {path}"
            );
            assert!(
                ids.insert(op["operationId"].as_str().unwrap().to_owned()),
                "duplicate id"
            );
            // Path templates are declared as path parameters.
            for name in path
                .split('/')
                .filter_map(|s| s.strip_prefix('{')?.strip_suffix('}'))
            {
                let declared = [&item["parameters"], &op["parameters"]].iter().any(|ps| {
                    ps.as_array().is_some_and(|ps| {
                        ps.iter().any(|p| {
                            let p = resolve(&doc, p);
                            p["name"] == name && p["in"] == "path"
                        })
                    })
                });
                assert!(declared, "{method} {path}: {{{name}}} not declared");
            }
        }
    }
    check_refs(&doc, &doc);
}

fn resolve<'a>(doc: &'a Value, v: &'a Value) -> &'a Value {
    match v["$ref"].as_str() {
        Some(r) => doc
            .pointer(r.trim_start_matches('#'))
            .unwrap_or_else(|| panic!("dangling {r}")),
        None => v,
    }
}

fn check_refs(doc: &Value, v: &Value) {
    match v {
        Value::Object(map) => {
            if let Some(Value::String(r)) = map.get("$ref") {
                assert!(
                    doc.pointer(r.trim_start_matches('#')).is_some(),
                    "dangling $ref {r}"
                );
            }
            map.values().for_each(|x| check_refs(doc, x));
        }
        Value::Array(items) => items.iter().for_each(|x| check_refs(doc, x)),
        _ => {}
    }
}

#[test]
fn every_route_served_is_documented_and_vice_versa() {
    let served: BTreeSet<(String, String)> = tbis::api::route_table()
        .into_iter()
        .map(|(m, p)| (m.to_string(), p.to_owned()))
        .collect();
    let doc = documented(&document());
    let undocumented: Vec<_> = served.difference(&doc).collect();
    let unserved: Vec<_> = doc.difference(&served).collect();
    assert!(
        undocumented.is_empty(),
        "served but not in openapi.yaml: {undocumented:?}"
    );
    assert!(
        unserved.is_empty(),
        "in openapi.yaml but not served: {unserved:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_serves_its_document_and_every_route_is_routed() {
    let app = TestApp::spawn_with(0).await;
    let resp = app.get("/openapi.yaml").await;
    assert_eq!(resp.status(), 200);
    let served: Value = serde_norway::from_str(&resp.text().await.unwrap()).unwrap();
    assert_eq!(served, document());
    // Each documented operation reaches a handler: never the router's own
    // 404 ("no such resource") or 405.
    let id = "00000000-0000-4000-8000-000000000000";
    for (method, path) in documented(&document()) {
        let url = app.url(
            &path
                .replace("{id}", id)
                .replace("{series}", "bridge_displacement")
                .replace("{file}", "bridge_displacement.svg"),
        );
        let method: reqwest::Method = method.parse().unwrap();
        let resp = app
            .client
            .request(method.clone(), url)
            .send()
            .await
            .unwrap();
        assert_ne!(resp.status(), 405, "{method} {path}");
        let body = resp.text().await.unwrap();
        assert!(
            !body.contains("no such resource"),
            "{method} {path}: {body}"
        );
    }
    app.shutdown().await;
}
