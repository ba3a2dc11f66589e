// The page of a cip_bt session: live state from the event stream, answers and
// teleoperation through the JSON API (docs/web.md). No external resources.
'use strict';

const token = new URLSearchParams(location.search).get('token');
const $ = (id) => document.getElementById(id);
const stats = { updates: 0, frames: 0, updateRate: 0, frameRate: 0 };
window.cipStats = stats;

const page = {
  state: null, graphRevision: null, graphInfo: null, treeLayout: 0, treeNodes: {},
  statuses: {}, frameShown: 0, frameLoading: false, frameUrl: null,
  trace: { id: 0, action: null, rows: [], anomaly: null, revision: null },
  band: null, bandKey: '', bandLoading: false, questionId: null, logCount: 0,
};
window.cipPage = page;  // what the page shows, for tests and the benchmark

function url(path) {
  if (!token) return path;
  return path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token);
}

function notice(text) { $('notice').textContent = text || ''; }

async function post(path, body) {
  const response = await fetch(url(path), {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body || {}),
  });
  let data = {};
  try { data = await response.json(); } catch (e) { data = {}; }
  if (!response.ok) notice(data.error || `HTTP ${response.status}`);
  return { ok: response.ok, status: response.status, data };
}

// -- the event stream -----------------------------------------------------------------

function connect() {
  const events = new EventSource(url('/api/events'));
  events.addEventListener('update', (e) => onUpdate(JSON.parse(e.data)));
  events.addEventListener('bye', () => { events.close(); setConnection('server stopped', false); });
  events.onopen = () => setConnection('live', true);
  events.onerror = () => setConnection('reconnecting', false);
}

function setConnection(text, live) {
  $('connection').textContent = text;
  $('connection').className = live ? 'pill live' : 'pill';
}

function onUpdate(update) {
  stats.updates += 1;
  const state = update.state;
  page.state = state;
  if (update.log && update.log.length) appendLog(update.log);
  if (update.trace) mergeTrace(update.trace);
  showHeader(state);
  showQuestion(state);
  showTeleop(state);
  showCamera(state);
  showGraph(state);
  showTree(state);
  showPlots();
}

function showHeader(state) {
  $('title').textContent = state.title;
  document.title = `cip_bt: ${state.title}`;
  $('revision').textContent = state.revision === null ? '-' : state.revision;
  const running = state.running ? `, ${state.running} step ${state.step}` : '';
  $('phase').textContent = (state.phase || '') + running;
  $('status').textContent = state.status || '-';
  $('rtf').textContent = state.rtf === null || state.rtf === undefined ? '-' : state.rtf.toFixed(2);
}

// -- the question -----------------------------------------------------------------------

function showQuestion(state) {
  const question = state.question;
  const id = question ? question.id : null;
  $('question-panel').classList.toggle('asking', Boolean(question));
  if (id === page.questionId) return;
  page.questionId = id;
  const answers = $('answers');
  answers.replaceChildren();
  $('question-context').replaceChildren();
  if (!question) {
    $('question-text').textContent = 'No question pending.';
    $('question-text').className = 'muted';
    return;
  }
  notice('');
  $('question-text').textContent = question.text;
  $('question-text').className = '';
  $('question-text').dataset.kind = question.kind;
  showContext(question);
  for (const choice of question.choices) {
    const button = document.createElement('button');
    button.id = `answer-${choice.id.replace(/[^a-zA-Z0-9_-]/g, '-')}`;
    button.dataset.choice = choice.id;
    button.textContent = choice.key ? `${choice.label} [${choice.key}]` : choice.label;
    button.onclick = () => answer(question.id, choice.id);
    answers.appendChild(button);
  }
}

function showContext(question) {
  const ratios = (question.context.anomaly || question.context.match || {}).ratios;
  if (!ratios) return;
  const table = document.createElement('table');
  table.className = 'ratios';
  for (const [name, value] of Object.entries(ratios)) {
    const row = table.insertRow();
    row.insertCell().textContent = `D/epsilon ${name}`;
    const cell = row.insertCell();
    cell.textContent = value.toFixed(2);
    if (value > 1) cell.className = 'over';
  }
  $('question-context').appendChild(table);
}

async function answer(questionId, choice) {
  for (const button of $('answers').querySelectorAll('button')) button.disabled = true;
  const result = await post(`/api/questions/${questionId}/answer`, { choice });
  if (!result.ok) for (const button of $('answers').querySelectorAll('button')) button.disabled = false;
}

// -- teleoperation ------------------------------------------------------------------------

