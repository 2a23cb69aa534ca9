// Browser tests of the dashboard's layout and behaviour (issue 28): results first, profiles
// beside their imposed targets, the particle view's first frame, live runs, outages, the form's
// empty-branch refusal, the jobs list, phones (390 × 844) and accessibility (axe-core).
// Usage: node ux_test.mjs DEMLABD OUT_DIR   (ctest -L dashboard runs it)
// Screenshots go to OUT_DIR/screenshots/ux/ ({jobs,job,submit}_{1280,390}.png among them).
import { mkdirSync, readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { createRequire } from 'node:module';
import assert from 'node:assert/strict';
import { startDaemon, launchChromium, reportFailure, finishTest } from './daemon.mjs';
import { contactsOf, inferOffset, nonAffine } from '../../client/web/src/particle_math.js';
import { shearColour } from '../../client/web/src/particles.js';

const [demlabd, outDir] = process.argv.slice(2);
const shots = join(outDir || '.', 'screenshots', 'ux');
rmSync(shots, { recursive: true, force: true });
mkdirSync(shots, { recursive: true });
const t0 = Date.now();
const log = (m) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${m}`);
const axeSource = readFileSync(createRequire(new URL('../../client/web/package.json', import.meta.url)).resolve('axe-core/axe.min.js'), 'utf8');
const DESKTOP = { width: 1280, height: 800 }, PHONE = { width: 390, height: 844 };

// The cached 200-disk assembly of data/assemblies (seed 3): these jobs start shearing at once.
// Series II by default: a constrained run has imposed profiles to draw beside the measured ones
// (Series I's targets are zeros nothing imposed, and the page leaves them out).
// Local damping's packings (the default until 2026-12-25): the views below were checked on them
// (the void cells' palette needs a cell at 3x the mean, and the assembly stage a slow generation).
const spec = ({ label, gamma_max = 0.002, outputs = {}, particles = 200, seed = 3, series = 'II' }) => ({
    schema_version: 1, series, seed, label, assembly: { generate: { particles, relaxation: 'local_damping' } },
    loading: { gamma_max }, outputs: { profile_interval: gamma_max / 4, timeseries_interval: gamma_max / 10, slices: 8, ...outputs },
});

const daemon = await startDaemon(demlabd, ['--workers', '2'], { assemblies: new URL('./data/assemblies', import.meta.url).pathname });
const browser = await launchChromium();
let failed = false;
const pageErrors = [];
try {
    const api = async (method, path, body) => {
        const res = await fetch(daemon.base + path, { method, body: body && JSON.stringify(body), headers: { 'Content-Type': 'application/json' } });
        return { status: res.status, body: await res.json().catch(() => null) };
    };
    const waitState = async (id, states, ms = 60000) => {
        for (const end = Date.now() + ms; Date.now() < end; await new Promise((r) => setTimeout(r, 200))) {
            const j = (await api('GET', `/v1/jobs/${id}`)).body;
            if (states.includes(j.state)) return j;
        }
        throw new Error(`job ${id} not ${states} in ${ms} ms`);
    };
    const newPage = async (viewport = DESKTOP) => {
        const p = await browser.ctx.newPage();
        await p.setViewportSize(viewport);
        p.on('pageerror', (e) => pageErrors.push(String(e)));
        return p;
    };
    /// axe-core's violations on the page as it is (injected by evaluate: the page's CSP allows
    /// no inline script tag, and DevTools evaluation is not subject to it).
    const axe = async (p, what) => {
        await p.evaluate(axeSource);
        const r = await p.evaluate(() => window.axe.run(document, { resultTypes: ['violations'] }));
        const v = r.violations.map((x) => `${x.id} (${x.impact}): ${x.help} — ${x.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(', ')}`);
        assert.deepEqual(v, [], `axe violations on ${what}`);
    };
    const noSideScroll = async (p, what) => {
        const [sw, iw] = await p.evaluate(() => [document.scrollingElement.scrollWidth, window.innerWidth]);
        assert.ok(sw <= iw, `${what}: scrollWidth ${sw} > innerWidth ${iw} (the page scrolls sideways)`);
    };

    // A finished job with everything the job page can show: void cells (16 raw arrays) and two
    // snapshots, the first the reference at γ = 0.
    const full = await api('POST', '/v1/jobs', spec({ label: 'ux results first', outputs: { snapshots: [0, 0.002], void_cells: true } }));
    assert.equal(full.status, 202, JSON.stringify(full.body));
    // A Series I run with void cells: microbands, for the void cells' palette.
    const micro = await api('POST', '/v1/jobs', spec({ label: 'ux microbands', series: 'I', outputs: { snapshots: [0.001, 0.002], void_cells: true } }));
    assert.equal(micro.status, 202, JSON.stringify(micro.body));
    const done = await waitState(full.body.id, ['succeeded']);
    const jobUrl = `${daemon.base}/#/job/${done.id}`;

    // --- 1. Results first: the σ21–γ plot starts within the first 1280 × 800 screen. ---
    const page = await newPage(DESKTOP);
    await page.goto(jobUrl);
    const ss = await page.waitForSelector('[data-testid=stress-strain][data-points]', { timeout: 20000 });
    await page.waitForSelector('canvas[data-testid=particles][data-draws]', { timeout: 20000 });
    const top = await ss.evaluate((el) => el.getBoundingClientRect().top);
    assert.ok(top < DESKTOP.height, `σ21–γ plot's top at ${top} px, below the first screen (${DESKTOP.height} px)`);
    const order = await page.evaluate(() => [...document.querySelectorAll('[data-plot]')].map((e) => e.dataset.plot).slice(0, 2));
    assert.deepEqual(order, ['stress_strain', 'dilation'], 'the physics comes first');
    for (const fold of ['spec-fold', 'void-fold', 'datasets-fold']) {
        assert.equal(await page.$eval(`[data-testid=${fold}]`, (d) => d.tagName === 'DETAILS' && !d.open), true, `${fold} is a closed fold`);
    }
    assert.equal(await page.locator('[data-testid=void-fold] .plot').count(), 0, 'void arrays are not fetched before the fold opens');
    await page.click('[data-testid=void-fold] > summary');
    await page.waitForFunction(() => document.querySelectorAll('[data-testid=void-fold] .plot[data-series]').length >= 10);
    await page.click('[data-testid=void-fold] > summary');
    log(`results first: σ21–γ top at ${top.toFixed(0)} px; spec, void cells and datasets folded`);

    // --- 1b. Void cells drawn as cells (polygons coloured by their shear), not as arrays. ---
    const vcv = await page.waitForSelector('[data-testid=void-cell-view] canvas[data-cells]', { timeout: 20000 });
    const group = await page.$eval('[data-testid=void-snapshot]', (s) => s.value);
    const vlist = (await api('GET', `/v1/results/${done.id}/data`)).body.datasets;
    const fcells = vlist.find((d) => d.path === `/snapshots/${group}/void_cells/shear_ratio`).dims[0];
    assert.ok(fcells > 10, `${fcells} void cells`);
    assert.equal(Number(await vcv.getAttribute('data-cells')), fcells, 'every void cell drawn as a polygon');
    const ratioData = (await api('GET', `/v1/results/${done.id}/data/snapshots/${group}/void_cells/shear_ratio`)).body.data;
    assert.ok(ratioData.some((v) => v !== 0), 'the view opens on an increment that sheared');
    assert.match(await page.textContent('[data-testid=void-cell-view] [data-testid=colour-bar]'), /shear/);
    const vcolours = await page.$eval('[data-testid=void-cell-view] canvas', (c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const count = new Map();
        for (let i = 0; i < d.length; i += 4) {
            if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) < 30) continue;
            const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
            count.set(k, (count.get(k) || 0) + 1);
        }
        return [...count.values()].filter((n) => n >= 50).length;
    });
    assert.ok(vcolours > 1, `void cells drawn in ${vcolours} colour(s)`);
    await page.locator('[data-testid=void-cell-view]').screenshot({ path: join(shots, 'void_cells.png') });
    log(`void cells: ${fcells} polygons of increment ${group}, ${vcolours} colours`);

    // --- 1c. The void cells' palette is the ratio against its area-weighted mean: a cell at the
    // mean is drawn white (neutral), one at 3× the mean or more in red; the colour bar says what
    // is shown. On a Series I run (microbands; the constrained Series II run has none at 3×).
    {
        const mb = await waitState(micro.body.id, ['succeeded']);
        const vp = await newPage(DESKTOP);
        await vp.goto(`${daemon.base}/#/job/${mb.id}`);
        const vcv = await vp.waitForSelector('[data-testid=void-cell-view] canvas[data-cells][data-view]', { timeout: 20000 });
        const group = await vp.$eval('[data-testid=void-snapshot]', (s) => s.value);
        const vcData = async (k) => (await api('GET', `/v1/results/${mb.id}/data/snapshots/${group}/void_cells/${k}`)).body.data;
        const [ratioData, vArea, vOff, vcx, vcy] = await Promise.all(['shear_ratio', 'area', 'vertex_offsets', 'centroid_x', 'centroid_y'].map(vcData));
        const drawnCell = (k) => vOff[k + 1] - vOff[k] >= 3;
        let wsum = 0, asum = 0;
        ratioData.forEach((v, k) => { if (drawnCell(k)) { wsum += vArea[k] * v; asum += vArea[k]; } });
        const vmean = wsum / asum;
        assert.ok(vmean > 0.5 && vmean < 1.5, `area-weighted mean shear ratio ${vmean}`);
        const vt = ratioData.map((v) => v / vmean);
        // Cells by area, largest first; each cell's pixel at its centroid as the page drew it
        // (a cell across the periodic seam is drawn whole, beside the cell).
        const byArea = vt.map((_, k) => k).filter(drawnCell).sort((a, b) => vArea[b] - vArea[a]);
        // The commonest colour of the 5 x 5 device pixels there: a cell's outline or a
        // neighbour's edge may cross its centre, its fill covers most of the patch.
        const pixelOf = (k) => vcv.evaluate((c, cell) => {
            const [px, py] = c.polygonView.centreOf(cell);
            const d = window.devicePixelRatio || 1;
            const p = c.getContext('2d').getImageData(Math.round(px * d) - 2, Math.round(py * d) - 2, 5, 5).data;
            const count = new Map();
            for (let i = 0; i < p.length; i += 4) {
                const key = `${p[i]},${p[i + 1]},${p[i + 2]}`;
                count.set(key, (count.get(key) || 0) + 1);
            }
            return [...count.entries()].sort((a, b) => b[1] - a[1])[0][0].split(',').map(Number);
        }, k);
        const rgbOf = (css) => css.match(/\d+/g).map(Number);
        const atMean = byArea.find((k) => Math.abs(Math.abs(vt[k]) - 1) < 0.03);
        assert.ok(atMean !== undefined, 'a cell shearing at the mean');
        assert.deepEqual(await pixelOf(atMean), [247, 247, 247], `cell ${atMean} at ${vt[atMean].toFixed(3)}× the mean is drawn neutral`);
        const high = byArea.filter((k) => Math.abs(vt[k]) >= 3);
        assert.ok(high.length, `a cell at 3× the mean or more (largest ${Math.max(...vt.map(Math.abs)).toFixed(2)}×)`);
        assert.deepEqual(await pixelOf(high[0]), rgbOf(shearColour(vt[high[0]])), `cell ${high[0]} at ${vt[high[0]].toFixed(2)}× drawn in its colour`);
        assert.ok(rgbOf(shearColour(vt[high[0]]))[1] <= 48, 'that colour is the palette\'s red or darker');
        const vbar = await vp.textContent('[data-testid=void-cell-view] [data-testid=colour-bar]');
        assert.match(vbar, /1× \(mean\).*2×.*3×.*÷ the area-weighted mean/);
        await vp.locator('[data-testid=void-cell-view]').screenshot({ path: join(shots, 'void_cells_series_i.png') });
        log(`void palette: mean ratio ${vmean.toFixed(3)}; cell at ${vt[atMean].toFixed(2)}× white, cell at ${vt[high[0]].toFixed(2)}× ${shearColour(vt[high[0]])}`);
        await vp.close();
    }

    // --- 2. Profiles: imposed beside measured; axes with symbols and units. ---
    const listing = (await api('GET', `/v1/results/${done.id}/data`)).body.datasets.map((d) => d.path);
    assert.ok(listing.includes('/profiles/gamma_imposed'), 'the payload has an imposed profile');
    const gp = await page.waitForSelector('[data-testid=profile-gamma][data-series]');
    assert.equal(await gp.getAttribute('data-series'), 'measured|imposed');
    assert.equal(await gp.getAttribute('data-x-name'), 'γ');
    assert.equal(await gp.getAttribute('data-y-name'), 'x2 (D50)');
    if (listing.includes('/profiles/u1_fluct_target')) {
        assert.equal(await page.getAttribute('[data-testid=profile-u1_fluct]', 'data-series'), 'measured|imposed');
    }
    assert.equal(await page.getAttribute('[data-testid=profile-sigma21]', 'data-x-name'), 'σ21 (p0)');
    assert.equal(await page.getAttribute('[data-testid=stress-strain]', 'data-y-name'), 'σ21 (p0)');
    await page.waitForSelector('[data-plot=phase_plane][data-series]');
    assert.equal(await page.getAttribute('[data-plot=phase_plane]', 'data-y-name'), 'γ′ (1/D50)');
    log('profiles: measured and imposed, axes γ, x2 (D50), σ21 (p0), γ′ (1/D50)');

    // --- 3. Particle view: opens on the last snapshot; its first frame has several colours. ---
    assert.equal(await page.$eval('[data-testid=snapshot]', (s) => s.value), '0001', 'the last snapshot opens');
    const colours = await page.$eval('canvas[data-testid=particles]', (c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const count = new Map();
        for (let i = 0; i < d.length; i += 4) {
            const [r, g, b] = [d[i], d[i + 1], d[i + 2]];
            if (Math.max(r, g, b) - Math.min(r, g, b) < 30) continue;  // white, greys, outlines
            const k = (r << 16) | (g << 8) | b;
            count.set(k, (count.get(k) || 0) + 1);
        }
        return [...count.values()].filter((n) => n >= 50).length;
    });
    assert.ok(colours > 1, `the first frame has ${colours} disk colour(s): uniform`);
    const bar = await page.textContent('[data-testid=colour-bar]');
    assert.match(bar, /D50/, 'the colour bar gives the unit');
    assert.match(await page.textContent('[data-testid=particle-view] .legend'), /periodic cell/);
    log(`particle view: last snapshot, ${colours} disk colours, colour bar "${bar}"`);

    // --- 3b. Colourings by the non-affine displacement and by rotation about the mean. ---
    const data = async (path, q = '') => (await api('GET', `/v1/results/${done.id}/data/${path}${q}`)).body;
    const options = await page.$$eval('[data-testid=colour] option', (os) => os.map((o) => o.value));
    for (const k of ['u1', 'nonaffine_u1', 'nonaffine_u2', 'nonaffine_mag', 'rotation', 'rotation_rel']) assert.ok(options.includes(k), `colouring ${k} offered (${options})`);
    const redraw = async (select, value) => {
        const before = await page.getAttribute('canvas[data-testid=particles]', 'data-draws');
        await page.selectOption(select, value);
        await page.waitForFunction((b) => document.querySelector('canvas[data-testid=particles]').dataset.draws !== b, before);
    };
    await redraw('[data-testid=colour]', 'nonaffine_u1');
    assert.match(await page.textContent('[data-testid=colour-bar]'), /non-affine.*\(D50\)/);
    const canvasColours = (sel) => page.$eval(sel, (c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const count = new Map();
        for (let i = 0; i < d.length; i += 4) {
            if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) < 30) continue;
            const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
            count.set(k, (count.get(k) || 0) + 1);
        }
        return [...count.values()].filter((n) => n >= 50).length;
    });
    assert.ok(await canvasColours('canvas[data-testid=particles]') > 1, 'the non-affine colouring is not uniform');

    // --- 3c. Inspecting a disk: click, keyboard and id; contacts from the geometry. ---
    const [sx, sy, sr, su1, su2, rx, ry, tg, tl2, tA, tz] = await Promise.all(['0001/x', '0001/y', '0001/r', '0001/u1', '0001/u2', '0000/x', '0000/y']
        .map((p) => data(`snapshots/${p}`)).concat(['gamma', 'l2', 'A', 'coordination'].map((p) => data(`timeseries/${p}`))));
    const l1 = done.summary?.assembly?.l1 ?? (await api('GET', `/v1/results/${done.id}`)).body.summary.assembly.l1;
    const cellRow = (k) => ({ l1, l2: tl2.data[k], A: tA.data[k], offset: tA.data[k] * tl2.data[k] - Math.round(tA.data[k] * tl2.data[k] / l1) * l1 });
    const last = tg.data.length - 1;
    // The cell's offset from the snapshot's wrapped centres (the time series' A is γ = A − A_ref).
    const cellNow = { ...cellRow(last), offset: inferOffset(sx.data, sy.data, sr.data, l1, tl2.data[last]) };
    // The geometry's contacts agree with the server's coordination number (same snapshot, end of run).
    const counts = sx.data.map((_, i) => contactsOf(i, sx.data, sy.data, sr.data, cellNow).length);
    const z = counts.reduce((a, b) => a + b, 0) / counts.length;
    assert.ok(Math.abs(z - tz.data[last]) < 0.02 * tz.data[last], `mean contacts from the geometry ${z} against the run's coordination ${tz.data[last]}`);
    // The non-affine displacement (its exactness is geometry_test's): not zero.
    const na = nonAffine({ x: sx.data, y: sy.data, u1: su1.data, u2: su2.data, cell: cellNow, ref: { ...cellRow(0), offset: inferOffset(rx.data, ry.data, (await data('snapshots/0000/r')).data, l1, tl2.data[0]) }, x0: rx.data, y0: ry.data });
    const rms = Math.sqrt(na.u1.reduce((a, v) => a + v * v, 0) / na.u1.length);
    assert.ok(rms > 0 && Number.isFinite(rms), `rms non-affine u1 ${rms}`);
    // Click on disk 17.
    const pick = 17;
    await page.locator('canvas[data-testid=particles]').scrollIntoViewIfNeeded();
    const vw = JSON.parse(await page.getAttribute('canvas[data-testid=particles]', 'data-view'));
    const box = await page.locator('canvas[data-testid=particles]').boundingBox();
    await page.mouse.click(box.x + vw.w / 2 + (sx.data[pick] - vw.cx) * vw.scale, box.y + vw.h / 2 - (sy.data[pick] - vw.cy) * vw.scale);
    await page.waitForSelector(`[data-testid=disk-info][data-disk="${pick}"]`, { timeout: 5000 });
    const rowText = async (k) => page.textContent(`[data-testid=disk-table] tr[data-key="${k}"] td`);
    assert.equal(await rowText('id'), String(pick));
    assert.match(await rowText('radius'), new RegExp(`^${Number(sr.data[pick]).toPrecision(4)} D50`));
    assert.equal(Number(await page.getAttribute('[data-testid=disk-info]', 'data-contacts')), counts[pick], 'contacts of the clicked disk');
    const naText = await rowText('non-affine u1 (u1 less the affine map)');
    assert.ok(Math.abs(Number(naText.split(' ')[0]) - na.u1[pick]) <= 6e-3 * Math.abs(na.u1[pick]) + 1e-12, `non-affine u1 of disk ${pick}: ${naText} vs ${na.u1[pick]}`);
    // Keyboard: focus the view, an arrow key moves to a neighbour; the id field picks any disk.
    await page.focus('canvas[data-testid=particles]');
    await page.keyboard.press('ArrowRight');
    await page.waitForFunction((p) => { const d = document.querySelector('[data-testid=disk-info]').dataset.disk; return d !== undefined && d !== String(p); }, pick);
    const moved = Number(await page.getAttribute('[data-testid=disk-info]', 'data-disk'));
    assert.ok(sx.data[moved] !== undefined && moved !== pick, `arrow key moved to disk ${moved}`);
    await page.fill('[data-testid=disk-id]', '5');
    await page.press('[data-testid=disk-id]', 'Enter');
    await page.waitForSelector('[data-testid=disk-info][data-disk="5"]', { timeout: 5000 });
    log(`disk inspection: click → disk ${pick} (${counts[pick]} contacts), arrow → ${moved}, id → 5; mean contacts ${z.toFixed(2)} vs coordination ${tz.data[last].toFixed(2)}`);

    // --- 3d. Zoom: one composited frame per animation frame, no re-rasterising per wheel event;
    // one sharp raster once the gesture rests. ---
    const zoom = await page.evaluate(async () => {
        const c = document.querySelector('canvas[data-testid=particles]');
        const r = c.getBoundingClientRect();
        const draws0 = c.dataset.draws, frames0 = Number(c.dataset.frames);
        const times = [];
        let prev = await new Promise(requestAnimationFrame);
        for (let k = 0; k < 30; ++k) {
            c.dispatchEvent(new WheelEvent('wheel', { deltaY: k < 15 ? -60 : 60, clientX: r.left + r.width / 2, clientY: r.top + r.height / 2, bubbles: true, cancelable: true }));
            const t = await new Promise(requestAnimationFrame);
            times.push(t - prev); prev = t;
        }
        const during = c.dataset.draws;
        await new Promise((res) => setTimeout(res, 400));
        return { draws0, during, after: c.dataset.draws, frames: Number(c.dataset.frames) - frames0, times };
    });
    assert.equal(zoom.during, zoom.draws0, 'no re-rasterising during the zoom gesture');
    assert.ok(zoom.frames >= 25, `${zoom.frames} frames for 30 wheel events`);
    assert.equal(Number(zoom.after), Number(zoom.draws0) + 1, 'one sharp raster after the gesture');
    const medFrame = zoom.times.slice().sort((a, b) => a - b)[15];
    log(`zoom: ${zoom.frames} frames, median frame interval ${medFrame.toFixed(1)} ms (200 disks), 1 raster after`);

    // --- 4a. A finished job shows no stale step counters. ---
    const info = await page.textContent('[data-testid=progress-info]');
    assert.match(info, /final strain γ = 0\.00200/);
    assert.doesNotMatch(info, /step|ETA/, `finished: "${info}"`);
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(shots, 'job_1280.png') });
    await page.screenshot({ path: join(shots, 'job_1280_full.png'), fullPage: true });

    // --- 7. Jobs list: label column, label filter, final strain. ---
    await page.goto(`${daemon.base}/#/jobs?label=${encodeURIComponent('ux results first')}`);
    const row = await page.waitForSelector(`tr[data-job="${done.id}"]`);
    assert.equal(await row.$eval('[data-col=label]', (td) => td.textContent), 'ux results first');
    assert.equal(Number(await row.$eval('[data-col=strain]', (td) => td.textContent)).toPrecision(4), done.strain.toPrecision(4));
    assert.ok(done.strain > 0.0019, `final strain ${done.strain}`);
    assert.equal(await page.locator('tbody tr').count(), 1, 'filtered by label');
    await page.goto(`${daemon.base}/#/jobs`);
    await page.waitForSelector(`tr[data-job="${done.id}"]`);
    await page.screenshot({ path: join(shots, 'jobs_1280.png') });
    log('jobs list: label column and filter, final strain');

    // --- 6. The form refuses a chosen but empty assembly branch, and sends nothing. ---
    const posts = [];
    page.on('request', (r) => { if (r.method() === 'POST') posts.push(r.url()); });
    await page.goto(`${daemon.base}/#/submit`);
    await page.screenshot({ path: join(shots, 'submit_1280.png') });
    await page.selectOption('select[name="/assembly:choice"]', 'import');
    await page.click('button[type=submit]');
    const groupErr = await page.waitForSelector('[data-error-for="/assembly"]:not(:empty)');
    assert.match(await groupErr.textContent(), /import.*empty/);
    assert.match(await page.textContent('[data-testid=submit-result]'), /Not submitted/);
    assert.notEqual(await page.textContent('[data-error-for="/assembly/import/content"]'), '');
    await page.waitForTimeout(300);
    assert.deepEqual(posts, [], 'nothing was submitted');
    log(`form: empty import refused ("${await groupErr.textContent()}")`);

    // --- 6b. The form: the paper's symbols as labels (the key as a hint), the numerics folded,
    // the body-force fields only for the constrained series, and an error inside the fold opens it.
    await page.goto(`${daemon.base}/#/jobs`);  // a fresh form, not the one left with "import"
    await page.goto(`${daemon.base}/#/submit`);
    await page.waitForSelector('select[name="/series"]');
    const gammaLabel = await page.textContent('label[for="f-loading-gamma_max"]');
    assert.match(gammaLabel, /γmax/, 'gamma_max labelled with its symbol');
    assert.match(gammaLabel, /gamma_max/, 'the key stays as a hint');
    const fold = page.locator('details[data-pointer="/numerics"]');
    assert.equal(await fold.getAttribute('open'), null, 'numerics start folded');
    assert.equal(await page.isVisible('input[name="/numerics/skin"]'), false, 'a folded field is not shown');
    const formHeight = await page.evaluate(() => document.documentElement.scrollHeight);
    await fold.evaluate((d) => { d.open = true; });
    const unfolded = await page.evaluate(() => document.documentElement.scrollHeight);
    await fold.evaluate((d) => { d.open = false; });
    assert.ok(unfolded > formHeight + 300, `the fold hides the numerics (${formHeight} px folded, ${unfolded} px open)`);
    const bodyForce = 'fieldset[data-pointer="/numerics/body_force"]';
    await page.selectOption('select[name="/series"]', '"I"');
    assert.equal(await page.$eval(bodyForce, (e) => e.hidden), true, 'no body-force fields for Series I');
    assert.equal(await page.$eval('[data-pointer="/outputs/body_forces"]', (e) => e.hidden), true);
    await page.selectOption('select[name="/series"]', '"II"');
    assert.equal(await page.$eval(bodyForce, (e) => e.hidden), false, 'body-force fields for Series II');
    await fold.evaluate((d) => { d.open = true; });
    await page.fill('input[name="/seed"]', '3');
    await page.fill('input[name="/numerics/skin"]', '-1');
    await fold.evaluate((d) => { d.open = false; });
    await page.click('button[type=submit]');
    await page.waitForSelector('[data-error-for="/numerics/skin"]:not(:empty)');
    assert.notEqual(await fold.getAttribute('open'), null, 'an error inside the fold opens it');
    log(`form: symbols as labels, numerics folded (page ${formHeight} px high at 1280, ${unfolded} px open), body forces only for II–IV, errors open the fold`);

    // --- 9. Accessibility: every form control has a label; axe finds nothing (both sizes). ---
    await page.goto(`${daemon.base}/#/submit`);
    await page.waitForSelector('select[name="/series"]');
    const unnamed = await page.$$eval('main input, main select, main textarea', (els) => els
        .filter((e) => !e.labels?.length && !e.getAttribute('aria-label')).map((e) => e.name || e.outerHTML.slice(0, 60)));
    assert.deepEqual(unnamed, [], 'form controls without a label');
    for (const [vp, name] of [[DESKTOP, '1280'], [PHONE, '390']]) {
        await page.setViewportSize(vp);
        for (const [what, url, ready] of [['jobs', '#/jobs', `tr[data-job="${done.id}"]`], ['submit', '#/submit', 'select[name="/series"]'],
            ['job', `#/job/${done.id}`, 'canvas[data-testid=particles][data-draws]']]) {
            await page.goto(`${daemon.base}/${url}`);
            await page.waitForSelector(ready, { timeout: 20000 });
            await page.waitForTimeout(300);
            await axe(page, `${what} at ${name} px`);
        }
    }
    log('accessibility: labels, axe-core clean at 1280 and 390 px');

    // --- 8. Phone: no page scrolls sideways at 390 × 844. ---
    const phone = await newPage(PHONE);
    for (const [what, url, ready] of [['jobs', '#/jobs', `tr[data-job="${done.id}"]`], ['job', `#/job/${done.id}`, 'canvas[data-testid=particles][data-draws]'],
        ['submit', '#/submit', 'select[name="/series"]']]) {
        await phone.goto(`${daemon.base}/${url}`);
        await phone.waitForSelector(ready, { timeout: 20000 });
        await phone.waitForTimeout(300);
        await noSideScroll(phone, `${what} at 390 px`);
        await phone.screenshot({ path: join(shots, `${what}_390.png`) });
    }
    log('phone: no horizontal scroll on jobs, job and submit');

    // --- 4b. A running job: spec at once; assembly stage without "/ 0" or "ETA 0 s". ---
    // 3000 disks of a seed with no cached assembly: it compacts for many seconds (cancelled).
    const gen = await api('POST', '/v1/jobs', spec({ label: 'ux assembly stage', particles: 3000, seed: 11 }));
    assert.equal(gen.status, 202);
    await page.setViewportSize(DESKTOP);
    await page.goto(`${daemon.base}/#/job/${gen.body.id}`);
    // In its (closed) fold, so attached rather than visible; there before any result.
    await page.waitForSelector('[data-testid=spec]:has-text("\\"particles\\": 3000")', { state: 'attached', timeout: 5000 });
    const stage = await page.waitForSelector('[data-testid=progress-info]:has-text("assembly: compaction")', { timeout: 30000 });
    await page.waitForSelector('[data-testid=progress-info]:has-text("step")', { timeout: 10000 });
    const stageText = await stage.textContent();
    assert.doesNotMatch(stageText, /\/ 0\b|ETA/, `assembly stage: "${stageText}"`);
    await page.screenshot({ path: join(shots, 'job_assembly.png') });
    await api('DELETE', `/v1/jobs/${gen.body.id}`);
    await waitState(gen.body.id, ['cancelled', 'failed']);
    log(`running job: spec shown at once; "${stageText}"`);

    // --- 4c. A running job draws σ21–γ live from its progress events; a page opened later
    // replays them from the first, so it draws the curve from the start too; a cancelled job
    // keeps the curve it drew. (Its own job, cancelled when seen: long enough not to end first.) ---
    const liveJob = await api('POST', '/v1/jobs', spec({ label: 'ux live', gamma_max: 1.0 }));
    assert.equal(liveJob.status, 202);
    const livePoints = (p) => p.evaluate(() => Number(document.querySelector('[data-testid=live-stress-strain]')?.dataset.points ?? 0));
    await page.goto(`${daemon.base}/#/job/${liveJob.body.id}`);
    await page.waitForFunction(() => Number(document.querySelector('[data-testid=live-stress-strain]')?.dataset.points) >= 3, null, { timeout: 30000 });
    const liveBefore = await livePoints(page);
    const late = await newPage(DESKTOP);
    await late.goto(`${daemon.base}/#/job/${liveJob.body.id}`);
    await late.waitForFunction((n) => Number(document.querySelector('[data-testid=live-stress-strain]')?.dataset.points) >= n, liveBefore, { timeout: 10000 });
    assert.equal(await late.getAttribute('[data-testid=live-stress-strain]', 'data-y-name'), 'σ21 (p0)');
    await late.close();
    await api('DELETE', `/v1/jobs/${liveJob.body.id}`);
    await page.waitForSelector('.card .state.cancelled', { timeout: 30000 });
    assert.ok(await livePoints(page) >= liveBefore, 'a cancelled job keeps its live curve');
    log(`live σ21–γ: ${liveBefore} points, replayed on a page opened later, kept after the cancel`);

    // --- 5. Outage: the daemon stops and comes back on the same port. ---
    const long = await api('POST', '/v1/jobs', spec({ label: 'ux outage', gamma_max: 0.3 }));
    assert.equal(long.status, 202);
    const jobs = await newPage(DESKTOP);
    await jobs.goto(`${daemon.base}/#/jobs`);
    await jobs.waitForSelector(`tr[data-job="${long.body.id}"]`);
    await page.goto(`${daemon.base}/#/job/${long.body.id}`);
    const progressBar = '.card [role=progressbar]';
    await page.waitForFunction((sel) => Number(document.querySelector(sel)?.getAttribute('aria-valuenow')) >= 1, progressBar, { timeout: 30000 });
    const rowsBefore = await jobs.locator('tbody tr').count();
    assert.equal(await daemon.pause(), 0, 'demlabd drained and exited');
    const before = Number(await page.getAttribute(progressBar, 'aria-valuenow'));
    await page.waitForSelector('[data-testid=reconnecting]:visible', { timeout: 10000 });
    await jobs.waitForSelector('[data-testid=reconnecting]:visible', { timeout: 15000 });
    await page.waitForTimeout(1500);
    assert.equal(await jobs.locator('tbody tr').count(), rowsBefore, 'the jobs table keeps its rows');
    assert.doesNotMatch(await jobs.textContent('main'), /Failed to fetch/);
    assert.doesNotMatch(await page.textContent('main'), /Failed to fetch/);
    assert.equal(await page.locator('[data-testid=progress-info]').count(), 1, 'the job page keeps its data');
    await page.screenshot({ path: join(shots, 'job_reconnecting.png') });
    await jobs.screenshot({ path: join(shots, 'jobs_reconnecting.png') });
    log(`daemon stopped: banner shown, data kept (progress ${before} %)`);
    await daemon.resume();
    await page.waitForSelector('[data-testid=reconnecting]', { state: 'hidden', timeout: 20000 });
    await jobs.waitForSelector('[data-testid=reconnecting]', { state: 'hidden', timeout: 20000 });
    await page.waitForFunction(([sel, b]) => Number(document.querySelector(sel).getAttribute('aria-valuenow')) > b, [progressBar, before], { timeout: 60000 });
    assert.equal(await page.textContent('[data-testid=job-error]'), '', 'no stale error');
    await page.waitForSelector('.card .state.succeeded', { timeout: 90000 });
    // The result's own curve, from every recorded row, replaces the live one.
    await page.waitForSelector('[data-testid=stress-strain][data-points]', { timeout: 20000 });
    assert.equal(await page.locator('[data-testid=live-stress-strain]').count(), 0, 'the live plot gives way to the result');
    log('daemon back: banner gone, live progress resumed to success');

    assert.deepEqual(pageErrors, [], 'no uncaught errors in the pages');
    log(`passed; screenshots in ${shots}`);
} catch (e) {
    failed = true;
    console.error(e);
    await reportFailure(browser, daemon, shots);
}
await finishTest('ux test', { browser, daemon, failed, t0 });
