// The tbis page: a job form (fields and the raw JSON, kept in step), recent
// jobs with live progress, and the results of a finished job (peaks in
// engineers' units, CSV links, SVG plots, a design check's verdicts).
// Plain browser JavaScript, no build step. Every value from the server is
// written with textContent (never innerHTML), so a job name cannot inject
// markup.
'use strict';

const EXAMPLES = {
  plate: '{"bridge": {"model": "plate"}}',
  beam: '{"bridge": {"model": "beam"}}',
};
const ACTIVE = new Set(['queued', 'running']);
/** Poll every second while a job is active and no event stream follows it. */
const FAST_POLL_MS = 1000;
/** Otherwise look for jobs submitted elsewhere now and then. */
const IDLE_POLL_MS = 15000;
/** Event streams open at once: a browser keeps about 6 connections per server. */
const MAX_STREAMS = 4;

const state = {
  /** Id of the job shown in the detail section, from the URL hash. */
  selected: null,
  /** Status of the selected job when its detail was last drawn. */
  drawnStatus: null,
  /** Scroll to the detail once it is drawn (the user just picked a job). */
  scrollPending: false,
  pollTimer: null,
  /** Specs of listed jobs by id (a spec never changes). */
  specs: new Map(),
  /** Open EventSource per job id. */
  streams: new Map(),
  /** The server has no event stream: poll. */
  noStreams: typeof EventSource === 'undefined',
  /** The JobSpec schema from /openapi.yaml. */
  schema: null,
  /** Train presets from /v1/trains ([] when the server has none). */
  presets: [],
};

const $ = (id) => document.getElementById(id);

/** An element with attributes and children (strings become text nodes). */
function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

/** fetch + JSON (or problem+json); never throws for an HTTP error status. */
async function api(path, options = {}) {
  let response;
  try {
    response = await fetch(path, options);
  } catch (error) {
    return { ok: false, status: 0, body: { title: 'The server cannot be reached', detail: String(error) } };
  }
  const type = response.headers.get('content-type') || '';
  let body = null;
  if (type.includes('json')) {
    try { body = await response.json(); } catch { body = null; }
  } else {
    body = { detail: await response.text() };
  }
  return { ok: response.ok, status: response.status, body };
}

function problemText(result) {
  const body = result.body || {};
  const head = body.title || `HTTP ${result.status}`;
  return body.detail ? `${head}: ${body.detail}` : head;
}

function formatTime(iso) {
  if (!iso) return '';
  const date = new Date(iso);
  return Number.isNaN(date.getTime()) ? iso : date.toLocaleString();
}

/** A number with 4 significant digits, in exponent form when tiny or huge. */
function formatNumber(value, digits = 4) {
  if (typeof value !== 'number' || !Number.isFinite(value)) return String(value);
  const magnitude = Math.abs(value);
  return magnitude !== 0 && (magnitude < 1e-3 || magnitude >= 1e6)
    ? value.toExponential(digits - 1)
    : String(Number(value.toPrecision(digits)));
}

// ---- The JobSpec schema, read from /openapi.yaml ----------------------------

/**
 * Reads the block-style YAML of openapi.yaml (mappings, lists of mappings,
 * flow `{...}` and `[...]`, `|`/`>` text): enough for the schemas, so the
 * form's defaults, units, ranges and choices come from the contract itself.
 */
function parseYaml(text) {
  const lines = text.split('\n').map((raw) => {
    const indent = raw.length - raw.trimStart().length;
    return { indent, text: stripComment(raw.trim()) };
  }).filter((line) => line.text !== '');
  let i = 0;

  function block(indent) {
    if (i < lines.length && lines[i].text.startsWith('- ') && lines[i].indent === indent) return list(indent);
    const map = {};
    while (i < lines.length && lines[i].indent === indent && !lines[i].text.startsWith('- ')) {
      entry(map, lines[i].text, indent);
    }
    return map;
  }

  function entry(map, text, indent) {
    const colon = keyEnd(text);
    if (colon < 0) { i += 1; return; }
    const key = unquote(text.slice(0, colon).trim());
    const rest = text.slice(colon + 1).trim();
    i += 1;
    if (rest === '') {
      const next = lines[i];
      map[key] = next && (next.indent > indent || (next.indent === indent && next.text.startsWith('- ')))
        ? block(next.indent) : null;
    } else if (/^[|>][-+]?$/.test(rest)) {
      const parts = [];
      while (i < lines.length && lines[i].indent > indent) { parts.push(lines[i].text); i += 1; }
      map[key] = parts.join(rest.startsWith('|') ? '\n' : ' ');
    } else {
      map[key] = flow(rest);
    }
  }

  function list(indent) {
    const items = [];
    while (i < lines.length && lines[i].indent === indent && lines[i].text.startsWith('- ')) {
      const text = lines[i].text.slice(2).trim();
      if (keyEnd(text) < 0 || text.startsWith('{') || text.startsWith('[')) {
        items.push(flow(text));
        i += 1;
        continue;
      }
      // "- key: value" opens a mapping whose other keys sit two columns in.
      const map = {};
      lines[i] = { indent: indent + 2, text };
      while (i < lines.length && lines[i].indent === indent + 2 && !lines[i].text.startsWith('- ')) {
        entry(map, lines[i].text, indent + 2);
      }
      items.push(map);
    }
    return items;
  }

  return lines.length ? block(lines[0].indent) : {};
}

/** The colon ending a mapping key (outside quotes and brackets), or -1. */
function keyEnd(text) {
  let quote = null;
  let depth = 0;
  for (let k = 0; k < text.length; k += 1) {
    const c = text[k];
    if (quote) { if (c === quote) quote = null; continue; }
    if (c === '"' || c === "'") quote = c;
    else if (c === '{' || c === '[') depth += 1;
    else if (c === '}' || c === ']') depth -= 1;
    else if (c === ':' && depth === 0 && (k + 1 === text.length || text[k + 1] === ' ')) return k;
  }
  return -1;
}

function stripComment(text) {
  if (text.startsWith('#')) return '';
  let quote = null;
  for (let k = 0; k < text.length; k += 1) {
    const c = text[k];
    if (quote) { if (c === quote) quote = null; continue; }
    if (c === '"' || c === "'") quote = c;
    else if (c === '#' && text[k - 1] === ' ') return text.slice(0, k).trimEnd();
  }
  return text;
}

function unquote(text) {
  if (text.length >= 2 && text[0] === "'" && text.endsWith("'")) return text.slice(1, -1).replaceAll("''", "'");
  if (text.length >= 2 && text[0] === '"' && text.endsWith('"')) {
    try { return JSON.parse(text); } catch { return text.slice(1, -1); }
  }
  return text;
}

