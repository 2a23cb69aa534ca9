// Submit page: the experiment form (generated from the bundled schema) and the server's answer.
// Validation is the server's: its RFC 9457 problems are shown next to the fields they name.
import schema from '../../../proto/schemas/experiment.schema.json';
import { request } from './api.js';
import { h, clear } from './dom.js';
import { SchemaForm } from './schema_form.js';
import { problemText } from './problem.js';

// A small, fast starting point (seconds: 200 disks, 0.2 % strain, a snapshot at the end, so every
// plot of the job page has data); every field can be edited.
const EXAMPLE = {
    series: 'I', seed: 1, label: 'dashboard: small free shear',
    assembly: { generate: { particles: 200 } },
    loading: { gamma_max: 0.002 },
    outputs: { profile_interval: 0.0005, timeseries_interval: 0.0001, slices: 8, snapshots: [0.002] },
};

export function submitPage(root) {
    const form = new SchemaForm(schema);
    form.fill(EXAMPLE);
    const out = h('div', { 'data-testid': 'submit-result' });
    const force = h('input', { type: 'checkbox', name: 'force' });
    const send = h('button.primary', { type: 'submit' }, 'Submit');
    const el = h('form.form', { novalidate: true, onsubmit: async (e) => {
        e.preventDefault();
        form.clearErrors();
        clear(out);
        // Refused here, not sent: the server would fill the empty branch with its default.
        const local = form.checkChoices();
        if (local.length) {
            form.showErrors(local);
            clear(out, h('p.error', { role: 'alert' }, `Not submitted: ${local.at(-1).detail}`));
            el.querySelector(`[data-pointer="${local.at(-1).pointer}"]`)?.scrollIntoView({ block: 'center' });
            return;
        }
        send.disabled = true;
        try {
            const r = await request('POST', `/v1/jobs${force.checked ? '?force=true' : ''}`, { body: form.value() });
            const kind = r.job_ids ? 'campaign' : 'job';
            clear(out, h('p.card', {}, r.existing ? 'An identical experiment already succeeded: ' : `Submitted ${kind} `,
                h('a', { href: `#/${kind}/${r.id}`, 'data-job-id': r.id }, r.id), ` (${r.state}).`));
        } catch (err) {
            const rest = err.problem && err.problem.errors ? form.showErrors(err.problem.errors) : [err.problem || {}];
            clear(out, h('p.error', {}, problemText(err)), rest.length ? h('ul.error', {}, rest.map((p) => h('li', {}, `${p.pointer ?? ''} ${p.detail || ''}`))) : null);
            const first = el.querySelector('.invalid input, .invalid select');
            if (first) first.scrollIntoView({ block: 'center' });
        } finally {
            send.disabled = false;
        }
    } }, form.el, h('div.row', {}, send, h('label', {}, force, ' run again even if an identical experiment succeeded (force)')), out);
    clear(root, h('h1', {}, 'Submit an experiment'),
        h('p.muted', {}, `Fields, units, ranges and defaults come from ${schema.title} (proto/schemas/experiment.schema.json). Empty fields take the server's defaults.`),
        el);
}
