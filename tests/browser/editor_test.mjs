// hv serve's page in a real headless browser (Debian's chromium, driven by puppeteer-core):
// open the page on a synthetic store, paint a region marquee and strokes on the walking
// figure with mouse events in two views (a capture camera and an orbited virtual camera),
// press Cut, check the overlay against the ground-truth ids (IoU), add a refinement stroke
// and check the overlay changes, apply a clone and undo it, drag the transform handles
// (an arrow moves along its axis, the ring turns; previews only), save the job, then replay the
// job with `hv run` on a fresh copy of the store and check that the selection and a view
// are what the page showed, bit for bit. A screenshot of each stage goes to OUT/.
//
//   node tests/browser/editor_test.mjs HV_BINARY OUT_DIR
// Exit 0: passed; 1: failed; 77: skipped (Chromium or puppeteer-core missing), with why.
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const [hvArg, outDir] = process.argv.slice(2);
const hv = hvArg && path.resolve(hvArg);
if (!hv || !outDir) { console.error('usage: node editor_test.mjs HV_BINARY OUT_DIR'); process.exit(2); }
const chromium = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find((p) => fs.existsSync(p));
if (!chromium) { console.log('SKIPPED: no Chromium (apt-get install chromium; scripts/install-deps.sh does)'); process.exit(77); }
let puppeteer;
try { puppeteer = (await import('puppeteer-core')).default; } catch (e) {
  console.log('SKIPPED: puppeteer-core is not installed (npm ci --prefix tests/browser; scripts/install-deps.sh does)');
  process.exit(77);
}

let failures = 0;
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures++; };
fs.mkdirSync(outDir, { recursive: true });
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'hv-browser-'));
const run = (...args) => execFileSync(hv, args, { cwd: work, encoding: 'utf8' });

// A synthetic store as hv demo makes it (4 cameras, 320 x 240), 4 frames.
run('synth', '-q', '--frames', '4', 'cap');
run('ingest', '-q', 'cap/capture.toml', 'store');
fs.cpSync(path.join(work, 'store'), path.join(work, 'original'), { recursive: true });

const server = spawn(hv, ['serve', 'store', '--job', 'edit.toml', '--mem', '512M'], { cwd: work });
let serverLog = '';
const url = await new Promise((resolve, reject) => {
  const t = setTimeout(() => reject(new Error('hv serve printed no URL in 20 s:\n' + serverLog)), 20000);
  server.stdout.on('data', (d) => {
    serverLog += d;
    const m = serverLog.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
    if (m) { clearTimeout(t); resolve(m[0]); }
  });
  server.stderr.on('data', (d) => { serverLog += d; });
  server.on('exit', (c) => reject(new Error(`hv serve exited (${c}):\n${serverLog}`)));
});

let browser;
try {
  browser = await puppeteer.launch({ executablePath: chromium, headless: true, args: ['--no-sandbox', '--disable-gpu'] });
} catch (e) {
  server.kill('SIGTERM');
  console.log('SKIPPED: Chromium does not start here: ' + e.message.split('\n')[0]);
  process.exit(77);
}

const page = await browser.newPage();
await page.setViewport({ width: 1100, height: 760 });
const shot = async (name) => page.screenshot({ path: path.join(outDir, name + '.png') });
const settle = async () => {
  await page.waitForFunction(() => !ui.rendering && !ui.again && document.getElementById('view').complete &&
                                   document.getElementById('view').naturalWidth > 0 && ui.lastView, { timeout: 20000 });
};

// Clicks an edit's button, checks its preview writes nothing, shoots it, then applies it
// and waits for the new version to be shown.
const previewThenApply = async (button, what, name) => {
  const before = await page.evaluate(() => ui.state.version);
  await page.click(button);
  await page.waitForFunction(() => !document.getElementById('edit-confirm').hidden, { timeout: 20000 });
  await settle();
  check(await page.evaluate((v) => ui.state.version === v, before), `the ${what} is shown before anything is written`);
  await shot(name);
  await page.click('#edit-apply');
  await page.waitForFunction((v) => ui.state.version > v, { timeout: 60000 }, before);
  await settle();
};