/** A YAML flow value: `{a: 1, b: [x, y]}`, a quoted string or a plain scalar. */
function flow(text) {
  let k = 0;
  const space = () => { while (k < text.length && text[k] === ' ') k += 1; };
  function value(stops) {
    space();
    if (text[k] === '{') {
      k += 1;
      const map = {};
      for (;;) {
        space();
        if (text[k] === '}' || k >= text.length) { k += 1; return map; }
        const key = scalar(':}');
        if (text[k] === ':') k += 1;
        map[key] = value(',}');
        space();
        if (text[k] === ',') k += 1;
      }
    }
    if (text[k] === '[') {
      k += 1;
      const items = [];
      for (;;) {
        space();
        if (text[k] === ']' || k >= text.length) { k += 1; return items; }
        items.push(value(',]'));
        space();
        if (text[k] === ',') k += 1;
      }
    }
    return typed(scalar(stops));
  }
  function scalar(stops) {
    space();
    const quote = text[k];
    if (quote === '"' || quote === "'") {
      let end = k + 1;
      while (end < text.length && !(text[end] === quote && text[end + 1] !== quote)) end += quote === "'" && text[end] === "'" ? 2 : 1;
      const raw = text.slice(k, end + 1);
      k = end + 1;
      return { quoted: unquote(raw) };
    }
    const start = k;
    while (k < text.length && !stops.includes(text[k])) k += 1;
    return text.slice(start, k).trim();
  }
  function typed(raw) {
    if (raw && typeof raw === 'object') return raw.quoted;
    if (raw === 'true') return true;
    if (raw === 'false') return false;
    if (raw === 'null' || raw === '~') return null;
    if (/^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(raw)) return Number(raw);
    return raw;
  }
  return value('');
}

/** The schema of `path` (`bridge.span_length`) inside `schema`, following `$ref`s. */
function schemaAt(path, schema = state.schema) {
  let node = schema;
  for (const part of path.split('.')) {
    node = resolve(node);
    if (!node || !node.properties) return null;
    node = node.properties[part];
  }
  return resolve(node);
}

function resolve(node) {
  for (let hops = 0; node && node.$ref && hops < 8; hops += 1) {
    node = state.components && state.components[node.$ref.split('/').pop()];
  }
  return merged(node || null);
}

/**
 * A `oneOf` (the kinds of `train` and of `irregularity`) read as one object
 * for the form: the union of the variants' properties, where two variants
 * share a property its `enum`s are joined, else the first variant's (the
 * default kind comes first).
 */
function merged(node) {
  const variants = node && node.oneOf;
  if (!Array.isArray(variants)) return node;
  const properties = {};
  for (const variant of variants.map(resolve)) {
    for (const [name, raw] of Object.entries((variant && variant.properties) || {})) {
      const property = resolve(raw);
      const seen = properties[name];
      if (!seen) properties[name] = property;
      else if (seen && property && Array.isArray(seen.enum) && Array.isArray(property.enum)) {
        properties[name] = { ...seen, enum: [...new Set([...seen.enum, ...property.enum])] };
      }
    }
  }
  return { ...node, properties };
}

async function loadSchema() {
  try {
    const response = await fetch('/openapi.yaml');
    if (!response.ok) return;
    const doc = parseYaml(await response.text());
    state.components = (doc.components && doc.components.schemas) || {};
    state.schema = state.components.JobSpec || null;
  } catch {
    state.schema = null;
  }
}

async function loadPresets() {
  const result = await api('/v1/trains');
  const list = result.ok ? (Array.isArray(result.body) ? result.body : result.body.trains) : null;
  state.presets = Array.isArray(list) ? list : [];
}

// ---- The job form: fields and JSON in step ----------------------------------

/**
 * The form's fields: where each sits in the spec, its label, the unit the
 * engineer types (`scale` converts it to the spec's SI value) and when it
 * applies. Defaults, ranges, choices and descriptions come from the schema.
 */
const FIELDS = [
  { group: 'deck-fields', path: 'bridge.model', label: 'Model' },
  { group: 'deck-fields', path: 'bridge.spans', label: 'Spans', integer: true },
  { group: 'deck-fields', path: 'bridge.span_length', label: 'Span length', unit: 'm' },
  { group: 'deck-fields', path: 'bridge.width', label: 'Width', unit: 'm' },
  { group: 'deck-fields', path: 'bridge.thickness', label: 'Thickness', unit: 'm' },
  { group: 'deck-fields', path: 'bridge.youngs_modulus', label: "Young's modulus E", unit: 'GPa', scale: 1e9 },
  { group: 'deck-fields', path: 'bridge.density', label: 'Density', unit: 'kg/m³' },
  { group: 'deck-fields', path: 'bridge.damping_ratio', label: 'Damping ratio ζ', unit: '%', scale: 0.01 },
  { group: 'deck-fields', path: 'bridge.plate.nodes_x', label: 'Plate nodes along', integer: true, when: (s) => model(s) === 'plate' },
  { group: 'deck-fields', path: 'bridge.plate.nodes_y', label: 'Plate nodes across', integer: true, when: (s) => model(s) === 'plate' },
  { group: 'train-fields', path: 'train.kind', label: 'Kind' },
  { group: 'train-fields', path: 'train.name', label: 'Preset', presets: true, when: (s) => trainKind(s) === 'preset' },
  { group: 'train-fields', path: 'train.cars', label: 'Cars', integer: true, when: (s) => trainKind(s) === 'sprung' },
  { group: 'train-fields', path: 'train.speed_kmh', label: 'Speed', unit: 'km/h' },
  { group: 'design-inputs', path: 'design.line_speed_kmh', label: 'Line speed', unit: 'km/h', fallback: 300 },
  { group: 'design-inputs', path: 'design.track', label: 'Track', choices: ['ballasted', 'direct_fastening'], fallback: 'ballasted' },
  { group: 'design-inputs', path: 'design.bridge_type', label: 'Bridge type', optional: true },
  { group: 'design-inputs', path: 'sweep.speeds_kmh.from', label: 'Speeds from', unit: 'km/h', hint: '144' },
  { group: 'design-inputs', path: 'sweep.speeds_kmh.to', label: 'to', unit: 'km/h', hint: '1.2 × line speed' },
  { group: 'design-inputs', path: 'sweep.speeds_kmh.step', label: 'step', unit: 'km/h', hint: '5' },
  { group: 'run-fields', path: 'irregularity.kind', label: 'Irregularity' },
  { group: 'run-fields', path: 'irregularity.level', label: 'Level', when: (s) => irregularityKind(s) === 'german' },
  { group: 'run-fields', path: 'analysis.solver', label: 'Solver' },
  { group: 'run-fields', path: 'analysis.dx', label: 'Step length dx', unit: 'm' },
];

function model(spec) { return getPath(spec, 'bridge.model') || fieldDefault('bridge.model') || 'plate'; }
function trainKind(spec) { return getPath(spec, 'train.kind') || fieldDefault('train.kind') || 'sprung'; }
function irregularityKind(spec) { return getPath(spec, 'irregularity.kind') || fieldDefault('irregularity.kind') || 'german'; }

function getPath(object, path) {
  let node = object;
  for (const part of path.split('.')) {
    if (!node || typeof node !== 'object') return undefined;
    node = node[part];
  }
  return node;
}

