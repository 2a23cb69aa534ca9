// The live daemon against its contract: starts a real demlabd (real runner, a pre-made 400-disk
// packing, tiny shears), provokes every (operation, status) pair it can — successes, 304s, every
// 4xx the API documents, a 500 — and validates each answer with openapi_contract.mjs (status,
// content type, body schema, declared and required headers). Also: every path answers the
// methods it lacks with 405 and an Allow that names exactly the document's methods, a HEAD of
// the payload carries the file's Content-Length, the event stream ends after the terminal
// state. Prints the covered pairs and the documented ones it could not provoke.
// Usage: node openapi_live.mjs DEMLABD OPENAPI.yaml ASSEMBLY_DIR
import { spawn, execFileSync } from 'node:child_process';
import { appendFileSync, copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import http from 'node:http';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { loadContract, checkAnswer, operationOf, METHODS } from './openapi_contract.mjs';

const [demlabd, contractFile, assemblies] = process.argv.slice(2);
if (!demlabd || !contractFile || !assemblies) {
    console.error('usage: node openapi_live.mjs DEMLABD OPENAPI.yaml ASSEMBLY_DIR');
    process.exit(2);
}
const t0 = Date.now();
const api = await loadContract(contractFile);
const PACKING = '7c4a1b637300dc5924454d5b5cbc1cf1d06264be6c11f64266a93094eef396ca';
const MAX_BODY = 65536;

// --- the daemon -------------------------------------------------------------------------------
const data = mkdtempSync(join(tmpdir(), 'demlab-contract-'));
const packings = join(data, 'packings');
mkdirSync(packings);
for (const ext of ['.h5', '.json']) copyFileSync(join(assemblies, PACKING + ext), join(packings, PACKING + ext));
let log = '';
const proc = spawn(demlabd, ['--data', data, '--port', '0', '--workers', '1', '--log-level', 'warn',
    '--assembly-cache', packings, '--max-body', String(MAX_BODY), '--max-queued-per-user', '2',
    // Unpinned succeeded jobs lose their payload at once (410); pinned ones keep it.
    '--retention-succeeded-days', '0', '--retention-interval-s', '0.1',
    '--progress-interval-ms', '20', '--sse-keepalive-ms', '300'], { stdio: ['ignore', 'ignore', 'pipe'] });
proc.stderr.on('data', (d) => { log += d; });
const portFile = join(data, 'demlabd.port');
for (let i = 0; i < 300 && !existsSync(portFile); ++i) {
    if (proc.exitCode !== null) throw new Error(`demlabd exited ${proc.exitCode}: ${log}`);
    await sleep(50);
}
const port = Number(readFileSync(portFile, 'utf8').trim());

function sleep(ms) { return new Promise((r) => setTimeout(r, ms)); }

/// One request on its own connection: {status, headers (lower-case), body: Buffer}.
function request(method, target, { headers = {}, body } = {}) {
    return new Promise((resolve, reject) => {
        const req = http.request({ host: '127.0.0.1', port, method, path: target, headers, agent: false }, (res) => {
            const chunks = [];
            res.on('data', (c) => chunks.push(c));
            res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(chunks) }));
            res.on('error', reject);
        });
        req.on('error', reject);
        if (body !== undefined) req.end(typeof body === 'string' || Buffer.isBuffer(body) ? body : JSON.stringify(body));
        else req.end();
    });
}

// --- checking ---------------------------------------------------------------------------------
const failures = [];
const covered = new Map();  // "operationId status" -> count
let token = null;           // the bearer token sent by call(), once users exist

