// SPDX-License-Identifier: BSD-3-Clause
// The viewer in a real browser (Debian's Chromium, headless): the pages load with no console error and no network
// request; the arms are drawn where the library's forward kinematics puts them (tests/viewer/viewer_fixture.cpp),
// seen through the viewer's own camera; the joint sliders move them; broken recordings show a readable error.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { PNG } from 'pngjs';
import { launch, open, screenshot, scenePair, covered, project } from './browser.mjs';

const dir = process.env.COOPKIN_VIEWER_FIXTURES;
const template = process.env.COOPKIN_VIEWER_HTML;
const boltNut = process.env.COOPKIN_BOLT_NUT_HTML;
const shotOut = process.env.COOPKIN_SCREENSHOT_OUT;
const carry = process.env.COOPKIN_CARRY_HTML;
if (!dir || !template) throw new Error('set COOPKIN_VIEWER_FIXTURES and COOPKIN_VIEWER_HTML (tests/CMakeLists.txt does)');
const json = (f) => JSON.parse(readFileSync(f, 'utf8'));

const browser = await launch();
test.after(() => browser.close());

/// Joint-frame points of every arm (the tool point, drawn only as thin axes, left out).
const jointPoints = (arms) => arms.points.flatMap((pts) => pts.slice(0, pts.length - 1));

function assertCovered(hits, points, cam, what) {
  const outside = points.filter((p) => {
    const [x, y] = project(cam, p);
    return !(x >= cam.rect.x && x < cam.rect.x + cam.rect.width && y >= cam.rect.y && y < cam.rect.y + cam.rect.height);
  });
  assert.equal(outside.length, 0, `${what}: ${outside.length} joint frames outside the view: ${JSON.stringify(outside)}`);
  const missed = hits.map((h, i) => (h ? null : `${i}: world ${points[i].map((v) => v.toFixed(3))} -> page ${project(cam, points[i]).map((v) => v.toFixed(0))}`)).filter(Boolean);
  assert.equal(missed.length, 0, `${what}: no arm drawn at ${missed.length} of ${points.length} joint frames:\n${missed.join('\n')}`);
}

test('replay: the arms are drawn at the library\'s joint frames, at each tested time', async () => {
  const { page, errors } = await open(browser, `${dir}/cell.html`);
  assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'ready');
  const expected = json(`${dir}/cell_expected.json`).frames;
  let first;
  for (const f of expected) {
    await page.evaluate((t) => window.coopkinViewer.setTime(t), f.t);
    const s = await scenePair(page);
    const pts = jointPoints(f.arms);
    assertCovered(covered(s.withArms, s.without, s.cam, pts), pts, s.cam, `t = ${f.t} s`);
    if (!first) first = s;
  }
  // The check can fail: the first frame's picture does not hold the last frame's joint frames.
  const last = jointPoints(expected[expected.length - 1].arms);
  const hits = covered(first.withArms, first.without, first.cam, last).filter(Boolean).length;
  assert.ok(hits <= last.length / 2, `the first frame covers ${hits} of ${last.length} points of the last frame`);
  assert.equal(await page.evaluate(() => window.coopkinViewer.stageText()), 'stage: second half');
  await page.evaluate(() => window.coopkinViewer.setTime(0));
  assert.equal(await page.evaluate(() => window.coopkinViewer.stageText()), 'stage: first half');
  // The tools close-up looks at the midpoint of the two tool origins; Cell returns to the whole cell.
  const tools = expected[0].arms.points.map((p) => p[p.length - 1]);
  await page.click('#view-tools');
  let cam = await page.evaluate(() => window.coopkinViewer.camera());
  const [cx, cy] = project(cam, tools.reduce((s, p) => s.map((v, i) => v + p[i] / 2), [0, 0, 0]));
  assert.ok(Math.abs(cx - (cam.rect.x + cam.rect.width / 2)) < 2 && Math.abs(cy - (cam.rect.y + cam.rect.height / 2)) < 2,
    `the tools' midpoint is drawn at ${cx}, ${cy}, not the view's centre`);
  await page.click('#view-cell');
  cam = await page.evaluate(() => window.coopkinViewer.camera());
  const pts = jointPoints(expected[0].arms);
  assertCovered(covered(first.withArms, first.without, cam, pts), pts, cam, 'back in the cell view');
  assert.deepEqual(errors, []);
  await page.close();
});