/** Sets (or, for `undefined`, deletes) `path`, dropping objects left empty. */
function setPath(object, path, value) {
  const parts = path.split('.');
  const trail = [object];
  let node = object;
  for (const part of parts.slice(0, -1)) {
    if (!node[part] || typeof node[part] !== 'object' || Array.isArray(node[part])) {
      if (value === undefined) return;
      node[part] = {};
    }
    node = node[part];
    trail.push(node);
  }
  const last = parts[parts.length - 1];
  if (value === undefined) delete node[last]; else node[last] = value;
  for (let k = parts.length - 1; k > 0; k -= 1) {
    if (Object.keys(trail[k]).length === 0) delete trail[k - 1][parts[k - 1]];
  }
}

function fieldDefault(path) {
  const schema = schemaAt(path);
  return schema && schema.default !== undefined ? schema.default : undefined;
}

function choicesOf(field) {
  if (field.presets) return state.presets.map((p) => p.name);
  const schema = schemaAt(field.path);
  if (schema && Array.isArray(schema.enum)) return schema.enum;
  return field.choices || null;
}

/** A spec value in the unit the engineer types, and back. */
function toDisplay(field, value) {
  if (typeof value !== 'number') return value === undefined || value === null ? '' : String(value);
  return field.scale ? String(Number((value / field.scale).toPrecision(10))) : String(value);
}

function fromDisplay(field, text) {
  if (text === '') return undefined;
  if (choicesOf(field)) return text;
  const number = Number(text);
  if (!Number.isFinite(number)) return text;
  return field.scale ? Number((number * field.scale).toPrecision(12)) : number;
}

const inputs = new Map();

/** Builds every field's input from the schema (once, after it loaded). */
function buildFields() {
  for (const field of FIELDS) {
    const schema = schemaAt(field.path);
    const choices = choicesOf(field);
    if (field.optional && !schema) continue;
    const id = `field-${field.path.replaceAll('.', '-')}`;
    let input;
    if (choices) {
      input = el('select', { id, name: field.path },
        field.presets || (schema && schema.default === undefined) ? el('option', { value: '' }, '—') : null,
        choices.map((c) => el('option', { value: c }, String(c).replaceAll('_', ' '))));
    } else {
      const attrs = { id, name: field.path, type: 'number', step: field.integer ? 1 : 'any', inputmode: 'decimal' };
      if (schema && typeof schema.minimum === 'number') attrs.min = schema.minimum / (field.scale || 1);
      if (schema && typeof schema.maximum === 'number') attrs.max = schema.maximum / (field.scale || 1);
      input = el('input', attrs);
    }
    const description = schema && schema.description;
    const label = el('label', { for: id, title: description || null }, field.label,
      field.unit ? el('span', { class: 'unit' }, ` (${field.unit})`) : null);
    const row = el('div', { class: 'field' }, label, input);
    input.addEventListener('change', () => formToJson(field));
    if (input.tagName === 'INPUT') input.addEventListener('input', () => formToJson(field));
    inputs.set(field.path, { field, input, row });
    $(field.group).append(row);
  }
  const known = FIELDS.filter((f) => fieldDefault(f.path) !== undefined).length;
  $('defaults-status').textContent = known
    ? 'Fields show the defaults of the service (from its openapi.yaml); a field left at its default stays out of the JSON.'
    : 'Empty fields take the defaults of the service.';
  drawTrainTicks();
}

function drawTrainTicks() {
  const box = $('train-ticks');
  if (!state.presets.length) {
    box.replaceChildren(el('p', { class: 'hint' }, 'This server lists no train presets (GET /v1/trains).'));
    return;
  }
  box.replaceChildren(...state.presets.map((p) => {
    const id = `tick-${p.name}`;
    const facts = [
      String(p.kind || '').replaceAll('_', ' '),
      countOf(p.axle_count ?? p.axles, 'axles'),
      typeof (p.length ?? p.length_m) === 'number' ? `${formatNumber(p.length ?? p.length_m)} m` : null,
      typeof (p.total_load ?? p.total_load_n) === 'number' ? `${formatNumber((p.total_load ?? p.total_load_n) / 1e3)} kN` : null,
    ].filter(Boolean).join(', ');
    const box = el('input', { type: 'checkbox', id, value: p.name, onchange: ticksToJson });
    return el('label', { class: 'tick', for: id, title: p.source || null }, box, ` ${p.name}`,
      facts ? el('span', { class: 'facts' }, ` — ${facts}`) : null);
  }));
}

function countOf(value, noun) {
  const n = Array.isArray(value) ? value.length : value;
  return typeof n === 'number' ? `${n} ${noun}` : null;
}

/** The JSON box's spec, or null (and a message) when it does not parse. */
function readSpec() {
  try {
    const spec = JSON.parse($('spec').value);
    if (spec && typeof spec === 'object' && !Array.isArray(spec)) return spec;
  } catch { /* reported below */ }
  $('form-status').textContent = 'The JSON does not parse: fix it, or pick an example, before the fields can change it.';
  return null;
}

function writeSpec(spec) {
  $('spec').value = JSON.stringify(spec, null, 2);
  $('spec').setAttribute('aria-invalid', 'false');
  $('form-status').textContent = '';
}

function formToJson(field) {
  const spec = readSpec();
  if (!spec) return;
  const { input } = inputs.get(field.path);
  let value = fromDisplay(field, input.value);
  const fallback = fieldDefault(field.path);
  // A default stays implicit, except the one field the spec requires.
  if (value !== undefined && value === fallback && field.path !== 'bridge.model') value = undefined;
  setPath(spec, field.path, value);
  writeSpec(spec);
  jsonToForm(spec);
}

function ticksToJson() {
  const spec = readSpec();
  if (!spec) return;
  const ticked = Array.from($('train-ticks').querySelectorAll('input:checked'), (box) => box.value);
  setPath(spec, 'sweep.trains', ticked.map((name) => ({ kind: 'preset', name })));
  writeSpec(spec);
}

/** Shows `spec` in the fields: its values, the defaults where it has none. */
function jsonToForm(spec) {
  const design = spec.sweep !== undefined || spec.design !== undefined;
  document.querySelector(`input[name="mode"][value="${design ? 'design' : 'single'}"]`).checked = true;
  for (const node of document.querySelectorAll('[data-mode]')) node.hidden = node.dataset.mode !== (design ? 'design' : 'single');
  for (const { field, input, row } of inputs.values()) {
    const value = getPath(spec, field.path);
    const fallback = fieldDefault(field.path);
    const shown = value !== undefined ? value : fallback;
    if (document.activeElement !== input) {
      input.value = toDisplay(field, shown);
      if (input.tagName === 'SELECT' && input.value !== toDisplay(field, shown)) input.value = '';
    }
    input.disabled = value !== undefined && typeof value === 'object';
    input.placeholder = input.disabled ? 'set in the JSON' : (field.hint || (fallback === undefined ? 'default' : ''));
    row.hidden = field.when ? !field.when(spec) : false;
  }
  const names = new Set((getPath(spec, 'sweep.trains') || []).map((t) => t && t.name));
  for (const box of $('train-ticks').querySelectorAll('input')) box.checked = names.has(box.value);
}

