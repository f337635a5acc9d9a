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

// ------------------------------------------------- JobSpec against the spec

/// A schema with its `$ref` (and a single-`allOf` wrapper) resolved.
fn schema<'a>(doc: &'a Value, v: &'a Value) -> &'a Value {
    let v = resolve(doc, v);
    match v["allOf"].as_array().map(Vec::as_slice) {
        Some([only]) => schema(doc, only),
        _ => v,
    }
}

/// The `default` of a property, beside its `$ref`/`allOf` or inside.
fn default_of<'a>(doc: &'a Value, p: &'a Value) -> Option<&'a Value> {
    p.get("default").or_else(|| schema(doc, p).get("default"))
}

/// The branch of a `oneOf` of tagged objects that takes `kind`.
fn branch<'a>(doc: &'a Value, s: &'a Value, kind: &str) -> &'a Value {
    let Some(branches) = s["oneOf"].as_array() else {
        return s;
    };
    branches
        .iter()
        .map(|b| schema(doc, b))
        .find(|b| {
            b["properties"]["kind"]["enum"]
                .as_array()
                .is_some_and(|e| e.iter().any(|k| k == kind))
        })
        .unwrap_or_else(|| panic!("no branch of kind {kind}"))
}

/// Equal as JSON, numbers by value (YAML `32` is the Rust default `32.0`).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

/// The minimal documents that reach every field: a beam with each kind of
/// train and irregularity.
fn documents() -> Vec<Value> {
    let mut out = Vec::new();
    for train in ["sprung", "moving_forces"] {
        for irregularity in ["german", "none", "harmonic", "profile"] {
            out.push(serde_json::json!({
                "bridge": {"model": "beam"},
                "train": {"kind": train},
                "irregularity": {"kind": irregularity},
            }));
        }
    }
    out
}

/// Every field of the Rust spec the document has, with its default, is in
/// JobSpec with the same `default`; every `default` in JobSpec is the Rust
/// one. Defaults that depend on other fields (`thickness`) are those of the
/// normalised spec.
#[test]
fn jobspec_defaults_are_the_specs() {
    let doc = document();
    let root = schema(&doc, &doc["components"]["schemas"]["JobSpec"]);
    let mut compared = 0;
    for d in documents() {
        // Deserialised only: the defaults as read, before normalisation.
        let raw =
            serde_json::to_value(serde_json::from_value::<tbis::spec::Spec>(d.clone()).unwrap())
                .unwrap();
        // Defaults that depend on other fields, as normalisation fills them.
        let normalised = serde_json::to_value(
            tbis::spec::Spec::parse(br#"{"bridge":{"model":"beam"}}"#).unwrap(),
        )
        .unwrap();
        compared += walk(&doc, root, &raw, &normalised, "");
    }
    assert!(compared > 50, "only {compared} defaults compared");
}

/// Compares the defaults under `s` at `pointer`; returns how many.
fn walk(doc: &Value, s: &Value, raw: &Value, normalised: &Value, pointer: &str) -> usize {
    let kind = raw
        .pointer(&format!("{pointer}/kind"))
        .and_then(Value::as_str);
    let s = match kind {
        Some(kind) => branch(doc, schema(doc, s), kind),
        None => schema(doc, s),
    };
    let properties = s["properties"].as_object().unwrap_or_else(|| {
        panic!("{pointer}: no properties in {s}");
    });
    let required: Vec<&str> = s["required"]
        .as_array()
        .map(|r| r.iter().map(|x| x.as_str().unwrap()).collect())
        .unwrap_or_default();
    let mut compared = 0;
    // Every schema default is the Rust one.
    for (name, p) in properties {
        let at = format!("{pointer}/{name}");
        if let Some(default) = default_of(doc, p) {
            let rust = raw
                .pointer(&at)
                .or_else(|| normalised.pointer(&at))
                .unwrap_or_else(|| panic!("openapi has a default for {at}, the spec none"));
            assert!(same(default, rust), "{at}: openapi {default}, Rust {rust}");
            compared += 1;
        }
    }
    // Every field of the Rust spec has a schema default (or is required),
    // and the objects' fields recursively.
    let fields = raw.pointer(pointer).and_then(Value::as_object).unwrap();
    for (name, value) in fields {
        let at = format!("{pointer}/{name}");
        let p = properties
            .get(name)
            .unwrap_or_else(|| panic!("{at} is in the spec but not in openapi"));
        if value.is_object() && default_of(doc, p).is_none() {
            compared += walk(doc, p, raw, normalised, &at);
        } else {
            assert!(
                default_of(doc, p).is_some() || required.contains(&name.as_str()),
                "{at}: the spec's default {value} is not in openapi"
            );
        }
    }
    compared
}

/// Every `minimum`/`maximum` of a JobSpec field is where validation refuses:
/// the bound itself is accepted (refused when exclusive) and a value just
/// beyond it is refused, at that field's pointer.
#[test]
fn jobspec_ranges_are_the_validations() {
    let doc = document();
    let root = schema(&doc, &doc["components"]["schemas"]["JobSpec"]);
    let mut checked = 0;
    for mut base in documents() {
        // The fields some kinds require.
        if base["train"]["kind"] == "moving_forces" {
            base["train"]["axles"] = serde_json::json!([{"offset": 0, "force": 1e5}]);
        }
        if base["irregularity"]["kind"] == "profile" {
            base["irregularity"]["values"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]);
        }
        checked += ranges(&doc, root, &base, "");
    }
    assert!(checked > 40, "only {checked} bounds checked");
}

