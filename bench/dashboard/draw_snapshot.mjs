// Time to draw a 10,020-disk snapshot in the dashboard, in headless Chromium.
// Usage: node bench/dashboard/draw_snapshot.mjs build/server/demlabd [repeats]
// Makes the snapshot quickly (snapshot_job.mjs: a 10,020-disk grid given inline, sheared by
// 1e-6, run by a real demlabd on a free port). Then opens the job page and reports (a) the
// particle view's own draw time (all disks, 64 colour bins), (b) choosing the other snapshot ->
// drawn (x, y, r and the colouring fetched from the slice endpoint, 4 x 10,020 values, + draw),
// (c) choosing a colouring -> drawn (10,020 values fetched + draw).
import { startDaemon, launchChromium } from '../../tests/dashboard/daemon.mjs';
import { runSnapshotJob } from './snapshot_job.mjs';

const [demlabd, repeatsArg] = process.argv.slice(2);
const repeats = Number(repeatsArg || 5);
const daemon = await startDaemon(demlabd, ['--workers', '1']);
const browser = await launchChromium();
try {
    const job = { id: await runSnapshotJob(daemon, 'bench: 10,020-disk snapshot for the dashboard') };
    const page = await browser.ctx.newPage();
    const tNav = Date.now();
    await page.goto(`${daemon.base}/#/job/${job.id}`);
    await page.waitForSelector('canvas[data-testid=particles][data-disks="10020"]', { timeout: 60000 });
    const pageToDisks = Date.now() - tNav;
    const draws = [];
    for (let k = 0; k < repeats; ++k) {
        draws.push(await page.evaluate(() => {
            const c = document.querySelector('canvas[data-testid=particles]');
            c.dispatchEvent(new MouseEvent('dblclick'));  // fit + full redraw of every disk
            return Number(c.dataset.drawMs);
        }));
    }
    // (b) The other snapshot: nothing of it is cached yet.
    const snapshotMs = await page.evaluate(async () => {
        const sel = document.querySelector('select[data-testid=snapshot]');
        const c = document.querySelector('canvas[data-testid=particles]');
        const before = c.dataset.draws;
        const t0 = performance.now();
        sel.value = sel.options[sel.options.length - 1].value;
        sel.dispatchEvent(new Event('change'));
        await new Promise((resolve) => { const poll = () => (c.dataset.draws !== before ? resolve() : setTimeout(poll, 2)); poll(); });
        return performance.now() - t0;
    });
    const colourings = [];
    for (const colour of ['u2', 'rotation', 'body_force', 'u1']) {
        const has = await page.locator(`select[data-testid=colour] option[value=${colour}]`).count();
        if (!has) continue;
        const t = await page.evaluate(async (value) => {
            const sel = document.querySelector('select[data-testid=colour]');
            const c = document.querySelector('canvas[data-testid=particles]');
            const before = c.dataset.draws;
            const t0 = performance.now();
            sel.value = value;
            sel.dispatchEvent(new Event('change'));
            await new Promise((resolve) => {
                const poll = () => (c.dataset.draws !== before ? resolve() : setTimeout(poll, 5));
                setTimeout(poll, 5);
            });
            return performance.now() - t0;
        }, colour);
        colourings.push([colour, t]);
    }
    await page.locator('[data-testid=particle-view]').screenshot({ path: '/tmp/demlab_snapshot_10020.png' });
    const med = (a) => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];
    console.log(`chromium headless, 10,020 disks: draw (median of ${repeats}) ${med(draws).toFixed(1)} ms; all: ${draws.map((d) => d.toFixed(1)).join(', ')} ms`);
    console.log(`  choose the other snapshot -> drawn (4 x 10,020 values fetched + draw): ${snapshotMs.toFixed(0)} ms`);
    console.log(`  open the job page -> all 10,020 disks drawn (page, plots, 4 x 10,020 values fetched): ${pageToDisks} ms`);
    for (const [c, t] of colourings) console.log(`  choose colouring '${c}' -> drawn (fetch 10,020 values + draw): ${t.toFixed(0)} ms`);
    console.log('  screenshot: /tmp/demlab_snapshot_10020.png');
} finally {
    await browser.close();
    await daemon.stop();
}
