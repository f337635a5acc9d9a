#!/usr/bin/env python3
"""The web page in headless Chromium, against the real built server.

usage: page_test.py [BINARY] [SCREENSHOT_DIR]

Starts BINARY (default target/release/tbis) on a loopback port with two
workers and a temp SQLite file, then drives the page as a user would: fills
the form, edits the JSON, submits coarse jobs, follows their progress to
`succeeded`, reads the peaks and checks each against the server's own
results (unit conversion), checks that every plot image loaded and that an
empty series shows a sentence instead of a broken image, deletes a job,
and, when the server has train presets, runs a design check and reads its
verdicts and sweep plot. Screenshots go to SCREENSHOT_DIR (default: a temp
dir, printed). Exits non-zero on the first failed check.
"""

import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

import yaml
from playwright.sync_api import sync_playwright

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TIMEOUT_MS = 90_000
COARSE = {"dx": 0.5, "lead_in": 5, "lead_out": 5}


def check(condition, message):
    if not condition:
        raise AssertionError(message)
    print(f"ok   {message}")


def start_server(binary, work):
    log = open(os.path.join(work, "server.log"), "w")
    env = dict(os.environ, RUST_LOG="info")
    server = subprocess.Popen(
        [binary, "serve", "--addr", "127.0.0.1:0", "--workers", "2",
         "--database-url", f"sqlite://{work}/tbis.db"],
        stdout=subprocess.DEVNULL, stderr=log, env=env)
    for _ in range(200):
        with open(os.path.join(work, "server.log")) as f:
            match = re.search(r"listening addr=([0-9.:]+)", f.read())
        if match:
            return server, f"http://{match.group(1)}"
        if server.poll() is not None:
            break
        time.sleep(0.1)
    server.kill()
    with open(os.path.join(work, "server.log")) as f:
        sys.stderr.write(f.read())
    raise SystemExit("the server did not start")


def get_json(base, path):
    with urllib.request.urlopen(base + path, timeout=30) as response:
        return json.load(response)


def status_of(base, path):
    try:
        with urllib.request.urlopen(base + path, timeout=30) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


def without_descriptions(node):
    """The schema tree minus free text (block scalars fold differently)."""
    if isinstance(node, list):
        return [without_descriptions(x) for x in node]
    if isinstance(node, dict):
        return {str(k): without_descriptions(v) for k, v in node.items() if k != "description"}
    return node


def significant(value, digits=4):
    """`value` to `digits` significant digits, as the page prints it."""
    if value == 0:
        return 0.0
    return float(f"{value:.{digits - 1}e}")


def shown_number(text):
    return float(text.replace("\u2212", "-"))


def submit(page):
    """Submits the form; the page then selects the new job."""
    before = page.evaluate("() => state.selected")
    page.click("#submit-button")
    page.wait_for_function("(before) => state.selected && state.selected !== before", arg=before, timeout=TIMEOUT_MS)


def wait_succeeded(page, what):
    page.wait_for_selector('#detail[data-status="succeeded"]', timeout=TIMEOUT_MS)
    live = page.get_attribute("#detail", "data-live")
    print(f"     {what}: succeeded (followed by {live or 'no update: finished before the first look'})")
    return live


def wait_plots(page):
    """Every plot either loaded or explained itself; returns the loaded images."""
    page.wait_for_function(
        """() => [...document.querySelectorAll('#detail .plot-message')]
                 .every((m) => m.hidden || m.textContent !== 'Drawing…')""",
        timeout=TIMEOUT_MS)
    return page.evaluate(
        """() => [...document.querySelectorAll('#detail img')].map((img) => ({
                 src: img.getAttribute('src'), hidden: img.hidden,
                 complete: img.complete, width: img.naturalWidth }))""")


def no_broken_images(images, what):
    broken = [i for i in images if not i["hidden"] and (not i["complete"] or i["width"] == 0)]
    check(not broken, f"{what}: no broken image ({len(images)} images)")
    shown = [i for i in images if not i["hidden"]]
    check(all(i["width"] > 0 for i in shown), f"{what}: every shown plot has naturalWidth > 0")
    return shown


