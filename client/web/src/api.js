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

function headers(extra = {}) {
    const hd = { ...extra };
    if (token()) hd.Authorization = `Bearer ${token()}`;
    return hd;
}

async function problemOf(res) {
    const text = await res.text();
    try { return JSON.parse(text); } catch { return { title: res.statusText, detail: text }; }
}

export async function request(method, path, { body, accept = 'application/json', raw = false } = {}) {
    const init = { method, headers: headers({ Accept: accept }) };
    if (body !== undefined) {
        init.body = typeof body === 'string' ? body : JSON.stringify(body);
        init.headers['Content-Type'] = 'application/json';
    }
    const res = await fetch(path, init);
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
/// send the Authorization header. Reconnects with Last-Event-ID until the job is final or the
/// returned stop() is called. onEvent(type, data, id).
export function followEvents(id, onEvent, onError = () => {}) {
    const ctrl = new AbortController();
    let last = 0;
    let stopped = false;
    let final = false;
    const run = async () => {
        while (!stopped && !final) {
            try {
                const hd = headers({ Accept: 'text/event-stream' });
                if (last) hd['Last-Event-ID'] = String(last);
                const res = await fetch(`/v1/jobs/${id}/events`, { headers: hd, signal: ctrl.signal });
                if (!res.ok) { onError(new ApiError(res.status, await problemOf(res))); return; }
                const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
                let buf = '';
                for (;;) {
                    const { value, done } = await reader.read();
                    if (done) break;
                    buf += value;
                    let cut;
                    while ((cut = buf.indexOf('\n\n')) >= 0) {
                        const frame = buf.slice(0, cut);
                        buf = buf.slice(cut + 2);
                        const ev = parseFrame(frame);
                        if (!ev) continue;
                        if (ev.id) last = ev.id;
                        if (ev.type === 'state' && ['succeeded', 'failed', 'cancelled'].includes(ev.data.state)) final = true;
                        onEvent(ev.type, ev.data, ev.id);
                    }
                }
            } catch (e) {
                if (stopped) return;
                onError(e);
            }
            if (!final && !stopped) await new Promise((r) => setTimeout(r, 1000));
        }
    };
    run();
    return () => { stopped = true; ctrl.abort(); };
}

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
