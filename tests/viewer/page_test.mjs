// The viewer page in headless Chromium (Debian's chromium, driven by playwright-core from
// web/node_modules). Usage:
//   node page_test.mjs live    DKVINS DATASET CONFIG WORKDIR   (dkvins run --viewer while the test watches)
//   node page_test.mjs offline DKVINS DATASET CONFIG WORKDIR   (dkvins view on that run, with a map.ply)
// Checks: no console errors; the 3D canvas is not blank (pixels of a screenshot); the page's
// trajectory has as many poses as the run's trajectory.tum; live: the image panel updates while
// the run goes. Writes WORKDIR/viewer_<mode>.png (the README's screenshot). Exit 77: skipped.
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const [mode, dkvins, dataset, config, work] = process.argv.slice(2);
const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../web');
const skip = why => { console.log(`SKIPPED: ${why}`); process.exit(77); };
const fail = why => { console.error(`FAIL: ${why}`); process.exitCode = 1; };

const chromiumPath = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find(p => fs.existsSync(p));
if (!chromiumPath) skip('chromium not found (Debian package chromium: bash scripts/install_deps.sh)');
let chromium;
try {
  chromium = createRequire(path.join(webDir, 'package.json'))('playwright-core').chromium;
} catch (e) {
  skip('playwright-core not found in web/node_modules (run `npm ci` in web/)');
}
if (!fs.existsSync(path.join(dataset, 'mav0'))) skip(`${dataset} not found (the build makes it: target vocab_default)`);

// Starts dkvins and resolves with [process, url] once it prints "viewer: URL".
function startDkvins(args) {
  return new Promise((resolve, reject) => {
    const p = spawn(dkvins, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error('no "viewer: URL" line within 60 s:\n' + out)), 60000);
    const onData = d => {
      out += d;
      const m = out.match(/viewer: (http:\/\/[^ \n]+)/);
      if (m) { clearTimeout(timer); resolve([p, m[1]]); }
    };
    p.stdout.on('data', onData);
    p.stderr.on('data', d => { out += d; });
    p.on('exit', code => reject(new Error(`dkvins exited (${code}) before serving:\n${out}`)));
  });
}

function poseCount(file) {
  return fs.readFileSync(file, 'utf8').split('\n').filter(l => l.trim() && !l.startsWith('#')).length;
}

// A small 3D Gaussian-splat PLY (the INRIA 3DGS layout): a coloured ring of splats, 0.6 m around the origin.
function writeSplatPly(file, n = 400) {
  const props = ['x', 'y', 'z', 'nx', 'ny', 'nz', 'f_dc_0', 'f_dc_1', 'f_dc_2', 'opacity',
    'scale_0', 'scale_1', 'scale_2', 'rot_0', 'rot_1', 'rot_2', 'rot_3'];
  const header = `ply\nformat binary_little_endian 1.0\nelement vertex ${n}\n` +
    props.map(p => `property float ${p}\n`).join('') + 'end_header\n';
  const body = Buffer.alloc(n * props.length * 4);
  for (let i = 0; i < n; i++) {
    const a = 2 * Math.PI * i / n;
    const v = [0.6 * Math.cos(a), 0.6 * Math.sin(a), 0.2 * Math.sin(3 * a), 0, 0, 1,
      Math.cos(a), Math.sin(a), -Math.cos(a), 3, -3, -3, -3, 1, 0, 0, 0];
    v.forEach((x, k) => body.writeFloatLE(x, (i * props.length + k) * 4));
  }
  fs.writeFileSync(file, Buffer.concat([Buffer.from(header), body]));
}

// Fraction of the screenshot's pixels that differ from its most common colour (the background).
async function nonBackgroundFraction(page, png) {
  return page.evaluate(async b64 => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data, count = new Map();
    for (let i = 0; i < d.length; i += 4) { const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2]; count.set(k, (count.get(k) || 0) + 1); }
    return 1 - Math.max(...count.values()) / (d.length / 4);
  }, png.toString('base64'));
}