try {
  await page.goto(url);
  await settle();
  await shot('1-opened');

  // The figure's pixels in the current view, from the object-id view (ground truth:
  // the synthetic figure's label), and the selection's, from the mask view.
  const figureLabel = 5;  // kSynthFigure (ingest/synth/synth.h)
  const pixels = async (mode, selection) => page.evaluate(async (mode, selection, label) => {
    const view = currentView(1);
    const body = { frame: ui.frame, view, mode };
    if (selection) body.selection = selection;
    const blob = await (await api('/api/view', body)).blob();
    const bmp = await createImageBitmap(blob);
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const g = c.getContext('2d');
    g.drawImage(bmp, 0, 0);
    const d = g.getImageData(0, 0, bmp.width, bmp.height).data;
    // label_colour (jobs/serve/preview.cpp)
    const h = Math.imul(label, 2654435761) >>> 0;
    const want = [64 + (h >>> 24) % 192, 64 + (h >>> 16) % 192, 64 + (h >>> 8) % 192];
    const out = [];
    for (let i = 0; i < d.length; i += 4) {
      out.push(mode === 'ids' ? (d[i] === want[0] && d[i + 1] === want[1] && d[i + 2] === want[2] ? 1 : 0) : (d[i] > 127 ? 1 : 0));
    }
    return { w: bmp.width, h: bmp.height, m: out };
  }, mode, selection, figureLabel);
  const iou = (a, b) => { let i = 0, u = 0; for (let k = 0; k < a.length; k++) { i += a[k] & b[k]; u += a[k] | b[k]; } return u ? i / u : 0; };

  const tool = async (name) => page.click(`input[name=tool][value=${name}]`);
  // Drags the mouse through image pixels of the current view.
  const drag = async (points) => {
    const box = await (await page.$('#paint')).boundingBox();
    const v = await page.evaluate(() => currentView(1));
    const at = (x, y) => [box.x + (x + 0.5) * box.width / v.width, box.y + (y + 0.5) * box.height / v.height];
    await page.mouse.move(...at(points[0], points[1]));
    await page.mouse.down();
    for (let i = 2; i < points.length; i += 2) await page.mouse.move(...at(points[i], points[i + 1]), { steps: 4 });
    await page.mouse.up();
  };
  // What a user paints on the figure: a region around it, a line down it, lines beside it
  // and over the floor at its feet (placed from its box in this view).
  const paintFigure = async (truth) => {
    let x0 = truth.w, x1 = -1, y0 = truth.h, y1 = -1;
    for (let y = 0; y < truth.h; y++) for (let x = 0; x < truth.w; x++) {
      if (truth.m[y * truth.w + x]) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
    }
    const cx = (a) => Math.max(0, Math.min(truth.w - 1, Math.round(a))), cy = (a) => Math.max(0, Math.min(truth.h - 1, Math.round(a)));
    const bw = x1 - x0, bh = y1 - y0, mx = Math.round((x0 + x1) / 2);
    await tool('roi');
    await drag([cx(x0 - bw * 0.6), cy(y0 - bh / 6), cx(x1 + bw * 0.6), cy(y1 + bh / 8)]);
    await tool('object');
    const line = [];
    for (let y = Math.round(y0 + bh / 6); y <= y1 - bh / 6; y += 4) if (truth.m[y * truth.w + mx]) line.push(mx, y);
    await drag(line);
    await tool('background');
    const left = cx(x0 - bw / 4), right = cx(x1 + bw / 4), floor = cy(y1 + bh / 16);
    await drag([left, cy(y0), left, floor]);
    await drag([right, cy(y0), right, floor]);
    await drag([left, floor, right, floor]);
    return { x0, x1, y0, y1 };
  };

  // View 1: capture camera cam0, at the page's size (640 x 480).
  const truth1 = await pixels('ids');
  check(truth1.m.some((x) => x), 'the figure is in cam0\'s view');
  await paintFigure(truth1);
  await shot('2-painted-cam0');
  // View 2: orbit to a virtual camera, and paint there too.
  await tool('orbit');
  const box = await (await page.$('#paint')).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 70, box.y + box.height / 2 + 10, { steps: 8 });
  await page.mouse.up();
  await settle();
  check(await page.evaluate(() => ui.camera === 'virtual'), 'orbiting leaves the capture camera for the virtual one');
  const truth2 = await pixels('ids');
  await paintFigure(truth2);
  await shot('3-painted-virtual');
  const view2 = await page.evaluate(() => currentView(1));

  // Cut.
  await page.click('#cut');
  await page.waitForFunction(() => /cut: done|cut failed/.test(document.getElementById('message').textContent), { timeout: 60000 });
  const message = await page.$eval('#message', (e) => e.textContent);
  check(/cut: done/.test(message), 'Cut: ' + message + ' ' + await page.$eval('#cut-error', (e) => e.textContent));
  await settle();
  await shot('4-cut-overlay-virtual');
  const sel2 = await pixels('mask', 'object');
  const iou2 = iou(sel2.m, truth2.m);
  await page.select('#camera', 'cam0');
  await settle();
  const sel1 = await pixels('mask', 'object');
  const iou1 = iou(sel1.m, truth1.m);
  await shot('5-cut-overlay-cam0');
  console.log(`[ figures  ] the page's cut: IoU ${iou1.toFixed(4)} in cam0, ${iou2.toFixed(4)} in the virtual view`);
  check(iou1 >= 0.95, `the overlay covers the figure in cam0 (IoU ${iou1.toFixed(4)} >= 0.95)`);
  check(iou2 >= 0.95, `the overlay covers the figure in the virtual view (IoU ${iou2.toFixed(4)} >= 0.95)`);

  // A refinement stroke: background over the floor just below the figure's box, cut again.
  await tool('background');
  let bx0 = truth1.w, bx1 = -1, by1 = -1;
  for (let y = 0; y < truth1.h; y++) for (let x = 0; x < truth1.w; x++) {
    if (truth1.m[y * truth1.w + x]) { bx0 = Math.min(bx0, x); bx1 = Math.max(bx1, x); by1 = Math.max(by1, y); }
  }
  const fy = Math.min(truth1.h - 1, by1 + 3);
  await drag([Math.max(0, bx0 - 10), fy, Math.min(truth1.w - 1, bx1 + 10), fy]);
  const cutFrom = await page.evaluate(() => ui.state.version);
  await page.click('#cut');
  await page.waitForFunction((v) => ui.state.version > v && /cut: done/.test(document.getElementById('message').textContent) ||
                                    /cut failed/.test(document.getElementById('message').textContent), { timeout: 60000 }, cutFrom);
  const refineMessage = await page.$eval('#message', (e) => e.textContent);
  console.log(`[ figures  ] the refinement: ${refineMessage}`);
  check(/graph of the cut before, refined/.test(refineMessage), 'a cut that adds a stroke refines the kept graph: ' + refineMessage);
  await settle();
  const refined = await pixels('mask', 'object');
  const changed = refined.m.reduce((n, x, i) => n + (x !== sel1.m[i] ? 1 : 0), 0);
  console.log(`[ figures  ] the refinement stroke changed ${changed} pixels of the overlay; IoU now ${iou(refined.m, truth1.m).toFixed(4)}`);
  check(changed > 0, 'a refinement stroke changes the overlay');
  await shot('6-refined');

  // The space-time slice of a line drawn across the figure's legs in cam0 (Sect. 3.2).
  {
    await tool('slice');
    let lx0 = truth1.w, lx1 = -1, ly0 = truth1.h, ly1 = -1;
    for (let y = 0; y < truth1.h; y++) for (let x = 0; x < truth1.w; x++) {
      if (truth1.m[y * truth1.w + x]) { lx0 = Math.min(lx0, x); lx1 = Math.max(lx1, x); ly0 = Math.min(ly0, y); ly1 = Math.max(ly1, y); }
    }
    const ly = Math.round(ly0 + (ly1 - ly0) * 0.8);
    await drag([Math.max(0, lx0 - 120), ly, Math.min(truth1.w - 1, lx1 + 120), ly]);
    await page.waitForFunction(() => !document.getElementById('slice-panel').hidden &&
                                     document.getElementById('slice-view').complete &&
                                     document.getElementById('slice-view').naturalWidth > 0, { timeout: 20000 });
    check(true, 'a line drawn in cam0 shows its space-time slice');
    await shot('5b-spacetime-slice');
  }

  // The basic marquee (Sect. 4.1) around the figure's box in cam0: a selection of its own.
  {
    await tool('marquee');
    await page.$eval('#sel-name', (e) => { e.value = 'box'; });
    let bx0 = truth1.w, bx1 = -1, by0 = truth1.h, by1 = -1;
    for (let y = 0; y < truth1.h; y++) for (let x = 0; x < truth1.w; x++) {
      if (truth1.m[y * truth1.w + x]) { bx0 = Math.min(bx0, x); bx1 = Math.max(bx1, x); by0 = Math.min(by0, y); by1 = Math.max(by1, y); }
    }
    await drag([bx0, by0, bx1, by1]);
    await page.waitForFunction(() => ui.state.selections.some((s) => s.name === 'box' && s.samples > 0), { timeout: 60000 });
    check(true, 'a marquee on cam0 makes the selection "box"');
    await page.select('#selection', 'object');
    await settle();
  }


  // Clone, then undo it.
  await page.$eval('#edit-translate', (e) => { e.value = '1.2, 0, 0'; });
  await previewThenApply('#edit-clone', 'clone', '7a-clone-preview');
  check(await page.evaluate(() => ui.state.selections.some((s) => s.name === 'object-clone')), 'the clone is a selection');
  await shot('7-cloned');
  await page.click('#undo');
  await page.waitForFunction(() => !ui.state.selections.some((s) => s.name === 'object-clone'), { timeout: 60000 });
  await settle();
  check(await page.evaluate(() => ui.state.can_redo), 'undo: the clone is gone and can be redone');

  // Copy the figure into the clipboard, then paste it moved: shown first, then a selection.
  {
    await page.click('#edit-copy');  // the clipboard is written; the store's version stays
    await page.waitForFunction(() => /copy: done|copy failed/.test(document.getElementById('message').textContent), { timeout: 60000 });
    check(/copy: done/.test(await page.$eval('#message', (e) => e.textContent)), 'Copy writes the clipboard');
    await page.$eval('#edit-translate', (e) => { e.value = '1.2, 0, 0'; });
    await previewThenApply('#edit-paste', 'paste', '7b-paste-preview');
    check(await page.evaluate(() => ui.state.selections.some((s) => s.name === 'pasted' && s.samples > 0)), 'copy and paste make the selection "pasted"');
    check(await page.$eval('#edit-confirm', (e) => getComputedStyle(e).display === 'none'), 'after Apply the Apply / Discard row is gone from the page');
    await page.select('#selection', 'pasted');  // the pasted copy overlaid, beside the figure
    await settle();
    await shot('7c-pasted');
    await page.select('#selection', 'object');
    await settle();
  }
  await shot('8-undone');

  // The transform handles (Move handles, G): the x arrow dragged along itself moves the
  // selection along x alone, by the arrow's length in scene units per its length on
  // screen; the ring turns it about its centre; both are shown before anything is written.
  {
    await page.$eval('#edit-translate', (e) => { e.value = '0, 0, 0'; });
    await tool('handles');
    await page.waitForFunction(() => ui.handles && ui.handles.selection === 'object', { timeout: 20000 });
    const g = await page.evaluate(() => { const h = handleGeometry(); return { c: h.pc, x: h.axes[0], ring: h.ring, L: h.L, centre: ui.handles.centre }; });
    const v0 = await page.evaluate(() => ui.state.version);
    const d = [g.x[0] - g.c[0], g.x[1] - g.c[1]], len = Math.hypot(d[0], d[1]);
    const from = [g.x[0] - d[0] / len * 3, g.x[1] - d[1] / len * 3];
    await drag([from[0], from[1], from[0] + d[0] / len * 40, from[1] + d[1] / len * 40]);
    await page.waitForFunction(() => !document.getElementById('edit-confirm').hidden, { timeout: 20000 });
    await settle();
    const t = await page.evaluate(() => numbers(document.getElementById('edit-translate').value, 3));
    const expect = 40 / len * g.L;
    console.log(`[ figures  ] the x arrow dragged 40 px: Move by ${t.join(', ')} (expected about ${expect.toFixed(3)} along x)`);
    check(t[0] > 0.6 * expect && t[0] < 1.4 * expect && Math.abs(t[1]) < 1e-9 && Math.abs(t[2]) < 1e-9,
          'the x arrow moves the selection along x alone, as far as it was dragged');
    const pending = await page.evaluate(() => ui.pendingEdit);
    check(pending && pending.op === 'edit.transform' && pending.options.pivot.every((x, i) => Math.abs(x - g.centre[i]) < 1e-5),
          'the move is an edit.transform about the selection\'s centre, shown as a preview');
    check(await page.evaluate((v) => ui.state.version === v, v0), 'the handles write nothing until Apply');
    await shot('9-handles-move');
    const ring = await page.evaluate(() => handleGeometry().ring);  // where the move put it
    const r0 = ring[15], r1 = ring[21];  // 112.5 to 157.5 degrees: away from every arrow
    await drag([r0[0], r0[1], (r0[0] + r1[0]) / 2, (r0[1] + r1[1]) / 2, r1[0], r1[1]]);
    await settle();
    const turn = await page.evaluate(() => Number(document.getElementById('edit-rotate').value));
    console.log(`[ figures  ] the ring dragged over an eighth of its round: turn ${turn} degrees (about 45 expected)`);
    check(Math.abs(Math.abs(turn) - 45) < 15, 'the ring turns the selection about y by the angle dragged');
    await page.waitForFunction(() => !document.getElementById('edit-confirm').hidden, { timeout: 20000 });
    await settle();
    await shot('9b-handles-turn');
    await page.click('#edit-discard');
    await tool('orbit');
    await settle();
  }

  // Save; what the page shows of the virtual view, to compare with the replay.
  await page.click('#save');
  await page.waitForFunction(() => /saved/.test(document.getElementById('message').textContent), { timeout: 20000 });
  const shown = await page.evaluate(async (view) => {
    const b = await (await api('/api/view', { frame: 0, view })).arrayBuffer();
    return Array.from(new Uint8Array(b));
  }, view2);
  const counts = await page.evaluate(() => ui.state.selections.map((s) => [s.name, s.samples]));
  server.kill('SIGTERM');

  // The saved job, replayed by hv run on a fresh copy of the original store.
  fs.cpSync(path.join(work, 'original'), path.join(work, 'replay'), { recursive: true });
  run('run', 'edit.toml', '--set', 'store=replay', '-q');
  const info = JSON.parse(run('info', '--json', 'replay'));
  console.log('[ figures  ] selections: page', JSON.stringify(counts), 'replay', JSON.stringify(info.selections));
  for (const [name, samples] of counts) {
    const got = info.selections && info.selections[name] ? info.selections[name].count : undefined;
    check(got === samples, `the replayed store's selection '${name}' has the page's ${samples} samples (${got})`);
  }
  check(counts.length === Object.keys(info.selections || {}).length, 'the replay has the page\'s selections and no other');
  const views = fs.readdirSync(path.join(work, 'edit-views')).sort();
  const file = views.find((f) => f.startsWith('view-2-') && f.endsWith('0000.png'));
  check(!!file, 'the replay rendered the virtual view the strokes were painted on: ' + views.join(' '));
  if (file) {
    const bytes = fs.readFileSync(path.join(work, 'edit-views', file));
    check(Buffer.compare(bytes, Buffer.from(shown)) === 0, `the replay's ${file} is the page's view, bit for bit`);
  }
} catch (e) {
  check(false, 'the page test ran to the end: ' + e.stack);
  try { await shot('failed'); } catch (x) { /* the browser may be gone */ }
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
console.log(`${failures === 0 ? 'PASSED' : 'FAILED'}: hv serve page test (${work}; screenshots in ${outDir})`);
if (failures === 0) fs.rmSync(work, { recursive: true, force: true });
process.exit(failures === 0 ? 0 : 1);