/// `method` on `target`, which is the documented `path` filled in; the answer must have status
/// `want` (a number or a list) and match the contract. Returns the answer (json: parsed body).
async function call(want, method, path, target, opts = {}) {
    const headers = { ...(opts.headers ?? {}) };
    if (token && !('Authorization' in headers)) headers.Authorization = `Bearer ${token}`;
    if (opts.body !== undefined && !('Content-Type' in headers)) headers['Content-Type'] = 'application/json';
    const res = await request(method, target, { ...opts, headers });
    const wants = [want].flat();
    const { id, other } = operationOf(api, path, method);
    const where = `${method} ${target} (${id})`;
    // A method the path lacks: its 405 counts for each of the path's operations.
    const ids = other ? METHODS.filter((m) => api.paths[path][m]).map((m) => api.paths[path][m].operationId) : [id];
    if (!wants.includes(res.status)) {
        failures.push(`${where}: status ${res.status}, expected ${wants.join(' or ')}: ${res.body.toString('utf8').slice(0, 300)}`);
    }
    for (const p of checkAnswer(api, path, method, res)) failures.push(`${where} -> ${res.status}: ${p}`);
    for (const i of ids) covered.set(`${i} ${res.status}`, (covered.get(`${i} ${res.status}`) ?? 0) + 1);
    try { res.json = JSON.parse(res.body.toString('utf8')); } catch { res.json = undefined; }
    return res;
}

function expect(cond, what) {
    if (!cond) failures.push(what);
}

// Series II on the pre-made packing (seed 1); `k` makes each spec (and its hash) its own.
const spec = (k, gammaMax = 0.0004) => ({
    schema_version: 1, series: 'II', seed: 1, label: `contract ${k}`,
    assembly: { generate: { particles: 400 } },
    loading: { gamma_max: gammaMax + k * 1e-6 },
    outputs: { profile_interval: 0.0002, timeseries_interval: 0.0001, slices: 8, snapshots: [0.0, gammaMax] },
    material: { friction: 0.5, stiffness: { kn_over_p0: 1000 } },
});

// The event stream as the document describes it: only its event names; the terminal state event
// is followed only by events about the job's files (which retention or a pin can log after the
// end), and the stream then closes (it was read to its end here).
const AFTER_END = ['pinned', 'unpinned', 'purged', 'integrity'];
function checkEvents(id, body) {
    const events = [...body.toString('utf8').matchAll(/^event: (.*)\ndata: (.*)$/gm)].map((m) => [m[1], JSON.parse(m[2])]);
    const bad = events.filter(([n]) => !['state', 'progress', ...AFTER_END].includes(n));
    expect(bad.length === 0, `events of ${id}: undocumented events ${bad.map(([n]) => n)}`);
    const end = events.findIndex(([n, d]) => n === 'state' && ['succeeded', 'failed', 'cancelled'].includes(d.state));
    expect(end >= 0, `events of ${id}: no terminal state event`);
    const after = events.slice(end + 1).filter(([n]) => !AFTER_END.includes(n));
    expect(after.length === 0, `events of ${id}: ${after.map(([n]) => n)} after the terminal state`);
}

async function jobState(id) {
    return (await request('GET', `/v1/jobs/${id}`, { headers: token ? { Authorization: `Bearer ${token}` } : {} })).body;
}
async function waitFor(id, pred, ms = 120000) {
    for (const end = Date.now() + ms; Date.now() < end; await sleep(50)) {
        const j = JSON.parse((await jobState(id)).toString('utf8'));
        if (pred(j)) return j;
    }
    throw new Error(`job ${id}: timed out waiting; daemon log:\n${log.slice(-3000)}`);
}