const out = path.join(work, 'live');
let dk;
let browser;
let page;
const consoleAll = [];
try {
  fs.mkdirSync(work, { recursive: true });
  // The run starts once the page is connected (--viewer-wait) and plays at a quarter of the dataset
  // clock: under ASan on a loaded machine half the clock dropped 59 of 61 frames (--realtime drops
  // what it cannot keep up with) and the page saw too few images.
  browser = await chromium.launch({ executablePath: chromiumPath,
    args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--no-sandbox'] });
  let url;
  if (mode === 'live') {
    [dk, url] = await startDkvins(['run', '--dataset', dataset, '--config', config, '--out', out, '--overwrite',
      '--quiet', '--realtime', '--rate', '0.25', '--viewer', '--viewer-port', '0', '--viewer-hold',
      '--viewer-wait', '60']);
  } else {
    if (!fs.existsSync(path.join(out, 'trajectory.tum'))) skip(`${out} has no run (the live test makes it)`);
    const off = path.join(work, 'offline');
    fs.rmSync(off, { recursive: true, force: true });
    fs.cpSync(out, off, { recursive: true });
    writeSplatPly(path.join(off, 'map.ply'));
    [dk, url] = await startDkvins(['view', off, '--dataset', dataset, '--port', '0']);
  }
  page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const consoleErrors = [];
  page.on('console', m => { consoleAll.push(`${m.type()}: ${m.text()}`); if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', e => consoleErrors.push(String(e)));
  await page.goto(url);
  if (mode === 'live') {
    // Live: images arrive while the run goes (the run plays at the dataset clock).
    await page.waitForFunction(() => window.dkvins && window.dkvins.imageUpdates >= 3, null, { timeout: 30000 });
    const during = await page.evaluate(() => ({ images: window.dkvins.imageUpdates, finished: window.dkvins.finished }));
    if (during.finished) fail('the run finished before the page showed 3 images: not a live update');
    await page.waitForFunction(() => window.dkvins.finished, null, { timeout: 60000 });
    const images = await page.evaluate(() => window.dkvins.imageUpdates);
    if (!(images > during.images)) fail(`the image panel did not update during the run (${during.images} -> ${images})`);
    console.log(`image panel: ${images} updates during the run`);
  } else {
    await page.waitForFunction(() => window.dkvins && window.dkvins.finished, null, { timeout: 30000 });
    const map = await page.evaluate(() => window.dkvins.map);
    console.log(`map.ply drawn as: ${map}`);
    const splats = await page.evaluate(() => window.dkvins.splatCount);
    console.log(`map.ply: ${splats} splats loaded`);
    if (!map || splats !== 400) fail(`map.ply was not drawn (${map}, ${splats} of 400 splats)`);
    await page.waitForTimeout(1500);  // the splat renderer sorts on a worker
  }
  const length = await page.evaluate(() => window.dkvins.trajectoryLength);
  const expected = poseCount(path.join(out, 'trajectory.tum'));
  console.log(`trajectory: page ${length} poses, trajectory.tum ${expected}`);
  if (length !== expected) fail(`the page shows ${length} poses, the run wrote ${expected}`);
  await page.waitForTimeout(300);
  const shot = await page.locator('#canvas3d').screenshot();
  const fraction = await nonBackgroundFraction(page, shot);
  console.log(`3D canvas: ${(100 * fraction).toFixed(2)} % non-background pixels`);
  if (!(fraction > 0.005)) fail('the 3D canvas is blank');
  await page.screenshot({ path: path.join(work, `viewer_${mode}.png`) });
  if (consoleErrors.length) fail('console errors:\n  ' + consoleErrors.join('\n  '));
} catch (e) {
  const seen = page ? await page.evaluate(() => JSON.stringify(window.dkvins) + ' | ' +
    document.getElementById('status').textContent).catch(() => '') : '';
  if (seen) console.error('page state: ' + seen);
  fail((e.stack || String(e)) + '\npage console:\n  ' + consoleAll.slice(-20).join('\n  '));
} finally {
  if (browser) await browser.close();
  if (dk && dk.exitCode === null) { dk.kill('SIGINT'); await new Promise(r => dk.on('exit', r)); }
}
if (!process.exitCode) console.log(`PASS: viewer page (${mode})`);
