// The side panels: the image with its tracked features (colour = track length, ring = stereo
// match), the stats text and small time plots (2D canvas).

// Track length -> colour: red (new) through yellow to green (long tracks, >= 20 frames).
export function trackColor(len) {
  const a = Math.min(1, (len - 1) / 19);
  return `rgb(${Math.round(255 * (1 - a))},${Math.round(80 + 175 * a)},40)`;
}

export class ImagePanel {
  constructor(img, canvas) {
    this.img = img;
    this.canvas = canvas;
    this.updates = 0;     // images shown so far (tests read it)
    this.loading = false; // one request at a time: a slow client asks less often, never queues
    this.features = [];
    this.size = [1, 1];
    img.addEventListener('load', () => { this.loading = false; this.updates++; this.draw(); });
    img.addEventListener('error', () => { this.loading = false; });
  }
  // Live: the newest frame's image; skipped while the previous one is still loading.
  request(url, features, size) {
    if (this.loading) return;
    this.loading = true;
    this.features = features; this.size = size;
    this.img.src = url;
  }
  draw() {
    const c = this.canvas, w = this.img.clientWidth, h = this.img.clientHeight;
    c.width = w; c.height = h;
    const g = c.getContext('2d');
    g.clearRect(0, 0, w, h);
    const sx = w / this.size[0], sy = h / this.size[1];
    for (const [u, v, len, stereo] of this.features) {
      g.fillStyle = trackColor(len);
      g.fillRect(u * sx - 2, v * sy - 2, 4, 4);
      if (stereo) { g.strokeStyle = '#4af'; g.beginPath(); g.arc(u * sx, v * sy, 4, 0, 2 * Math.PI); g.stroke(); }
    }
  }
}

// A line plot of several series over time: series = {name: {color, points: [[t, v], ...]}}.
export function drawPlot(canvas, title, series, cursorT) {
  const g = canvas.getContext('2d'), W = canvas.width, H = canvas.height;
  g.clearRect(0, 0, W, H);
  let t0 = Infinity, t1 = -Infinity, vmax = 0;
  for (const s of Object.values(series)) for (const [t, v] of s.points) { t0 = Math.min(t0, t); t1 = Math.max(t1, t); vmax = Math.max(vmax, v); }
  g.fillStyle = '#aaa'; g.font = '11px sans-serif';
  g.fillText(title + (vmax > 0 ? `  (max ${vmax.toPrecision(3)})` : ''), 4, 12);
  if (!(t1 > t0) || vmax <= 0) return;
  const x = t => 4 + (W - 8) * (t - t0) / (t1 - t0), y = v => H - 4 - (H - 20) * v / vmax;
  let lx = 4;
  for (const [name, s] of Object.entries(series)) {
    g.strokeStyle = s.color; g.beginPath();
    s.points.forEach(([t, v], i) => (i ? g.lineTo(x(t), y(v)) : g.moveTo(x(t), y(v))));
    g.stroke();
    g.fillStyle = s.color; g.fillText(name, lx + 180, 12); lx += 70;
  }
  if (cursorT !== undefined) { g.strokeStyle = '#fff'; g.beginPath(); g.moveTo(x(cursorT), 14); g.lineTo(x(cursorT), H); g.stroke(); }
}

// Error [m] -> colour: green (0) to red (the run's maximum).
export function errorColor(e, emax) {
  const a = emax > 0 ? Math.min(1, e / emax) : 0;
  return [a, 1 - a, 0.1];
}