/// An object schema, or a `oneOf` of them (the tagged train and irregularity).
fn is_object(doc: &Value, s: &Value) -> bool {
    s["type"] == "object"
        || s["oneOf"]
            .as_array()
            .is_some_and(|b| b.iter().all(|b| schema(doc, b)["type"] == "object"))
}

/// Problems at `pointer` of `document` with `value` there.
fn problems_at(document: &Value, pointer: &str, value: Value) -> Vec<String> {
    let mut d = document.clone();
    let (parent, name) = pointer.rsplit_once('/').unwrap();
    d.pointer_mut(parent)
        .unwrap()
        .as_object_mut()
        .unwrap()
        .insert(name.to_owned(), value);
    // Fields of other kinds are left out.
    match tbis::spec::Spec::parse(d.to_string().as_bytes()) {
        Ok(_) => Vec::new(),
        Err(tbis::spec::SpecError::Invalid(problems)) => problems
            .into_iter()
            .filter(|p| p.pointer == pointer)
            .map(|p| p.detail)
            .collect(),
        Err(e) => panic!("{d}: {e:?}"),
    }
}

fn ranges(doc: &Value, s: &Value, base: &Value, pointer: &str) -> usize {
    let kind = base
        .pointer(&format!("{pointer}/kind"))
        .and_then(Value::as_str);
    let s = match kind {
        Some(kind) => branch(doc, schema(doc, s), kind),
        None => schema(doc, s),
    };
    let Some(properties) = s["properties"].as_object() else {
        return 0;
    };
    let mut checked = 0;
    for (name, p) in properties {
        let at = format!("{pointer}/{name}");
        let p = schema(doc, p);
        if is_object(doc, p) {
            let mut b = base.clone();
            if b.pointer(&at).is_none() {
                b.pointer_mut(pointer)
                    .unwrap()
                    .as_object_mut()
                    .unwrap()
                    .insert(name.clone(), serde_json::json!({}));
            }
            checked += ranges(doc, p, &b, &at);
            continue;
        }
        let integer = p["type"] == "integer";
        if !integer && p["type"] != "number" {
            continue;
        }
        let exclusive = |k: &str| p[k] == true;
        let beyond = |bound: f64, up: bool| {
            let step = if integer {
                1.0
            } else {
                bound.abs().max(1.0) * 1e-9
            };
            let v = if up { bound + step } else { bound - step };
            if integer {
                serde_json::json!(v as i64)
            } else {
                serde_json::json!(v)
            }
        };
        let exact = |bound: f64| {
            if integer {
                serde_json::json!(bound as i64)
            } else {
                serde_json::json!(bound)
            }
        };
        for (key, up) in [("minimum", false), ("maximum", true)] {
            let Some(bound) = p[key].as_f64() else {
                continue;
            };
            let excl = exclusive(if up {
                "exclusiveMaximum"
            } else {
                "exclusiveMinimum"
            });
            let at_bound = problems_at(base, &at, exact(bound));
            assert_eq!(
                at_bound.is_empty(),
                !excl,
                "{at} = {bound} ({key}{}): {at_bound:?}",
                if excl { ", exclusive" } else { "" }
            );
            let past = beyond(bound, up);
            assert!(
                !problems_at(base, &at, past.clone()).is_empty(),
                "{at} = {past} is past its {key} {bound} but accepted"
            );
            checked += 1;
        }
    }
    checked
}
