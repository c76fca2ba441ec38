// First render of two or more builds of the page, alternated on the same machine: for an A/B of a
// change to the page's start-up. Each argument is a folder served as the site root (a copy of
// `www/` with its `pkg/`, e.g. one per commit); each round opens every folder once in a fresh
// browser profile, and the median of the rounds is printed per folder.
//
//   node bench/web_ab.mjs /tmp/www-before www [--rounds 7]
//
// Environment: CHROMIUM (as for the browser tests).
import { launch, open, serveDir } from '../tests/helpers.mjs';

const args = process.argv.slice(2);
const r = args.indexOf('--rounds');
const rounds = r >= 0 ? Number(args.splice(r, 2)[1]) : 7;
if (!args.length || !(rounds > 0)) {
  console.error('usage: node bench/web_ab.mjs SITE_DIR [SITE_DIR ...] [--rounds N]');
  process.exit(2);
}
const sites = await Promise.all(args.map(serveDir));
const ms = args.map(() => []);
for (let i = 0; i < rounds; i++) {
  for (let k = 0; k < sites.length; k++) {
    const { page, close } = await launch();
    try {
      await open(page, sites[k].url);
      ms[k].push(await page.evaluate(() => window.sonarmap.metrics.firstRenderMs - performance.getEntriesByType('navigation')[0].startTime));
    } finally {
      await close();
    }
  }
}
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
args.forEach((dir, k) => console.log(`${dir}: first render median ${median(ms[k]).toFixed(0)} ms of ${ms[k].map((x) => x.toFixed(0)).join(', ')}`));
await Promise.all(sites.map((s) => s.close()));
process.exit(0);
