// Opens a flocdem report.html in headless Chromium (the distribution's package) and fails unless
// the page loads with no console error, no page error and no network request, and its 3D view
// renders the aggregate: the canvas's screenshot is not blank and its pixels carry the colours
// of the particles' external fractions. Then it rotates and zooms the view and checks the
// picture changed. Usage: node check_report.mjs REPORT.html [SCREENSHOT_DIR]
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';
import { mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';

const [report, shots = 'target/browser'] = process.argv.slice(2);
if (!report) {
  console.error('usage: node check_report.mjs REPORT.html [SCREENSHOT_DIR]');
  process.exit(2);
}
mkdirSync(shots, { recursive: true });

const problems = [];
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  chromiumSandbox: false,
  args: [
    '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  ],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  // The report must need nothing beyond itself: any request other than the file fails the test.
  const url = pathToFileURL(resolve(report)).href;
  await page.route('**/*', (route) => {
    const r = route.request().url();
    if (r === url) return route.continue();
    problems.push(`request beyond the page: ${r}`);
    return route.abort();
  });
  await page.goto(url);
  // Until the view says it rendered, or an error shows it never will (60 s at most).
  const deadline = Date.now() + 60000;
  let view = null;
  while (!view && problems.length === 0 && Date.now() < deadline) {
    view = await page.evaluate(() => (window.flocdemView && window.flocdemView.rendered ? window.flocdemView : null));
    if (!view) await page.waitForTimeout(100);
  }
  if (!view) throw new Error('the 3D view did not render');
  const canvas = page.locator('#aggregate-view');
  const first = await canvas.screenshot({ path: join(shots, 'report_view.png') });

  // The checker itself must fail on a blank picture and on one of a colour off the scale.
  const blank = await page.evaluate(analyse, { png: null, fill: '#ffffff', view });
  const red = await page.evaluate(analyse, { png: null, fill: '#ff0000', view });
  if (blank.ok || red.ok) problems.push(`pixel check passes a blank (${blank.ok}) or red (${red.ok}) picture`);

  const seen = await page.evaluate(analyse, { png: first.toString('base64'), fill: null, view });
  console.log(`3D view: ${seen.summary}`);
  if (!seen.ok) problems.push(`3D view: ${seen.reasons.join('; ')}`);

  // Rotate (drag) and zoom (wheel): the picture must change, still without errors.
  const box = await canvas.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 150, box.y + box.height / 2 + 60, { steps: 10 });
  await page.mouse.up();
  await page.mouse.wheel(0, -400);
  await page.waitForTimeout(300);
  const moved = await canvas.screenshot({ path: join(shots, 'report_view_rotated.png') });
  if (moved.equals(first)) problems.push('3D view: rotating and zooming did not change the picture');
  const after = await page.evaluate(analyse, { png: moved.toString('base64'), fill: null, view });
  console.log(`3D view rotated: ${after.summary}`);
  if (!after.ok) problems.push(`rotated 3D view: ${after.reasons.join('; ')}`);
} catch (e) {
  problems.push(e.message);
} finally {
  await browser.close();
}
if (problems.length) {
  for (const p of problems) console.error(`FAIL ${p}`);
  process.exit(1);
}
console.log(`browser test passed: ${report}`);

// Runs in the page: decodes the screenshot (or paints a test fill), then matches every pixel that
// is not background against the colour scale by chromaticity (Lambert shading scales a colour,
// so its direction in RGB stays). Passes when the aggregate covers >= 2 % of the canvas, >= 50 %
// of its pixels lie on the scale, and every tenth of the scale holding >= 10 % of the particles
// is seen in >= 20 pixels.
async function analyse({ png, fill, view }) {
  let width = 800, height = 560, bitmap = null;
  if (png) {
    const bytes = Uint8Array.from(atob(png), (c) => c.charCodeAt(0));
    bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    width = bitmap.width; height = bitmap.height;
  }
  const canvas = new OffscreenCanvas(width, height);
  const ctx = canvas.getContext('2d');
  if (bitmap) ctx.drawImage(bitmap, 0, 0);
  else { ctx.fillStyle = fill; ctx.fillRect(0, 0, width, height); }
  const pixels = ctx.getImageData(0, 0, width, height).data;
  const unit = (c) => { const n = Math.hypot(c[0], c[1], c[2]) || 1; return c.map((v) => v / n); };
  const stops = view.scale;
  const samples = [];
  for (let k = 0; k <= 100; k++) {
    const f = k / 100;
    let j = 0;
    while (j < stops.length - 2 && f > stops[j + 1][0]) j++;
    const [f0, c0] = stops[j], [f1, c1] = stops[j + 1];
    const t = (f - f0) / (f1 - f0);
    samples.push({ f, dir: unit([0, 1, 2].map((i) => c0[i] + t * (c1[i] - c0[i]))) });
  }
  let foreground = 0, matched = 0;
  const seenBins = new Array(10).fill(0);
  for (let p = 0; p < pixels.length; p += 4) {
    const c = [pixels[p], pixels[p + 1], pixels[p + 2]];
    if (c.every((v) => v > 245)) continue;
    foreground++;
    if (Math.max(...c) < 20) continue; // edges in shadow: no colour to read
    const d = unit(c);
    let best = null, bestDistance = Infinity;
    for (const s of samples) {
      const distance = Math.hypot(d[0] - s.dir[0], d[1] - s.dir[1], d[2] - s.dir[2]);
      if (distance < bestDistance) { bestDistance = distance; best = s; }
    }
    if (bestDistance < 0.06) { matched++; seenBins[Math.min(9, Math.floor(best.f * 10))]++; }
  }
  const dataBins = new Array(10).fill(0);
  for (const f of view.external_fraction) dataBins[Math.min(9, Math.floor(f * 10))]++;
  const reasons = [];
  const total = width * height;
  if (foreground < 0.02 * total) reasons.push(`only ${foreground} of ${total} pixels are not background`);
  if (matched < 0.5 * foreground) reasons.push(`only ${matched} of ${foreground} aggregate pixels have a colour of the scale`);
  const n = view.external_fraction.length;
  for (let b = 0; b < 10; b++) {
    if (dataBins[b] >= 0.1 * n && seenBins[b] < 20) {
      reasons.push(`external fraction ${b / 10}-${(b + 1) / 10} (${dataBins[b]} particles) seen in ${seenBins[b]} pixels`);
    }
  }
  const summary = `${foreground} of ${total} pixels drawn, ${matched} on the colour scale; pixels per tenth of the scale ${seenBins.join(' ')}; particles ${dataBins.join(' ')}`;
  return { ok: reasons.length === 0, reasons, summary };
}
