// End-to-end test of the dashboard in a real headless Chromium against a real demlabd.
// Usage: node dashboard_test.mjs DEMLABD OUT_DIR   (ctest -L dashboard runs it)
// Screenshots of every page go to OUT_DIR/screenshots/.
import { mkdirSync, readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import assert from 'node:assert/strict';
import { startDaemon, launchChromium, reportFailure, finishTest } from './daemon.mjs';

const [demlabd, outDir] = process.argv.slice(2);
const shots = join(outDir || '.', 'screenshots');
rmSync(shots, { recursive: true, force: true });  // no screenshot of an earlier run stays
mkdirSync(shots, { recursive: true });
const t0 = Date.now();
const log = (m) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${m}`);

// The tiniest experiment that still has every plot: 200 disks (fewer do not compact to p0
// reliably), 0.2 % strain, one snapshot. Every job here shares its assembly (same generate
// parameters and seed), and data/assemblies holds it already: its compaction (238,600 steps,
// ~20 s under ASan) is not what this test is about. Should the generator's cache version change,
// the entry misses and the first job generates it: slower, still correct.
const TINY = { particles: '200', gamma_max: '0.002', profile_interval: '0.0005', timeseries_interval: '0.0001', slices: '8', snapshots: '0.002' };
const tinySpec = (series, extra = {}) => ({
    schema_version: 1, series, seed: 3, assembly: { generate: { particles: 200 } },
    loading: { gamma_max: 0.002, ...extra }, outputs: { profile_interval: 0.0005, timeseries_interval: 0.0002, slices: 8 },
});

const daemon = await startDaemon(demlabd, ['--workers', '2'], { assemblies: new URL('./data/assemblies', import.meta.url).pathname });
const browser = await launchChromium();
let failed = false;
try {
    const api = async (method, path, body, token) => {
        const res = await fetch(daemon.base + path, { method, body: body && JSON.stringify(body),
            headers: { 'Content-Type': 'application/json', ...(token ? { Authorization: `Bearer ${token}` } : {}) } });
        return { status: res.status, body: await res.json().catch(() => null), res };
    };

    // --- Static files: types, validators, no external URLs. ---
    const index = await fetch(`${daemon.base}/`);
    assert.equal(index.status, 200);
    assert.match(index.headers.get('content-type'), /^text\/html/);
    const html = await index.text();
    assert.doesNotMatch(html, /https?:\/\//, 'index.html must not load anything from elsewhere');
    const js = await fetch(`${daemon.base}/assets/app.js`);
    assert.match(js.headers.get('content-type'), /^text\/javascript/);
    const etag = js.headers.get('etag');
    assert.ok(etag && js.headers.get('cache-control'));
    assert.equal((await fetch(`${daemon.base}/assets/app.js`, { headers: { 'If-None-Match': etag } })).status, 304);
    assert.equal((await fetch(`${daemon.base}/assets/nope.js`)).status, 404);
    log('static files ok');

    const page = await browser.ctx.newPage();
    const consoleErrors = [];
    // Chromium logs every 4xx reply as a console error; the 422 of the bad-value check is the
    // answer the page is meant to show, so only that one is expected.
    const expected = /Failed to load resource: the server responded with a status of 422/;
    page.on('console', (m) => { if (m.type() === 'error' && !expected.test(m.text())) consoleErrors.push(m.text()); });
    page.on('pageerror', (e) => consoleErrors.push(String(e)));
    const external = [];
    page.on('request', (r) => { if (!r.url().startsWith(daemon.base) && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) external.push(r.url()); });

    // --- Jobs page loads without console errors. ---
    await page.goto(`${daemon.base}/`);
    await page.waitForSelector('p:has-text("job(s)")');
    log('jobs page loaded');

    // --- Submit the tiniest job through the form. ---
    await page.goto(`${daemon.base}/#/submit`);
    await page.selectOption('select[name="/series"]', '"I"');
    for (const [k, v] of Object.entries({ '/seed': '3', '/assembly/generate/particles': TINY.particles, '/loading/gamma_max': TINY.gamma_max,
        '/outputs/profile_interval': TINY.profile_interval, '/outputs/timeseries_interval': TINY.timeseries_interval,
        '/outputs/slices': TINY.slices, '/outputs/snapshots': TINY.snapshots })) {
        await page.fill(`input[name="${k}"]`, v);
    }
    await page.screenshot({ path: join(shots, 'submit.png'), fullPage: true });
    await page.click('button[type=submit]');
    const link = await page.waitForSelector('[data-testid=submit-result] a[data-job-id]');
    const jobId = await link.getAttribute('data-job-id');
    log(`submitted job ${jobId} through the form`);

    // --- It appears in the jobs table and its bar reaches 100 %. ---
    await page.goto(`${daemon.base}/#/jobs`);
    await page.waitForSelector(`tr[data-job="${jobId}"] [role=progressbar][aria-valuenow="100"]`, { timeout: 60000 });
    await page.waitForSelector(`tr[data-job="${jobId}"] .state.succeeded`);
    log('progress bar at 100 %');
    // A small Series III campaign for the campaign page (through the API; the assembly is cached
    // by now, so its two runs take a moment).
    const camp = await api('POST', '/v1/jobs', { schema_version: 1, campaign: { name: 'dashboard test', base: tinySpec('III', { n: 1 }), sweep: { 'loading.phi': [0, 1.5708] } } });
    assert.equal(camp.status, 202, JSON.stringify(camp.body));
    // A Series IV campaign of single runs without holds (conditions 1 and 2 at one γo): Table 2.
    const camp4 = await api('POST', '/v1/jobs', { schema_version: 1, campaign: { name: 'dashboard test IV', base: {
        schema_version: 1, series: 'IV', seed: 3, assembly: { generate: { particles: 200 } },
        loading: { n: 1, gamma_o: 0.002, increment: { size: 0.0005 } }, outputs: { profile_interval: 0.0005, timeseries_interval: 0.0002, slices: 8 } },
    sweep: { 'loading.condition': [1, 2] } } });
    assert.equal(camp4.status, 202, JSON.stringify(camp4.body));
    await page.screenshot({ path: join(shots, 'jobs.png'), fullPage: true });

    // --- Its stress–strain plot holds as many points as the dataset has rows. ---
    await page.goto(`${daemon.base}/#/job/${jobId}`);
    const plot = await page.waitForSelector('[data-testid=stress-strain][data-points]', { timeout: 20000 });
    const listing = (await api('GET', `/v1/results/${jobId}/data`)).body;
    const rows = listing.datasets.find((d) => d.path.replace(/^\//, '') === 'timeseries/sigma21').dims[0];
    const points = Number(await plot.getAttribute('data-points'));
    assert.ok(rows > 1);
    assert.equal(points, rows, 'stress–strain points = rows of timeseries/sigma21');
    await page.waitForSelector('canvas[data-testid=particles][data-disks="200"]', { timeout: 20000 });
    await page.waitForSelector('[data-testid=void-cells]');
    await page.waitForFunction(() => document.querySelectorAll('.plot canvas').length >= 5);
    await page.waitForTimeout(300);  // last profile/phase-plane fetches
    log(`stress–strain plot has ${points} points = ${rows} rows`);
    // Downloads: CSV (rows + header), SVG and PNG of the plot, the HDF5 payload.
    const download = async (selector) => {
        const [dl] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
        return { name: dl.suggestedFilename(), bytes: readFileSync(await dl.path()) };
    };
    const csv = await download('[data-testid=stress-strain] button:has-text("CSV")');
    assert.equal(csv.bytes.toString().trim().split('\n').length, rows + 1, csv.name);
    const svg = await download('[data-testid=stress-strain] button:has-text("SVG")');
    assert.match(svg.bytes.toString(), /^<svg/);
    const png = await download('[data-testid=stress-strain] button:has-text("PNG")');
    assert.equal(png.bytes.subarray(1, 4).toString(), 'PNG');
    const h5 = await download('button:has-text("Download HDF5")');
    const result = (await api('GET', `/v1/results/${jobId}`)).body;
    assert.equal(h5.bytes.length, result.payload.size_bytes);
    assert.equal(h5.bytes.subarray(1, 4).toString(), 'HDF');
    log(`downloads: ${csv.name}, ${svg.name}, ${png.name}, ${h5.name} (${h5.bytes.length} bytes)`);
    await page.screenshot({ path: join(shots, 'job.png'), fullPage: true });

    // --- A bad value shows the server's error next to the field. ---
    await page.goto(`${daemon.base}/#/submit`);
    await page.fill('input[name="/material/friction"]', '-1');
    await page.click('button[type=submit]');
    const err = await page.waitForSelector('[data-error-for="/material/friction"]:not(:empty)');
    const shown = await err.textContent();
    const direct = await api('POST', '/v1/jobs', { schema_version: 1, series: 'I', seed: 1, assembly: { generate: { particles: 200 } },
        loading: { gamma_max: 0.002 }, outputs: { profile_interval: 0.0005, timeseries_interval: 0.0001, slices: 8, snapshots: [0.002] }, material: { friction: -1 } });
    assert.equal(direct.status, 422);
    const serverErr = direct.body.errors.find((e) => e.pointer === '/material/friction');
    assert.equal(shown, serverErr.detail, 'the field shows the server\'s problem detail');
    log(`field error shown: "${shown}"`);
    await page.locator('[data-pointer="/material/friction"]').scrollIntoViewIfNeeded();
    await page.screenshot({ path: join(shots, 'submit_error.png') });

    // --- Campaign page (Series III analysis once both jobs are done). ---
    await page.goto(`${daemon.base}/#/campaign/${camp.body.id}`);
    await page.waitForSelector('[data-plot=series3_map] canvas', { timeout: 60000 });
    await page.waitForTimeout(300);
    // Standard errors drawn (one error-bar series per bin), every bin's legend entry visible
    // (an HTML list, not a scrolling legend), the σ21 map's diverging palette centred on 0.
    const avgPlot = page.locator('[data-plot=series3_averaged]');
    await avgPlot.waitFor();
    const entries = avgPlot.locator('.series-legend li');
    const bins = await entries.allTextContents();
    assert.ok(bins.length >= 2, `bins: ${bins}`);
    const drawn = await avgPlot.getAttribute('data-series');  // the chart's series names (bin names contain '|')
    for (const b of bins) assert.ok(drawn.includes(b.replace(/ ± s\.e\.$/, '')), `legend entry "${b}" names a curve`);
    assert.equal(Number(await avgPlot.getAttribute('data-error-bars')), bins.length, 'error bars for every bin');
    const panelBox = await avgPlot.boundingBox();
    for (let k = 0; k < bins.length; ++k) {
        const b = await entries.nth(k).boundingBox();
        assert.ok(b && b.width > 0 && b.x >= panelBox.x - 1 && b.x + b.width <= panelBox.x + panelBox.width + 1, `legend entry ${k} visible inside its panel`);
        assert.ok(await entries.nth(k).isVisible());
    }
    const vmin = Number(await page.getAttribute('[data-plot=series3_map]', 'data-vmin'));
    const vmax = Number(await page.getAttribute('[data-plot=series3_map]', 'data-vmax'));
    assert.ok(vmax > 0 && Math.abs(vmin + vmax) < 1e-12 * vmax, `σ21 map range [${vmin}, ${vmax}] centred on 0`);
    log('campaign page with Series III analysis');
    await page.screenshot({ path: join(shots, 'campaign.png'), fullPage: true });

    // Table 2 from single runs: "one run", not "± 0 (1)"; the footnote says what was done
    // (no hold in this campaign, so none was subtracted).
    await page.goto(`${daemon.base}/#/campaign/${camp4.body.id}`);
    const moduli = await page.waitForSelector('[data-testid=moduli]', { timeout: 90000 });
    const table2 = await moduli.textContent();
    assert.match(table2, /\(one run\)/);
    assert.doesNotMatch(table2, /± 0 \(1\)|±\s*0\.0+ \(1\)/);
    const note4 = await page.textContent('[data-testid=moduli-note]');
    assert.match(note4, /no hold in the campaign/);
    assert.doesNotMatch(note4, /subtracted \(/);
    log(`Series IV Table 2 of single runs; footnote: "${note4}"`);
    await page.screenshot({ path: join(shots, 'campaign_iv.png'), fullPage: true });

    assert.deepEqual(consoleErrors, [], 'no console errors');
    assert.deepEqual(external, [], 'no request leaves the daemon');

    // --- With users: no token -> 401; another user's job cannot be cancelled (403). ---
    const alice = daemon.addUser('alice');
    const bob = daemon.addUser('bob');
    // Long enough to be still running when bob tries (the cached assembly: it starts at once).
    const long = await api('POST', '/v1/jobs', { ...tinySpec('I'), loading: { gamma_max: 0.5 }, outputs: { profile_interval: 0.01, timeseries_interval: 0.001, slices: 8 } }, alice);
    assert.equal(long.status, 202);
    const anon = await browser.ctx.newPage();
    await anon.goto(`${daemon.base}/#/jobs`);
    await anon.waitForSelector('p.error:has-text("401")');
    assert.equal(await anon.locator('button:has-text("Cancel")').count(), 0);
    await anon.goto(`${daemon.base}/#/job/${long.body.id}`);
    await anon.waitForSelector('p.error:has-text("401")');
    assert.equal(await anon.locator('button:has-text("Cancel"):visible').count(), 0);
    await anon.screenshot({ path: join(shots, 'no_token.png') });
    log('no token: 401, nothing to cancel');
    await anon.goto(`${daemon.base}/#/signin`);
    await anon.fill('input[name=token]', bob);
    await anon.click('button[type=submit]');
    await anon.waitForSelector('[data-testid=signin-result]:has-text("Signed in")');
    await anon.goto(`${daemon.base}/#/jobs`);
    const row = `tr[data-job="${long.body.id}"]`;
    await anon.waitForSelector(`${row} button:has-text("Cancel")`);
    await anon.click(`${row} button:has-text("Cancel")`);
    await anon.waitForSelector(`${row} .error:has-text("403")`);
    const still = await api('GET', `/v1/jobs/${long.body.id}`, undefined, alice);
    assert.ok(['queued', 'running'].includes(still.body.state), `alice's job is ${still.body.state}`);
    await anon.screenshot({ path: join(shots, 'cancel_forbidden.png') });
    log('bob cannot cancel alice\'s job: 403 shown');
    assert.equal((await api('DELETE', `/v1/jobs/${long.body.id}`, undefined, alice)).status >= 200, true);
    log(`passed; screenshots in ${shots}`);
} catch (e) {
    failed = true;
    console.error(e);
    await reportFailure(browser, daemon, shots);
}
await finishTest('dashboard test', { browser, daemon, failed, t0 });
