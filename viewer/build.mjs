// SPDX-License-Identifier: BSD-3-Clause
// Build the viewer: bundle src/viewer.js with three.js (node_modules, from the lock file) into one script and inline
// it into src/index.html, giving one self-contained page that opens from file:// with no network.
//   node build.mjs OUT.html
import { build } from 'esbuild';
import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUT.html');
  process.exit(2);
}
const result = await build({
  entryPoints: [join(here, 'src/viewer.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  write: false,
  legalComments: 'none',
  logLevel: 'warning',
});
let js = result.outputFiles[0].text;
js = js.replace(/<\/(script)/gi, '<\\/$1');  // inside an inline <script> element
const page = readFileSync(join(here, 'src/index.html'), 'utf8');
const bundleMarker = '/*COOPKIN_VIEWER_BUNDLE*/';
const recordingMarker = '/*COOPKIN_RECORDING*/';
if (page.split(bundleMarker).length !== 2) throw new Error('index.html must hold the bundle marker once');
const html = page.replace(bundleMarker, () => js);
if (html.split(recordingMarker).length !== 2) throw new Error('the page must hold the recording marker exactly once');
writeFileSync(out, html);
console.log(`viewer: ${out} (${(html.length / 1024).toFixed(0)} KiB, three.js r${JSON.parse(readFileSync(join(here, 'node_modules/three/package.json'))).version})`);
