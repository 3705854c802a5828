// The page of `antcov serve`: reads the status and the picture on a bounded schedule
// (one request of each at a time, none while the page is hidden) and sends the
// controls' requests through the HTTP API, showing every answer or refusal.
'use strict';

const STATUS_EVERY_MS = __STATUS_EVERY_MS__;
const VIEW_EVERY_MS = __VIEW_EVERY_MS__;
// Longest a request may take before the page gives up on it.
const REQUEST_TIMEOUT_MS = 30000;

const $ = (id) => document.getElementById(id);

// The access token, if the server wants one: kept in this page's memory only.
let token = null;
let picture = null; // { bitmap, extent: [x0, y0, x1, y1] }
let lastStatus = null;
let frames = 0;

class Refusal extends Error {
  constructor(code, message) {
    super(message);
    this.code = code;
  }
}

// One API request; resolves with the JSON (or the Response for a picture), rejects
// with a Refusal carrying the API's own message.
async function api(method, path, body, raw) {
  const headers = {};
  if (token !== null) headers.Authorization = 'Bearer ' + token;
  const init = { method, headers, cache: 'no-store', signal: AbortSignal.timeout(REQUEST_TIMEOUT_MS) };
  if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    throw new Refusal(0, `${method} ${path}: no answer from the server (${e.message})`);
  }
  if (response.status === 401) askToken();
  if (!response.ok) {
    let text = await response.text();
    try {
      text = JSON.parse(text).error || text;
    } catch (_) {
      // Not JSON: the text as it came.
    }
    throw new Refusal(response.status, `${method} ${path}: ${response.status}: ${text}`);
  }
  return raw ? response : response.json();
}

function show(text, isError) {
  const m = $('message');
  m.textContent = text;
  m.classList.toggle('error', Boolean(isError));
}

function askToken() {
  const form = $('token-form');
  if (form.hidden) {
    form.hidden = false;
    $('token').focus();
  }
}

$('token-form').addEventListener('submit', (e) => {
  e.preventDefault();
  const t = $('token').value.trim();
  $('token').value = '';
  if (t === '') return;
  token = t;
  $('token-form').hidden = true;
  show('token set', false);
  refreshView();
});

// ---- status ----

function fmt(v, digits) {
  return Number.isFinite(v) ? v.toFixed(digits) : '–';
}

function rateText(rate) {
  return rate === 'max' ? 'max' : `${rate} × real time`;
}

function showStatus(s) {
  lastStatus = s;
  const state = $('state');
  state.textContent = s.paused ? 'paused' : 'running';
  state.className = 'badge ' + (s.paused ? 'paused' : 'running');
  $('st-time').textContent = `${fmt(s.time, 2)} s`;
  $('st-steps').textContent = String(s.steps);
  $('st-rate').textContent = rateText(s.rate);
  $('st-speed').textContent = `${fmt(s.sim_speed, 1)} × real time`;
  $('st-coverages').textContent = String(s.coverages);
  $('st-covered').textContent = `${fmt(100 * s.covered_fraction, 1)} % of coverage ${s.coverages + 1}`;
  const failed = s.robots.filter((r) => r.failed).length;
  const stuck = s.robots.filter((r) => r.stuck).length;
  $('st-robots').textContent = `${s.robots.length} (${failed} failed, ${stuck} stuck)`;
  $('st-clients').textContent = String(s.clients);
  $('st-recording').textContent = s.recording
    ? `${s.recording.file} (${(s.recording.bytes / 1048576).toFixed(1)} MiB)`
    : 'not recorded';
  document.body.dataset.steps = String(s.steps);
  drawView();
  drawPlot(s.cover_times);
}

async function refreshStatus() {
  try {
    showStatus(await api('GET', '/status'));
  } catch (e) {
    $('state').textContent = 'offline';
    $('state').className = 'badge offline';
  }
}

// ---- picture ----

