// A form generated from a JSON Schema (proto/schemas/experiment.schema.json, bundled at build
// time): one input per leaf with its unit, range and default from the schema; objects become
// fieldsets; a oneOf of single-key objects ("exactly one of") becomes a choice. Empty inputs are
// left out of the request, so the server fills its defaults. demlab's x-series / x-conditions
// hide fields that do not apply to the chosen series / condition; form_labels.js gives the labels
// (the key stays as a hint), the folded advanced groups and the fields of constrained series only.
import { h } from './dom.js';
import { ADVANCED, CONSTRAINED_ONLY, LABELS } from './form_labels.js';

/// A field's label: its symbol and words, then its JSON key as a hint.
function labelOf(key, ptr, required) {
    const text = LABELS[ptr];
    return [text ?? key, required ? ' *' : '', text ? h('code.key', {}, key) : null];
}

/// The legend of a group, and its key as a hint.
function legendOf(key, ptr) {
    const text = LABELS[ptr];
    return h('legend', {}, text ?? key, text ? h('code.key', {}, key) : null);
}

/// "in D50", "in p0", "radians", "dimensionless", "(count)" in a description -> a unit label.
export function unitOf(desc = '') {
    if (/\(count\)|, count\.?$/.test(desc)) return 'count';
    const m = desc.match(/\bin (D50[²^2]*|p0|radians|1\/D50)\b/);
    if (m) return m[1];
    if (/per unit time/.test(desc)) return '1/time';
    if (/dimensionless/i.test(desc)) return '1 (dimensionless)';
    return '';
}

/// An element id from a JSON pointer: "/loading/gamma_max" -> "f-loading-gamma_max".
const idOf = (ptr) => `f${ptr.replace(/[^A-Za-z0-9_]/g, '-')}`;

function rangeOf(s) {
    const lo = s.exclusiveMinimum ?? s.minimum, hi = s.exclusiveMaximum ?? s.maximum;
    if (lo === undefined && hi === undefined) return '';
    const l = lo === undefined ? '(−∞' : `${s.exclusiveMinimum !== undefined ? '(' : '['}${lo}`;
    const r = hi === undefined ? '∞)' : `${hi}${s.exclusiveMaximum !== undefined ? ')' : ']'}`;
    return `${l}, ${r}`;
}

export class SchemaForm {
    constructor(schema) {
        this.schema = schema;
        this.fields = new Map();   // JSON pointer -> {wrap, input, schema, read()}
        this.groups = new Map();   // pointer -> fieldset (for errors on objects)
        this.el = h('div');
        this.el.append(...this.objectChildren(schema, ''));
        this.el.addEventListener('change', () => this.applyVisibility());
        this.el.addEventListener('input', (e) => e.target.closest('.field')?.classList.remove('invalid'));
        this.applyVisibility();
    }

    objectChildren(s, ptr) {
        const out = [];
        for (const [k, sub] of Object.entries(s.properties || {})) {
            if (sub.const !== undefined) continue;  // schema_version: nothing to choose
            out.push(this.node(k, sub, `${ptr}/${k}`, (s.required || []).includes(k)));
        }
        return out;
    }

    node(key, s, ptr, required) {
        if (s.oneOf && s.oneOf.every((b) => b.required && b.required.length === 1)) return this.choice(key, s, ptr);
        if (s.type === 'object' && s.properties) {
            const fs = h('fieldset', { 'data-pointer': ptr }, legendOf(key, ptr), s.description ? h('div.muted', {}, s.description) : null,
                h('div.field-error.group-error'), ...this.objectChildren(s, ptr));
            this.groups.set(ptr, fs);
            fs.xs = s;
            fs.formSeries = CONSTRAINED_ONLY[ptr];
            if (!ADVANCED.has(ptr)) return fs;
            // Folded, but still in the form: value() reads its filled fields, and an error opens it.
            const fold = h('details.fold.advanced', { 'data-pointer': ptr }, h('summary', {}, ADVANCED.get(ptr)), fs);
            fs.fold = fold;
            return fold;
        }
        return this.leaf(key, s, ptr, required);
    }

