// Draw, paint and zoom frame times of the particle view at 10,020 disks, in headless Chromium.
// Usage: node bench/dashboard/frame_times.mjs DEMLABD [--bundle APP.js] [--frames N]
// Makes the snapshot of snapshot_job.mjs (as draw_snapshot.mjs does), opens its job page and
// measures:
//   draw  — the view's own rasterisation of every disk (median of 7 fits, data-draw-ms);
//   paint — choosing a colouring until its pixels are on screen (fetch + draw + the next frame);
//   zoom  — N wheel events, one per animation frame, over the view: the intervals between
//           frames (what the eye sees: 16.7 ms = 60 fps) and the main-thread time per event.
// --bundle serves another app.js for /assets/app.js (e.g. the bundle built from the sources
// before a change), so that before and after run against the same daemon and payload.
import { readFileSync } from 'node:fs';
import { startDaemon, launchChromium } from '../../tests/dashboard/daemon.mjs';
import { runSnapshotJob } from './snapshot_job.mjs';

const args = process.argv.slice(2);
const demlabd = args[0];
const opt = (k, d) => { const i = args.indexOf(k); return i > 0 ? args[i + 1] : d; };
const bundle = opt('--bundle', null), frames = Number(opt('--frames', 60));
const med = (a) => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];
const pct = (a, p) => a.slice().sort((x, y) => x - y)[Math.min(a.length - 1, Math.floor(p * a.length))];

const daemon = await startDaemon(demlabd, ['--workers', '1']);
const browser = await launchChromium();
try {
    const tRun = Date.now();
    const job = { id: await runSnapshotJob(daemon, 'frame times: 10,020-disk snapshot') };
    console.log(`10,020-disk job ${job.id} ran in ${((Date.now() - tRun) / 1000).toFixed(1)} s`);
    const page = await browser.ctx.newPage();
    await page.setViewportSize({ width: 1280, height: 800 });
    if (bundle) await page.route('**/assets/app.js', (route) => route.fulfill({ contentType: 'text/javascript', body: readFileSync(bundle) }));
    await page.goto(`${daemon.base}/#/job/${job.id}`);
    await page.waitForSelector('canvas[data-testid=particles][data-disks="10020"]', { timeout: 60000 });
    await page.locator('canvas[data-testid=particles]').scrollIntoViewIfNeeded();
    await page.waitForTimeout(500);
    const draws = [];
    for (let k = 0; k < 7; ++k) {
        draws.push(await page.evaluate(() => {
            const c = document.querySelector('canvas[data-testid=particles]');
            c.dispatchEvent(new MouseEvent('dblclick'));  // fit + full redraw of every disk
            return Number(c.dataset.drawMs);
        }));
    }
    // Paint: a colouring → its pixels on screen (the frame after the draw).
    const paints = [];
    for (const colour of ['u2', 'rotation', 'u1']) {
        paints.push(await page.evaluate(async (value) => {
            const sel = document.querySelector('select[data-testid=colour]');
            const c = document.querySelector('canvas[data-testid=particles]');
            const before = c.dataset.draws;
            const t0 = performance.now();
            sel.value = value;
            sel.dispatchEvent(new Event('change'));
            await new Promise((resolve) => { const poll = () => (c.dataset.draws !== before ? resolve() : setTimeout(poll, 1)); poll(); });
            await new Promise(requestAnimationFrame);
            return performance.now() - t0;
        }, colour));
    }
    // Zoom: in, then out, one wheel event per animation frame, about the view's centre.
    const zoom = await page.evaluate(async (n) => {
        const c = document.querySelector('canvas[data-testid=particles]');
        c.dispatchEvent(new MouseEvent('dblclick'));
        const r = c.getBoundingClientRect();
        const intervals = [], busy = [];
        let prev = await new Promise(requestAnimationFrame);
        const t0 = prev;
        for (let k = 0; k < n; ++k) {
            const s = performance.now();
            c.dispatchEvent(new WheelEvent('wheel', { deltaY: k < n / 2 ? -40 : 40, clientX: r.left + r.width / 2, clientY: r.top + r.height / 2, bubbles: true, cancelable: true }));
            busy.push(performance.now() - s);
            const t = await new Promise(requestAnimationFrame);
            intervals.push(t - prev); prev = t;
        }
        return { intervals, busy, total: prev - t0, frameMs: c.dataset.frameMs ?? null };
    }, frames);
    await page.waitForTimeout(400);
    console.log(`bundle: ${bundle || 'served by demlabd'}; chromium headless --disable-gpu (software canvas), 1280 × 800, 10,020 disks`);
    console.log(`  draw (all disks, median of 7): ${med(draws).toFixed(1)} ms; all ${draws.map((d) => d.toFixed(1)).join(', ')}`);
    console.log(`  paint (colouring chosen -> fetched, drawn, next frame): ${paints.map((d) => d.toFixed(0)).join(', ')} ms`);
    console.log(`  zoom: ${frames} wheel events in ${zoom.total.toFixed(0)} ms = ${(1000 * frames / zoom.total).toFixed(1)} fps; frame interval median ${med(zoom.intervals).toFixed(1)} ms, 90th pct ${pct(zoom.intervals, 0.9).toFixed(1)} ms, max ${Math.max(...zoom.intervals).toFixed(1)} ms; main thread per wheel event median ${med(zoom.busy).toFixed(2)} ms${zoom.frameMs ? `; composite of the last frame ${zoom.frameMs} ms` : ''}`);
    await page.locator('[data-testid=particle-view]').screenshot({ path: '/tmp/demlab_frames_10020.png' });
} finally {
    await browser.close();
    await daemon.stop();
}
