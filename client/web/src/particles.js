// The particle view: every disk of a snapshot drawn to scale on a plain Canvas 2D, coloured by a
// per-particle quantity, with wheel zoom and drag pan. Disks are grouped into 64 colour bins and
// each bin is filled as one path, so 10,020 disks cost 64 fills, not 10,020.
import { h, saveBlob } from './dom.js';

const BINS = 64;
// Diverging blue–white–red: the quantities (u1, rotation, body force) are signed.
const STOPS = [[49, 54, 149], [116, 173, 209], [247, 247, 247], [244, 109, 67], [165, 0, 38]];

function colour(t) {
    const x = Math.max(0, Math.min(1, t)) * (STOPS.length - 1);
    const i = Math.min(STOPS.length - 2, Math.floor(x));
    const f = x - i;
    const c = STOPS[i].map((v, k) => Math.round(v + f * (STOPS[i + 1][k] - v)));
    return `rgb(${c[0]},${c[1]},${c[2]})`;
}
const PALETTE = Array.from({ length: BINS }, (_, i) => colour(i / (BINS - 1)));

/// Symmetric colour range around 0 (a robust max: the 99th percentile of |v|).
function range(values) {
    const a = Float64Array.from(values, Math.abs).sort();
    const m = a.length ? a[Math.min(a.length - 1, Math.floor(0.99 * a.length))] : 0;
    return m > 0 ? m : 1;
}

/// The colour bar under the view: the same stops as the disks, ticks at ∓max and 0, and the
/// quantity with its unit as the caption.
function colourBar() {
    const ramp = h('div.ramp', { style: { background: `linear-gradient(to right, ${STOPS.map((c) => `rgb(${c})`).join(', ')})` } });
    const lo = h('span'), hi = h('span'), caption = h('div.caption');
    const el = h('div.colour-bar', { 'data-testid': 'colour-bar' }, ramp, h('div.ticks', {}, lo, h('span', {}, '0'), hi), caption);
    return { el, set(max, label, units) {
        lo.textContent = `−${max.toPrecision(3)}`;
        hi.textContent = `+${max.toPrecision(3)}`;
        caption.textContent = units && units !== '1' ? `${label} (${units})` : label;
    } };
}

export class ParticleView {
    constructor() {
        this.canvas = h('canvas', { 'data-testid': 'particles', role: 'img', 'aria-label': 'particles of the snapshot' });
        this.legend = h('div.legend');
        this.bar = colourBar();
        this.colourBar = this.bar.el;
        this.el = h('div.particles', {}, this.canvas);
        this.view = null;   // {cx, cy, scale}: data centre and pixels per D50
        this.drawMs = 0;
        this.installHandlers();
    }

    /// x, y, r: arrays (D50); values: the colouring quantity (same length), its label and
    /// units; cell: {l1, l2, offset} of the periodic cell (D50) to outline, or null.
    setData({ x, y, r, values, label, units = '', cell = null }) {
        this.x = x; this.y = y; this.r = r;
        this.cell = cell;
        this.values = values;
        this.label = label;
        this.max = range(values);
        let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
        for (let i = 0; i < x.length; ++i) {
            x0 = Math.min(x0, x[i] - r[i]); x1 = Math.max(x1, x[i] + r[i]);
            y0 = Math.min(y0, y[i] - r[i]); y1 = Math.max(y1, y[i] + r[i]);
        }
        this.bounds = { x0, x1, y0, y1 };
        if (!this.view) this.fit();
        this.bar.set(this.max, label, units);
        this.canvas.setAttribute('aria-label', `${x.length} disks coloured by ${label}`);
        this.legend.textContent = `${x.length} disks · colour: ${label}, range ±${this.max.toPrecision(3)} (99th percentile of |value|)${cell ? ' · dashed: the periodic cell' : ''} · wheel: zoom, drag: pan, double-click: fit`;
        return this.draw();
    }