    /// "exactly one of": a select of the branch names and the chosen branch's fields.
    choice(key, s, ptr) {
        const names = s.oneOf.map((b) => b.required[0]);
        const dflt = s.default ? Object.keys(s.default)[0] : '';
        const sel = h('select', { name: `${ptr}:choice`, id: idOf(`${ptr}:choice`) }, h('option', { value: '' }, dflt ? `default (${dflt})` : '—'),
            names.map((n) => h('option', { value: n }, n)));
        const bodies = s.oneOf.map((b, i) => {
            const sub = b.properties[names[i]];
            const inner = sub.type === 'object' && sub.properties
                ? this.objectChildren(sub, `${ptr}/${names[i]}`)
                : [this.leaf(names[i], sub, `${ptr}/${names[i]}`, true)];
            const body = h('div', { hidden: true, 'data-branch': names[i] }, ...inner);
            body.required = sub.required || [];  // what the chosen branch cannot do without
            return body;
        });
        sel.addEventListener('change', () => bodies.forEach((b) => { b.hidden = b.dataset.branch !== sel.value; }));
        const fs = h('fieldset', { 'data-pointer': ptr }, legendOf(key, ptr), h('div.muted', {}, s.description || ''),
            h('div.field-error.group-error', { 'data-error-for': ptr }), h('label', { for: sel.id }, `${key}: choose one `), sel, ...bodies);
        fs.xs = s;
        fs.choice = sel;
        fs.bodies = bodies;
        this.groups.set(ptr, fs);
        return fs;
    }

    leaf(key, s, ptr, required) {
        let input;
        if (s.enum) {
            input = h('select', {}, h('option', { value: '' }, s.default !== undefined ? `default (${s.default})` : required ? 'choose…' : '—'),
                s.enum.map((v) => h('option', { value: JSON.stringify(v) }, String(v))));
        } else if (s.type === 'boolean') {
            input = h('select', {}, h('option', { value: '' }, `default (${s.default})`), h('option', { value: 'true' }, 'true'), h('option', { value: 'false' }, 'false'));
        } else {
            const ph = s.default !== undefined ? `default ${Array.isArray(s.default) ? (s.default.join(', ') || 'none') : s.default}` : required ? 'required' : '';
            input = h('input', { type: 'text', placeholder: ph, size: 18, inputMode: s.type === 'string' ? 'text' : 'decimal' });
        }
        input.name = ptr;
        input.id = idOf(ptr);
        const unit = unitOf(s.description);
        const range = rangeOf(s);
        const err = h('div.field-error', { 'data-error-for': ptr });
        const wrap = h('div.field', { 'data-pointer': ptr },
            h('label', { for: input.id }, ...labelOf(key, ptr, required)), h('div', {}, input, err),
            h('div', {}, h('span.unit', {}, [unit, range, s.type === 'array' ? 'comma-separated list' : ''].filter(Boolean).join(' · ')),
                h('div.help', {}, s.description || '')));
        wrap.xs = s;
        wrap.formSeries = CONSTRAINED_ONLY[ptr];
        const read = () => {
            const v = input.value.trim();
            if (v === '') return undefined;
            if (s.enum || s.type === 'boolean') return JSON.parse(v);
            if (s.type === 'array') return v.split(/[,\s]+/).filter(Boolean).map(Number);
            if (s.type === 'number' || s.type === 'integer') return Number.isNaN(Number(v)) ? v : Number(v);
            return v;
        };
        this.fields.set(ptr, { wrap, input, err, schema: s, read });
        return wrap;
    }

    /// Shows a field only where its x-series / x-conditions allow it.
    applyVisibility() {
        const series = this.fields.get('/series')?.read();
        const cond = this.fields.get('/loading/condition')?.read();
        const visible = (el) => {
            const s = el.xs;
            return (!s['x-series'] || !series || s['x-series'].includes(series)) &&
                (!el.formSeries || !series || el.formSeries.includes(series)) &&
                (!s['x-conditions'] || cond === undefined || s['x-conditions'].includes(cond));
        };
        for (const el of this.el.querySelectorAll('.field, fieldset')) el.hidden = el.xs ? !visible(el) : el.hidden;
        // Branches of a choice stay as their select says.
        for (const fs of this.groups.values()) {
            if (!fs.choice) continue;
            for (const b of fs.querySelectorAll(':scope > [data-branch]')) b.hidden = b.dataset.branch !== fs.choice.value;
        }
    }

