// The page's only way to the server: fetch() on /v1 with the signed-in user's token. Errors come
// back as the server's RFC 9457 problem (status, code, detail, pointer) so pages can show them.
const TOKEN_KEY = 'demlab.token';

export function token() { return sessionStorage.getItem(TOKEN_KEY) || ''; }
export function setToken(t) {
    if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
}

export class ApiError extends Error {
    constructor(status, problem) {
        super(problem.detail || problem.title || `HTTP ${status}`);
        this.status = status;
        this.problem = problem;
    }
}

// Whether the daemon answers: fetch() rejecting (refused, reset) means it does not; any HTTP
// answer, even an error, means it does. Pages keep what they show while it is down and the
// banner of main.js says so, instead of replacing their content with "Failed to fetch".
let online = true;
const watchers = new Set();
export function onConnection(fn) { watchers.add(fn); return () => watchers.delete(fn); }
export const isOnline = () => online;
function setOnline(v) {
    if (v === online) return;
    online = v;
    watchers.forEach((fn) => fn(v));
}

/// True for a failure to reach the daemon (as opposed to its answer): worth retrying.
export function isOutage(e) {
    return e instanceof TypeError || (e instanceof ApiError && [502, 503, 504].includes(e.status));
}

/// Retry delays: 0.5 s doubling to 8 s, so a restarted daemon is found within seconds and a
/// long outage costs one request per 8 s.
export const backoff = (attempt) => Math.min(8000, 500 * 2 ** attempt);

async function send(path, init) {
    let res;
    try { res = await fetch(path, init); } catch (e) {
        if (e.name !== 'AbortError') setOnline(false);
        throw e;
    }
    setOnline(true);
    return res;
}

function headers(extra = {}) {
    const hd = { ...extra };
    if (token()) hd.Authorization = `Bearer ${token()}`;
    return hd;
}

async function problemOf(res) {
    const text = await res.text();
    try { return JSON.parse(text); } catch { return { title: res.statusText, detail: text }; }
}

/// fresh: past the browser's cache (an ETag that names only part of what the answer holds, as the
/// campaign analysis' names its payloads but not its counts of pending jobs, would give the
/// cached copy back).
export async function request(method, path, { body, accept = 'application/json', raw = false, fresh = false } = {}) {
    const init = { method, headers: headers({ Accept: accept }) };
    if (fresh) init.cache = 'no-store';
    if (body !== undefined) {
        init.body = typeof body === 'string' ? body : JSON.stringify(body);
        init.headers['Content-Type'] = 'application/json';
    }
    const res = await send(path, init);
    if (!res.ok) throw new ApiError(res.status, await problemOf(res));
    if (raw) return res;
    return res.status === 204 ? null : res.json();
}

export const get = (path) => request('GET', path);

/// Query string from an object, skipping empty values.
export function query(params) {
    const q = new URLSearchParams();
    for (const [k, v] of Object.entries(params)) if (v !== '' && v != null) q.set(k, v);
    const s = q.toString();
    return s ? `?${s}` : '';
}

/// A dataset or a slice of it: {data, dims, units, description}.
export function dataset(id, path, { rows, cols } = {}) {
    return get(`/v1/results/${id}/data/${path}${query({ rows, cols })}`);
}

export async function datasetCsv(id, path, { rows, cols } = {}) {
    const res = await request('GET', `/v1/results/${id}/data/${path}${query({ rows, cols, format: 'csv' })}`,
        { accept: 'text/csv', raw: true });
    return res.blob();
}

/// Follows GET /v1/jobs/{id}/events. fetch() instead of EventSource because EventSource cannot
/// send the Authorization header. Reconnects with Last-Event-ID (so nothing is replayed twice
/// and nothing is missed) until the job is final or the returned stop() is called, backing off
/// while the daemon is away. onEvent(type, data, id); onError(e) for each failed attempt;
/// onOpen() whenever a stream is open again (pages clear their error then). A 4xx answer (not
/// signed in, no such job) ends it: retrying cannot change that.
export function followEvents(id, onEvent, onError = () => {}, onOpen = () => {}) {
    const ctrl = new AbortController();
    let last = 0;
    let stopped = false;
    let final = false;
    let failures = 0;
    const readStream = async (res) => {
        const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
        let buf = '';
        for (;;) {
            const { value, done } = await reader.read();
            if (done) return;
            buf += value;
            let cut;
            while ((cut = buf.indexOf('\n\n')) >= 0) {
                const ev = parseFrame(buf.slice(0, cut));
                buf = buf.slice(cut + 2);
                if (!ev) continue;
                if (ev.id) last = ev.id;
                if (ev.type === 'state' && FINAL_STATES.includes(ev.data.state)) final = true;
                onEvent(ev.type, ev.data, ev.id);
            }
        }
    };
    const run = async () => {
        while (!stopped && !final) {
            try {
                const hd = headers({ Accept: 'text/event-stream' });
                if (last) hd['Last-Event-ID'] = String(last);
                const res = await send(`/v1/jobs/${id}/events`, { headers: hd, signal: ctrl.signal });
                if (!res.ok) {
                    const err = new ApiError(res.status, await problemOf(res));
                    if (!isOutage(err)) { onError(err); return; }
                    throw err;
                }
                failures = 0;
                onOpen();
                await readStream(res);
            } catch (e) {
                if (stopped) return;
                onError(e);
                failures += 1;
            }
            if (!final && !stopped) await new Promise((r) => setTimeout(r, backoff(failures)));
        }
    };
    run();
    return () => { stopped = true; ctrl.abort(); };
}

export const FINAL_STATES = ['succeeded', 'failed', 'cancelled'];

function parseFrame(frame) {
    let type = 'message', id = 0;
    const data = [];
    for (const line of frame.split('\n')) {
        if (line.startsWith(':') || !line) continue;
        const i = line.indexOf(':');
        const k = i < 0 ? line : line.slice(0, i);
        const v = i < 0 ? '' : line.slice(i + 1).replace(/^ /, '');
        if (k === 'event') type = v;
        else if (k === 'id') id = Number(v);
        else if (k === 'data') data.push(v);
    }
    if (!data.length) return null;
    try { return { type, id, data: JSON.parse(data.join('\n')) }; } catch { return null; }
}

/// Checks the token by listing one job (there is no /v1/me). In quickstart mode (no users) the
/// server ignores tokens and every request is user 'local', so any token passes there.
export async function whoami() {
    await get('/v1/jobs?limit=1');
    return token() ? 'token accepted, or quickstart mode where none is needed' : 'no token';
}
