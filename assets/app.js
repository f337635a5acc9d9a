// The tbis page: recent jobs with live progress, a job form, and the
// results of a finished job (peak values, CSV links, SVG plots).
// Plain browser JavaScript, no build step. Every value from the server is
// written with textContent (never innerHTML), so a job name cannot inject
// markup.
'use strict';

const EXAMPLES = {
  plate: '{"bridge": {"model": "plate"}}',
  beam: '{"bridge": {"model": "beam"}}',
};
const ACTIVE = new Set(['queued', 'running']);
/** Poll every second while a job is queued or running, rarely otherwise. */
const FAST_POLL_MS = 1000;
const IDLE_POLL_MS = 15000;

/** Units and readable names of the summary's peak values (openapi.yaml, ResultsIndex). */
const SUMMARY = {
  min_bridge_displacement: ['Min bridge displacement', 'm'],
  max_bridge_displacement: ['Max bridge displacement', 'm'],
  max_abs_bridge_acceleration: ['Max |bridge acceleration|', 'm/s²'],
  max_abs_carbody_acceleration: ['Max |carbody acceleration|', 'm/s²'],
  min_contact_force: ['Min contact force', 'N'],
  max_contact_force: ['Max contact force', 'N'],
  max_unloading_ratio: ['Max unloading ratio', ''],
};