const LINEAR = 0.08, ANGULAR = 0.5, SLOW = 0.3;
const KEYS = {
  w: ['linear', 0, 1], s: ['linear', 0, -1], a: ['linear', 1, 1], d: ['linear', 1, -1],
  r: ['linear', 2, 1], f: ['linear', 2, -1], q: ['angular', 2, 1], e: ['angular', 2, -1],
  i: ['angular', 1, 1], k: ['angular', 1, -1], j: ['angular', 0, -1], l: ['angular', 0, 1],
};
const held = new Set();
let slow = false, sending = false, moving = false, ending = false;

function recording() { return Boolean(page.state && page.state.teleop && page.state.teleop.recording); }
function demonstrationAsked() { return Boolean(page.state && page.state.question && page.state.question.kind === 'demonstration'); }

function showTeleop(state) {
  const on = recording();
  $('teleop-panel').style.display = state.teleop ? '' : 'none';
  $('recording').textContent = on ? 'recording' : '';
  $('recording').className = on ? 'pill recording' : 'pill';
  $('record-start').disabled = !demonstrationAsked();
  $('record-stop').disabled = !on;
  $('gripper').disabled = !on;
  if (!on) { held.clear(); ending = false; }
}

function velocity() {
  const linear = [0, 0, 0], angular = [0, 0, 0];
  for (const key of held) {
    const [kind, axis, sign] = KEYS[key];
    const speed = (kind === 'linear' ? LINEAR : ANGULAR) * (slow ? SLOW : 1);
    (kind === 'linear' ? linear : angular)[axis] += sign * speed;
  }
  return { linear, angular };
}

async function sendTeleop(extra) {
  if (!recording() || ending || (sending && !extra)) return;
  const command = { ...velocity(), duration: 0.3, ...(extra || {}) };
  sending = true;
  try { await post('/api/teleop', command); } finally { sending = false; }
}

setInterval(() => {
  if (held.size) { moving = true; sendTeleop(); } else if (moving) { moving = false; sendTeleop(); }
}, 100);

function stopMoving() { held.clear(); if (recording()) sendTeleop({ duration: 0 }); }

function startRecording() { if (demonstrationAsked()) post('/api/demonstration/start', {}); }
async function stopRecording() {
  held.clear();
  moving = false;
  if (recording()) await sendTeleop({ duration: 0 });  // stand still before the end
  ending = true;  // no command after the end, until the state says it ended
  post('/api/demonstration/stop', {});
}
function toggleGripper() { sendTeleop({ gripper: 'toggle' }); }

$('record-start').onclick = startRecording;
$('record-stop').onclick = stopRecording;
$('gripper').onclick = toggleGripper;

document.addEventListener('keydown', (event) => {
  if (event.target && event.target.tagName === 'SELECT') return;
  const key = event.key.toLowerCase();
  slow = event.shiftKey;
  if (key === 'enter') { event.preventDefault(); recording() ? stopRecording() : startRecording(); return; }
  if (recording()) {
    if (key === 'g' || key === ' ') { event.preventDefault(); if (!event.repeat) toggleGripper(); return; }
    if (KEYS[key]) { event.preventDefault(); held.add(key); }
    return;
  }
  const question = page.state && page.state.question;
  if (question && !event.repeat) {
    const choice = question.choices.find((c) => c.key && c.key === key);
    if (choice) answer(question.id, choice.id);
  }
});
document.addEventListener('keyup', (event) => {
  slow = event.shiftKey;
  held.delete(event.key.toLowerCase());
});
window.addEventListener('blur', stopMoving);
document.addEventListener('visibilitychange', () => { if (document.hidden) stopMoving(); });

// -- the camera ---------------------------------------------------------------------------

async function showCamera(state) {
  if (state.frame === null) { $('camera-note').textContent = 'this session has no camera'; return; }
  if (!state.frame || state.frame === page.frameShown || page.frameLoading) return;
  page.frameLoading = true;
  try {
    const response = await fetch(url('/api/frame.jpg'));
    if (!response.ok) return;
    const blob = await response.blob();
    const shown = URL.createObjectURL(blob);
    $('camera').src = shown;
    if (page.frameUrl) URL.revokeObjectURL(page.frameUrl);
    page.frameUrl = shown;
    page.frameShown = Number(response.headers.get('X-Frame')) || state.frame;
    stats.frames += 1;
    $('camera-note').textContent = `frame ${page.frameShown}`;
  } finally {
    page.frameLoading = false;
  }
}

// -- the task graph and the behaviour tree ------------------------------------------