function drawView() {
  const canvas = $('view');
  const ctx = canvas.getContext('2d');
  if (picture === null) return;
  const { bitmap, extent } = picture;
  if (canvas.width !== bitmap.width || canvas.height !== bitmap.height) {
    canvas.width = bitmap.width;
    canvas.height = bitmap.height;
  }
  ctx.drawImage(bitmap, 0, 0);
  if (lastStatus === null) return;
  const [x0, y0, x1, y1] = extent;
  const sx = canvas.width / (x1 - x0);
  const sy = canvas.height / (y1 - y0);
  const radius = Math.max(3, 0.15 * sx);
  ctx.font = `${Math.max(10, Math.round(canvas.width / 45))}px system-ui, sans-serif`;
  ctx.lineWidth = 1.5;
  for (const r of lastStatus.robots) {
    const px = (r.x - x0) * sx;
    const py = canvas.height - (r.y - y0) * sy;
    const h = (r.heading_deg * Math.PI) / 180;
    ctx.fillStyle = r.failed ? '#dc2626' : r.stuck ? '#f97316' : '#f59e0b';
    ctx.strokeStyle = '#111827';
    ctx.beginPath();
    ctx.arc(px, py, radius, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.lineTo(px + 2 * radius * Math.cos(h), py - 2 * radius * Math.sin(h));
    ctx.stroke();
    ctx.fillStyle = '#111827';
    ctx.fillText(String(r.id), px + radius + 2, py - radius - 2);
  }
}

async function refreshView() {
  try {
    const response = await api('GET', '/snapshot/view.png', undefined, true);
    const extent = (response.headers.get('x-antcov-extent') || '').split(' ').map(Number);
    const bitmap = await createImageBitmap(await response.blob());
    if (extent.length !== 4 || !extent.every(Number.isFinite)) {
      throw new Refusal(0, 'GET /snapshot/view.png: the answer gave no x-antcov-extent');
    }
    if (picture !== null) picture.bitmap.close();
    picture = { bitmap, extent };
    frames += 1;
    document.body.dataset.frames = String(frames);
    drawView();
  } catch (e) {
    // A 401 opened the token form; a 503 (snapshots busy) passes with the next poll.
    if (e.code !== 401 && e.code !== 503) show(e.message, true);
  }
}

// ---- cover-time plot ----

function drawPlot(times) {
  const canvas = $('plot');
  const ctx = canvas.getContext('2d');
  const w = canvas.width;
  const h = canvas.height;
  const left = 44;
  const bottom = 22;
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = '#374151';
  ctx.strokeStyle = '#9ca3af';
  ctx.font = '11px system-ui, sans-serif';
  ctx.beginPath();
  ctx.moveTo(left, 6);
  ctx.lineTo(left, h - bottom);
  ctx.lineTo(w - 6, h - bottom);
  ctx.stroke();
  if (times.length === 0) {
    ctx.fillText('no coverage finished yet', left + 10, h / 2);
    return;
  }
  // The newest 200 at most, so the plot stays legible and cheap on a long run.
  const shown = times.slice(-200);
  const first = times.length - shown.length + 1;
  const top = Math.max(...shown) * 1.1;
  const plotW = w - left - 10;
  const plotH = h - bottom - 10;
  const bar = plotW / shown.length;
  ctx.fillText(`${top.toFixed(0)} s`, 2, 14);
  ctx.fillText('0', left - 12, h - bottom);
  ctx.fillText(`coverage ${first}`, left, h - 6);
  ctx.fillText(`${times.length}`, w - 24, h - 6);
  ctx.fillStyle = '#2563eb';
  shown.forEach((t, i) => {
    const bh = (t / top) * plotH;
    ctx.fillRect(left + i * bar + 1, h - bottom - bh, Math.max(1, bar - 2), bh);
  });
  const mean = shown.reduce((a, b) => a + b, 0) / shown.length;
  const my = h - bottom - (mean / top) * plotH;
  ctx.strokeStyle = '#dc2626';
  ctx.beginPath();
  ctx.moveTo(left, my);
  ctx.lineTo(w - 6, my);
  ctx.stroke();
  ctx.fillStyle = '#dc2626';
  ctx.fillText(`mean ${mean.toFixed(1)} s`, left + 4, my - 3);
}

// ---- controls ----

function integer(id) {
  const v = $(id).value.trim();
  return /^-?\d+$/.test(v) ? Number(v) : v;
}

function number(id) {
  const v = $(id).value.trim();
  const n = Number(v);
  return v !== '' && Number.isFinite(n) ? n : v;
}

function control(id, describe, request) {
  $(id).addEventListener('click', async () => {
    const button = $(id);
    button.disabled = true;
    try {
      const answer = await request();
      show(describe(answer), false);
      await refreshStatus();
    } catch (e) {
      show(e.message, true);
    } finally {
      button.disabled = false;
    }
  });
}

function applied(answer) {
  return (answer.applied || [])
    .map((a) => `step ${a.step}: ${a.command.command} ${a.result}${a.robot !== undefined ? ' ' + a.robot : ''}`)
    .join('\n');
}

control('pause', (s) => `paused at ${fmt(s.time, 2)} s`, () => api('POST', '/pause'));
control('resume', (s) => `resumed at ${fmt(s.time, 2)} s`, () => api('POST', '/resume'));
control('step', (s) => `stepped to ${fmt(s.time, 2)} s (step ${s.steps})`, () =>
  api('POST', '/step', { steps: integer('step-n') }));
control('set-rate', (s) => `rate ${rateText(s.rate)}`, () => {
  const v = $('rate').value.trim();
  const n = Number(v);
  return api('POST', '/speed', { rate: v !== '' && Number.isFinite(n) ? n : v });
});
control('inject', applied, () => {
  const kind = $('fault-kind').value;
  const fault = kind === 'kidnap'
    ? { kind, robot: integer('fault-robot'), distance: number('fault-distance') }
    : { kind, count: integer('fault-count') };
  return api('POST', '/commands', { command: 'inject_fault', fault });
});
control('add-robot', applied, () => api('POST', '/commands', { command: 'add_robot' }));
control('remove-robot', applied, () =>
  api('POST', '/commands', { command: 'remove_robot', robot: integer('remove-id') }));

// ---- schedule ----

// Runs `task` every `every` ms after the previous run ended, skipping while hidden.
function every(ms, task) {
  const run = async () => {
    if (!document.hidden) await task();
    setTimeout(run, ms);
  };
  run();
}

every(STATUS_EVERY_MS, refreshStatus);
every(VIEW_EVERY_MS, refreshView);
