// Plots on a canvas, in the style of Fig. 6 of the paper: D/epsilon per modality with
// the threshold line and the anomaly marked (6i), and an action's learned band of one
// dimension with the measured values (6g). Plain canvas drawing, no library.
'use strict';

const MODALITY_COLOURS = { pose: '#1f77b4', wrench: '#2ca02c', gripper: '#9467bd' };
const MODALITY_NAMES = ['pose', 'wrench', 'gripper'];
const DIMENSION_NAMES = ['x', 'y', 'z', 'qw', 'qx', 'qy', 'qz', 'fx', 'fy', 'fz',
  'tx', 'ty', 'tz', 'g', 'h'];

function plotFrame(canvas, xMax, yMin, yMax, yLabel) {
  const ctx = canvas.getContext('2d');
  const w = canvas.width, h = canvas.height;
  const box = { left: 52, right: w - 10, top: 10, bottom: h - 28 };
  ctx.clearRect(0, 0, w, h);
  ctx.font = '11px Helvetica, Arial, sans-serif';
  ctx.strokeStyle = '#999';
  ctx.strokeRect(box.left, box.top, box.right - box.left, box.bottom - box.top);
  const x = (v) => box.left + (box.right - box.left) * (xMax > 0 ? v / xMax : 0);
  const span = yMax - yMin || 1;
  const y = (v) => box.bottom - (box.bottom - box.top) * (v - yMin) / span;
  ctx.fillStyle = '#444';
  for (let k = 0; k <= 4; k++) {
    const v = yMin + span * k / 4;
    ctx.fillText(formatTick(v), 4, y(v) + 4);
    ctx.strokeStyle = '#eee';
    ctx.beginPath(); ctx.moveTo(box.left, y(v)); ctx.lineTo(box.right, y(v)); ctx.stroke();
  }
  for (let k = 0; k <= 5; k++) {
    const v = xMax * k / 5;
    ctx.fillText(String(Math.round(v)), x(v) - 8, box.bottom + 14);
  }
  ctx.fillText('step (50 Hz)', box.right - 70, h - 2);
  ctx.fillText(yLabel, box.left + 4, box.top + 12);
  return { ctx, x, y, box };
}

function formatTick(v) {
  const a = Math.abs(v);
  if (a >= 100) return v.toFixed(0);
  if (a >= 1) return v.toFixed(2);
  return v.toFixed(3);
}

function polyline(ctx, points, colour, width) {
  if (!points.length) return;
  ctx.strokeStyle = colour; ctx.lineWidth = width || 1.5;
  ctx.beginPath();
  points.forEach(([px, py], k) => (k ? ctx.lineTo(px, py) : ctx.moveTo(px, py)));
  ctx.stroke();
  ctx.lineWidth = 1;
}

function markAnomaly(plot, anomaly) {
  if (!anomaly) return;
  const marks = [[anomaly.t_thresh, '#ff7f0e', 't_thresh'], [anomaly.t_anomaly, '#d62728', 't_anomaly']];
  for (const [step, colour, name] of marks) {
    const px = plot.x(step);
    plot.ctx.strokeStyle = colour; plot.ctx.lineWidth = 1.5;
    plot.ctx.beginPath(); plot.ctx.moveTo(px, plot.box.top); plot.ctx.lineTo(px, plot.box.bottom);
    plot.ctx.stroke(); plot.ctx.lineWidth = 1;
    plot.ctx.fillStyle = colour; plot.ctx.fillText(name, px + 3, plot.box.top + 24 + (name === 't_anomaly' ? 12 : 0));
  }
}

// rows: [step, D/eps pose, D/eps wrench, D/eps gripper, x_0 .. x_14]
function drawRatios(canvas, trace, nSteps) {
  const rows = trace ? trace.rows : [];
  let top = 2.0;
  for (const r of rows) top = Math.max(top, Math.min(10, 1.1 * Math.max(r[1], r[2], r[3])));
  const last = rows.length ? rows[rows.length - 1][0] : 0;
  const plot = plotFrame(canvas, Math.max(nSteps || 0, last, 10), 0, top, 'D / epsilon');
  const ctx = plot.ctx;
  ctx.setLineDash([6, 4]); ctx.strokeStyle = '#444';
  ctx.beginPath(); ctx.moveTo(plot.box.left, plot.y(1)); ctx.lineTo(plot.box.right, plot.y(1)); ctx.stroke();
  ctx.setLineDash([]);
  MODALITY_NAMES.forEach((name, k) => {
    const points = rows.map((r) => [plot.x(r[0]), plot.y(Math.min(r[k + 1], top))]);
    polyline(ctx, points, MODALITY_COLOURS[name], 1.6);
    ctx.fillStyle = MODALITY_COLOURS[name];
    ctx.fillText(name, plot.box.right - 170 + 55 * k, plot.box.top + 12);
  });
  ctx.fillStyle = '#444'; ctx.fillText('threshold 1', plot.box.right - 70, plot.y(1) - 4);
  markAnomaly(plot, trace ? trace.anomaly : null);
}

function drawBand(canvas, band, trace) {
  const rows = trace ? trace.rows : [];
  if (!band) {
    plotFrame(canvas, 10, 0, 1, 'no action running yet');
    return;
  }
  const index = band.index;
  const lows = band.mean.map((m, k) => m - 2 * band.std[k]);
  const highs = band.mean.map((m, k) => m + 2 * band.std[k]);
  let yMin = Math.min(...lows), yMax = Math.max(...highs);
  for (const r of rows) { yMin = Math.min(yMin, r[4 + index]); yMax = Math.max(yMax, r[4 + index]); }
  const pad = 0.05 * (yMax - yMin || 1);
  const plot = plotFrame(canvas, band.mean.length - 1, yMin - pad, yMax + pad,
    `${band.action}: ${band.dimension}, mean +- 2 sigma`);
  const ctx = plot.ctx;
  ctx.fillStyle = 'rgba(31, 119, 180, 0.2)';
  ctx.beginPath();
  highs.forEach((v, k) => (k ? ctx.lineTo(plot.x(k), plot.y(v)) : ctx.moveTo(plot.x(k), plot.y(v))));
  for (let k = lows.length - 1; k >= 0; k--) ctx.lineTo(plot.x(k), plot.y(lows[k]));
  ctx.closePath(); ctx.fill();
  polyline(ctx, band.mean.map((v, k) => [plot.x(k), plot.y(v)]), '#1f77b4', 1.6);
  polyline(ctx, rows.map((r) => [plot.x(r[0]), plot.y(r[4 + index])]), '#000', 1.2);
  ctx.fillStyle = '#000'; ctx.fillText('measured', plot.box.right - 60, plot.box.top + 12);
  markAnomaly(plot, trace ? trace.anomaly : null);
}
