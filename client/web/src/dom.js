// Tiny DOM helpers: h('tag.class', {attrs}, ...children). Text is always set as text, never as
// HTML, so values from the server cannot inject markup.
export function h(spec, attrs = {}, ...children) {
    const [tag, ...classes] = spec.split('.');
    const el = document.createElement(tag || 'div');
    if (classes.length) el.className = classes.join(' ');
    for (const [k, v] of Object.entries(attrs || {})) {
        if (v === undefined || v === null || v === false) continue;
        if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
        else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
        else if (k in el && k !== 'list') el[k] = v;
        else el.setAttribute(k, v === true ? '' : v);
    }
    append(el, children);
    return el;
}

function append(el, children) {
    for (const c of children.flat()) {
        if (c === null || c === undefined || c === false) continue;
        el.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
}

export function clear(el, ...children) {
    el.replaceChildren();
    append(el, children);
    return el;
}

export function fmt(v, digits = 4) {
    if (v === null || v === undefined) return '–';
    if (typeof v === 'number') {
        if (!Number.isFinite(v)) return String(v);
        if (Number.isInteger(v)) return String(v);
        return Math.abs(v) >= 1e-3 && Math.abs(v) < 1e5 ? v.toPrecision(digits) : v.toExponential(2);
    }
    return String(v);
}

export function fmtDuration(s) {
    if (s === null || s === undefined || !Number.isFinite(s)) return '–';
    if (s < 60) return `${Math.round(s)} s`;
    if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
    return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
}

/// Saves a Blob under a file name (the browser's download).
export function saveBlob(blob, name) {
    const url = URL.createObjectURL(blob);
    const a = h('a', { href: url, download: name });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/// A progress bar; `label` is its accessible name (a screen reader has nothing else to go by).
export function progressBar(fraction, done = false, label = 'progress') {
    const pct = Math.max(0, Math.min(100, Math.round((fraction || 0) * 100)));
    const bar = h(`div.bar${done ? '.done' : ''}`, { role: 'progressbar', 'aria-valuenow': pct, 'aria-label': label,
        'aria-valuemin': 0, 'aria-valuemax': 100, title: `${pct}%` },
        h('div', { style: { width: `${pct}%` } }));
    return bar;
}

export function setProgress(bar, fraction, done = false) {
    const pct = Math.max(0, Math.min(100, Math.round((fraction || 0) * 100)));
    bar.setAttribute('aria-valuenow', pct);
    bar.title = `${pct}%`;
    bar.firstChild.style.width = `${pct}%`;
    bar.classList.toggle('done', done);
}