async function showGraph(state) {
  if (state.revision !== null && state.revision !== page.graphRevision) {
    page.graphRevision = state.revision;
    page.graphInfo = null;  // no band is asked of an action the new revision may lack
    const [svg, info] = await Promise.all([
      fetch(url('/api/graph.svg')).then((r) => r.text()),
      fetch(url('/api/graph')).then((r) => r.json()),
    ]);
    $('graph').innerHTML = svg;
    $('graph').dataset.revision = String(info.revision);
    page.graphInfo = info;
    showEdits(info.edits);
  }
  if (!page.graphInfo) return;
  const visited = new Set(state.visited || []);
  for (const name of Object.keys(page.graphInfo.actions)) {
    const element = document.getElementById(`action-${name}`);
    if (!element) continue;
    element.classList.toggle('taken', visited.has(name));
    element.classList.toggle('running', state.running === name);
  }
  $('paths').textContent = 'paths: ' + (state.paths || []).map((p) => p.join(' -> ')).join(' | ');
}

function showEdits(edits) {
  const body = $('edits').tBodies[0];
  body.replaceChildren();
  for (const edit of edits) {
    const row = body.insertRow();
    row.insertCell().textContent = edit.revision;
    row.insertCell().textContent = edit.kind;
    row.insertCell().textContent = edit.summary;
  }
}

async function showTree(state) {
  const compiled = state.tree_revision;
  $('tree-revision').textContent = compiled === null || compiled === undefined ? '' :
    (compiled === state.revision ? `(revision ${compiled})`
      : `(compiled at revision ${compiled}; recompiled when the next run starts)`);
  if (state.tree_layout && state.tree_layout !== page.treeLayout) {
    const layout = state.tree_layout;
    page.treeLayout = layout;
    const svg = await fetch(url('/api/tree.svg')).then((r) => r.text());
    if (layout !== page.treeLayout) return;
    $('tree').innerHTML = svg;
    page.treeNodes = {};
    page.statuses = {};
    for (const element of $('tree').querySelectorAll('g.bt')) page.treeNodes[element.id.slice(3)] = element;
  }
  for (const [id, status] of Object.entries(state.statuses || {})) {
    const element = page.treeNodes[id];
    if (!element || page.statuses[id] === status) continue;
    element.setAttribute('class', `node bt ${status}`);
    page.statuses[id] = status;
  }
}

// -- the running action's plots -----------------------------------------------------------

function mergeTrace(trace) {
  if (trace.id !== page.trace.id) {
    page.trace = { id: trace.id, action: trace.action, rows: [], anomaly: null, revision: trace.revision };
  }
  if (trace.start === 0) page.trace.rows = trace.rows.slice();
  else if (trace.start === page.trace.rows.length) page.trace.rows.push(...trace.rows);
  page.trace.anomaly = trace.anomaly;
}

function showPlots() {
  const trace = page.trace;
  $('trace-action').textContent = trace.action ? `${trace.action} (run ${trace.id})` : '-';
  const dimension = $('dimension').value;
  const action = page.graphInfo && trace.action ? page.graphInfo.actions[trace.action] : null;
  const key = `${trace.action}@${page.graphInfo ? page.graphInfo.revision : ''}:${dimension}`;
  if (action && key !== page.bandKey && !page.bandLoading) {
    page.bandLoading = true;
    fetch(url(`/api/actions/${encodeURIComponent(trace.action)}/band?dimension=${dimension}`))
      .then((r) => (r.ok ? r.json() : null))
      .then((band) => { page.band = band; page.bandKey = key; })
      .finally(() => { page.bandLoading = false; });
  }
  drawRatios($('ratios'), trace, action ? action.n_steps : 0);
  drawBand($('band'), page.band && page.band.action === trace.action ? page.band : null, trace);
}
$('dimension').onchange = showPlots;

// -- the event log ------------------------------------------------------------------------

function appendLog(entries) {
  const list = $('log');
  for (const entry of entries) {
    const item = document.createElement('li');
    item.className = `kind-${entry.kind}`;
    item.textContent = entry.text.trim();
    list.appendChild(item);
    page.logCount += 1;
  }
  while (list.children.length > 500) list.removeChild(list.firstChild);
  list.scrollTop = list.scrollHeight;
}

// -- rates ----------------------------------------------------------------------------

let counted = { updates: 0, frames: 0, at: performance.now() };
setInterval(() => {
  const now = performance.now();
  const seconds = (now - counted.at) / 1000;
  stats.updateRate = (stats.updates - counted.updates) / seconds;
  stats.frameRate = (stats.frames - counted.frames) / seconds;
  counted = { updates: stats.updates, frames: stats.frames, at: now };
  $('update-rate').textContent = stats.updateRate.toFixed(1);
  $('frame-rate').textContent = stats.frameRate.toFixed(1);
}, 1000);

connect();