try {
    // --- public endpoints, quickstart mode (no users: no token) ---------------------------
    await call(200, 'GET', '/v1/health', '/v1/health');
    await call(200, 'GET', '/v1/metrics', '/v1/metrics');
    const served = await call(200, 'GET', '/v1/openapi.json', '/v1/openapi.json');
    expect(served.json?.paths && Object.keys(served.json.paths).join() === Object.keys(api.paths).join(),
        'GET /v1/openapi.json: its paths are not proto/openapi.yaml\'s');
    expect(!/"\$ref":"[^#]/.test(JSON.stringify(served.json ?? '')),
        'GET /v1/openapi.json: still refers to proto/schemas files (not bundled)');
    await loadContract(structuredClone(served.json)).catch((e) => failures.push(`GET /v1/openapi.json: invalid: ${e.message}`));
    await call(200, 'GET', '/v1/assemblies', '/v1/assemblies');
    await call(409, 'POST', '/v1/tokens/rotate', '/v1/tokens/rotate');

    // --- submissions refused ---------------------------------------------------------------
    await call(400, 'POST', '/v1/jobs', '/v1/jobs', { body: '{"series": ' });
    await call(415, 'POST', '/v1/jobs', '/v1/jobs', { body: 'series=II', headers: { 'Content-Type': 'text/plain' } });
    await call(422, 'POST', '/v1/jobs', '/v1/jobs', { body: { series: 'V', seed: 1 } });
    await call(400, 'POST', '/v1/jobs', '/v1/jobs?priority=99', { body: spec(1) });
    await call(413, 'POST', '/v1/jobs', '/v1/jobs', { body: JSON.stringify({ ...spec(1), label: 'x'.repeat(MAX_BODY) }) });

    // --- job A: pinned while queued (so retention keeps its payload), followed to the end -----
    const a = (await call(202, 'POST', '/v1/jobs', '/v1/jobs', { body: spec(1) })).json.id;
    await call(200, 'POST', '/v1/jobs/{id}/pin', `/v1/jobs/${a}/pin`);
    for (const [method, path, target] of [
        ['GET', '/v1/results/{id}', `/v1/results/${a}`],
        ['GET', '/v1/results/{id}/data', `/v1/results/${a}/data`],
        ['GET', '/v1/results/{id}/data/{dataset}', `/v1/results/${a}/data/timeseries%2Fsigma21`],
        ['GET', '/v1/results/{id}/payload', `/v1/results/${a}/payload`],
        ['HEAD', '/v1/results/{id}/payload', `/v1/results/${a}/payload`]]) {
        // 409 while it is queued or running; a job this small may already be done.
        await call([409, 200], method, path, target);
    }
    const events = await call(200, 'GET', '/v1/jobs/{id}/events', `/v1/jobs/${a}/events`);
    checkEvents(a, events.body);
    await call(400, 'GET', '/v1/jobs/{id}/events', `/v1/jobs/${a}/events`, { headers: { 'Last-Event-ID': 'x' } });
    const job = await call(200, 'GET', '/v1/jobs/{id}', `/v1/jobs/${a}`);
    expect(job.json?.state === 'succeeded', `job ${a} is ${job.json?.state}`);
    await call(304, 'GET', '/v1/jobs/{id}', `/v1/jobs/${a}`, { headers: { 'If-None-Match': job.headers.etag } });
    await call(200, 'POST', '/v1/jobs', '/v1/jobs', { body: spec(1) });  // the same spec: existing
    await call(200, 'POST', '/v1/jobs/{id}/pin', `/v1/jobs/${a}/pin`);  // pinned already: unchanged

    // --- A's result, datasets and payload ---------------------------------------------------
    const result = (await call(200, 'GET', '/v1/results/{id}', `/v1/results/${a}`)).json;
    const list = (await call(200, 'GET', '/v1/results/{id}/data', `/v1/results/${a}/data`)).json;
    const enc = (p) => encodeURIComponent(p.replace(/^\//, ''));
    const D = '/v1/results/{id}/data/{dataset}';
    const one = list.datasets.find((d) => d.dims.length === 1 && d.dims[0] >= 2) ?? list.datasets[0];
    const two = list.datasets.find((d) => d.dims.length === 2 && d.dims[0] >= 1);
    const many = list.datasets.find((d) => d.dims.length > 2);
    const slice = await call(200, 'GET', D, `/v1/results/${a}/data/${enc(one.path)}`);
    await call(200, 'GET', D, `/v1/results/${a}/data${one.path.startsWith('/') ? '' : '/'}${one.path}`);  // '/' unencoded
    await call(200, 'GET', D, `/v1/results/${a}/data/${enc(one.path)}?rows=0:2&format=csv`);
    if (two) await call(200, 'GET', D, `/v1/results/${a}/data/${enc(two.path)}?rows=0:1&cols=0:1`);
    await call(304, 'GET', D, `/v1/results/${a}/data/${enc(one.path)}`, { headers: { 'If-None-Match': slice.headers.etag } });
    await call(400, 'GET', D, `/v1/results/${a}/data/${enc(one.path)}?rows=5:1`);
    await call(400, 'GET', D, `/v1/results/${a}/data/bad%21name`);
    await call(404, 'GET', D, `/v1/results/${a}/data/no%2Fsuch`);
    if (many) await call(406, 'GET', D, `/v1/results/${a}/data/${enc(many.path)}`);
    const P = '/v1/results/{id}/payload';
    const size = result.payload.size_bytes;
    const full = await call(200, 'GET', P, `/v1/results/${a}/payload`);
    expect(full.body.length === size && Number(full.headers['content-length']) === size,
        `GET payload: ${full.body.length} bytes, Content-Length ${full.headers['content-length']}, size_bytes ${size}`);
    const head = await call(200, 'HEAD', P, `/v1/results/${a}/payload`);
    expect(Number(head.headers['content-length']) === size, `HEAD payload: Content-Length ${head.headers['content-length']}, size_bytes ${size}`);
    const part = await call(206, 'GET', P, `/v1/results/${a}/payload`, { headers: { Range: 'bytes=0-99' } });
    expect(part.body.length === 100 && part.headers['content-range'] === `bytes 0-99/${size}`, `Range: ${part.headers['content-range']}`);
    const headPart = await call(206, 'HEAD', P, `/v1/results/${a}/payload`, { headers: { Range: 'bytes=-10' } });
    expect(Number(headPart.headers['content-length']) === 10, `HEAD Range: Content-Length ${headPart.headers['content-length']}`);
    await call(416, 'GET', P, `/v1/results/${a}/payload`, { headers: { Range: `bytes=${size}-` } });
    await call(416, 'HEAD', P, `/v1/results/${a}/payload`, { headers: { Range: 'bytes=0-1,5-9' } });
    await call(304, 'GET', P, `/v1/results/${a}/payload`, { headers: { 'If-None-Match': full.headers.etag } });
    await call(304, 'HEAD', P, `/v1/results/${a}/payload`, { headers: { 'If-None-Match': full.headers.etag } });

    // --- job B: submitted with an Idempotency-Key, purged by retention once it succeeds ------
    const keyed = { headers: { 'Idempotency-Key': 'contract-b' }, body: spec(2) };
    const b = (await call(202, 'POST', '/v1/jobs', '/v1/jobs', keyed)).json.id;
    const replay = await call(202, 'POST', '/v1/jobs', '/v1/jobs', keyed);
    expect(replay.headers['idempotent-replayed'] === 'true' && replay.json?.id === b, 'Idempotency-Key: no replay');
    await call(422, 'POST', '/v1/jobs', '/v1/jobs', { headers: keyed.headers, body: spec(3) });
    await waitFor(b, (j) => j.purged_at);
    await call(200, 'GET', '/v1/results/{id}', `/v1/results/${b}`);
    await call(410, 'GET', '/v1/results/{id}/data', `/v1/results/${b}/data`);
    await call(410, 'GET', D, `/v1/results/${b}/data/${enc(one.path)}`);
    await call(410, 'GET', P, `/v1/results/${b}/payload`);
    await call(410, 'HEAD', P, `/v1/results/${b}/payload`);
    await call(409, 'POST', '/v1/jobs/{id}/pin', `/v1/jobs/${b}/pin`);
    const purgedEvents = (await call(200, 'GET', '/v1/jobs/{id}/events', `/v1/jobs/${b}/events`)).body;
    checkEvents(b, purgedEvents);
    expect(/event: purged/.test(purgedEvents.toString('utf8')), `events of ${b}: no purged event`);

    // --- a long job L running; a campaign queued behind it; the queue cap; cancels ------------
    const l = (await call(202, 'POST', '/v1/jobs', '/v1/jobs', { body: spec(4, 0.05) })).json.id;
    await waitFor(l, (j) => j.state === 'running');
    await call(409, 'GET', '/v1/results/{id}', `/v1/results/${l}`);
    await call(409, 'GET', P, `/v1/results/${l}/payload`);
    const campaign = {
        campaign: { name: 'contract', base: spec(5, 0.05), sweep: { seed: [5, 6], label: ['c5', 'c6'] }, mode: 'zip' },
    };
    const c = (await call(202, 'POST', '/v1/jobs', '/v1/jobs', { body: campaign })).json;
    await call(429, 'POST', '/v1/jobs', '/v1/jobs', { body: spec(7) });  // two queued: the cap
    await call(200, 'GET', '/v1/campaigns/{id}', `/v1/campaigns/${c.id}`);
    for (const id of c.job_ids) await call(200, 'DELETE', '/v1/jobs/{id}', `/v1/jobs/${id}`);
    await call(202, 'DELETE', '/v1/jobs/{id}', `/v1/jobs/${l}`);
    await waitFor(l, (j) => j.state === 'cancelled');
    await call(200, 'DELETE', '/v1/jobs/{id}', `/v1/jobs/${l}`);  // already cancelled
    await call(409, 'DELETE', '/v1/jobs/{id}', `/v1/jobs/${a}`);  // succeeded: final
    const analysis = await call(200, 'GET', '/v1/campaigns/{id}/analysis', `/v1/campaigns/${c.id}/analysis`);
    await call(304, 'GET', '/v1/campaigns/{id}/analysis', `/v1/campaigns/${c.id}/analysis`, { headers: { 'If-None-Match': analysis.headers.etag } });

    // --- the listing: filters, pages, refusals ---------------------------------------------
    const page = await call(200, 'GET', '/v1/jobs', '/v1/jobs?limit=1&state=succeeded&state=cancelled,failed');
    expect(page.headers.link && page.json?.next_cursor, 'GET /v1/jobs?limit=1: no Link or next_cursor');
    await call(200, 'GET', '/v1/jobs', `/v1/jobs?limit=1&state=succeeded&state=cancelled,failed&cursor=${encodeURIComponent(page.json.next_cursor)}`);
    await call(400, 'GET', '/v1/jobs', '/v1/jobs?limit=0');
    await call(400, 'GET', '/v1/jobs', '/v1/jobs?state=bogus');
    await call(400, 'GET', '/v1/jobs', '/v1/jobs?cursor=not-a-cursor');

    // --- unknown ids --------------------------------------------------------------------------
    const none = 'no-such-job';
    for (const [method, path] of [['GET', '/v1/jobs/{id}'], ['DELETE', '/v1/jobs/{id}'],
        ['POST', '/v1/jobs/{id}/pin'], ['DELETE', '/v1/jobs/{id}/pin'], ['GET', '/v1/jobs/{id}/events'],
        ['GET', '/v1/results/{id}'], ['GET', '/v1/results/{id}/data'], ['GET', P], ['HEAD', P],
        ['GET', '/v1/campaigns/{id}'], ['GET', '/v1/campaigns/{id}/analysis']]) {
        await call(404, method, path, path.replace('{id}', none));
    }
    await call(404, 'GET', D, `/v1/results/${none}/data/${enc(one.path)}`);

    // --- every path: the methods it lacks are 405, Allow = the document's methods -------------
    const sample = { '{id}': a, '{dataset}': enc(one.path) };
    for (const [path, item] of Object.entries(api.paths)) {
        const target = path.replace(/\{[a-z]+\}/g, (k) => sample[k]);
        const documented = METHODS.filter((m) => item[m]).map((m) => m.toUpperCase());
        for (const m of METHODS.map((x) => x.toUpperCase()).filter((x) => !documented.includes(x) && x !== 'OPTIONS' && x !== 'TRACE')) {
            const r = await call(405, m, path, target);
            const allow = (r.headers.allow ?? '').split(',').map((s) => s.trim()).sort().join(', ');
            expect(allow === [...documented].sort().join(', '), `${m} ${path}: Allow '${r.headers.allow}', the document has ${documented.join(', ')}`);
        }
    }

    // --- 500: A's payload altered on disk ------------------------------------------------------
    appendFileSync(join(data, 'payloads', readdirSync(join(data, 'payloads')).find((f) => f.startsWith(a))), 'x');
    await call(500, 'GET', P, `/v1/results/${a}/payload`);
    await call(500, 'HEAD', P, `/v1/results/${a}/payload`);
    await call(200, 'DELETE', '/v1/jobs/{id}/pin', `/v1/jobs/${a}/pin`);

    // --- users: no token, a bad token, someone else's job, token rotation -----------------------
    const add = (name) => execFileSync(demlabd, ['--data', data, 'user', 'add', name], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }).trim().split('\n').pop().trim();
    const bob = add('bob');
    for (const [path, item] of Object.entries(api.paths)) {
        const target = path.replace(/\{[a-z]+\}/g, (k) => sample[k]);
        for (const m of METHODS.filter((x) => item[x])) {
            if ((item[m].security ?? api.security).length === 0) continue;  // public
            const body = m === 'post' && path === '/v1/jobs' ? spec(8) : undefined;
            await call(401, m.toUpperCase(), path, target, { body });
            await call(401, m.toUpperCase(), path, target, { body, headers: { Authorization: 'Bearer not-a-token' } });
        }
    }
    token = bob;
    await call(403, 'DELETE', '/v1/jobs/{id}', `/v1/jobs/${a}`);
    await call(403, 'POST', '/v1/jobs/{id}/pin', `/v1/jobs/${a}/pin`);
    await call(403, 'DELETE', '/v1/jobs/{id}/pin', `/v1/jobs/${a}/pin`);
    await call(200, 'GET', '/v1/jobs', '/v1/jobs');
    const rotated = await call(200, 'POST', '/v1/tokens/rotate', '/v1/tokens/rotate');
    await call(401, 'GET', '/v1/jobs', '/v1/jobs');  // the old token
    token = rotated.json?.token;
    await call(200, 'GET', '/v1/jobs', '/v1/jobs');
    await call(200, 'GET', '/v1/health', '/v1/health', { headers: { Authorization: '' } });
} catch (e) {
    failures.push(`aborted: ${e.stack}`);
}

proc.kill('SIGTERM');
await new Promise((r) => (proc.exitCode !== null || proc.signalCode !== null ? r() : proc.on('exit', r)));
if (proc.exitCode !== 0) failures.push(`demlabd exited with ${proc.exitCode ?? proc.signalCode}:\n${log.slice(-3000)}`);
rmSync(data, { recursive: true, force: true });

// --- coverage --------------------------------------------------------------------------------
const byOp = new Map();
for (const key of [...covered.keys()].sort()) {
    const [op, status] = key.split(' ');
    byOp.set(op, [...(byOp.get(op) ?? []), status]);
}
for (const [op, statuses] of byOp) console.log(`  ${op}: ${statuses.join(' ')}`);
const missing = [];
for (const item of Object.values(api.paths)) {
    for (const m of METHODS.filter((x) => item[x])) {
        for (const s of Object.keys(item[m].responses)) {
            if (!covered.has(`${item[m].operationId} ${s}`)) missing.push(`${item[m].operationId} ${s}`);
        }
    }
}
console.log(`documented but not provoked: ${missing.join(', ') || 'none'}`);
for (const f of failures) console.error(`MISMATCH ${f}`);
console.log(`openapi live: ${[...covered.values()].reduce((x, y) => x + y, 0)} answers, ${covered.size} (operation, status) pairs, ` +
    `${failures.length} mismatches, ${((Date.now() - t0) / 1000).toFixed(1)} s`);
process.exit(failures.length ? 1 : 0);