    fit() {
        const { x0, x1, y0, y1 } = this.bounds;
        const w = this.canvas.clientWidth || 800, hgt = this.canvas.clientHeight || 560;
        this.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale: 0.95 * Math.min(w / (x1 - x0), hgt / (y1 - y0)) };
    }

    /// Draws and returns the time it took (ms).
    draw() {
        const t0 = performance.now();
        const c = this.canvas;
        const dpr = window.devicePixelRatio || 1;
        const w = c.clientWidth || 800, hgt = c.clientHeight || 560;
        if (c.width !== Math.round(w * dpr) || c.height !== Math.round(hgt * dpr)) {
            c.width = Math.round(w * dpr); c.height = Math.round(hgt * dpr);
        }
        const g = c.getContext('2d');
        g.setTransform(dpr, 0, 0, dpr, 0, 0);
        g.fillStyle = '#fff';
        g.fillRect(0, 0, w, hgt);
        if (!this.x) return 0;
        const { cx, cy, scale } = this.view;
        // Screen y grows downwards; x2 (height) grows upwards.
        const sx = (v) => w / 2 + (v - cx) * scale, sy = (v) => hgt / 2 - (v - cy) * scale;
        const bins = Array.from({ length: BINS }, () => new Path2D());
        const { x, y, r, values, max } = this;
        for (let i = 0; i < x.length; ++i) {
            const px = sx(x[i]), py = sy(y[i]), pr = r[i] * scale;
            if (px + pr < 0 || px - pr > w || py + pr < 0 || py - pr > hgt) continue;
            const b = Math.max(0, Math.min(BINS - 1, Math.round(((values[i] / max) + 1) / 2 * (BINS - 1))));
            bins[b].moveTo(px + pr, py);
            bins[b].arc(px, py, pr, 0, 2 * Math.PI);
        }
        for (let b = 0; b < BINS; ++b) {
            g.fillStyle = PALETTE[b];
            g.fill(bins[b]);
        }
        // Outlines only when disks are large enough to show them.
        if (scale > 6) {
            g.strokeStyle = 'rgba(0,0,0,.35)';
            g.lineWidth = 0.5;
            for (const p of bins) g.stroke(p);
        }
        if (this.cell) this.outlineCell(g, sx, sy);
        this.drawMs = performance.now() - t0;
        c.dataset.drawMs = this.drawMs.toFixed(1);
        c.dataset.disks = String(x.length);
        c.dataset.draws = String(Number(c.dataset.draws || 0) + 1);  // lets tests and benches wait for a draw
        return this.drawMs;
    }

    /// The cell as a dashed parallelogram: corners (0,0), (l1,0), (l1+offset,l2), (offset,l2).
    outlineCell(g, sx, sy) {
        const { l1, l2, offset } = this.cell;
        g.save();
        g.strokeStyle = '#1d2733';
        g.lineWidth = 1.2;
        g.setLineDash([6, 4]);
        g.beginPath();
        g.moveTo(sx(0), sy(0)); g.lineTo(sx(l1), sy(0)); g.lineTo(sx(l1 + offset), sy(l2)); g.lineTo(sx(offset), sy(l2));
        g.closePath();
        g.stroke();
        g.restore();
    }

    installHandlers() {
        const c = this.canvas;
        c.addEventListener('wheel', (e) => {
            if (!this.view) return;
            e.preventDefault();
            const rect = c.getBoundingClientRect();
            const mx = e.clientX - rect.left - rect.width / 2, my = e.clientY - rect.top - rect.height / 2;
            const k = Math.exp(-e.deltaY * 0.0015);
            const v = this.view;
            // Keep the point under the cursor fixed.
            v.cx += mx / v.scale - mx / (v.scale * k);
            v.cy -= my / v.scale - my / (v.scale * k);
            v.scale *= k;
            this.draw();
        }, { passive: false });
        let drag = null;
        c.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; c.setPointerCapture(e.pointerId); });
        c.addEventListener('pointermove', (e) => {
            if (!drag || !this.view) return;
            this.view.cx -= (e.clientX - drag.x) / this.view.scale;
            this.view.cy += (e.clientY - drag.y) / this.view.scale;
            drag = { x: e.clientX, y: e.clientY };
            this.draw();
        });
        c.addEventListener('pointerup', () => { drag = null; });
        c.addEventListener('dblclick', () => { if (this.bounds) { this.fit(); this.draw(); } });
    }

    savePng(name) { this.canvas.toBlob((b) => saveBlob(b, `${name}.png`)); }

    /// The whole snapshot as SVG circles (data coordinates, y flipped), with the same colours.
    saveSvg(name) {
        const { x0, x1, y0, y1 } = this.bounds;
        const parts = [`<svg xmlns="http://www.w3.org/2000/svg" viewBox="${x0} ${-y1} ${x1 - x0} ${y1 - y0}">`];
        for (let i = 0; i < this.x.length; ++i) {
            const b = Math.max(0, Math.min(BINS - 1, Math.round(((this.values[i] / this.max) + 1) / 2 * (BINS - 1))));
            parts.push(`<circle cx="${this.x[i].toFixed(4)}" cy="${(-this.y[i]).toFixed(4)}" r="${this.r[i].toFixed(4)}" fill="${PALETTE[b]}"/>`);
        }
        parts.push('</svg>');
        saveBlob(new Blob([parts.join('\n')], { type: 'image/svg+xml' }), `${name}.svg`);
    }
}