def peak_cells(page):
    return page.evaluate(
        """() => Object.fromEntries([...document.querySelectorAll('#detail table.peaks tbody tr')].map((tr) =>
                 [tr.dataset.key, [...tr.children].map((c) => c.textContent.trim())]))""")


def set_field(page, path, value):
    selector = f'[name="{path}"]'
    if page.eval_on_selector(selector, "e => e.tagName") == "SELECT":
        page.select_option(selector, str(value))
    else:
        page.fill(selector, str(value))


def spec_box(page):
    return json.loads(page.input_value("#spec"))


def set_spec(page, spec):
    page.click("#json-details summary") if not page.eval_on_selector("#json-details", "d => d.open") else None
    page.fill("#spec", json.dumps(spec))


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/tbis"
    work = tempfile.mkdtemp(prefix="tbis-page-")
    shots = sys.argv[2] if len(sys.argv) > 2 else os.path.join(work, "screenshots")
    os.makedirs(shots, exist_ok=True)
    server, base = start_server(binary, work)
    print(f"     server at {base}; screenshots in {shots}")
    try:
        run(base, shots)
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()


def run(base, shots):
    contract = yaml.safe_load(urllib.request.urlopen(base + "/openapi.yaml", timeout=30).read())
    has_events = "/v1/jobs/{id}/events" in contract["paths"]
    has_presets = status_of(base, "/v1/trains") == 200
    has_sweep = "/v1/jobs/{id}/sweep" in contract["paths"]

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("dialog", lambda d: d.accept())
        page.goto(base + "/")
        page.wait_for_selector('body[data-ready="true"]', timeout=TIMEOUT_MS)

        # The page reads its defaults from openapi.yaml with its own small
        # YAML reader: it must read the contract as PyYAML does.
        parsed = page.evaluate(
            "async () => parseYaml(await (await fetch('/openapi.yaml')).text()).components.schemas.JobSpec")
        check(without_descriptions(parsed) == without_descriptions(contract["components"]["schemas"]["JobSpec"]),
              "the page's YAML reader reads the JobSpec schema as PyYAML does")
        defaults = {}

        def collect(schema, prefix):
            for name, node in (schema.get("properties") or {}).items():
                if isinstance(node, dict):
                    if "default" in node:
                        defaults[prefix + name] = node["default"]
                    collect(node, prefix + name + ".")
        collect(contract["components"]["schemas"]["JobSpec"], "")
        for path, value in defaults.items():
            if page.query_selector(f'[name="{path}"]') and isinstance(value, (int, float, str)):
                shown = page.input_value(f'[name="{path}"]')
                scale = {"bridge.youngs_modulus": 1e9, "bridge.damping_ratio": 0.01}.get(path, 1)
                ok = (math.isclose(float(shown) * scale, float(value), rel_tol=1e-9)
                      if isinstance(value, (int, float)) and not isinstance(value, bool) else shown == str(value))
                check(ok, f"field {path} shows the contract's default {value} (shows {shown!r})")
        page.screenshot(path=os.path.join(shots, "1-form.png"), full_page=True)

        # ---- A sprung train over a beam, through the form. ----
        set_field(page, "bridge.model", "beam")
        check(page.is_hidden('[name="bridge.plate.nodes_x"]'), "the plate's node counts hide for a beam")
        set_field(page, "train.cars", 2)
        set_field(page, "train.speed_kmh", 250)
        set_field(page, "analysis.dx", 0.1)
        spec = spec_box(page)
        check(spec["bridge"]["model"] == "beam" and spec["train"]["cars"] == 2
              and spec["train"]["speed_kmh"] == 250 and spec["analysis"]["dx"] == 0.1,
              f"form edits are in the JSON: {json.dumps(spec)}")
        spec["analysis"].update({"lead_in": 5, "lead_out": 5})
        spec["bridge"]["youngs_modulus"] = 3.0e10
        set_spec(page, spec)
        check(page.input_value('[name="bridge.youngs_modulus"]') == "30",
              "a JSON edit shows in the fields, in GPa")
        set_field(page, "bridge.damping_ratio", 2)
        check(spec_box(page)["bridge"]["damping_ratio"] == 0.02, "damping typed in % is a ratio in the JSON")
        submit(page)
        live = wait_succeeded(page, "sprung train over a beam")
        if has_events and live:
            check(live == "events", "progress came by the event stream")
        detail_top = page.eval_on_selector("#detail", "d => d.getBoundingClientRect().top")
        check(0 <= detail_top < 200, f"the selected job's detail is scrolled into view (top {detail_top:.0f} px)")
        job_id = page.evaluate("() => state.selected")
        results = get_json(base, f"/v1/jobs/{job_id}/results")
        summary = results["summary"]
        page.wait_for_selector("#detail table.peaks")
        cells = peak_cells(page)
        row = cells["max_abs_bridge_acceleration"]
        check(math.isclose(shown_number(row[1]), significant(summary["max_abs_bridge_acceleration"]), rel_tol=1e-9)
              and row[2] == "m/s²", f"deck acceleration in m/s²: {row[1]} {row[2]}")
        envelopes = get_json(base, f"/v1/jobs/{job_id}/envelopes")
        worst = max(envelopes["probes"], key=lambda p: max(abs(p["acceleration"]["max"]), abs(p["acceleration"]["min"])))
        acc = worst["acceleration"]
        t_peak = acc["t_max"] if abs(acc["max"]) >= abs(acc["min"]) else acc["t_min"]
        check(row[3] == f"t = {significant(t_peak):g} s" or math.isclose(float(row[3][4:-2]), t_peak, rel_tol=1e-3),
              f"the deck acceleration peak says when: {row[3]} (envelope {t_peak} s)")
        row = cells["min_bridge_displacement"]
        check(math.isclose(shown_number(row[1]), significant(summary["min_bridge_displacement"] * 1e3), rel_tol=1e-9)
              and row[2] == "mm", f"deck displacement in mm: {row[1]} {row[2]}")
        row = cells["min_contact_force"]
        check(math.isclose(shown_number(row[1]), significant(summary["min_contact_force"] / 1e3), rel_tol=1e-9)
              and row[2] == "kN", f"contact force in kN: {row[1]} {row[2]}")
        shown = no_broken_images(wait_plots(page), "beam job")
        check(any("envelope.svg" in i["src"] for i in shown), "the envelope plot rendered")
        check(any("bridge_displacement.svg" in i["src"] for i in shown), "a time-history plot rendered")
        envelope_svg = urllib.request.urlopen(f"{base}/v1/jobs/{job_id}/plots/envelope.svg", timeout=30).read().decode()
        check("along the span" in envelope_svg and "Position along the span x (m)" in envelope_svg,
              "a beam's envelope is drawn along the span")
        legend = urllib.request.urlopen(f"{base}/v1/jobs/{job_id}/plots/bridge_displacement.svg", timeout=30).read().decode()
        check(re.search(r"y=\d+(\.\d{1,3})?\b", legend) and not re.search(r"y=\d+\.\d{4,}", legend),
              "probe labels in the legend are rounded to the millimetre")
        page.screenshot(path=os.path.join(shots, "2-beam-sprung.png"))
        page.screenshot(path=os.path.join(shots, "2-beam-sprung-full.png"), full_page=True)

        # ---- Moving forces on a coarse plate, through the JSON. ----
        page.click("#example-plate")
        set_spec(page, {
            "bridge": {"model": "plate", "plate": {"nodes_x": 7, "nodes_y": 5}},
            "train": {"kind": "moving_forces", "speed_kmh": 200,
                      "axles": [{"offset": 0, "force": 1.5e5}, {"offset": 2.5, "force": 1.5e5}]},
            "analysis": COARSE,
        })
        check(page.input_value('[name="train.kind"]') == "moving_forces"
              and page.input_value('[name="bridge.plate.nodes_x"]') == "7"
              and page.is_hidden('[name="train.cars"]'),
              "the fields follow a JSON edit (kind, nodes; cars hidden for moving forces)")
        submit(page)
        wait_succeeded(page, "moving forces over a plate")
        page.wait_for_selector('#detail figure.series[data-series="carbody_acceleration"]', timeout=TIMEOUT_MS)
        images = wait_plots(page)
        shown = no_broken_images(images, "moving-force job")
        check(not any("carbody_acceleration.svg" in i["src"] for i in images),
              "the empty carbody series gets no <img>")
        text = page.text_content('#detail figure.series[data-series="carbody_acceleration"]')
        check("nothing recorded" in text, f"it gets a sentence instead: {text.strip()!r}")
        check(any("acceleration_map.svg" in i["src"] for i in shown), "the plate's acceleration map rendered")
        cells = peak_cells(page)
        check(cells["max_abs_carbody_acceleration"][1] == "n/a", "carbody peak is n/a for moving forces")
        page.screenshot(path=os.path.join(shots, "3-plate-moving-forces.png"))

        # ---- Live progress on a job of a few seconds. ----
        page.evaluate("""() => {
            window.seenStatus = [];
            new MutationObserver(() => window.seenStatus.push(document.querySelector('#detail-status').textContent))
              .observe(document.querySelector('#detail-status'), { childList: true, characterData: true, subtree: true });
        }""")
        set_spec(page, {
            "bridge": {"model": "plate", "plate": {"nodes_x": 21, "nodes_y": 9}},
            "train": {"cars": 4}, "analysis": {"dx": 0.02, "lead_in": 5, "lead_out": 5},
        })
        submit(page)
        live = wait_succeeded(page, "a plate of a few seconds")
        seen = page.evaluate("() => window.seenStatus")
        running = [int(m.group(1)) for m in (re.match(r"(?:queued|running), (\d+) %", s) for s in seen) if m]
        check(running and running == sorted(running),
              f"the detail showed the progress while it was active, never falling: {running} %")
        expected = "events" if has_events else "polling"
        check(live == expected, f"progress came by {expected} (the server {'has' if has_events else 'has no'} event stream)")
        page.screenshot(path=os.path.join(shots, "4-plate-sprung.png"))

        # ---- The job list: deck, train, speed; delete a finished job. ----
        page.wait_for_selector(f'#job-table tr[data-id="{job_id}"]')
        row = page.evaluate(f"""() => [...document.querySelector('#job-table tr[data-id="{job_id}"]').children]
                                      .map((c) => c.textContent.trim())""")
        check(row[1].startswith("beam") and "sprung" in row[2] and row[3] == "250 km/h",
              f"the job list shows deck, train and speed: {row[1:4]}")
        page.click(f'#job-table tr[data-id="{job_id}"] button.danger')
        page.wait_for_selector(f'#job-table tr[data-id="{job_id}"]', state="detached", timeout=TIMEOUT_MS)
        check(status_of(base, f"/v1/jobs/{job_id}") == 404, "Delete removed the job from the server")
        page.eval_on_selector("#jobs", "j => j.scrollIntoView()")
        page.screenshot(path=os.path.join(shots, "5-list.png"))

        # ---- A preset train, and the presets of the design form. ----
        if has_presets:
            presets(page, base, shots)
        else:
            print("skip presets: this server has no GET /v1/trains")
        # ---- A design check (when the server runs sweeps). ----
        if has_sweep:
            design_check(page, base, shots)
        else:
            print("skip the design check: this server has no GET /v1/jobs/{id}/sweep")

        check(not errors, f"no JavaScript errors ({errors})")
        browser.close()


