// replay.html in a real browser: Debian's Chromium (/usr/bin/chromium), headless, software
// rendering (SwiftShader), driven by playwright-core. No browser download. tests/browser/README.md
// says what each check means; tests/browser/run.sh makes the pages and runs this.
//
//   node replay.test.mjs --mpc <mpc binary> --shots <dir> [--readme <png>] <case.json>...
//
// A case: {"name", "page": replay.html, "spec": spec for `mpc fk` or null, "fk_links": n,
// "fps": true to measure the frame rate}.
import { chromium } from 'playwright-core';
import { execFileSync } from 'node:child_process';
import { readFileSync, statSync, mkdirSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const MAX_BYTES = 3 * 1024 * 1024;
const MIN_FPS = 30;
const FK_TOLERANCE = 1e-6;
// A picture changed when at least this many of its pixels differ (of 1200 x 760).
const MIN_CHANGED_PIXELS = 200;

const args = process.argv.slice(2);
const opt = (name) => {
  const i = args.indexOf(name);
  if (i < 0) return null;
  const v = args[i + 1];
  args.splice(i, 2);
  return v;
};
const mpc = opt('--mpc');
const shots = resolve(opt('--shots') || 'replay-shots');
const readme = opt('--readme');
const cases = args.map((f) => ({ ...JSON.parse(readFileSync(f, 'utf8')), file: f }));
if (!mpc || cases.length === 0) {
  console.error('usage: node replay.test.mjs --mpc <mpc> --shots <dir> [--readme <png>] <case.json>...');
  process.exit(2);
}
mkdirSync(shots, { recursive: true });

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: [
    '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--no-first-run', '--disable-quic',
  ],
});

/** The canvas's pixels right after showing step k (read in the same task as the render). */
async function picture(page, k) {
  return page.evaluate((k) => {
    if (k !== null) window.replay.seek(k);
    else window.replay.seek(window.replay.step());
    const c = document.querySelector('#view canvas');
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    return Array.from(g.getImageData(0, 0, t.width, t.height).data);
  }, k);
}

function changed(a, b) {
  let n = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 24) n += 1;
  }
  return n;
}