function switchMode(mode) {
  const spec = readSpec();
  if (!spec) return;
  if (mode === 'design') {
    delete spec.train;
    if (!spec.sweep) spec.sweep = { trains: [] };
    if (!spec.design) {
      spec.design = {};
      for (const path of ['design.line_speed_kmh', 'design.track']) {
        const field = inputs.get(path);
        const value = fieldDefault(path) ?? (field && field.field.fallback);
        if (value !== undefined) setPath(spec, path, value);
      }
    }
  } else {
    delete spec.sweep;
    delete spec.design;
  }
  writeSpec(spec);
  jsonToForm(spec);
}

function tickTrains(predicate) {
  for (const box of $('train-ticks').querySelectorAll('input')) box.checked = predicate(box.value);
  ticksToJson();
}

// ---- Job list ----------------------------------------------------------------

function jobLabel(job) {
  return job.name || (job.spec && job.spec.name) || job.id.slice(0, 8);
}

/** Deck, train and speed of a spec, for the list. */
function describe(spec) {
  if (!spec) return { deck: '', train: '', speed: '' };
  const bridge = spec.bridge || {};
  const spans = bridge.spans > 1 ? `${bridge.spans} × ` : '';
  const deck = bridge.model ? `${bridge.model}, ${spans}${typeof bridge.span_length === 'number' ? `${formatNumber(bridge.span_length)} m` : ''}` : '';
  if (spec.sweep) {
    const trains = spec.sweep.trains || [];
    const speeds = spec.sweep.speeds_kmh;
    const speed = Array.isArray(speeds)
      ? `${speeds.length} speeds`
      : speeds ? `${speeds.from}–${speeds.to} km/h` : '';
    const names = trains.map((t) => t.name).filter(Boolean);
    return { deck, train: names.length ? `sweep: ${names.length > 3 ? `${names.length} trains` : names.join(', ')}` : `sweep: ${trains.length} trains`, speed };
  }
  const train = spec.train || {};
  let what = train.name || '';
  if (!what && train.kind === 'moving_forces') what = `moving forces${countOf(train.axles, 'axles') ? `, ${countOf(train.axles, 'axles')}` : ''}`;
  if (!what && train.kind) what = `${train.kind.replaceAll('_', ' ')}${countOf(train.cars, 'cars') ? `, ${countOf(train.cars, 'cars')}` : ''}`;
  return { deck, train: what, speed: typeof train.speed_kmh === 'number' ? `${formatNumber(train.speed_kmh)} km/h` : '' };
}

async function refreshJobs() {
  const result = await api('/v1/jobs?limit=20');
  const tbody = $('job-table').querySelector('tbody');
  if (!result.ok) {
    $('jobs-status').textContent = problemText(result);
    return [];
  }
  const jobs = Array.isArray(result.body) ? result.body : (result.body.jobs || []);
  // The list carries no specs: fetch each job's once (a spec never changes).
  await Promise.all(jobs.filter((job) => !state.specs.has(job.id)).map(async (job) => {
    const full = await api(`/v1/jobs/${job.id}`);
    if (full.ok) state.specs.set(job.id, full.body.spec);
  }));
  $('jobs-status').textContent = jobs.length ? '' : 'No jobs yet: submit one above.';
  tbody.replaceChildren(...jobs.map((job) => {
    const { deck, train, speed } = describe(state.specs.get(job.id));
    const active = ACTIVE.has(job.status);
    return el('tr', { class: job.id === state.selected ? 'selected' : null, 'data-id': job.id, 'data-status': job.status },
      el('td', {}, el('a', { href: `#job=${job.id}`, title: job.id, onclick: () => { state.scrollPending = true; } }, jobLabel(job))),
      el('td', {}, deck),
      el('td', {}, train),
      el('td', { class: 'number' }, speed),
      el('td', {}, el('span', { class: `badge ${job.status}` }, job.cancel_requested && active ? 'cancelling' : job.status)),
      progressCell(job),
      el('td', {}, formatTime(job.created_at)),
      el('td', { class: 'actions' },
        el('button', { type: 'button', class: 'secondary small', onclick: () => selectJob(job.id) }, 'Show'),
        active
          ? el('button', { type: 'button', class: 'secondary small', onclick: () => cancelJob(job.id) }, 'Cancel')
          : el('button', { type: 'button', class: 'danger small', onclick: () => deleteJob(job) }, 'Delete')));
  }));
  return jobs;
}

function progressCell(job) {
  const fraction = typeof job.progress === 'number' ? job.progress : 0;
  return el('td', { class: 'progress' },
    el('progress', { max: 1, value: fraction, 'aria-label': `${jobLabel(job)} progress` }),
    el('span', { class: 'percent' }, ` ${Math.round(fraction * 100)} %`));
}

async function cancelJob(id) {
  const result = await api(`/v1/jobs/${id}/cancel`, { method: 'POST' });
  if (!result.ok) $('jobs-status').textContent = problemText(result);
  schedule(0);
}

async function deleteJob(job) {
  if (!window.confirm(`Delete job ${jobLabel(job)} and its results?`)) return;
  const result = await api(`/v1/jobs/${job.id}`, { method: 'DELETE' });
  if (!result.ok) {
    $('jobs-status').textContent = problemText(result);
    return;
  }
  state.specs.delete(job.id);
  $('jobs-status').textContent = `Deleted job ${jobLabel(job)}.`;
  if (state.selected === job.id) history.replaceState(null, '', location.pathname + location.search);
  if (state.selected === job.id) showJob(null);
  schedule(0);
}

// ---- Live progress: an event stream per active job, polling as the fallback --

/** Follows `id` by its event stream; false when it cannot (so poll it). */
function follow(id) {
  if (state.streams.has(id)) return true;
  if (state.noStreams || state.streams.size >= MAX_STREAMS) return false;
  const source = new EventSource(`/v1/jobs/${id}/events`);
  let heard = false;
  const handle = (event) => {
    heard = true;
    let data;
    try { data = JSON.parse(event.data); } catch { return; }
    showProgress(id, data);
    if (id === state.selected) $('detail').dataset.live = 'events';
    if (event.type === 'status' || !ACTIVE.has(data.status)) {
      source.close();
      state.streams.delete(id);
      schedule(0);
    }
  };
  source.addEventListener('progress', handle);
  source.addEventListener('status', handle);
  source.addEventListener('error', () => {
    source.close();
    state.streams.delete(id);
    // No event ever: this server has no stream (or refuses it); poll.
    if (!heard) state.noStreams = true;
    schedule(FAST_POLL_MS);
  });
  state.streams.set(id, source);
  return true;
}

/** Draws a job's status and progress in its row and, if selected, its detail. */
function showProgress(id, { status, progress }) {
  const row = document.querySelector(`#job-table tr[data-id="${id}"]`);
  const fraction = typeof progress === 'number' ? progress : 0;
  if (row) {
    const bar = row.querySelector('progress');
    if (bar) bar.value = fraction;
    const percent = row.querySelector('.percent');
    if (percent) percent.textContent = ` ${Math.round(fraction * 100)} %`;
    const badge = row.querySelector('.badge');
    if (badge && status) { badge.textContent = status; badge.className = `badge ${status}`; }
  }
  if (id === state.selected && ACTIVE.has(status)) {
    $('detail-status').textContent = `${status}, ${Math.round(fraction * 100)} %`;
  }
}

