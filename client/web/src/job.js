// Job page: state (live from the event stream), state history, canonical spec, downloads, and the
// plots of its payload. Every plot asks the slice endpoints for exactly what it draws.
import { get, request, followEvents, token } from './api.js';
import { h, clear, fmt, fmtDuration, progressBar, setProgress, saveBlob } from './dom.js';
import { problemText } from './problem.js';
import { resultPlots } from './job_plots.js';

const FINAL = ['succeeded', 'failed', 'cancelled'];

export function jobPage(root, id) {
    const title = h('h1', {}, `Job ${id}`);
    const summary = h('div.card');
    const history = h('ol', { 'data-testid': 'history' });
    const spec = h('pre', { 'data-testid': 'spec' }, '…');
    const plots = h('div');
    clear(root, title, summary, h('h2', {}, 'State history'), history, h('h2', {}, 'Canonical spec'), spec, plots);

    const bar = progressBar(0);
    const stateEl = h('span.state');
    const info = h('span.muted');
    const msg = h('div.error');
    const cancelBtn = h('button', { onclick: cancel }, 'Cancel');
    let job = null;
    let plotted = false;
    let stop = () => {};

    function show(j) {
        job = j;
        stateEl.textContent = j.state;
        stateEl.className = `state ${j.state}`;
        setProgress(bar, j.state === 'succeeded' ? 1 : j.progress, j.state === 'succeeded');
        const eta = FINAL.includes(j.state) ? '' : ` · ETA ${fmtDuration(j.eta_s)}`;
        info.textContent = ` owner ${j.owner} · strain ${fmt(j.strain)} · step ${fmt(j.step)} / ${fmt(j.planned_steps)}${eta}` +
            (j.error ? ` · error ${j.error.code}: ${j.error.message}` : '');
        cancelBtn.hidden = FINAL.includes(j.state) || j.state === 'cancelling';
        if (j.state === 'succeeded' && !plotted) { plotted = true; loadResult(); }
    }

    async function load() {
        try {
            const j = await get(`/v1/jobs/${id}`);
            clear(summary, h('div.row', {}, stateEl, bar, info, cancelBtn),
                h('div.row', {}, 'campaign ', j.campaign_id ? h('a', { href: `#/campaign/${j.campaign_id}` }, j.campaign_id) : '–',
                    ` · created ${j.created_at} · started ${j.started_at || '–'} · finished ${j.finished_at || '–'} · attempts ${j.attempts}`), msg);
            show(j);
            stop = followEvents(id, (type, d) => {
                if (type === 'state') {
                    history.append(h('li', {}, h('span.state', { className: `state ${d.state}` }, d.state),
                        d.attempt ? ` attempt ${d.attempt}` : '', d.reason ? ` — ${d.reason}` : '',
                        d.error ? ` — ${d.error.code}` : ''));
                    show({ ...job, state: d.state });
                    if (FINAL.includes(d.state)) get(`/v1/jobs/${id}`).then(show).catch(() => {});
                } else if (type === 'progress') {
                    show({ ...job, progress: d.progress, strain: d.strain, eta_s: d.eta_s, step: d.step, planned_steps: d.planned_steps });
                }
            }, (e) => { msg.textContent = problemText(e); });
            if (j.state !== 'succeeded') spec.textContent = 'The canonical spec is shown with the result, once the job has succeeded.';
        } catch (e) {
            clear(summary, h('p.error', {}, problemText(e)));
            spec.textContent = '';
        }
    }

    async function cancel() {
        msg.textContent = '';
        try { show(await request('DELETE', `/v1/jobs/${id}`)); } catch (e) { msg.textContent = problemText(e); }
    }

    async function loadResult() {
        try {
            const res = await get(`/v1/results/${id}`);
            // An imported assembly's file text can be megabytes: show its start only.
            spec.textContent = JSON.stringify(res.spec, (k, v) => (typeof v === 'string' && v.length > 300 ? `${v.slice(0, 120)}… (${v.length} characters)` : v), 2);
            const dl = h('button', { onclick: () => downloadPayload(res) }, `Download HDF5 (${(res.payload.size_bytes / 1e6).toFixed(2)} MB)`);
            summary.append(h('div.row', {}, dl, h('span.muted', {}, `SHA-256 ${res.payload.sha256.slice(0, 16)}… · wall ${fmt(res.provenance.wall_time_s)} s · ${res.provenance.steps} steps · ${res.provenance.code_version}`)));
            await resultPlots(plots, id, res);
        } catch (e) {
            plots.append(h('p.error', {}, problemText(e)));
        }
    }

    async function downloadPayload(res) {
        // Without a token a plain link streams the file; with one the header must be sent, so the
        // file is fetched into memory first.
        if (!token()) { const a = h('a', { href: res.payload.href, download: `${id}.h5` }); document.body.append(a); a.click(); a.remove(); return; }
        try {
            const r = await request('GET', res.payload.href, { accept: 'application/x-hdf5', raw: true });
            saveBlob(await r.blob(), `${id}.h5`);
        } catch (e) { msg.textContent = problemText(e); }
    }

    load();
    return () => stop();
}