def presets(page, base, shots):
    names = [t["name"] for t in get_json(base, "/v1/trains")["trains"]]
    page.evaluate("() => window.scrollTo(0, 0)")
    page.click("#example-beam")
    set_field(page, "train.kind", "preset")
    check(page.is_visible('[name="train.name"]') and page.is_hidden('[name="train.cars"]'),
          "a preset train shows the preset chooser, not the car count")
    options = page.eval_on_selector('[name="train.name"]', "s => [...s.options].map((o) => o.value).filter(Boolean)")
    check(options == names, f"the preset chooser lists the server's presets ({len(names)})")
    set_field(page, "train.name", names[0])
    # 300 km/h is the schema's default, which the form leaves out of the JSON.
    set_field(page, "train.speed_kmh", 250)
    set_field(page, "analysis.dx", 0.5)
    spec = spec_box(page)
    check(spec["train"] == {"kind": "preset", "name": names[0], "speed_kmh": 250},
          f"the preset is in the JSON: {json.dumps(spec['train'])}")
    submit(page)
    wait_succeeded(page, f"{names[0]} over the beam")
    no_broken_images(wait_plots(page), f"{names[0]} job")
    page.screenshot(path=os.path.join(shots, "5-preset.png"))
    page.evaluate("() => window.scrollTo(0, 0)")
    page.check('input[name="mode"][value="design"]')
    ticks = page.eval_on_selector_all("#train-ticks input", "boxes => boxes.map((b) => b.value)")
    check(ticks == names, "the design form offers every preset to tick")
    page.click("#tick-hslm")
    spec = spec_box(page)
    hslm = [n for n in names if n.startswith("HSLM-A")]
    check([t["name"] for t in spec["sweep"]["trains"]] == hslm and "train" not in spec,
          f"'All HSLM-A' ticks the {len(hslm)} HSLM trains into the sweep")
    page.screenshot(path=os.path.join(shots, "6-design-form.png"), full_page=True)
    page.check('input[name="mode"][value="single"]')
    check("sweep" not in spec_box(page), "back to one crossing drops the sweep")


