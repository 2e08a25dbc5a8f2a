// Browser test of the seamesh viewer, in Debian's Chromium driven by playwright-core.
//
//   node web/test/viewer.test.mjs --seamesh BUILD/bin/seamesh --data OUTPUT_DIR
//        [--chromium /usr/bin/chromium] [--out DIR_FOR_SCREENSHOTS]
//
// 1. `seamesh view DATA --port P` serves the page; Chromium loads it, waits for
//    window.__seameshReady (mesh parsed and drawn), takes a screenshot, checks
//    that the centre region differs from the background (the mesh was drawn),
//    flips the enhanced/raw texture toggle, and that no console error occurred.
// 2. `seamesh view DATA --static SITE` is opened from file:// and checked the same way.
// Exits 77 (CTest SKIP_RETURN_CODE) when Chromium or web/node_modules is missing.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const SKIP = 77;
const here = dirname(fileURLToPath(import.meta.url));

function arg(name, fallback) {
  const i = process.argv.indexOf(name);
  return i >= 0 && i + 1 < process.argv.length ? process.argv[i + 1] : fallback;
}

const seamesh = arg('--seamesh', process.env.SEAMESH_BIN);
const dataDir = arg('--data', process.env.SEAMESH_VIEWER_TEST_DIR);
const chromiumPath = arg('--chromium', process.env.SEAMESH_CHROMIUM || '/usr/bin/chromium');
const outDir = resolve(arg('--out', join(tmpdir(), 'seamesh-viewer-test')));

if (!existsSync(chromiumPath)) {
  console.log(`SKIP: no Chromium at ${chromiumPath} (apt-get install chromium)`);
  process.exit(SKIP);
}
let chromium;
try {
  ({ chromium } = await import(pathToFileURL(join(here, '..', 'node_modules', 'playwright-core', 'index.mjs')).href));
} catch (e) {
  console.log(`SKIP: playwright-core is not installed in web/node_modules (run: npm ci --prefix web): ${e.message}`);
  process.exit(SKIP);
}
if (!seamesh || !existsSync(seamesh)) throw new Error(`--seamesh: no seamesh binary at ${seamesh}`);
if (!dataDir || !existsSync(join(dataDir, 'scene.glb'))) throw new Error(`--data: no scene.glb in ${dataDir}`);
mkdirSync(outDir, { recursive: true });

const BACKGROUND = [0x0b, 0x1e, 0x2d];  // the viewer's clear colour (web/src/main.js)

function freePort() {
  return new Promise((res, rej) => {
    const s = createServer();
    s.once('error', rej);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => res(port));
    });
  });
}

// Starts `seamesh view` and resolves with {proc, url} once it printed its URL.
function startServer(port) {
  return new Promise((res, rej) => {
    const proc = spawn(seamesh, ['view', dataDir, '--port', String(port)], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => rej(new Error(`seamesh view printed no URL in 15 s:\n${out}`)), 15000);
    const onData = (d) => {
      out += d;
      const m = out.match(/(http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) {
        clearTimeout(timer);
        res({ proc, url: m[1] });
      }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.once('exit', (code) => rej(new Error(`seamesh view exited with ${code}:\n${out}`)));
  });
}

// PNG decoding without extra packages: let the page decode the screenshot in a canvas.
async function centreStats(page, png) {
  return page.evaluate(async ({ b64, bg }) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const x0 = Math.floor(img.width * 0.35), y0 = Math.floor(img.height * 0.35);
    const w = Math.floor(img.width * 0.3), h = Math.floor(img.height * 0.3);
    const d = ctx.getImageData(x0, y0, w, h).data;
    let differ = 0;
    let sum = [0, 0, 0];
    for (let i = 0; i < d.length; i += 4) {
      const diff = Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]);
      if (diff > 30) differ++;
      for (let k = 0; k < 3; k++) sum[k] += d[i + k];
    }
    const n = d.length / 4;
    return { fraction: differ / n, mean: sum.map((s) => s / n) };
  }, { b64: png.toString('base64'), bg: BACKGROUND });
}

// Pixels of the whole screenshot in the loop-edge colour (web/src/main.js COLORS.loop, 0xff3b6b).
async function loopColourPixels(page, png) {
  return page.evaluate(async (b64) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    // Right of the panel, whose legend swatch has the same colour.
    const x0 = Math.ceil(document.getElementById('panel').getBoundingClientRect().right * (img.width / window.innerWidth));
    const d = ctx.getImageData(x0, 0, img.width - x0, img.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - 0xff) + Math.abs(d[i + 1] - 0x3b) + Math.abs(d[i + 2] - 0x6b) < 60) n++;
    }
    return n;
  }, png.toString('base64'));
}

// Closures of summary.json with both positions (what the viewer draws as loop edges).
function loopEdgeCount() {
  const p = join(dataDir, 'summary.json');
  if (!existsSync(p)) return 0;
  const lc = JSON.parse(readFileSync(p, 'utf8')).loop_closing;
  if (!lc || !Array.isArray(lc.closures)) return 0;
  return lc.closures.filter((c) => c && Array.isArray(c.query_position) && Array.isArray(c.match_position)).length;
}

