// SPDX-License-Identifier: BSD-3-Clause
// The browser tests' helpers: Debian's Chromium, headless, driven by playwright-core (no browser download); a page
// opened from file://, its console errors collected; screenshots decoded with pngjs; the library's points projected
// with the viewer's camera.
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';
import { existsSync } from 'node:fs';

export const CHROMIUM = process.env.COOPKIN_CHROMIUM || '/usr/bin/chromium';
export const haveBrowser = existsSync(CHROMIUM);

export async function launch() {
  return chromium.launch({
    executablePath: CHROMIUM,
    // As root in a container: no sandbox. No network: every background connection off. WebGL: SwiftShader.
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
      '--disable-quic', '--disable-default-apps', '--mute-audio'],
  });
}

/// Open a page; `errors` collects console errors and uncaught exceptions.
export async function open(browser, file, viewport = { width: 1280, height: 720 }) {
  const page = await browser.newPage({ viewport, deviceScaleFactor: 1 });
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`exception: ${e.message}`));
  page.on('request', (r) => {
    if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) errors.push(`network request: ${r.url()}`);
  });
  await page.goto(`file://${file}`);
  await page.waitForFunction(() => window.coopkinViewer && window.coopkinViewer.state !== 'loading', null,
    { timeout: 20000 });
  return { page, errors };
}

export async function screenshot(page) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  await page.evaluate(() => window.coopkinViewer.renderNow && window.coopkinViewer.renderNow());
  return PNG.sync.read(await page.screenshot());
}

export function pixel(png, x, y) {
  const i = (png.width * Math.round(y) + Math.round(x)) * 4;
  return [png.data[i], png.data[i + 1], png.data[i + 2]];
}

/// Page coordinates of world point p through the viewer's camera (view-projection matrix, column-major).
export function project(cam, p) {
  const m = cam.viewProjection;
  const x = m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12];
  const y = m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13];
  const w = m[3] * p[0] + m[7] * p[1] + m[11] * p[2] + m[15];
  const r = cam.rect;
  return [r.x + ((x / w + 1) / 2) * r.width, r.y + ((1 - y / w) / 2) * r.height];
}

/// How many of `points` the arms cover: at the projected point, most pixels of a 3x3 patch differ between the
/// screenshot with the arms and the one without them.
export function covered(withArms, without, cam, points) {
  const hits = [];
  for (const p of points) {
    const [x, y] = project(cam, p);
    let differ = 0;
    for (let dx = -1; dx <= 1; ++dx)
      for (let dy = -1; dy <= 1; ++dy) {
        const a = pixel(withArms, x + dx, y + dy);
        const b = pixel(without, x + dx, y + dy);
        if (Math.max(Math.abs(a[0] - b[0]), Math.abs(a[1] - b[1]), Math.abs(a[2] - b[2])) > 40) ++differ;
      }
    hits.push(differ >= 5);
  }
  return hits;
}

/// Screenshots with and without the arms (labels hidden in both), and the camera.
export async function scenePair(page) {
  await page.evaluate(() => window.coopkinViewer.setLabelsVisible(false));
  const withArms = await screenshot(page);
  await page.evaluate(() => window.coopkinViewer.setArmsVisible(false));
  const without = await screenshot(page);
  await page.evaluate(() => window.coopkinViewer.setArmsVisible(true));
  await page.evaluate(() => window.coopkinViewer.setLabelsVisible(true));
  const cam = await page.evaluate(() => window.coopkinViewer.camera());
  return { withArms, without, cam };
}