async function testCase(c) {
  const path = resolve(c.page);
  const url = pathToFileURL(path).href;
  console.log(`\n== ${c.name}: ${path}`);
  const bytes = statSync(path).size;
  check(bytes < MAX_BYTES, `page size ${(bytes / 1048576).toFixed(2)} MiB < 3 MiB`);
  const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (r) => { if (r.url() !== url) problems.push(`request outside the file: ${r.url()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.replay && window.replay.steps > 0, null, { timeout: 30000 });
  const info = await page.evaluate(() => ({ steps: window.replay.steps, modes: window.replay.modes, layers: window.replay.layers, links: window.replay.links, software: window.replay.software }));
  console.log(`   ${info.steps} steps, modes ${info.modes.join(', ')}, ${info.links.length} links, layers ${info.layers.join(', ')}; ${info.software ? 'software' : 'hardware'} rendering`);
  const last = info.steps - 1;

  // The robot alone at the first and the last step: its pixels moved.
  for (const l of info.layers) await page.evaluate((l) => window.replay.setLayer(l, l === 'robot'), l);
  const first = await picture(page, 0);
  await page.screenshot({ path: join(shots, `${c.name}-robot-first.png`) });
  const end = await picture(page, last);
  await page.screenshot({ path: join(shots, `${c.name}-robot-last.png`) });
  const moved = changed(first, end);
  check(moved >= MIN_CHANGED_PIXELS, `the robot's pixels moved from step 0 to step ${last}: ${moved} pixels`);

  // Every layer toggle changes the picture, at the step where the layer shows the most.
  for (const l of info.layers) await page.evaluate((l) => window.replay.setLayer(l, true), l);
  for (const l of info.layers) {
    const k = await page.evaluate((l) => {
      let best = -1;
      let most = 0;
      for (let k = window.replay.steps - 1; k >= 0; k--) {
        const n = window.replay.counts(k)[l];
        if (n > most) { most = n; best = k; }
      }
      return best;
    }, l);
    if (k < 0) { check(false, `layer '${l}' has a toggle but nothing to show`); continue; }
    const on = await picture(page, k);
    await page.evaluate((l) => window.replay.setLayer(l, false), l);
    const off = await picture(page, k);
    await page.screenshot({ path: join(shots, `${c.name}-without-${l.replace(/ /g, '-')}.png`) });
    await page.evaluate((l) => window.replay.setLayer(l, true), l);
    const n = changed(on, off);
    check(n >= 1, `toggling '${l}' at step ${k} changes ${n} pixels`);
  }

  // Each mode has its own run: switching changes the picture at the same step.
  if (info.modes.length > 1) {
    const k = Math.floor(info.steps / 2);
    const a = await picture(page, k);
    await page.evaluate((m) => window.replay.mode(m), info.modes[1]);
    const b = await picture(page, k);
    await page.screenshot({ path: join(shots, `${c.name}-${info.modes[1]}.png`) });
    await page.evaluate((m) => window.replay.mode(m), info.modes[0]);
    check(changed(a, b) >= MIN_CHANGED_PIXELS, `mode '${info.modes[1]}' differs from '${info.modes[0]}' at step ${k}`);
  }

  // The page's robot is mpc fk's: three links at two steps.
  if (c.spec) {
    for (const k of [Math.floor(info.steps / 3), last]) {
      const state = await page.evaluate((k) => window.replay.state(k), k);
      const out = execFileSync(mpc, ['fk', '--spec', c.spec, '--state', state.map((v) => v.toPrecision(17)).join(','), '--json']);
      const fk = JSON.parse(out.toString());
      const names = Object.keys(fk.links);
      const pick = [names[0], names[Math.floor(names.length / 2)], names[names.length - 1]];
      for (const name of pick) {
        const p = await page.evaluate(([k, n]) => { window.replay.seek(k); return window.replay.linkPosition(n); }, [k, name]);
        const q = fk.links[name].position;
        const err = p ? Math.max(...p.map((v, i) => Math.abs(v - q[i]))) : Infinity;
        check(err <= FK_TOLERANCE, `step ${k}: link ${name} at [${p && p.map((v) => v.toFixed(6))}] is mpc fk's within ${err.toExponential(2)} m`);
      }
    }
  }

  // Playback: the frame rate while playing at 1x, three windows of 3 s; their median counts.
  if (c.fps) {
    const windows = [];
    for (let i = 0; i < 3; i++) {
      await page.evaluate(() => { window.replay.seek(0); window.replay.play(); });
      const r = await page.evaluate(() => new Promise((done) => {
        const f0 = window.replay.frames;
        const t0 = performance.now();
        setTimeout(() => done({ frames: window.replay.frames - f0, s: (performance.now() - t0) / 1000 }), 3000);
      }));
      await page.evaluate(() => window.replay.pause());
      windows.push(r.frames / r.s);
    }
    const fps = [...windows].sort((a, b) => a - b)[1];
    const drawn = await page.evaluate(() => window.replay.drawn());
    check(fps >= MIN_FPS, `plays at ${fps.toFixed(1)} fps, the median of ${windows.map((f) => f.toFixed(1)).join(', ')} (3 s each; ${drawn.calls} draw calls, ${drawn.triangles} triangles a frame) >= ${MIN_FPS}`);
    writeFileSync(join(shots, `${c.name}-fps.json`), JSON.stringify({ fps, windows, ...drawn }) + '\n');
  }

  // The picture of the run, everything on, part-way through.
  await picture(page, Math.floor(info.steps * 0.55));
  await page.screenshot({ path: join(shots, `${c.name}.png`) });
  if (readme && c.readme) await page.screenshot({ path: readme });

  check(problems.length === 0, `no console error, page error or request outside the file${problems.length ? ':\n     ' + problems.join('\n     ') : ''}`);
  await page.close();
}

try {
  for (const c of cases) await testCase(c);
} finally {
  await browser.close();
}
console.log(`\n${failures === 0 ? 'all checks passed' : failures + ' checks failed'}; screenshots in ${shots}`);
process.exit(failures === 0 ? 0 : 1);