const state = {
  /** Id of the job shown in the detail section, from the URL hash. */
  selected: null,
  /** Status of the selected job when its detail was last drawn. */
  drawnStatus: null,
  pollTimer: null,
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
    if (child === null || child === undefined) continue;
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

function jobLabel(job) {
  return job.name || (job.spec && job.spec.name) || job.id.slice(0, 8);
}

/** The bridge model; only the full job resource carries the spec, list items do not. */
function jobModel(job) {
  return (job.spec && job.spec.bridge && job.spec.bridge.model) || '';
}

function formatTime(iso) {
  if (!iso) return '';
  const date = new Date(iso);
  return Number.isNaN(date.getTime()) ? iso : date.toLocaleString();
}

/** A number with 4 significant digits, in exponent form when small or large. */
function formatNumber(value) {
  if (typeof value !== 'number' || !Number.isFinite(value)) return String(value);
  const magnitude = Math.abs(value);
  return magnitude !== 0 && (magnitude < 1e-2 || magnitude >= 1e5)
    ? value.toExponential(3)
    : String(Number(value.toPrecision(4)));
}

function progressCell(job) {
  const fraction = typeof job.progress === 'number' ? job.progress : 0;
  const percent = Math.round(fraction * 100);
  return el('td', { class: 'progress' },
    el('progress', { max: 1, value: fraction, 'aria-label': `${jobLabel(job)} progress` }),
    ` ${percent} %`);
}

// ---- Job list --------------------------------------------------------------

async function refreshJobs() {
  const result = await api('/v1/jobs?limit=20');
  const tbody = $('job-table').querySelector('tbody');
  if (!result.ok) {
    $('jobs-status').textContent = problemText(result);
    return false;
  }
  const jobs = Array.isArray(result.body) ? result.body : (result.body.jobs || []);
  $('jobs-status').textContent = jobs.length ? '' : 'No jobs yet: submit one above.';
  tbody.replaceChildren(...jobs.map((job) => {
    const select = () => selectJob(job.id);
    return el('tr', { class: job.id === state.selected ? 'selected' : null, 'data-status': job.status },
      el('td', {}, el('a', { href: `#job=${job.id}`, title: job.id }, jobLabel(job))),
      el('td', {}, el('span', { class: `badge ${job.status}` }, job.cancel_requested ? 'cancelling' : job.status)),
      progressCell(job),
      el('td', {}, formatTime(job.created_at)),
      el('td', {}, ACTIVE.has(job.status)
        ? el('button', { type: 'button', class: 'secondary small', onclick: () => cancelJob(job.id) }, 'Cancel')
        : el('button', { type: 'button', class: 'secondary small', onclick: select }, 'Show')));
  }));
  return jobs.some((job) => ACTIVE.has(job.status));
}

async function cancelJob(id) {
  const result = await api(`/v1/jobs/${id}/cancel`, { method: 'POST' });
  if (!result.ok) $('jobs-status').textContent = problemText(result);
  schedule(0);
}

/** Refreshes the list and the selected job, then polls again. */
async function tick() {
  const anyActive = await refreshJobs();
  const selectedActive = state.selected ? await refreshDetail() : false;
  schedule(anyActive || selectedActive ? FAST_POLL_MS : IDLE_POLL_MS);
}

function schedule(ms) {
  clearTimeout(state.pollTimer);
  state.pollTimer = setTimeout(tick, ms);
}

// ---- Submitting ------------------------------------------------------------

function problemText(result) {
  const body = result.body || {};
  const head = body.title || `HTTP ${result.status}`;
  return body.detail ? `${head}: ${body.detail}` : head;
}

function showErrors(items) {
  const list = $('form-errors');
  list.replaceChildren(...items.map(({ pointer, detail }) =>
    el('li', {}, pointer ? el('code', {}, pointer) : null, pointer ? ' ' : null, detail)));
  list.hidden = items.length === 0;
  $('spec').setAttribute('aria-invalid', items.length ? 'true' : 'false');
}

async function submitJob(event) {
  event.preventDefault();
  const text = $('spec').value;
  showErrors([]);
  try {
    JSON.parse(text);
  } catch (error) {
    $('form-status').textContent = 'Not valid JSON.';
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

// ---- A job's detail ----------------------------------------------------------

function selectJob(id) {
  if (location.hash !== `#job=${id}`) {
    location.hash = `job=${id}`; // hashchange does the rest
    return;
  }
  state.selected = id;
  state.drawnStatus = null;
  $('detail').hidden = false;
  $('detail-body').replaceChildren();
  schedule(0);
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
  // Results do not change once a job has finished: draw them once.
  if (job.status === state.drawnStatus) return active;
  state.drawnStatus = job.status;
  const body = $('detail-body');
  body.replaceChildren(specBlock(job));
  if (job.status === 'failed' && job.error) {
    body.append(el('p', { class: 'errors' }, `${job.error.title}: ${job.error.detail || ''}`));
  }
  if (job.status === 'succeeded') await drawResults(job, body);
  return active;
}

function specBlock(job) {
  return el('details', { class: 'spec' },
    el('summary', {}, 'Spec as run'),
    el('pre', {}, JSON.stringify(job.spec, null, 2)));
}

async function drawResults(job, body) {
  const id = job.id;
  const result = await api(`/v1/jobs/${id}/results`);
  if (!result.ok) {
    body.append(el('p', { class: 'errors' }, problemText(result)));
    return;
  }
  const results = result.body;
  body.append(peaksTable(results));
  if (Array.isArray(results.frequencies_hz) && results.frequencies_hz.length) {
    body.append(el('p', {}, 'Natural frequencies of one span: ',
      results.frequencies_hz.map((f) => `${formatNumber(f)} Hz`).join(', '), '.'));
  }
  const series = results.series || [];
  body.append(el('p', { class: 'downloads' }, 'CSV: ', ...series.flatMap((name, k) => [
    k ? ' · ' : null,
    el('a', { href: `/v1/jobs/${id}/results/${encodeURIComponent(name)}?format=csv`, download: `${jobLabel(job)}-${name}.csv` }, name),
  ])));

  const plots = el('div', { class: 'plots' });
  body.append(el('h3', {}, 'Plots'), plots);
  plots.append(figure(`/v1/jobs/${id}/plots/envelope.svg`, 'Envelopes across the width at mid-span'));
  if (jobModel(job) === 'plate') {
    plots.append(figure(`/v1/jobs/${id}/plots/acceleration_map.svg`, 'Mid-span acceleration across the width over time'));
  }
  for (const name of series) plots.append(await seriesPlot(id, name, results));
}

function peaksTable(results) {
  const summary = results.summary || {};
  const rows = Object.entries(summary)
    .filter(([, value]) => value !== null && value !== undefined)
    .map(([key, value]) => {
      const [label, unit] = SUMMARY[key] || [key.replaceAll('_', ' '), ''];
      return el('tr', {}, el('th', { scope: 'row' }, label), el('td', { class: 'number' }, formatNumber(value)), el('td', {}, unit));
    });
  const timing = results.timing || {};
  const seconds = Object.values(timing).filter((v) => typeof v === 'number').reduce((a, b) => a + b, 0);
  return el('table', { class: 'peaks' },
    el('caption', {}, `Peak values (${results.steps} steps of ${formatNumber(results.dt)} s, computed in ${formatNumber(seconds)} s)`),
    el('tbody', {}, rows));
}

function figure(src, caption) {
  const img = el('img', { alt: caption, loading: 'lazy' });
  const message = el('p', { class: 'errors', role: 'status' });
  explainFailures(img, message);
  img.src = src;
  return el('figure', {}, img, message, el('figcaption', {}, caption));
}

/** An <img> cannot show a problem+json body: on failure, fetch it to say what went wrong. */
function explainFailures(img, message) {
  img.addEventListener('error', async () => {
    message.textContent = problemText(await api(img.src));
  });
}

/**
 * A series plot with a column chooser and a time window. The column labels
 * come from the series itself, fetched with one sample in `every` steps so
 * that only the first and last samples travel.
 */
async function seriesPlot(id, name, results) {
  const every = Math.max(1, results.steps || 1);
  const meta = await api(`/v1/jobs/${id}/results/${encodeURIComponent(name)}?every=${every}`);
  const columns = meta.ok && Array.isArray(meta.body.columns) ? meta.body.columns : [];
  const select = el('select', { multiple: true, size: Math.min(8, Math.max(2, columns.length)), 'aria-label': `${name} columns` },
    columns.map((column, k) => el('option', { value: k, selected: columns.length <= 30 || k < 8 }, column.label)));
  const from = el('input', { type: 'number', step: 'any', min: 0, placeholder: 'start', 'aria-label': `${name} from (s)` });
  const to = el('input', { type: 'number', step: 'any', min: 0, placeholder: 'end', 'aria-label': `${name} to (s)` });
  const img = el('img', { alt: `${name} time history`, loading: 'lazy' });
  const message = el('p', { class: 'errors', role: 'status' });

  const draw = () => {
    const chosen = Array.from(select.selectedOptions, (o) => o.value);
    const query = new URLSearchParams();
    if (chosen.length) query.set('columns', chosen.join(','));
    if (from.value !== '') query.set('from', from.value);
    if (to.value !== '') query.set('to', to.value);
    message.textContent = '';
    img.src = `/v1/jobs/${id}/plots/${encodeURIComponent(name)}.svg?${query}`;
  };
  explainFailures(img, message);
  const form = el('form', { class: 'plot-controls', onsubmit: (e) => { e.preventDefault(); draw(); } },
    el('label', {}, 'Columns ', select),
    el('label', {}, 'From (s) ', from),
    el('label', {}, 'To (s) ', to),
    el('button', { type: 'submit', class: 'secondary' }, 'Draw'));
  draw();
  return el('figure', { class: 'series' }, form, img, message, el('figcaption', {}, name));
}

// ---- Start -----------------------------------------------------------------

function readHash() {
  const match = /^#job=([0-9a-fA-F-]+)$/.exec(location.hash);
  const id = match ? match[1] : null;
  if (id === state.selected) return;
  state.selected = id;
  state.drawnStatus = null;
  $('detail').hidden = !id;
  $('detail-body').replaceChildren();
  schedule(0);
}

$('job-form').addEventListener('submit', submitJob);
$('example-plate').addEventListener('click', () => { $('spec').value = EXAMPLES.plate; showErrors([]); });
$('example-beam').addEventListener('click', () => { $('spec').value = EXAMPLES.beam; showErrors([]); });
window.addEventListener('hashchange', readHash);
readHash();
schedule(0);
