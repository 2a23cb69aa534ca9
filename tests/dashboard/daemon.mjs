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
    const proc = spawn(demlabd, ['--data', data, '--port', '0', '--log-level', 'warn', ...extra],
        { stdio: ['ignore', 'ignore', 'pipe'] });
    let log = '';
    proc.stderr.on('data', (d) => { log += d; });
    const portFile = join(data, 'demlabd.port');
    for (let i = 0; i < 300 && !existsSync(portFile); ++i) {
        if (proc.exitCode !== null) throw new Error(`demlabd exited ${proc.exitCode}: ${log}`);
        await new Promise((r) => setTimeout(r, 100));
    }
    const port = Number(readFileSync(portFile, 'utf8').trim());
    const base = `http://127.0.0.1:${port}`;
    for (let i = 0; i < 100; ++i) {
        try { if ((await fetch(`${base}/v1/health`)).ok) break; } catch { /* not yet */ }
        await new Promise((r) => setTimeout(r, 100));
    }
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
        /// SIGTERM (drain) and the daemon's exit status (ASan builds exit non-zero on leaks).
        async stop() {
            if (proc.exitCode === null) {
                proc.kill('SIGTERM');
                await new Promise((r) => proc.on('exit', r));
            }
            rmSync(data, { recursive: true, force: true });
            return proc.exitCode;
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
