// Starts a real demlabd on 127.0.0.1 (port 0 = a free one) with a temp data directory, for the
// browser tests and the snapshot bench. The daemon writes its port to DATA/demlabd.port.
import { spawn, execFileSync } from 'node:child_process';
import { cpSync, mkdtempSync, readFileSync, existsSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

/// `assemblies`: a directory whose files are copied into DATA/assemblies (the default assembly
/// cache) first, so jobs whose assembly is there skip its generation.
export async function startDaemon(demlabd, extra = [], { assemblies } = {}) {
    const data = mkdtempSync(join(tmpdir(), 'demlab-dash-'));
    if (assemblies) cpSync(assemblies, join(data, 'assemblies'), { recursive: true });
    const portFile = join(data, 'demlabd.port');
    let proc = null;
    let log = '';
    let port = 0;
    // Starts demlabd on `port` (0: a free one, written to the port file) and waits for /v1/health.
    async function spawnOn(want) {
        rmSync(portFile, { force: true });
        proc = spawn(demlabd, ['--data', data, '--port', String(want), '--log-level', 'warn', ...extra],
            { stdio: ['ignore', 'ignore', 'pipe'] });
        proc.stderr.on('data', (d) => { log += d; });
        for (let i = 0; i < 300 && !existsSync(portFile); ++i) {
            if (proc.exitCode !== null) throw new Error(`demlabd exited ${proc.exitCode}: ${log}`);
            await new Promise((r) => setTimeout(r, 100));
        }
        port = Number(readFileSync(portFile, 'utf8').trim());
        for (let i = 0; i < 100; ++i) {
            try { if ((await fetch(`http://127.0.0.1:${port}/v1/health`)).ok) break; } catch { /* not yet */ }
            await new Promise((r) => setTimeout(r, 100));
        }
    }
    // SIGTERM (drain: running jobs checkpoint and requeue) and the exit status.
    async function terminate() {
        if (proc.exitCode === null && proc.signalCode === null) {
            const exited = new Promise((r) => proc.on('exit', r));
            proc.kill('SIGTERM');
            await exited;
        }
        return proc.exitCode;
    }
    await spawnOn(0);
    const base = `http://127.0.0.1:${port}`;
    return {
        base, data,
        log: () => log,
        /// `demlabd --data DIR user add NAME` prints the token on its last line.
        addUser(name) {
            const out = execFileSync(demlabd, ['--data', data, 'user', 'add', name], { encoding: 'utf8' });
            const token = out.trim().split('\n').pop().trim();
            if (!token) throw new Error(`no token in: ${out}`);
            return token;
        },
        /// An outage: the daemon stops (drained, exit status returned); its data directory stays.
        pause: terminate,
        /// The end of the outage: the same data directory, on the same port (same base URL).
        resume: () => spawnOn(port),
        /// SIGTERM (drain) and the daemon's exit status (ASan builds exit non-zero on leaks).
        async stop() {
            const rc = await terminate();
            rmSync(data, { recursive: true, force: true });
            return rc;
        },
    };
}

/// Playwright from client/web's node_modules, driving Debian's chromium (scripts/setup).
export async function launchChromium() {
    const { createRequire } = await import('node:module');
    const require = createRequire(new URL('../../client/web/package.json', import.meta.url));
    const { chromium } = require('playwright-core');
    const userData = mkdtempSync(join(tmpdir(), 'demlab-chromium-'));
    const ctx = await chromium.launchPersistentContext(userData, {
        executablePath: process.env.DEMLAB_CHROMIUM || '/usr/bin/chromium',
        headless: true,
        args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
        viewport: { width: 1400, height: 1000 },
        acceptDownloads: true,
    });
    return { ctx, async close() { await ctx.close(); rmSync(userData, { recursive: true, force: true }); } };
}

/// What a failed browser test leaves to read: a screenshot and the text of every open page, and
/// the daemon's log.
export async function reportFailure(browser, daemon, shots) {
    for (const [i, p] of browser.ctx.pages().entries()) {
        await p.screenshot({ path: join(shots, `failure_${i}.png`), fullPage: true }).catch(() => {});
        console.error(`page ${i} ${p.url()}: ${(await p.textContent('main').catch(() => '')).replace(/\s+/g, ' ').slice(0, 600)}`);
    }
    console.error(`daemon log:\n${daemon.log().slice(-4000)}`);
}

/// Closes the browser and the daemon (a daemon that exits non-zero fails the test) and ends the
/// process with the test's outcome.
export async function finishTest(name, { browser, daemon, failed, t0 }) {
    await browser.close();
    const rc = await daemon.stop();
    if (rc !== 0) { failed = true; console.error(`demlabd exited with ${rc}:\n${daemon.log().slice(-4000)}`); }
    console.log(`${name} ${failed ? 'FAILED' : 'passed'} in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    process.exit(failed ? 1 : 0);
}