    /// The request body: every filled, visible input at its pointer.
    value() {
        const out = {};
        for (const [ptr, f] of this.fields) {
            if (f.wrap.closest('[hidden]')) continue;
            const v = f.read();
            if (v === undefined) continue;
            const keys = ptr.split('/').slice(1);
            let o = out;
            for (const k of keys.slice(0, -1)) o = o[k] ??= {};
            o[keys.at(-1)] = v;
        }
        if (this.schema.properties.schema_version) out.schema_version = this.schema.properties.schema_version.const;
        return out;
    }

    fill(obj, ptr = '') {
        for (const [k, v] of Object.entries(obj)) {
            const p = `${ptr}/${k}`;
            const g = this.groups.get(p);
            if (g && g.choice && v && typeof v === 'object') {
                const branch = Object.keys(v)[0];
                g.choice.value = branch;
                this.fill(v, p);
            } else if (this.fields.has(p)) {
                const f = this.fields.get(p);
                f.input.value = f.schema.enum || f.schema.type === 'boolean' ? JSON.stringify(v) : Array.isArray(v) ? v.join(', ') : String(v);
            } else if (v && typeof v === 'object' && !Array.isArray(v)) {
                this.fill(v, p);
            }
        }
        this.applyVisibility();
    }

    /// Problems the form can tell before sending: a chosen branch of an "exactly one of" whose
    /// required fields are empty. Left empty, the branch would be dropped from the request and
    /// the server would quietly use its default instead of what was chosen (an empty "import"
    /// generated the default packing). [{pointer, detail}]
    checkChoices() {
        const out = [];
        for (const [ptr, fs] of this.groups) {
            if (!fs.choice || !fs.choice.value || fs.closest('[hidden]')) continue;
            const branch = fs.choice.value;
            const body = fs.bodies.find((b) => b.dataset.branch === branch);
            const missing = body.required.filter((k) => this.fields.get(`${ptr}/${branch}/${k}`)?.read() === undefined);
            for (const k of missing) out.push({ pointer: `${ptr}/${branch}/${k}`, detail: `${branch} needs ${k}` });
            if (missing.length) out.push({ pointer: ptr, detail: `"${branch}" is chosen but ${missing.join(' and ')} ${missing.length > 1 ? 'are' : 'is'} empty: fill ${missing.length > 1 ? 'them' : 'it'}, or choose another ${ptr.split('/').pop()}.` });
        }
        return out;
    }

    clearErrors() {
        for (const e of this.el.querySelectorAll('.field-error')) e.textContent = '';
        for (const e of this.el.querySelectorAll('.invalid')) e.classList.remove('invalid');
    }

    /// Puts each problem next to the field its pointer names (or the nearest enclosing group).
    /// Returns the problems no field took.
    showErrors(problems) {
        const rest = [];
        for (const p of problems) {
            let ptr = p.pointer ?? '';
            let placed = false;
            while (!placed) {
                const f = this.fields.get(ptr);
                const g = this.groups.get(ptr);
                if (f) { f.err.textContent = p.detail || p.title || p.code; f.wrap.classList.add('invalid'); placed = true; }
                else if (g) { g.querySelector('.group-error').textContent = p.detail || p.code; placed = true; }
                // A problem inside a folded group opens it, so the message is seen.
                if (placed) for (let d = (f?.wrap ?? g).closest('details'); d; d = d.parentElement.closest('details')) d.open = true;
                else if (!ptr) break;
                else ptr = ptr.slice(0, ptr.lastIndexOf('/'));
            }
            if (!placed) rest.push(p);
        }
        return rest;
    }
}
