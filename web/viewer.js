// dkvins viewer page: live (`dkvins run --viewer`, server-sent events from /api/events) or a
// finished run (`dkvins view OUT`, /api/run) with a time slider. window.dkvins exposes counters
// the page tests read (tests/viewer/page_test.mjs).
import { Scene3D } from './scene.js';
import { ImagePanel, drawPlot, errorColor } from './panels.js';

const $ = id => document.getElementById(id);
const state = window.dkvins = { mode: '', trajectoryLength: 0, framesReceived: 0, finished: false, errors: [], map: '', splatCount: 0 };
const scene = new Scene3D($('canvas3d'));
const image = new ImagePanel($('image'), $('features'));
Object.defineProperty(state, 'imageUpdates', { get: () => image.updates });
$('follow').addEventListener('change', e => { scene.follow = e.target.checked; });
$('legend').innerHTML = '<span style="color:#3af">odometry</span><span style="color:#fa2">loop-corrected</span>' +
  '<span style="color:#888">ground truth</span><span style="color:#f36">loops</span><span style="color:#6f6">landmarks</span>';
const setStatus = text => { $('status').textContent = text; };

function showStats(s) {
  const ms = Object.entries(s.stage_ms || {}).map(([k, v]) => `  ${k.padEnd(16)} ${v.toFixed(2)} ms`).join('\n');
  $('stats').textContent = `frames ${s.frames}  keyframes ${s.keyframes}  resets ${s.resets}  loops ${s.loops}\n` +
    `fps ${(s.fps || 0).toFixed(1)}\n${ms}`;
}

function live() {
  state.mode = 'live';
  $('plot_error').style.display = 'none';  // no ground truth while running
  const timing = { tracking: { color: '#3af', points: [] }, estimator: { color: '#fa2', points: [] } };
  let keyframes = [], lastT = 0;
  const events = new EventSource('/api/events');
  events.addEventListener('trajectory', e => {
    const d = JSON.parse(e.data);
    if (d.from !== state.trajectoryLength) console.warn(`trajectory gap: ${state.trajectoryLength} -> ${d.from}`);
    scene.appendOdometry(d.points);
    state.trajectoryLength = d.from + d.points.length;
  });
  events.addEventListener('frame', e => {
    const f = JSON.parse(e.data);
    state.framesReceived++;
    lastT = f.t;
    if (f.pose) scene.setPose(f.pose);
    if (f.image.width > 0) image.request(`/api/image.jpg?v=${f.version}`, f.features, [f.image.width, f.image.height]);
    setStatus(`live: frame ${f.index}, t ${f.t.toFixed(2)} s, ${f.features.length} features, dropped ${f.dropped}`);
  });
  events.addEventListener('window', e => {
    const w = JSON.parse(e.data);
    keyframes = w.keyframes;
    scene.setKeyframes(w.keyframes);
    scene.setLandmarks(w.landmarks);
    scene.setLoopCorrected(w.corrected_keyframes);
    scene.setLoops(w.loops, w.corrected_keyframes.length ? w.corrected_keyframes : keyframes);
  });
  events.addEventListener('stats', e => {
    const s = JSON.parse(e.data);
    showStats(s);
    for (const k of Object.keys(timing)) { timing[k].points.push([lastT, s.stage_ms[k] || 0]); if (timing[k].points.length > 600) timing[k].points.shift(); }
    drawPlot($('plot_timing'), 'ms per frame', timing);
  });
  events.addEventListener('finished', e => {
    const d = JSON.parse(e.data);
    if (d.trajectory_loop.length) scene.setLoopCorrected(d.trajectory_loop);
    state.finished = true;
    setStatus(`live: run finished, ${state.trajectoryLength} poses`);
  });
  events.onerror = () => { if (state.finished) { events.close(); } else setStatus('live: connection lost, retrying...'); };
}

async function offline() {
  state.mode = 'offline';
  $('plot_timing').style.display = 'none';  // stats.json holds summaries, not per-frame times
  const run = await (await fetch('/api/run')).json();
  const traj = run.trajectory;
  scene.appendOdometry(traj);
  state.trajectoryLength = traj.length;
  scene.setKeyframes(run.keyframes);
  if (run.trajectory_loop.length) scene.setLoopCorrected(run.trajectory_loop);
  scene.setLoops(run.loops, run.keyframes);
  const notes = [...run.notes];
  const errorSeries = { ATE: { color: '#f55', points: run.errors || [] } };
  if (run.ground_truth) {
    scene.setGroundTruth(run.ground_truth);
    // Error colouring: each pose takes the error of the nearest associated pose in time.
    const errs = run.errors, emax = Math.max(...errs.map(e => e[1]));
    let j = 0;
    scene.colorOdometry(traj.map(p => {
      while (j + 1 < errs.length && Math.abs(errs[j + 1][0] - p[0]) <= Math.abs(errs[j][0] - p[0])) j++;
      return errs.length ? errorColor(errs[j][1], emax) : [0.2, 0.67, 1];
    }));
    notes.push(`ATE rmse ${(run.ate_rmse * 1000).toFixed(1)} mm (green 0 .. red ${(emax * 1000).toFixed(1)} mm)`);
  } else notes.push('no ground truth (pass --gt FILE or --dataset DIR with one)');
  if (run.map_ply) state.map = await scene.loadMap('/api/map.ply').catch(e => 'map.ply failed: ' + e.message);
  state.splatCount = scene.splatCount || 0;
  if (run.stats && run.stats.timing) showStats({ frames: run.stats.frames, keyframes: run.stats.keyframes,
    resets: run.stats.resets, loops: (run.loops || []).length, fps: run.stats.wall_time_s ? run.stats.frames / run.stats.wall_time_s : 0,
    stage_ms: Object.fromEntries(Object.entries(run.stats.timing).map(([k, v]) => [k + ' (median)', v.median_ms || 0])) });
  const slider = $('slider');
  $('timebar').classList.add('on');
  slider.max = traj.length - 1;
  slider.value = traj.length - 1;
  let imageTimer = 0;
  const show = () => {
    const k = +slider.value, p = traj[k];
    scene.showOdometryUpTo(k + 1);
    scene.setPosePosition(p[1], p[2], p[3]);
    $('time').textContent = `t ${(p[0] - traj[0][0]).toFixed(2)} s  (${k + 1}/${traj.length})`;
    drawPlot($('plot_error'), 'ATE error [m]', errorSeries, p[0]);
    if (run.images) { clearTimeout(imageTimer); imageTimer = setTimeout(() => image.request(`/api/image.jpg?t=${p[0]}`, [], [1, 1]), 50); }
  };
  slider.addEventListener('input', show);
  show();
  setStatus(`offline: ${run.out}, ${traj.length} poses. ${notes.join('; ')}${state.map ? '; map: ' + state.map : ''}`);
  state.finished = true;
}

fetch('/api/status').then(r => r.json()).then(s => (s.mode === 'live' ? live() : offline()))
  .catch(e => { console.error(e); setStatus('viewer: ' + e.message); });
window.addEventListener('error', e => state.errors.push(String(e.message)));
