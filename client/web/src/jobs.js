// Jobs page: the catalog as a table with the server's filters, live progress bars and ETA from
// each active job's event stream, and cancel (the server decides who may; its 401/403 is shown).
// While the daemon is away the table keeps its last rows (main.js shows the banner) and the
// refresh backs off.
import { get, request, query, followEvents, isOutage, backoff, FINAL_STATES as FINAL } from './api.js';
import { campaignLink } from './job.js';
import { h, clear, fmt, fmtDuration, progressBar, setProgress } from './dom.js';
import { problemText } from './problem.js';

const FILTERS = [
    ['state', 'select', ['', 'queued', 'running', 'succeeded', 'failed', 'cancelling', 'cancelled']],
    ['label', 'text'], ['owner', 'text'], ['series', 'select', ['', 'I', 'II', 'III', 'IV']], ['n', 'number'],
    ['phi', 'number'], ['gamma_o', 'number'], ['campaign', 'text'],
];
const MAX_STREAMS = 4;  // HTTP/1.1 browsers allow ~6 connections per host; keep some for fetches
const REFRESH_MS = 3000;

export function jobsPage(root, params) {
    const inputs = {};
    const filterBar = h('form.filters', { onsubmit: (e) => { e.preventDefault(); apply(); } },
        FILTERS.map(([name, type, opts]) => {
            const input = type === 'select'
                ? h('select', { name }, opts.map((o) => h('option', { value: o }, o || 'any')))
                : h('input', { name, type, step: 'any', size: 10, id: `filter-${name}` });
            input.value = params.get(name) || '';
            inputs[name] = input;
            return h('label', {}, name, input);
        }),
        h('button.primary', { type: 'submit' }, 'Filter'));
    const status = h('p.muted');
    const tbody = h('tbody');
    const table = h('table', { 'data-testid': 'jobs' },
        h('thead', {}, h('tr', {}, ['job', 'label', 'owner', 'state', 'series', 'n', 'phi', 'γo', 'campaign',
            'progress', 'strain γ', 'ETA', 'created', 'action'].map((t) => h('th', {}, t)))), tbody);
    // The table scrolls inside its box on a narrow screen, not the whole page.
    clear(root, h('h1', {}, 'Jobs'), filterBar, status, h('div.table-wrap', {}, table));

    const rows = new Map();     // id -> {tr, bar, strain, eta, state, cancel, msg}
    const streams = new Map();  // id -> stop()
    let timer = null;

    function apply() {
        const q = {};
        for (const [k, el] of Object.entries(inputs)) if (el.value !== '') q[k] = el.value;
        location.hash = `#/jobs${query(q)}`;
    }

    let failures = 0;
    let left = false;
    async function refresh() {
        const q = { limit: 100 };
        for (const [k, el] of Object.entries(inputs)) if (el.value !== '') q[k] = el.value;
        try {
            const list = await get(`/v1/jobs${query(q)}`);
            failures = 0;
            status.textContent = `${list.count} job(s)${list.next_cursor ? ' (first 100)' : ''}`;
            status.className = 'muted';
            render(list.items);
        } catch (e) {
            if (isOutage(e)) {
                failures += 1;  // keep the rows: the banner says they are the last known
            } else {
                status.textContent = problemText(e);
                status.className = 'error';
                tbody.replaceChildren();
                rows.clear();
            }
        }
        if (!left) timer = setTimeout(refresh, failures ? backoff(failures) : REFRESH_MS);
    }

    function render(items) {
        const seen = new Set();
        for (const job of items) {
            seen.add(job.id);
            let row = rows.get(job.id);
            if (!row) { row = makeRow(job); rows.set(job.id, row); }
            update(row, job);
            tbody.append(row.tr);  // keeps the server's order
        }
        for (const [id, row] of rows) if (!seen.has(id)) { row.tr.remove(); rows.delete(id); }
        for (const [id, stop] of streams) if (!seen.has(id)) { stop(); streams.delete(id); }
        for (const job of items) {
            if (FINAL.includes(job.state) || streams.has(job.id) || streams.size >= MAX_STREAMS) continue;
            const row = rows.get(job.id);
            streams.set(job.id, followEvents(job.id, (type, d) => {
                if (type === 'progress') update(row, { ...row.job, progress: d.progress, strain: d.strain, eta_s: d.eta_s });
                if (type === 'state') update(row, { ...row.job, state: d.state, progress: d.state === 'succeeded' ? 1 : row.job.progress });
                // The job as it ended: its final strain (the server sets it on success).
                if (type === 'state' && FINAL.includes(d.state)) {
                    streams.delete(job.id);
                    get(`/v1/jobs/${job.id}`).then((j) => update(row, j)).catch(() => {});
                }
            }));
        }
    }

    function makeRow(job) {
        const r = { job };
        r.state = h('span.state');
        r.bar = progressBar(0, false, `progress of job ${job.id}`);
        r.strain = h('td.num', { 'data-col': 'strain' });
        r.eta = h('td.num');
        r.msg = h('div.error');
        r.cancel = h('button', { onclick: () => cancel(r), 'aria-label': `Cancel job ${job.id}` }, 'Cancel');
        const ix = job.index || {};
        r.tr = h('tr', { 'data-job': job.id },
            h('td', {}, h('a', { href: `#/job/${job.id}` }, job.id)),
            h('td.label', { title: ix.label || '', 'data-col': 'label' }, ix.label || '–'),
            h('td', {}, job.owner), h('td', {}, r.state), h('td', {}, ix.series ?? '–'),
            h('td.num', {}, fmt(ix.n)), h('td.num', {}, fmt(ix.phi)), h('td.num', {}, fmt(ix.gamma_o)),
            h('td', { 'data-col': 'campaign' }, campaignLink(job)),
            h('td', {}, r.bar), r.strain, r.eta, h('td', {}, job.created_at.replace('T', ' ').replace('Z', '')),
            h('td', {}, r.cancel, r.msg));
        return r;
    }

    function update(r, job) {
        r.job = job;
        r.state.textContent = job.state;
        r.state.className = `state ${job.state}`;
        setProgress(r.bar, job.state === 'succeeded' ? 1 : job.progress, job.state === 'succeeded');
        r.strain.textContent = fmt(job.strain);
        r.eta.textContent = FINAL.includes(job.state) ? '–' : fmtDuration(job.eta_s);
        r.cancel.hidden = FINAL.includes(job.state) || job.state === 'cancelling';
    }

    async function cancel(r) {
        r.msg.textContent = '';
        try {
            const job = await request('DELETE', `/v1/jobs/${r.job.id}`);
            update(r, { ...r.job, ...job });
        } catch (e) {
            r.msg.textContent = problemText(e);
        }
    }

    refresh();
    return () => { left = true; clearTimeout(timer); streams.forEach((s) => s()); };
}
