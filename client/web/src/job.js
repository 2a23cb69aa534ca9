// Job page: state and progress (live from the event stream), then the result's physics plots
// first; the spec, the state history, the dataset table and raw arrays sit behind folds below.
// Every plot asks the slice endpoints for exactly what it draws.
import { get, request, followEvents, token, isOutage, backoff, FINAL_STATES as FINAL } from './api.js';
import { h, clear, fmt, fmtDuration, progressBar, setProgress, saveBlob } from './dom.js';
import { problemText } from './problem.js';
import { resultPlots } from './job_plots.js';
import { plotPanel, lineOption, disposePanel } from './charts.js';

/// A job's campaign as a link named by the campaign's name (its id as the tooltip), or '–'.
export function campaignLink(j) {
    if (!j.campaign_id) return '–';
    return h('a', { href: `#/campaign/${j.campaign_id}`, title: `campaign ${j.campaign_id}` }, j.campaign_name || j.campaign_id);
}

/// σ21–γ of a running job, drawn from its progress events as they arrive (the stream replays
/// the job's events from the first, so a page opened late draws the curve from γ = 0). The
/// result's own plot, from every recorded row, replaces it when the job succeeds.
const LIVE_POINTS_MAX = 4000;  // then every other point goes: a long job's curve stays light
function livePlot(box) {
    let panel = null;
    let queued = false;
    let ended = false;
    let points = [];  // [γ, σ21, step]
    const draw = () => {
        queued = false;
        if (!panel || panel.chart.isDisposed()) return;
        panel.set(lineOption({ x: 'γ', y: 'σ21 (p0)', series: [{ name: 'σ21/p0 (live)', data: points.map(([g, s]) => [g, s]) }] }));
        panel.el.dataset.points = String(points.length);
    };
    return {
        add(gamma, sigma21, step) {
            if (ended || gamma == null || sigma21 == null) return;
            if (!panel) {
                panel = plotPanel('Shear stress σ21/p0 against γ, live', { name: 'stress_strain_live' });
                panel.el.dataset.testid = 'live-stress-strain';
                box.append(h('div.plots', {}, panel.el));
            }
            // A new attempt resumes from its checkpoint, behind where the last one reported: the
            // steps it does again replace the old attempt's, not double the curve back.
            if (step != null) points = points.filter((p) => p[2] == null || p[2] < step);
            points.push([gamma, sigma21, step]);
            if (points.length > LIVE_POINTS_MAX) points = points.filter((p, i) => i % 2 === 0 || i === points.length - 1);
            // One redraw per frame, however many events a replay delivers at once.
            if (!queued) { queued = true; requestAnimationFrame(draw); }
        },
        /// For good: a succeeded job's events, replayed, do not draw it again.
        remove() {
            ended = true;
            if (panel && !panel.chart.isDisposed()) disposePanel(panel);
            panel = null;
            box.replaceChildren();
        },
    };
}

/// The progress line of a job. Assembly generation ("assembly: compaction", …) has no planned
/// step count or ETA (the server sends 0 for both), and a final job's step counters are the
/// last throttled sample of the run, not where it ended: both are left out rather than shown as
/// "step 82000 / 0 · ETA 0 s" or a stale "step 96000 / 108578".
export function progressText(j) {
    const parts = [];
    if (j.state === 'queued') parts.push('waiting for a worker');
    else if (j.state === 'succeeded') parts.push(`final strain γ = ${fmt(j.strain)}`);
    else if (FINAL.includes(j.state)) { if (j.strain != null) parts.push(`stopped at γ = ${fmt(j.strain)}`); }
    else if (j.stage && j.stage.startsWith('assembly')) {
        parts.push(j.stage);
        if (j.step) parts.push(`step ${fmt(j.step)}`);
    } else {
        if (j.stage) parts.push(j.stage);
        parts.push(`γ = ${fmt(j.strain)}`);
        if (j.step) parts.push(j.planned_steps ? `step ${fmt(j.step)} / ${fmt(j.planned_steps)}` : `step ${fmt(j.step)}`);
        if (j.planned_steps && j.progress > 0) parts.push(`ETA ${fmtDuration(j.eta_s)}`);
    }
    if (j.error) parts.push(`error ${j.error.code}: ${j.error.message}`);
    return parts.join(' · ');
}