test('replay: play advances the time, the slider and the trace seek it', async () => {
  const { page, errors } = await open(browser, `${dir}/cell.html`);
  await page.click('#play');
  await page.waitForTimeout(600);
  const t = await page.evaluate(() => window.coopkinViewer.time());
  assert.ok(t > 0.2, `after 0.6 s of play at 1x the time is ${t} s`);
  await page.click('#play');  // pause
  const paused = await page.evaluate(() => window.coopkinViewer.time());
  await page.waitForTimeout(300);
  assert.equal(await page.evaluate(() => window.coopkinViewer.time()), paused);
  await page.locator('#time').evaluate((el) => {
    el.value = '2.5';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  assert.equal(await page.evaluate(() => window.coopkinViewer.time()), 2.5);
  const box = await page.locator('canvas.trace').first().boundingBox();
  await page.mouse.click(box.x + 34 + 0.1 * (box.width - 40), box.y + box.height / 2);  // 10 % into the trace
  const seek = await page.evaluate(() => window.coopkinViewer.time());
  assert.ok(Math.abs(seek - 0.3) < 0.1, `a click 10 % into the trace seeks to ${seek} s of 3 s`);
  assert.deepEqual(errors, []);
  await page.close();
});

for (const name of ['hostile7', 'cell', 'unlimited']) {
  test(`pose checker (${name}): the sliders move the chain to the library's joint frames`, async () => {
    const { page, errors } = await open(browser, `${dir}/pose_${name}.html`);
    assert.equal(await page.evaluate(() => window.coopkinViewer.mode), 'pose');
    const expected = json(`${dir}/pose_${name}.json`);
    let s = await scenePair(page);
    const start = jointPoints(expected.start);
    assertCovered(covered(s.withArms, s.without, s.cam, start), start, s.cam, 'start pose');
    const sliders = page.locator('#joints input[type=range]');
    const count = expected.moved.q.reduce((n, q) => n + q.length, 0);
    assert.equal(await sliders.count(), count);
    for (let k = 0; k < expected.moved.q.length; ++k)
      for (let i = 0; i < expected.moved.q[k].length; ++i)
        await page.locator(`#joints input[data-arm="${k}"][data-joint="${i}"]`).evaluate((el, v) => {
          el.value = String(v);
          el.dispatchEvent(new Event('input', { bubbles: true }));
        }, expected.moved.q[k][i]);
    s = await scenePair(page);
    const moved = jointPoints(expected.moved);
    assertCovered(covered(s.withArms, s.without, s.cam, moved), moved, s.cam, 'moved pose');
    // Joints that moved more than 5 cm are no longer drawn where they started.
    const far = start.filter((p, i) => Math.hypot(p[0] - moved[i][0], p[1] - moved[i][1], p[2] - moved[i][2]) > 0.05);
    const stale = covered(s.withArms, s.without, s.cam, far).filter(Boolean).length;
    assert.ok(far.length >= 1 && stale <= far.length / 2, `${stale} of ${far.length} moved joints still drawn at their start`);
    const labels = await page.locator('.label').allTextContents();
    for (const l of expected.labels) assert.ok(labels.includes(l), `no frame labelled ${l} (labels: ${labels.join(', ')})`);
    assert.deepEqual(errors, []);
    await page.close();
  });
}

for (const [file, message] of [
  ['truncated.html', /ends early: truncated/],
  ['badversion.html', /format version 2; this viewer reads version 1/],
]) {
  test(`a broken recording (${file}) shows a readable error`, async () => {
    const { page, errors } = await open(browser, `${dir}/${file}`);
    assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'error');
    const box = page.locator('#error');
    assert.ok(await box.isVisible());
    assert.match(await box.innerText(), message);
    assert.match(await box.innerText(), /This recording cannot be shown/);
    assert.deepEqual(errors, []);
    await page.close();
  });
}

test('the viewer page without a recording says how to get one, and opens a recording file', async () => {
  const { page, errors } = await open(browser, template);
  assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'empty');
  assert.match(await page.locator('#error').innerText(), /No recording in this page/);
  await page.setInputFiles('#open', `${dir}/cell_recording.json`);
  await page.waitForFunction(() => window.coopkinViewer.state === 'ready');
  assert.equal(await page.evaluate(() => window.coopkinViewer.frameCount), 61);
  assert.deepEqual(errors, []);
  await page.close();
});

