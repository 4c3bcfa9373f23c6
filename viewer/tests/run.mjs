// SPDX-License-Identifier: BSD-3-Clause
// CTest's entry to the browser tests: exit 77 (CTest: skipped), saying why, only when no Chromium is installed.
import { spawnSync } from 'node:child_process';
import { CHROMIUM, haveBrowser } from './browser.mjs';

if (!haveBrowser) {
  console.log(`SKIPPED: no Chromium at ${CHROMIUM} (bash scripts/test installs Debian's chromium; COOPKIN_CHROMIUM names another)`);
  process.exit(77);
}
const r = spawnSync(process.execPath, ['--test', '--test-reporter=spec', 'tests/viewer.test.mjs'], { stdio: 'inherit' });
process.exit(r.status === null ? 1 : r.status);