// Poses in a TUM file of the data folder (0 when absent).
function poseCount(file) {
  const p = join(dataDir, file);
  if (!existsSync(p)) return 0;
  return readFileSync(p, 'utf8').split(/\r?\n/).filter((l) => l.trim() && !l.trim().startsWith('#')).length;
}

const failures = [];
function check(cond, what) {
  console.log(`${cond ? 'ok  ' : 'FAIL'} ${what}`);
  if (!cond) failures.push(what);
}

async function exercise(context, url, label, withReport) {
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console.error: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  await page.setViewportSize({ width: 1024, height: 700 });
  await page.goto(url);
  try {
    await page.waitForFunction(() => window.__seameshReady === true || window.__seameshError, null, { timeout: 45000 });
  } catch (e) {
    errors.push(`viewer not ready in 45 s: ${e.message}`);
  }
  const state = await page.evaluate(() => ({ state: window.__seameshState, error: window.__seameshError }));
  check(!state.error, `${label}: viewer reports no error (${state.error || 'none'})`);
  check(state.state && state.state.mesh && state.state.triangles > 0,
    `${label}: mesh loaded (${state.state ? state.state.triangles : 0} triangles)`);
  // What the page drew must match the files of the folder.
  for (const [file, key] of [['trajectory.tum', 'trajectoryPoses'], ['groundtruth_aligned.tum', 'groundTruthPoses'],
    ['keyframes.tum', 'keyframes'], ['trajectory_online.tum', 'onlinePoses']]) {
    const expected = poseCount(file);
    if (state.state) check(state.state[key] === expected, `${label}: ${key} = ${state.state[key]}, ${file} has ${expected}`);
  }
  await page.mouse.move(1, 1);  // keep the pointer off the map
  const shot = await page.screenshot({ path: join(outDir, `${label}.png`) });
  const stats = await centreStats(page, shot);
  check(stats.fraction > 0.5, `${label}: centre region drawn (${(100 * stats.fraction).toFixed(1)}% of pixels differ from the background, mean RGB ${stats.mean.map((v) => v.toFixed(0)).join(',')})`);
  if (state.state) {
    const expected = loopEdgeCount();
    check(state.state.loopEdges === expected, `${label}: loopEdges = ${state.state.loopEdges}, summary.json has ${expected}`);
  }
  if (state.state && state.state.loopEdges > 0) {
    // The loop edges are drawn in their colour, and their toggle hides them.
    const on = await loopColourPixels(page, shot);
    await page.evaluate(() => window.__seameshSetLoops(false));
    await page.waitForTimeout(300);
    const off = await loopColourPixels(page, await page.screenshot({ path: join(outDir, `${label}-noloops.png`) }));
    await page.evaluate(() => window.__seameshSetLoops(true));
    check(on > off + 20, `${label}: loop edges drawn (${on} pixels in their colour, ${off} with the toggle off)`);
  }
  if (state.state && state.state.rawTexture) {
    await page.check('input[name=texture][value=raw]');
    await page.waitForTimeout(300);
    const raw = await centreStats(page, await page.screenshot({ path: join(outDir, `${label}-raw.png`) }));
    const delta = raw.mean.reduce((s, v, k) => s + Math.abs(v - stats.mean[k]), 0);
    check(delta > 5, `${label}: raw texture toggle changes the picture (mean RGB differs by ${delta.toFixed(1)})`);
  }
  if (state.state && state.state.report && withReport) {
    await page.click('#toggle-report');
    const frame = page.frameLocator('#report-frame');
    await frame.locator('#settings').waitFor({ timeout: 10000 }).catch(() => {});
    const n = await frame.locator('svg').count();
    check(n > 0, `${label}: report charts shown in the page (${n} SVG charts)`);
    await page.screenshot({ path: join(outDir, `${label}-report.png`) });
  }
  check(errors.length === 0, `${label}: no console errors${errors.length ? ':\n  ' + errors.join('\n  ') : ''}`);
  await page.close();
}

const profile = mkdtempSync(join(tmpdir(), 'seamesh-chromium-'));
let server = null;
let context = null;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    // Without the background-networking flags Chromium tries to reach Google
    // services, which a closed network refuses; SwiftShader gives WebGL without a GPU.
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  server = await startServer(await freePort());
  console.log(`serving ${dataDir} at ${server.url}`);
  await exercise(context, server.url, 'served', true);

  const site = join(outDir, 'static-site');
  rmSync(site, { recursive: true, force: true });
  const r = spawnSync(seamesh, ['view', dataDir, '--static', site], { encoding: 'utf8' });
  check(r.status === 0, `seamesh view --static exits 0 (${(r.stderr || '').trim()})`);
  if (r.status === 0) await exercise(context, pathToFileURL(join(site, 'index.html')).href, 'static-file', false);
} catch (e) {
  failures.push(String(e && e.stack ? e.stack : e));
  console.log('FAIL', e);
} finally {
  if (context) await context.close();
  if (server) server.proc.kill('SIGTERM');
  rmSync(profile, { recursive: true, force: true });
}
console.log(failures.length ? `\n${failures.length} check(s) failed; screenshots in ${outDir}` : `\nall checks passed; screenshots in ${outDir}`);
process.exit(failures.length ? 1 : 0);
