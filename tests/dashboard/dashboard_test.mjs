// End-to-end test of the dashboard in a real headless Chromium against a real demlabd.
// Usage: node dashboard_test.mjs DEMLABD OUT_DIR   (ctest -L dashboard runs it)
// Screenshots of every page go to OUT_DIR/screenshots/.
import { mkdirSync, readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import assert from 'node:assert/strict';
import { startDaemon, launchChromium, reportFailure, finishTest } from './daemon.mjs';
import { estimateText, TABLE2_COLUMNS } from '../../client/web/src/campaign_analysis.js';
import { fmt } from '../../client/web/src/dom.js';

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
    // A Series II campaign of one run, and a Series I campaign (void cells) whose second run is
    // long: its page is looked at while that run is pending, then the run is cancelled.
    const camp2 = await api('POST', '/v1/jobs', { schema_version: 1, campaign: { name: 'dashboard test II', base: tinySpec('II'), sweep: { seed: [3] } } });
    assert.equal(camp2.status, 202, JSON.stringify(camp2.body));
    const camp1 = await api('POST', '/v1/jobs', { schema_version: 1, campaign: { name: 'dashboard test I pending', base: { ...tinySpec('I'),
        outputs: { profile_interval: 0.0005, timeseries_interval: 0.0002, slices: 8, snapshots: [0, 0.001, 0.002], void_cells: true } },
    sweep: { 'loading.gamma_max': [0.002, 1] } } });
    assert.equal(camp1.status, 202, JSON.stringify(camp1.body));
    await page.screenshot({ path: join(shots, 'jobs.png'), fullPage: true });
    // A campaign's jobs name their campaign in the list (the id is the link's target and title).
    await page.goto(`${daemon.base}/#/jobs?campaign=${camp2.body.id}`);
    const campRow = await page.waitForSelector(`tr[data-job="${camp2.body.job_ids[0]}"]`);
    assert.equal(await campRow.$eval('[data-col=campaign]', (td) => td.textContent), 'dashboard test II');
    assert.equal(await campRow.$eval('[data-col=campaign] a', (a) => a.getAttribute('href')), `#/campaign/${camp2.body.id}`);
    log('jobs list: a campaign\'s jobs show its name');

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

    // --- Campaign page: the server's analysis (GET /v1/campaigns/{id}/analysis), one request;
    // no dataset or result is fetched for it. ---
    const waitDone = async (id, ms = 90000) => {
        for (const end = Date.now() + ms; Date.now() < end; await new Promise((r) => setTimeout(r, 250))) {
            if ((await api('GET', `/v1/campaigns/${id}`)).body.done) return;
        }
        throw new Error(`campaign ${id} not done in ${ms} ms`);
    };
    const requests = [];
    page.on('request', (r) => requests.push(r.url().replace(daemon.base, '')));
    const campaignRequests = (id) => {
        const mine = requests.filter((u) => u.startsWith('/v1/'));
        const analyses = mine.filter((u) => u === `/v1/campaigns/${id}/analysis`).length;
        assert.ok(analyses >= 1, `the page asks for the campaign's analysis: ${mine}`);
        assert.deepEqual(mine.filter((u) => u.startsWith('/v1/results/')), [], 'no dataset or result requests for the analysis');
        return mine;
    };
    await waitDone(camp.body.id);
    const doc3 = (await api('GET', `/v1/campaigns/${camp.body.id}/analysis`)).body;
    requests.length = 0;
    const t3 = Date.now();
    await page.goto(`${daemon.base}/#/campaign/${camp.body.id}`);
    await page.waitForSelector('[data-plot=series3_map] canvas', { timeout: 60000 });
    const drawMs3 = Date.now() - t3;
    await page.waitForTimeout(300);
    const reqs3 = campaignRequests(camp.body.id);
    assert.equal(await page.getAttribute('[data-testid=analysis-status]', 'data-complete'), 'true');
    // Standard errors drawn (one error-bar series per bin), every bin's legend entry visible
    // (an HTML list, not a scrolling legend), the σ21 map's diverging palette centred on 0.
    const avgPlot = page.locator('[data-plot=series3_averaged]');
    await avgPlot.waitFor();
    const entries = avgPlot.locator('.series-legend li');
    const bins = await entries.allTextContents();
    assert.ok(bins.length >= 2, `bins: ${bins}`);
    assert.equal(bins.length, doc3.series_iii.bins.length, 'one curve per bin of the server\'s document');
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
    // The map's cells are the bins' mean curves.
    const mapCells = doc3.series_iii.bins.reduce((a, b) => a + b.gamma.length, 0);
    assert.ok(mapCells > 0);
    log(`campaign page with Series III analysis: ${reqs3.length} requests (${reqs3.join(' ')}), drawn in ${drawMs3} ms`);
    await page.screenshot({ path: join(shots, 'campaign.png'), fullPage: true });

    // Table 2 from single runs: "one run", not "± 0 (1)"; the footnote says what was done
    // (no hold in this campaign, so none was subtracted). Every cell is the server's value.
    await waitDone(camp4.body.id);
    const doc4 = (await api('GET', `/v1/campaigns/${camp4.body.id}/analysis`)).body;
    requests.length = 0;
    const t4 = Date.now();
    await page.goto(`${daemon.base}/#/campaign/${camp4.body.id}`);
    const moduli = await page.waitForSelector('[data-testid=moduli]', { timeout: 90000 });
    const drawMs4 = Date.now() - t4;
    const table2 = await moduli.textContent();
    const shownRows = await page.$$eval('[data-testid=moduli] tbody tr', (trs) => trs.map((tr) => ({ gamma_o: tr.dataset.gammaO,
        cells: Object.fromEntries([...tr.querySelectorAll('td[data-key]')].map((td) => [td.dataset.key, { text: td.textContent, mean: td.dataset.mean, se: td.dataset.se, n: td.dataset.n }])) })));
    assert.equal(shownRows.length, doc4.series_iv.rows.length, 'one row per γo of the server\'s Table 2');
    doc4.series_iv.rows.forEach((r, k) => {
        assert.equal(shownRows[k].gamma_o, String(r.gamma_o));
        for (const [key] of TABLE2_COLUMNS) {
            const c = shownRows[k].cells[key];
            assert.deepEqual([c.mean, c.se, c.n], [String(r[key].mean ?? ''), String(r[key].se ?? ''), String(r[key].n)], `${key} at γo ${r.gamma_o}`);
            assert.equal(c.text, estimateText(r[key], fmt), `${key} text`);
        }
    });
    assert.ok(doc4.series_iv.rows.some((r) => TABLE2_COLUMNS.some(([key]) => r[key].n === 1)), 'the campaign has single-run cells');
    const reqs4 = campaignRequests(camp4.body.id);
    assert.match(table2, /\(one run\)/);
    assert.doesNotMatch(table2, /± 0 \(1\)|±\s*0\.0+ \(1\)/);
    const note4 = await page.textContent('[data-testid=moduli-note]');
    assert.match(note4, /no hold in the campaign/);
    assert.doesNotMatch(note4, /subtracted \(/);
    log(`Series IV Table 2 of single runs (${reqs4.length} requests, drawn in ${drawMs4} ms); footnote: "${note4}"`);
    await page.screenshot({ path: join(shots, 'campaign_iv.png'), fullPage: true });

    // Series II: the mean curve and its measures, the server's numbers.
    await waitDone(camp2.body.id);
    const doc2 = (await api('GET', `/v1/campaigns/${camp2.body.id}/analysis`)).body;
    await page.goto(`${daemon.base}/#/campaign/${camp2.body.id}`);
    await page.waitForSelector('[data-plot=series2_mean][data-series]', { timeout: 30000 });
    assert.equal(await page.textContent('[data-testid=series2-measures] tr[data-key=peak_sigma21] td.num'), estimateText(doc2.series_ii.peak_sigma21, fmt));
    log('Series II section: mean curve and peak');

    // Series I while a job is pending: the analysis of the succeeded run, "complete: false" on
    // the page; once the other is cancelled, the page asks again and says it is complete.
    const [, longJob] = camp1.body.job_ids;
    for (const end = Date.now() + 60000; (await api('GET', `/v1/campaigns/${camp1.body.id}`)).body.states.succeeded !== 1;) {
        assert.ok(Date.now() < end, 'the short Series I run succeeds');
        await new Promise((r) => setTimeout(r, 250));
    }
    await page.goto(`${daemon.base}/#/campaign/${camp1.body.id}`);
    await page.waitForSelector('[data-testid=analysis-status][data-complete=false]', { timeout: 20000 });
    assert.match(await page.textContent('[data-testid=analysis-status]'), /complete: false — 1 job is still pending/);
    const doc1 = (await api('GET', `/v1/campaigns/${camp1.body.id}/analysis`)).body;
    assert.equal(doc1.complete, false);
    assert.equal(await page.textContent('[data-testid=series1-measures] tr[data-key=void_area_fraction_above_2] td.num'),
        estimateText(doc1.series_i.void_area_fraction_above_2, fmt));
    await page.screenshot({ path: join(shots, 'campaign_i_pending.png'), fullPage: true });
    assert.equal((await api('DELETE', `/v1/jobs/${longJob}`)).status < 300, true);
    await page.waitForSelector('[data-testid=analysis-status][data-complete=true]', { timeout: 30000 });
    assert.match(await page.textContent('[data-testid=analysis-status]'), /1 failed or cancelled, left out/);
    log('Series I campaign: complete: false while a job is pending, complete once it is cancelled');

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