export function jobPage(root, id) {
    const title = h('h1', {}, `Job ${id}`);
    const summary = h('div.card', {}, h('p.muted', {}, 'Loading…'));
    const history = h('ol', { 'data-testid': 'history' });
    const spec = h('pre', { 'data-testid': 'spec' }, '…');
    const plots = h('div', { 'data-testid': 'results' });
    const liveBox = h('div');
    const live = livePlot(liveBox);
    clear(root, title, summary, liveBox, plots,
        h('details.fold', { 'data-testid': 'spec-fold' }, h('summary', {}, 'Canonical spec'), spec),
        h('details.fold', {}, h('summary', {}, 'State history'), history));

    const bar = progressBar(0, false, `progress of job ${id}`);
    const stateEl = h('span.state');
    const info = h('span', { 'data-testid': 'progress-info' });
    const owner = h('span.muted');
    const msg = h('div.error', { 'data-testid': 'job-error' });
    const cancelBtn = h('button', { onclick: cancel }, 'Cancel');
    const times = h('div.row.muted');
    let job = null;
    let plotted = false;
    let stop = () => {};
    let left = false;

    function show(j) {
        job = j;
        stateEl.textContent = j.state;
        stateEl.className = `state ${j.state}`;
        setProgress(bar, j.state === 'succeeded' ? 1 : j.progress, j.state === 'succeeded');
        info.textContent = progressText(j);
        owner.textContent = `owner ${j.owner}`;
        cancelBtn.hidden = FINAL.includes(j.state) || j.state === 'cancelling';
        clear(times, 'campaign ', campaignLink(j),
            ` · created ${j.created_at} · started ${j.started_at || '–'} · finished ${j.finished_at || '–'} · attempts ${j.attempts}`);
        if (j.index?.label) title.textContent = `Job ${id} — ${j.index.label}`;
        if (j.spec && !plotted) spec.textContent = specText(j.spec);
        if (j.state === 'succeeded' && !plotted) { plotted = true; live.remove(); loadResult(); }
    }

    function onEvent(type, d) {
        if (type === 'state') {
            history.append(h('li', {}, h('span.state', { className: `state ${d.state}` }, d.state),
                d.attempt ? ` attempt ${d.attempt}` : '', d.reason ? ` — ${d.reason}` : '',
                d.error ? ` — ${d.error.code}` : ''));
            show({ ...job, state: d.state });
            if (FINAL.includes(d.state)) resync();
        } else if (type === 'progress') {
            show({ ...job, progress: d.progress, strain: d.strain, eta_s: d.eta_s, step: d.step,
                planned_steps: d.planned_steps, stage: d.stage ?? job.stage });
            live.add(d.gamma, d.sigma21, d.step);
        }
    }

    // The job as the server has it now: after a final state, and after an outage (the stream
    // resumes from Last-Event-ID, but fields like attempts come only with the job).
    const resync = () => get(`/v1/jobs/${id}`).then(show).catch(() => {});

    async function load(attempt = 0) {
        try {
            const j = await get(`/v1/jobs/${id}`);
            if (left) return;
            clear(summary, h('div.row', {}, stateEl, bar, info, owner, cancelBtn), times, msg);
            show(j);
            stop = followEvents(id, onEvent,
                (e) => { if (!isOutage(e)) msg.textContent = problemText(e); },
                () => { msg.textContent = ''; if (job) resync(); });
        } catch (e) {
            // While the daemon is away the banner says so; try again rather than give up.
            if (isOutage(e) && !left) { setTimeout(() => load(attempt + 1), backoff(attempt)); return; }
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
            spec.textContent = specText(res.spec);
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
    return () => { left = true; stop(); live.remove(); };
}

/// The spec as indented JSON. An imported assembly's file text can be megabytes: its start only.
function specText(s) {
    return JSON.stringify(s, (k, v) => (typeof v === 'string' && v.length > 300 ? `${v.slice(0, 120)}… (${v.length} characters)` : v), 2);
}