/** Refreshes the list and the selected job, then waits for events or polls. */
async function tick() {
  clearTimeout(state.pollTimer);
  const jobs = await refreshJobs();
  const selectedActive = state.selected ? await refreshDetail() : false;
  const active = jobs.filter((job) => ACTIVE.has(job.status)).map((job) => job.id);
  if (selectedActive && !active.includes(state.selected)) active.push(state.selected);
  const unfollowed = active.filter((id) => !follow(id));
  if (state.selected && selectedActive && !state.streams.has(state.selected)) $('detail').dataset.live = 'polling';
  schedule(unfollowed.length ? FAST_POLL_MS : IDLE_POLL_MS);
}

function schedule(ms) {
  clearTimeout(state.pollTimer);
  state.pollTimer = setTimeout(tick, ms);
}

// ---- Submitting --------------------------------------------------------------

function showErrors(items) {
  const list = $('form-errors');
  list.replaceChildren(...items.map(({ pointer, detail }) =>
    el('li', {}, pointer ? el('code', {}, pointer) : null, pointer ? ' ' : null, detail)));
  list.hidden = items.length === 0;
  $('spec').setAttribute('aria-invalid', items.length ? 'true' : 'false');
  // A pointer names a field: mark its input too.
  for (const { input } of inputs.values()) input.removeAttribute('aria-invalid');
  for (const { pointer } of items) {
    const entry = inputs.get((pointer || '').replace(/^\//, '').replaceAll('/', '.'));
    if (entry) entry.input.setAttribute('aria-invalid', 'true');
  }
}

async function submitJob(event) {
  event.preventDefault();
  const text = $('spec').value;
  showErrors([]);
  try {
    JSON.parse(text);
  } catch (error) {
    $('form-status').textContent = 'Not valid JSON.';
    $('json-details').open = true;
    showErrors([{ pointer: '', detail: error.message }]);
    return;
  }
  $('submit-button').disabled = true;
  $('form-status').textContent = 'Submitting…';
  const result = await api('/v1/jobs', {
    method: 'POST',
    headers: { 'content-type': 'application/json' },
    body: text,
  });
  $('submit-button').disabled = false;
  if (result.ok) {
    $('form-status').textContent = `Submitted job ${jobLabel(result.body)}.`;
    selectJob(result.body.id);
    return;
  }
  $('form-status').textContent = problemText(result);
  const errors = (result.body && Array.isArray(result.body.errors)) ? result.body.errors : [];
  showErrors(errors.map((e) => ({ pointer: e.pointer || '', detail: e.detail || '' })));
}

// ---- A job's detail ------------------------------------------------------------

function selectJob(id) {
  state.scrollPending = true;
  if (location.hash !== `#job=${id}`) {
    location.hash = `job=${id}`; // hashchange does the rest
    return;
  }
  showJob(id);
}

function showJob(id) {
  state.selected = id;
  state.drawnStatus = null;
  $('detail').hidden = !id;
  $('detail-body').replaceChildren();
  $('detail-status').textContent = id ? 'Loading…' : '';
  delete $('detail').dataset.live;
  delete $('detail').dataset.status;
  for (const row of document.querySelectorAll('#job-table tr[data-id]')) {
    row.classList.toggle('selected', row.dataset.id === id);
  }
  if (id && state.scrollPending) scrollToDetail();
  schedule(0);
}

/**
 * Brings the detail to the top of the window. The section is at least a
 * window high (style.css), so there is room to scroll before its results
 * arrive; it scrolls once more when they are drawn.
 */
function scrollToDetail() {
  $('detail').scrollIntoView({ block: 'start' });
  $('detail').focus({ preventScroll: true });
}

/** Draws the selected job; returns whether it is still queued or running. */
async function refreshDetail() {
  const id = state.selected;
  const result = await api(`/v1/jobs/${id}`);
  if (id !== state.selected) return false;
  if (!result.ok) {
    $('detail-title').textContent = 'Job';
    $('detail-status').textContent = problemText(result);
    return false;
  }
  const job = result.body;
  $('detail-title').textContent = `Job ${jobLabel(job)}`;
  const active = ACTIVE.has(job.status);
  $('detail-status').textContent = active
    ? `${job.status}, ${Math.round((job.progress || 0) * 100)} %`
    : `${job.status}${job.finished_at ? ` at ${formatTime(job.finished_at)}` : ''}`;
  $('detail').dataset.status = job.status;
  // Results do not change once a job has finished: draw them once.
  if (job.status === state.drawnStatus) return active;
  state.drawnStatus = job.status;
  const body = $('detail-body');
  body.replaceChildren(...[specBlock(job), warningsBlock(job.warnings)].filter(Boolean));
  if (job.status === 'failed' && job.error) {
    body.append(el('p', { class: 'errors' }, `${job.error.title}: ${job.error.detail || ''}`));
  }
  if (job.status === 'succeeded') {
    if (job.spec && job.spec.sweep) await drawSweep(job, body);
    else await drawResults(job, body, null);
  }
  if (state.scrollPending && id === state.selected) {
    state.scrollPending = false;
    scrollToDetail();
  }
  return active;
}

function specBlock(job) {
  const { deck, train, speed } = describe(job.spec);
  return el('div', {},
    el('p', { class: 'facts' }, [deck, train, speed].filter(Boolean).join(' · ')),
    el('details', { class: 'spec' },
      el('summary', {}, 'Spec as run'),
      el('pre', {}, JSON.stringify(job.spec, null, 2))));
}

function warningsBlock(warnings) {
  if (!Array.isArray(warnings) || !warnings.length) return null;
  return el('ul', { class: 'warnings' }, warnings.map((w) => el('li', {},
    typeof w === 'string' ? w : [w.pointer ? el('code', {}, w.pointer) : null, ' ', w.detail || w.title || JSON.stringify(w)])));
}

// ---- Peaks in engineers' units -----------------------------------------------

/** Display unit per SI unit: the units an engineer reads. */
const UNITS = {
  m: ['mm', 1e3],
  N: ['kN', 1e-3],
  'm/s^2': ['m/s²', 1],
  '': ['', 1],
};

function inUnit(value, si) {
  const [unit, factor] = UNITS[si] || [si, 1];
  return { text: formatNumber(value * factor), unit };
}

/** The probe of an envelope as the series label writes it. */
function probeText(probe) {
  if (!probe) return '';
  const metres = (v) => String(Number(v.toFixed(3)));
  return `span ${probe.span}, x = ${metres(probe.x)} m, y = ${metres(probe.y)} m`;
}

/** The extreme of `pick` over the probes: value, time, probe. */
function extremeOver(probes, pick, which) {
  let best = null;
  for (const p of probes) {
    const e = p[pick];
    if (!e) continue;
    const candidate = which === 'abs'
      ? (Math.abs(e.max) >= Math.abs(e.min) ? { value: e.max, t: e.t_max } : { value: e.min, t: e.t_min })
      : { value: e[which], t: e[`t_${which}`] };
    const key = (c) => (which === 'min' ? -c.value : which === 'abs' ? Math.abs(c.value) : c.value);
    if (!best || key(candidate) > key(best)) best = { ...candidate, probe: p.probe };
  }
  return best;
}

/** The summary value of `key`: a number or `{value, t, ...}`. */
function summaryValue(summary, key) {
  const v = summary[key];
  if (v && typeof v === 'object') return { value: v.value, t: v.t ?? v.time };
  return typeof v === 'number' ? { value: v, t: summary[`t_${key}`] ?? summary[`${key}_t`] } : null;
}

/**
 * The rows of the peaks table: the summary's values, each with its time and
 * place from the envelopes where the summary does not say, and its limit
 * where the job has one.
 */
function peakRows(results, envelopes, checks) {
  const summary = results.summary || {};
  const probes = (envelopes && envelopes.probes) || [];
  const rows = [];
  const add = (key, label, si, where, check) => {
    const s = summaryValue(summary, key);
    const known = s && typeof s.value === 'number';
    if (!known && !(key in summary)) return;
    rows.push({ key, label, si, value: known ? s.value : null, t: known ? (s.t ?? (where && where.t)) : undefined, where: where ? where.where : '', check });
  };
  const at = (e) => (e ? { t: e.t, where: probeText(e.probe) } : null);
  add('min_bridge_displacement', 'Min deck displacement', 'm', at(extremeOver(probes, 'displacement', 'min')), /deck_(displacement|deflection)/);
  add('max_bridge_displacement', 'Max deck displacement', 'm', at(extremeOver(probes, 'displacement', 'max')));
  add('max_abs_bridge_acceleration', 'Max |deck acceleration|', 'm/s^2', at(extremeOver(probes, 'acceleration', 'abs')), /deck_acceleration/);
  const cars = (envelopes && envelopes.cars) || [];
  const worstCar = cars.reduce((a, c) => (!a || c.max_abs_acceleration > a.max_abs_acceleration ? c : a), null);
  add('max_abs_carbody_acceleration', 'Max |carbody acceleration|', 'm/s^2', worstCar ? { where: `car ${worstCar.car}` } : null, /carbody|comfort/);
  const onBridge = 'min_contact_force_whole_run' in summary ? { where: 'wheels on the bridge' } : null;
  add('min_contact_force', 'Min contact force', 'N', onBridge, /contact_force/);
  add('max_contact_force', 'Max contact force', 'N', onBridge);
  add('max_unloading_ratio', 'Max unloading ratio', '', onBridge, /unloading/);
  add('min_contact_force_whole_run', 'Min contact force, whole run', 'N', { where: 'lead-in and lead-out included' });
  add('max_contact_force_whole_run', 'Max contact force, whole run', 'N', { where: 'lead-in and lead-out included' });
  add('max_unloading_ratio_whole_run', 'Max unloading ratio, whole run', '', { where: 'lead-in and lead-out included' });
  // Whatever else the summary reports, as it names it.
  const shown = new Set(rows.map((r) => r.key));
  for (const key of Object.keys(summary)) {
    if (shown.has(key) || key.startsWith('t_') || key.endsWith('_t')) continue;
    const s = summaryValue(summary, key);
    if (s && typeof s.value === 'number') rows.push({ key, label: key.replaceAll('_', ' '), si: guessUnit(key), value: s.value, t: s.t, where: '' });
  }
  for (const row of rows) {
    row.limit = row.check ? (checks || []).find((c) => row.check.test(String(c.check))) || null : null;
  }
  return rows;
}

function guessUnit(key) {
  if (key.includes('acceleration')) return 'm/s^2';
  if (key.includes('displacement')) return 'm';
  if (key.includes('force')) return 'N';
  return '';
}

function peaksTable(results, envelopes, checks) {
  const rows = peakRows(results, envelopes, checks).map((row) => {
    const value = row.value === null ? { text: 'n/a', unit: '' } : inUnit(row.value, row.si);
    const limit = row.limit;
    const limitCell = limit && typeof limit.limit === 'number'
      ? [inUnit(limit.limit, row.si).text, ' ', verdictBadge(limit)]
      : '—';
    return el('tr', { 'data-key': row.key },
      el('th', { scope: 'row' }, row.label),
      el('td', { class: 'number' }, value.text),
      el('td', {}, value.unit),
      el('td', {}, typeof row.t === 'number' ? `t = ${formatNumber(row.t, 4)} s` : ''),
      el('td', {}, row.where || (row.value === null ? 'no carbodies (moving forces)' : '')),
      el('td', { class: 'limit' }, limitCell));
  });
  const timing = results.timing || {};
  const seconds = Object.values(timing).filter((v) => typeof v === 'number').reduce((a, b) => a + b, 0);
  return el('table', { class: 'peaks' },
    el('caption', {}, `Peak values (${results.steps} steps of ${formatNumber(results.dt)} s, computed in ${formatNumber(seconds, 3)} s)`),
    el('thead', {}, el('tr', {}, ['Quantity', 'Value', 'Unit', 'When', 'Where', 'Limit'].map((h) => el('th', { scope: 'col' }, h)))),
    el('tbody', {}, rows));
}

function verdictBadge(check) {
  const passed = check.passed === true;
  return el('span', { class: `badge ${passed ? 'succeeded' : 'failed'}` }, passed ? 'passes' : 'fails');
}

// ---- Results and plots -------------------------------------------------------

async function drawResults(job, body, checks) {
  const id = job.id;
  const [result, envelopes] = await Promise.all([
    api(`/v1/jobs/${id}/results`),
    api(`/v1/jobs/${id}/envelopes`),
  ]);
  if (!result.ok) {
    body.append(el('p', { class: 'errors' }, problemText(result)));
    return;
  }
  const results = result.body;
  const loss = results.summary && results.summary.contact_loss;
  const warnings = warningsBlock([
    ...(Array.isArray(results.warnings) ? results.warnings : []),
    ...(loss && typeof loss === 'object' ? [`A wheel left the rail: ${loss.first_contact} first at t = ${formatNumber(loss.first_t)} s`
      + `${loss.first_on_bridge ? ' on the bridge' : ' off the bridge'} (${loss.contacts} contact points, ${loss.steps} steps); `
      + 'the linear contact spring then pulls it down, so the results past this point overstate the contact.'] : []),
  ]);
  if (warnings) body.append(warnings);
  body.append(peaksTable(results, envelopes.ok ? envelopes.body : null, checks || results.checks));
  if (Array.isArray(results.frequencies_hz) && results.frequencies_hz.length) {
    body.append(el('p', {}, 'Natural frequencies of one span: ',
      results.frequencies_hz.map((f) => `${formatNumber(f)} Hz`).join(', '), '.'));
  }
  const series = (results.series || []).map((s) => (typeof s === 'string' ? { name: s } : s));
  body.append(el('p', { class: 'downloads' }, 'CSV: ', ...series.flatMap((s, k) => [
    k ? ' · ' : null,
    el('a', { href: `/v1/jobs/${id}/results/${encodeURIComponent(s.name)}?format=csv`, download: `${jobLabel(job)}-${s.name}.csv` }, s.name),
  ])));

  const plots = el('div', { class: 'plots' });
  body.append(el('h3', {}, 'Plots'), plots);
  const beam = job.spec && job.spec.bridge && job.spec.bridge.model === 'beam';
  plots.append(figure(`/v1/jobs/${id}/plots/envelope.svg`, beam ? 'Envelopes along the span' : 'Envelopes across the width at mid-span'));
  if (!beam) {
    plots.append(figure(`/v1/jobs/${id}/plots/acceleration_map.svg`, 'Mid-span acceleration across the width over time'));
  }
  for (const s of series) plots.append(await seriesPlot(id, s, results));
}

/**
 * A plot that never shows a broken image: the <img> stays hidden until it
 * has loaded; on failure the problem the server sent is shown instead.
 */
function plotImage(alt) {
  const img = el('img', { alt, hidden: true });
  const message = el('p', { class: 'plot-message', role: 'status' }, 'Drawing…');
  img.addEventListener('load', () => { img.hidden = false; message.textContent = ''; message.hidden = true; });
  img.addEventListener('error', async () => {
    img.hidden = true;
    message.hidden = false;
    const src = img.getAttribute('src');
    const answer = await api(src);
    if (img.getAttribute('src') !== src) return;
    message.className = 'plot-message errors';
    message.textContent = answer.ok ? 'The plot could not be shown.' : `No plot: ${problemText(answer)}`;
  });
  const show = (src) => {
    message.hidden = false;
    message.className = 'plot-message';
    message.textContent = 'Drawing…';
    img.src = src;
  };
  return { img, message, show };
}

function figure(src, caption) {
  const plot = plotImage(caption);
  plot.show(src);
  return el('figure', {}, plot.img, plot.message, el('figcaption', {}, caption));
}

/**
 * A series plot with a column chooser and a time window. The column labels
 * come from the series itself, fetched with one sample in `every` steps so
 * that only the first and last samples travel. A series without columns
 * (the carbodies of moving forces) gets a sentence, not an image.
 */
async function seriesPlot(id, s, results) {
  const name = s.name;
  let columns = Array.isArray(s.columns) ? s.columns : null;
  if (!columns || typeof s.columns === 'number') {
    const every = Math.max(1, results.steps || 1);
    const meta = await api(`/v1/jobs/${id}/results/${encodeURIComponent(name)}?every=${every}`);
    if (!meta.ok) {
      return el('figure', { class: 'series', 'data-series': name }, el('p', { class: 'plot-message errors' }, `No plot of ${name}: ${problemText(meta)}`), el('figcaption', {}, name));
    }
    columns = Array.isArray(meta.body.columns) ? meta.body.columns : [];
  }
  if (!columns.length) {
    return el('figure', { class: 'series empty', 'data-series': name },
      el('p', { class: 'plot-message' }, `${name}: nothing recorded for this job${name.startsWith('carbody') ? ' (moving forces have no carbodies)' : ''}.`),
      el('figcaption', {}, name));
  }
  const select = el('select', { multiple: true, size: Math.min(8, Math.max(2, columns.length)), 'aria-label': `${name} columns` },
    columns.map((column, k) => el('option', { value: k, selected: columns.length <= 30 || k < 8 }, column.label)));
  const from = el('input', { type: 'number', step: 'any', min: 0, placeholder: 'start', 'aria-label': `${name} from (s)` });
  const to = el('input', { type: 'number', step: 'any', min: 0, placeholder: 'end', 'aria-label': `${name} to (s)` });
  const plot = plotImage(`${name} time history`);

  const draw = () => {
    const chosen = Array.from(select.selectedOptions, (o) => o.value);
    const query = new URLSearchParams();
    if (chosen.length) query.set('columns', chosen.join(','));
    if (from.value !== '') query.set('from', from.value);
    if (to.value !== '') query.set('to', to.value);
    const text = query.toString();
    plot.show(`/v1/jobs/${id}/plots/${encodeURIComponent(name)}.svg${text ? `?${text}` : ''}`);
  };
  const form = el('form', { class: 'plot-controls', onsubmit: (e) => { e.preventDefault(); draw(); } },
    el('label', {}, 'Columns ', select),
    el('label', {}, 'From (s) ', from),
    el('label', {}, 'To (s) ', to),
    el('button', { type: 'submit', class: 'secondary' }, 'Draw'));
  draw();
  return el('figure', { class: 'series', 'data-series': name }, form, plot.img, plot.message, el('figcaption', {}, name));
}

// ---- A design check: verdicts, sweep plots, governing histories ---------------

/** The sweep's quantities: label and SI unit. */
const SWEEP_QUANTITIES = {
  max_deck_acceleration: ['Max deck acceleration', 'm/s^2'],
  max_deck_displacement: ['Max deck displacement', 'm'],
  max_deck_twist: ['Max deck twist over 3 m', 'm'],
  max_carbody_acceleration: ['Max carbody acceleration', 'm/s^2'],
  min_contact_force: ['Min contact force', 'N'],
  dynamic_factor: ["Dynamic factor φ'dyn", ''],
};

/** SI unit of a check's value, by the quantity it checks. */
function checkUnit(check) {
  if (check.unit) return check.unit;
  if (check.quantity && SWEEP_QUANTITIES[check.quantity]) return SWEEP_QUANTITIES[check.quantity][1];
  const name = check.check || '';
  if (name.includes('twist')) return 'm';
  if (name.includes('acceleration')) return 'm/s^2';
  if (name.includes('displacement') || name.includes('deflection')) return 'm';
  if (name.includes('force')) return 'N';
  return '';
}

const DYNAMIC_ANALYSIS_REASONS = {
  required_by_speed: 'the line speed is above 200 km/h',
  required_outside_figure: 'the span is outside the 4–100 m of Fig. 6.10',
  required_by_frequency: 'n0 is outside the Fig. 6.10 limits',
  not_required: 'n0 is inside the Fig. 6.10 limits at up to 200 km/h',
};

/** The rules of a design check that are no verdict on a peak (the report's `design`). */
function designFacts(design) {
  const facts = [];
  const analysis = design.dynamic_analysis;
  if (analysis) {
    const limits = Array.isArray(analysis.n0_limits_hz)
      ? ` (limits ${formatNumber(analysis.n0_limits_hz[0])}–${formatNumber(analysis.n0_limits_hz[1])} Hz)` : '';
    facts.push(`Dynamic analysis ${analysis.required ? 'required' : 'not required'}: ${DYNAMIC_ANALYSIS_REASONS[analysis.reason] || analysis.reason}; n0 = ${formatNumber(design.n0_hz)} Hz${limits}.`);
  }
  if (design.irregularity_allowance) facts.push(`φ'' = ${formatNumber(design.irregularity_allowance.value)}.`);
  const e = design.dynamic_enhancement;
  if (e) facts.push(`Dynamic enhancement 1 + φ'dyn + φ''/2 = ${formatNumber(e.value)} (${e.train} at ${formatNumber(e.speed_kmh)} km/h).`);
  const c = design.comfort;
  if (c) {
    const peak = inUnit(c.value, 'm/s^2');
    facts.push(`Passenger comfort: ${String(c.level).replaceAll('_', ' ')} (${peak.text} ${peak.unit}, ${c.train} at ${formatNumber(c.speed_kmh)} km/h).`);
  }
  return el('p', { class: 'facts design-facts' }, facts.join(' '));
}

async function drawSweep(job, body) {
  const id = job.id;
  const result = await api(`/v1/jobs/${id}/sweep`);
  if (!result.ok) {
    body.append(el('p', { class: 'errors' }, problemText(result)));
    return;
  }
  const sweep = result.body;
  const checks = Array.isArray(sweep.checks) ? sweep.checks : [];
  const failed = checks.filter((c) => c.passed === false).length;
  body.append(el('p', { class: `verdict ${failed ? 'fails' : 'passes'}` },
    checks.length
      ? (failed ? `The deck fails ${failed} of ${checks.length} checks.` : `The deck passes all ${checks.length} checks.`)
      : 'No checks were made.'));
  body.append(el('table', { class: 'checks' },
    el('caption', {}, 'Verdicts (each at its governing train and speed)'),
    el('thead', {}, el('tr', {}, ['Verdict', 'Check', 'Value', 'Limit', 'Unit', 'Train', 'Speed', 'Clause'].map((h) => el('th', { scope: 'col' }, h)))),
    el('tbody', {}, checks.map((c) => {
      const si = checkUnit(c);
      const value = typeof c.value === 'number' ? inUnit(c.value, si) : { text: String(c.value ?? ''), unit: '' };
      const limit = typeof c.limit === 'number' ? inUnit(c.limit, si).text : String(c.limit ?? '');
      return el('tr', { 'data-check': c.check },
        el('td', {}, verdictBadge(c)),
        el('th', { scope: 'row' }, String(c.check || '').replaceAll('_', ' ')),
        el('td', { class: 'number' }, value.text),
        el('td', { class: 'number' }, limit),
        el('td', {}, value.unit),
        el('td', {}, c.train ?? ''),
        el('td', { class: 'number' }, typeof c.speed_kmh === 'number' ? `${formatNumber(c.speed_kmh)} km/h` : ''),
        el('td', {}, c.clause ?? '', c.confirmed === false ? el('span', { class: 'unconfirmed', title: 'The rule is not confirmed against the standard\'s text' }, ' (to be confirmed)') : null));
    }))));

  const design = sweep.design && typeof sweep.design === 'object' ? sweep.design : null;
  if (design) body.append(designFacts(design));

  const governing = sweep.governing && typeof sweep.governing === 'object' ? Object.entries(sweep.governing) : [];
  if (governing.length) {
    body.append(el('p', { class: 'facts' }, 'Governing: ', governing.map(([quantity, g], k) => [
      k ? '; ' : '',
      `${(SWEEP_QUANTITIES[quantity] || [quantity.replaceAll('_', ' ')])[0]}: ${g && g.train ? g.train : ''}${g && typeof g.speed_kmh === 'number' ? ` at ${formatNumber(g.speed_kmh)} km/h` : ''}`,
    ])));
  }
  const resonances = Array.isArray(sweep.resonances) ? sweep.resonances : [];
  if (resonances.length) {
    body.append(el('details', { class: 'spec' }, el('summary', {}, `Resonance speeds in the range (${resonances.length})`),
      el('p', {}, resonances.map((r) => (typeof r === 'number' ? `${formatNumber(r)} km/h`
        : `${r.train ?? ''}${r.i !== undefined ? ` i = ${r.i}` : ''}: ${formatNumber(r.speed_kmh ?? r.v_kmh ?? r.speed)} km/h`)).join(' · '))));
  }
  const rows = Array.isArray(sweep.rows) ? sweep.rows : [];
  body.append(el('p', { class: 'downloads' }, `${rows.length} runs. `,
    el('a', { href: `/v1/jobs/${id}/sweep?format=csv`, download: `${jobLabel(job)}-sweep.csv` }, 'Rows as CSV')));

  const plots = el('div', { class: 'plots' });
  body.append(el('h3', {}, 'Peaks against speed'), plots);
  for (const [quantity, [label]] of Object.entries(SWEEP_QUANTITIES)) {
    // A quantity no run has (carbodies of moving forces) gets no plot.
    if (rows.length && !rows.some((r) => typeof r[quantity] === 'number')) continue;
    plots.append(figure(`/v1/jobs/${id}/plots/sweep.svg?quantity=${quantity}`, `${label} against speed: each train, the envelope, the limit and the resonance speeds`));
  }

  const governingRun = el('div', { class: 'governing' });
  const kept = sweep.results_run;
  body.append(el('h3', {}, 'Governing run'), governingRun);
  if (kept && kept.train) {
    governingRun.append(el('p', { class: 'facts' },
      `${kept.train} at ${formatNumber(kept.speed_kmh)} km/h, the run that governs ${String(kept.check || '').replaceAll('_', ' ')}, with every time history:`));
  }
  const results = await api(`/v1/jobs/${id}/results`);
  if (results.ok) await drawResults(job, governingRun, checks);
  else governingRun.append(el('p', { class: 'hint' }, `No time histories: ${problemText(results)}`));
}

// ---- Start ---------------------------------------------------------------------

function readHash() {
  const match = /^#job=([0-9a-fA-F-]+)$/.exec(location.hash);
  const id = match ? match[1] : null;
  if (id === state.selected) return;
  showJob(id);
}

function loadExample(name) {
  $('spec').value = EXAMPLES[name];
  showErrors([]);
  const spec = readSpec();
  if (spec) { writeSpec(spec); jsonToForm(spec); }
}

async function start() {
  $('job-form').addEventListener('submit', submitJob);
  $('example-plate').addEventListener('click', () => loadExample('plate'));
  $('example-beam').addEventListener('click', () => loadExample('beam'));
  $('spec').addEventListener('input', () => {
    try {
      const spec = JSON.parse($('spec').value);
      if (spec && typeof spec === 'object' && !Array.isArray(spec)) {
        $('spec').setAttribute('aria-invalid', 'false');
        $('form-status').textContent = '';
        jsonToForm(spec);
        return;
      }
    } catch { /* below */ }
    $('spec').setAttribute('aria-invalid', 'true');
  });
  for (const radio of document.querySelectorAll('input[name="mode"]')) {
    radio.addEventListener('change', () => switchMode(radio.value));
  }
  $('tick-hslm').addEventListener('click', () => tickTrains((name) => /^HSLM-A/.test(name)));
  $('tick-none').addEventListener('click', () => tickTrains(() => false));
  window.addEventListener('hashchange', readHash);
  readHash();
  schedule(0);
  await Promise.all([loadSchema(), loadPresets()]);
  buildFields();
  loadExample('plate');
  document.body.dataset.ready = 'true';
}

start();