def design_check(page, base, shots):
    page.evaluate("() => window.scrollTo(0, 0)")
    page.click("#example-beam")
    page.check('input[name="mode"][value="design"]')
    check(page.is_visible("#design-fields") and page.is_hidden("#train-fields"),
          "design mode shows the design fields, not the single train")
    page.click("#tick-none")
    first = page.eval_on_selector("#train-ticks input", "b => b.value")
    page.check(f'#train-ticks input[value="{first}"]')
    set_field(page, "design.line_speed_kmh", 200)
    set_field(page, "sweep.speeds_kmh.from", 200)
    set_field(page, "sweep.speeds_kmh.to", 240)
    set_field(page, "sweep.speeds_kmh.step", 20)
    spec = spec_box(page)
    check("train" not in spec and spec["sweep"]["trains"] == [{"kind": "preset", "name": first}]
          and spec["design"]["line_speed_kmh"] == 200,
          f"the design form writes a sweep and a design: {json.dumps(spec)}")
    submit(page)
    wait_succeeded(page, f"design check of {first}")
    page.wait_for_selector("#detail table.checks", timeout=TIMEOUT_MS)
    job_id = page.evaluate("() => state.selected")
    sweep = get_json(base, f"/v1/jobs/{job_id}/sweep")
    verdicts = page.evaluate("""() => [...document.querySelectorAll('#detail table.checks tbody tr')]
                                 .map((tr) => [tr.dataset.check, tr.children[0].textContent.trim()])""")
    expected = [[c["check"], "passes" if c["passed"] else "fails"] for c in sweep["checks"]]
    check(verdicts == expected, f"the verdicts are the server's: {verdicts}")
    facts = page.text_content("#detail .design-facts") or ""
    required = sweep["design"]["dynamic_analysis"]["required"]
    check(facts.startswith(f"Dynamic analysis {'required' if required else 'not required'}:")
          and "1 + φ'dyn + φ''/2" in facts,
          f"the design rules' facts are the server's: {facts}")
    shown = no_broken_images(wait_plots(page), "design check")
    check(any("sweep.svg" in i["src"] for i in shown), "a sweep plot rendered")
    page.screenshot(path=os.path.join(shots, "7-design-result.png"), full_page=True)


if __name__ == "__main__":
    main()
