// SPDX-License-Identifier: BSD-3-Clause
// The recording format (docs/viewer.md): parse and check a recording's text, with messages a person can act on.

export const FORMAT = 'coopkin-replay';
export const VERSION = 1;

export class RecordingError extends Error {}

function fail(msg) {
  throw new RecordingError(msg);
}

function isNum(v) {
  return typeof v === 'number' && Number.isFinite(v);
}

function checkPose(p, where) {
  if (!p || !Array.isArray(p.R) || p.R.length !== 9 || !Array.isArray(p.p) || p.p.length !== 3)
    fail(`${where}: a pose needs R (9 numbers, row-major) and p (3 numbers)`);
  for (const v of p.R.concat(p.p)) if (!isNum(v)) fail(`${where}: a pose entry is not a finite number (${v})`);
  const R = p.R;
  let off = 0;  // |R^T R - I| and det R: a rotation, to 1e-6
  for (let i = 0; i < 3; ++i)
    for (let j = 0; j < 3; ++j) {
      const d = R[i] * R[j] + R[3 + i] * R[3 + j] + R[6 + i] * R[6 + j] - (i === j ? 1 : 0);
      off = Math.max(off, Math.abs(d));
    }
  const det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (!(off <= 1e-6) || !(det > 0)) fail(`${where}: R is not a rotation (|R^T R - I| = ${off.toPrecision(2)}, det ${det.toPrecision(3)})`);
}

function limit(v, fallback) {
  return v === null || v === undefined ? fallback : v;
}

/// Parse the text of a recording. Returns the recording with `frames` as arrays of numbers (null -> NaN) and
/// per-arm offsets into a frame; throws RecordingError saying what is wrong.
export function parseRecording(text) {
  if (typeof text !== 'string' || text.trim() === '') fail('the recording is empty');
  let r;
  try {
    r = JSON.parse(text);
  } catch (e) {
    const at = /position (\d+)/.exec(e.message);
    const truncated = /end of (JSON )?input|Unterminated|Unexpected end/i.test(e.message) ||
      (at !== null && Number(at[1]) >= text.trimEnd().length - 1);
    fail(`the recording is not valid JSON${truncated ? ' (it ends early: truncated?)' : ''}: ${e.message}`);
  }
  if (!r || typeof r !== 'object' || Array.isArray(r)) fail('the recording is not a JSON object');
  if (r.format !== FORMAT) fail(`not a coopkin recording: "format" is ${JSON.stringify(r.format)}, expected "${FORMAT}"`);
  if (r.version !== VERSION)
    fail(`recording format version ${JSON.stringify(r.version)}; this viewer reads version ${VERSION}`);
  if (!Array.isArray(r.arms) || r.arms.length < 1 || r.arms.length > 2) fail('"arms" must list one or two arms');
  let offset = 2;
  r.arms.forEach((a, k) => {
    const where = `arm ${k} (${a && a.name})`;
    if (!a || !Array.isArray(a.joints) || a.joints.length < 1) fail(`${where}: no joints`);
    checkPose(a.base, `${where} base`);
    checkPose(a.tool, `${where} tool`);
    a.joints.forEach((j, i) => {
      const jw = `${where} joint ${i + 1} (${j && j.name})`;
      if (!j || (j.type !== 'revolute' && j.type !== 'prismatic')) fail(`${jw}: type must be revolute or prismatic`);
      checkPose(j.origin, jw + ' origin');
      if (!Array.isArray(j.axis) || j.axis.length !== 3 || !j.axis.every(isNum)) fail(`${jw}: axis needs 3 numbers`);
      const n = Math.hypot(...j.axis);
      if (!(n > 0)) fail(`${jw}: axis has zero length`);
      j.axis = j.axis.map((v) => v / n);
      j.lower = limit(j.lower, -Infinity);
      j.upper = limit(j.upper, Infinity);
      j.velocity = limit(j.velocity, Infinity);
    });
    a.n = a.joints.length;
    a.q = offset;
    a.qdot = offset + a.n;
    a.flags = offset + 2 * a.n;
    offset += 3 * a.n;
  });
  r.grasp = offset;
  r.misalignment = offset + 7;
  r.true_misalignment = offset + 8;
  const stride = offset + 9;
  if (r.stride !== stride)
    fail(`"stride" is ${JSON.stringify(r.stride)}, but the arms' joints give ${stride} numbers per frame`);
  if (!Array.isArray(r.frames)) fail('"frames" is missing');
  if (r.frames.length < 1) fail('the recording has no frames');
  if (r.frame_count !== undefined && r.frame_count !== r.frames.length)
    fail(`"frame_count" says ${JSON.stringify(r.frame_count)} frames, the file holds ${r.frames.length} (truncated?)`);
  r.dropped = Number.isInteger(r.dropped) && r.dropped > 0 ? r.dropped : 0;
  // Frames are shown up to the first one that cannot be: a run that went wrong is shown until it did.
  let last = -Infinity;
  const frames = [];
  for (let k = 0; k < r.frames.length; ++k) {
    const f = r.frames[k];
    let why = null;
    if (!Array.isArray(f) || f.length !== stride) why = `${f && f.length} numbers, expected ${stride}`;
    const g = why ? [] : f.map((v) => (v === null ? NaN : v));
    if (!why && !g.every((v) => typeof v === 'number')) why = 'an entry is not a number';
    if (!why && (!isNum(g[0]) || g[0] < last)) why = `time ${f[0]} is not finite or runs backwards`;
    for (const a of why ? [] : r.arms)
      for (let i = 0; i < a.n && !why; ++i) if (!isNum(g[a.q + i])) why = `${a.name} joint ${i + 1} is not finite`;
    if (why) {
      if (k === 0) fail(`frame 0: ${why}`);
      r.cut = `shown up to frame ${k - 1} of ${r.frames.length}: frame ${k}: ${why}`;
      break;
    }
    last = g[0];
    frames.push(g);
  }
  r.frames = frames;
  r.stages = Array.isArray(r.stages) ? r.stages.map(String) : [];
  r.parts = Array.isArray(r.parts) ? r.parts : [];
  r.parts.forEach((p, k) => {
    const where = `part ${k} (${p && p.name})`;
    if (!p || !Number.isInteger(p.arm) || !(p.arm >= 0 && p.arm < r.arms.length))
      fail(`${where}: "arm" must be the index of one of the ${r.arms.length} arms`);
    checkPose(p.in_tool, where);
    if (!Array.isArray(p.size) || p.size.length !== 3 || !p.size.every((v) => isNum(v) && v >= 0))
      fail(`${where}: size needs 3 finite numbers >= 0`);
    if (!['cylinder', 'hexagon', 'box'].includes(p.shape)) fail(`${where}: shape must be cylinder, hexagon or box`);
  });
  r.mode = r.mode === 'pose' ? 'pose' : 'replay';
  r.duration = r.frames[r.frames.length - 1][0] - r.frames[0][0];
  return r;
}

/// Index of the last frame at or before time t (binary search; the first frame before the start).
export function frameAt(frames, t) {
  let lo = 0;
  let hi = frames.length - 1;
  if (t <= frames[0][0]) return 0;
  if (t >= frames[hi][0]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (frames[mid][0] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}