test('bolt_nut --html: the five stages replay, the arms where the library puts them', { skip: !boltNut && 'COOPKIN_BOLT_NUT_HTML not set' }, async () => {
  const { page, errors } = await open(browser, boltNut);
  assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'ready');
  const expected = json(boltNut.replace(/\.html$/, '_expected.json')).frames;
  assert.equal(expected.length, 5, 'a frame of each of the five stages');
  const stages = await page.evaluate(() => window.coopkinViewer.stages);
  for (const f of expected) {
    await page.evaluate((t) => window.coopkinViewer.setTime(t), f.t);
    assert.equal(await page.evaluate(() => window.coopkinViewer.stageText()), `stage: ${stages[f.stage]}`);
    const s = await scenePair(page);
    const pts = jointPoints(f.arms);
    assertCovered(covered(s.withArms, s.without, s.cam, pts), pts, s.cam, `stage ${f.stage}, t = ${f.t} s`);
    if (f.stage === 4 && shotOut) {
      writeFileSync(shotOut, PNG.sync.write(await screenshot(page)));
      await page.click('#view-tools');  // and the close-up of the bolt and the nut
      writeFileSync(shotOut.replace(/\.png$/, '_tools.png'), PNG.sync.write(await screenshot(page)));
      await page.click('#view-cell');
    }
  }
  assert.deepEqual(errors, []);
  await page.close();
});

test('07 --html: the dual-arm carry replays its three legs with the box between the tools', { skip: !carry && 'COOPKIN_CARRY_HTML not set' }, async () => {
  const { page, errors } = await open(browser, carry);
  assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'ready');
  assert.deepEqual(await page.evaluate(() => window.coopkinViewer.stages), ['lift', 'carry and turn', 'lower']);
  const n = await page.evaluate(() => window.coopkinViewer.frameCount);
  const end = await page.evaluate((k) => window.coopkinViewer.frameTime(k), n - 1);
  const seen = new Set();
  for (let k = 0; k <= 10; ++k) {
    await page.evaluate((t) => window.coopkinViewer.setTime(t), (k / 10) * end);
    seen.add(await page.evaluate(() => window.coopkinViewer.stageText()));
  }
  assert.deepEqual([...seen], ['stage: lift', 'stage: carry and turn', 'stage: lower']);
  // The grasp the solve held closes in the model to well under a millimetre (the run's drift bound is 1 um).
  const gap = await page.locator('#closure').innerText();
  assert.match(gap, /^grasp gap \(model\) 0\.0\d mm$/);
  const s = await scenePair(page);
  let changed = 0;
  for (let i = 0; i < s.withArms.data.length; i += 4) if (s.withArms.data[i] !== s.without.data[i]) ++changed;
  assert.ok(changed > 5000, `the arms and the box change only ${changed} pixels`);
  assert.deepEqual(errors, []);
  await page.close();
});

test('a run that went wrong is shown up to the frame that cannot be', async () => {
  const { page, errors } = await open(browser, `${dir}/cut_at_40.html`);
  assert.equal(await page.evaluate(() => window.coopkinViewer.state), 'ready');
  assert.equal(await page.evaluate(() => window.coopkinViewer.frameCount), 40);
  assert.match(await page.locator('#clock').innerText(), /shown up to frame 39 of 61: frame 40: master joint 1 is not finite/);
  assert.deepEqual(errors, []);
  await page.close();
});

test('Open replaces the recording shown: a large one, a broken one, then a good one again', async () => {
  const { page, errors } = await open(browser, `${dir}/cell.html`);
  const canvases = () => page.locator('#view canvas').count();
  assert.equal(await canvases(), 1);
  await page.setInputFiles('#open', `${dir}/part_on_no_arm.json`);
  await page.waitForFunction(() => window.coopkinViewer.state === 'error');
  assert.match(await page.locator('#error').innerText(), /part 0 \(box\): "arm" must be the index of one of the 2 arms/);
  assert.equal(await canvases(), 0, 'the old view is gone with the refused recording');
  await page.setInputFiles('#open', `${dir}/bolt_nut.json`);  // 1.7 MB, 6620 frames
  await page.waitForFunction(() => window.coopkinViewer.state === 'ready');
  assert.ok(await page.evaluate(() => window.coopkinViewer.frameCount) > 6000);
  assert.equal(await canvases(), 1);
  assert.equal(await page.locator('canvas.trace').count(), 3, 'one set of traces, not two');
  assert.equal(await page.locator('#error').isVisible(), false);
  await page.locator('#time').evaluate((el) => {
    el.value = '30';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  assert.match(await page.evaluate(() => window.coopkinViewer.stageText()), /^stage: /);
  assert.deepEqual(errors, []);
  await page.close();
});
