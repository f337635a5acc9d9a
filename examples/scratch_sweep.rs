use std::time::Instant;
use tbis::solver::{BridgeCache, Control};
use tbis::spec::Spec;
fn main() {
    let model = std::env::args().nth(1).unwrap_or("beam".into());
    let json = format!(
        r#"{{"bridge": {{"model": "{model}", "damping_model": "modal"}}, "irregularity": {{"kind": "none"}}, "sweep": {{"trains": [
    {{"kind": "preset", "name": "HSLM-A1"}}, {{"kind": "preset", "name": "HSLM-A2"}},
    {{"kind": "preset", "name": "HSLM-A3"}}, {{"kind": "preset", "name": "HSLM-A4"}},
    {{"kind": "preset", "name": "HSLM-A5"}}, {{"kind": "preset", "name": "HSLM-A6"}},
    {{"kind": "preset", "name": "HSLM-A7"}}, {{"kind": "preset", "name": "HSLM-A8"}},
    {{"kind": "preset", "name": "HSLM-A9"}}, {{"kind": "preset", "name": "HSLM-A10"}}],
    "speeds_kmh": {{"from": 145, "to": 420, "step": 5}}}}, "analysis": {{"solver": "modal"}}, "design": {{"line_speed_kmh": 350}}}}"#
    );
    let spec = Spec::parse(json.as_bytes()).unwrap();
    let cache = BridgeCache::new(1 << 30);
    let n = tbis::sweep::run_count(&spec);
    let t = Instant::now();
    tbis::sweep::run(&spec, 0, &cache, &mut |_| Control::Continue).unwrap();
    println!("first run (builds) {:.3} s", t.elapsed().as_secs_f64());
    for rep in 0..2 {
        let t = Instant::now();
        for i in 0..n {
            tbis::sweep::run(&spec, i, &cache, &mut |_| Control::Continue).unwrap();
        }
        println!(
            "rep {rep}: {n} runs {:.3} s, {:.3} ms/run",
            t.elapsed().as_secs_f64(),
            t.elapsed().as_secs_f64() * 1e3 / n as f64
        );
    }
}
