// The particle view: every disk of a snapshot drawn to scale on a plain Canvas 2D, coloured by a
// per-particle quantity, with wheel zoom, drag pan and disk inspection (click, or the keyboard).
// Disks are grouped into 64 colour bins and each bin is filled as one path, so 10,020 disks cost
// 64 fills, not 10,020. They are rasterised into an offscreen canvas (the view plus a margin)
// only when the data or the colouring change or a zoom/pan gesture has come to rest; each frame
// of a gesture (requestAnimationFrame) draws that raster with the gesture's transform, which
// costs one image copy whatever the number of disks.
import { h, saveBlob } from './dom.js';

const BINS = 64;
// Diverging blue–white–red for signed quantities (u1, rotation, body force); white–red for
// magnitudes (|u| of the non-affine displacement).
const STOPS = [[49, 54, 149], [116, 173, 209], [247, 247, 247], [244, 109, 67], [165, 0, 38]];
const SEQUENTIAL = STOPS.slice(2);
const MARGIN = 0.5;        // the raster extends this fraction of the view on each side
const SETTLE_MS = 140;     // a gesture at rest this long: rasterise again, sharp

function colourOf(stops, t) {
    const x = Math.max(0, Math.min(1, t)) * (stops.length - 1);
    const i = Math.min(stops.length - 2, Math.floor(x));
    const f = x - i;
    const c = stops[i].map((v, k) => Math.round(v + f * (stops[i + 1][k] - v)));
    return `rgb(${c[0]},${c[1]},${c[2]})`;
}
const PALETTES = {
    signed: Array.from({ length: BINS }, (_, i) => colourOf(STOPS, i / (BINS - 1))),
    magnitude: Array.from({ length: BINS }, (_, i) => colourOf(SEQUENTIAL, i / (BINS - 1))),
};
export const rampCss = (signed = true) => `linear-gradient(to right, ${(signed ? STOPS : SEQUENTIAL).map((c) => `rgb(${c})`).join(', ')})`;
export const binColour = (t, signed = true) => PALETTES[signed ? 'signed' : 'magnitude'][Math.max(0, Math.min(BINS - 1, Math.round((signed ? (t + 1) / 2 : t) * (BINS - 1))))];

/// A robust colour range: the 99th percentile of |v| (symmetric around 0 for signed values).
export function robustRange(values) {
    const a = Float64Array.from(values, Math.abs).sort();
    const m = a.length ? a[Math.min(a.length - 1, Math.floor(0.99 * a.length))] : 0;
    return m > 0 ? m : 1;
}

/// Void cells (the paper's microband figure): |shear ratio| over its area-weighted mean on a fixed
/// scale 0 … 4×, pale blue below the mean, white at the mean (the neutral colour), orange at 2×
/// and red at 3× (the paper's microband levels), dark red from 4×. 65 bins, so that 1×, 2× and 3×
/// are bins of their own, exactly the stops' colours.
const SHEAR_TOP = 4;
const SHEAR_STOPS = [[209, 229, 240], [247, 247, 247], [253, 174, 97], [215, 48, 39], [103, 0, 31]];
const SHEAR_BINS = 65;
export const SHEAR_PALETTE = {
    colours: Array.from({ length: SHEAR_BINS }, (_, i) => colourOf(SHEAR_STOPS, i / (SHEAR_BINS - 1))),
    /// The bin of t = ratio / mean: by its magnitude (the paper counts |ratio| > 2 and > 3).
    binOf: (t) => Math.max(0, Math.min(SHEAR_BINS - 1, Math.round(Math.abs(t) / SHEAR_TOP * (SHEAR_BINS - 1)))),
    ramp: `linear-gradient(to right, ${SHEAR_STOPS.map((c) => `rgb(${c})`).join(', ')})`,
    ticks: [[0, '0'], [0.25, '1× (mean)'], [0.5, '2×'], [0.75, '3×'], [1, '≥ 4×']],
    marks: [0.5, 0.75],
};
export const shearColour = (t) => SHEAR_PALETTE.colours[SHEAR_PALETTE.binOf(t)];

/// The colour bar under a view: the same stops as the disks, ticks at the ends and 0, and the
/// quantity with its unit as the caption; or (setScale) a palette's own ramp, ticks placed along
/// it and level marks on it.
export function colourBar() {
    const ramp = h('div.ramp');
    const lo = h('span'), mid = h('span'), hi = h('span'), caption = h('div.caption');
    const ticks = h('div.ticks', {}, lo, mid, hi);
    const el = h('div.colour-bar', { 'data-testid': 'colour-bar' }, ramp, ticks, caption);
    return { el, set(max, label, units, signed = true) {
        ramp.style.background = rampCss(signed);
        lo.textContent = signed ? `−${max.toPrecision(3)}` : '0';
        mid.textContent = signed ? '0' : `${(max / 2).toPrecision(3)}`;
        hi.textContent = `+${max.toPrecision(3)}`;
        caption.textContent = units && units !== '1' ? `${label} (${units})` : label;
    }, setScale(palette, text) {
        ramp.style.background = palette.ramp;
        ramp.replaceChildren(...(palette.marks || []).map((at) => h('span.mark', { style: { left: `${100 * at}%` } })));
        ticks.classList.add('placed');
        ticks.replaceChildren(...palette.ticks.map(([at, t]) => h('span', { style: { left: `${100 * at}%` } }, t)));
        caption.textContent = text;
    } };
}

export class ParticleView {
    constructor() {
        this.canvas = h('canvas', { 'data-testid': 'particles', role: 'img', tabIndex: 0,
            'aria-label': 'particles of the snapshot' });
        this.raster = document.createElement('canvas');   // offscreen: the disks, drawn once
        this.legend = h('div.legend');
        this.bar = colourBar();
        this.colourBar = this.bar.el;
        this.el = h('div.particles', {}, this.canvas);
        this.view = null;        // {cx, cy, scale}: data centre and pixels per D50
        this.rasterView = null;  // the view the raster was drawn for
        this.selected = -1;
        this.onselect = null;    // (index) => void
        this.drawMs = 0;
        this.frames = 0;
        this.installHandlers();
    }

    /// x, y, r: arrays (D50); values: the colouring quantity (same length), its label and
    /// units; signed: a diverging map around 0 (else 0 … max); cell: {l1, l2, offset} of the
    /// periodic cell (D50) to outline, or null.
    setData({ x, y, r, values, label, units = '', cell = null, signed = true }) {
        this.x = x; this.y = y; this.r = r;
        this.cell = cell;
        this.values = values;
        this.label = label;
        this.signed = signed;
        this.max = robustRange(values);
        let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
        for (let i = 0; i < x.length; ++i) {
            x0 = Math.min(x0, x[i] - r[i]); x1 = Math.max(x1, x[i] + r[i]);
            y0 = Math.min(y0, y[i] - r[i]); y1 = Math.max(y1, y[i] + r[i]);
        }
        this.bounds = { x0, x1, y0, y1 };
        if (this.selected >= x.length) this.selected = -1;
        if (!this.view) this.fit();
        this.bar.set(this.max, label, units, signed);
        this.canvas.setAttribute('aria-label', `${x.length} disks coloured by ${label}; click a disk, or use the arrow keys, to inspect it`);
        this.legend.textContent = `${x.length} disks · colour: ${label}, range ${signed ? '±' : '0 … '}${this.max.toPrecision(3)} (99th percentile of |value|)${cell ? ' · dashed: the periodic cell' : ''} · wheel or +/−: zoom, drag: pan, double-click or 0: fit, click or arrow keys: inspect a disk`;
        return this.draw();
    }

    fit() {
        const { x0, x1, y0, y1 } = this.bounds;
        const w = this.canvas.clientWidth || 800, hgt = this.canvas.clientHeight || 560;
        this.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale: 0.95 * Math.min(w / (x1 - x0), hgt / (y1 - y0)) };
    }

    binOf(v) {
        const t = v / this.max;
        return Math.max(0, Math.min(BINS - 1, Math.round((this.signed ? (t + 1) / 2 : t) * (BINS - 1))));
    }

    /// Rasterises the disks for the current view and shows them; returns the time (ms).
    draw() {
        const ms = this.rasterise();
        this.composite();
        return ms;
    }

    size() {
        const c = this.canvas;
        const dpr = window.devicePixelRatio || 1;
        const w = c.clientWidth || 800, hgt = c.clientHeight || 560;
        if (c.width !== Math.round(w * dpr) || c.height !== Math.round(hgt * dpr)) {
            c.width = Math.round(w * dpr); c.height = Math.round(hgt * dpr);
        }
        return { w, hgt, dpr };
    }

    /// The disks inside the view and its margin, into the offscreen raster, at the view's scale.
    rasterise() {
        clearTimeout(this.settle);
        this.settle = null;
        const t0 = performance.now();
        const { w, hgt, dpr } = this.size();
        const W = Math.round(w * (1 + 2 * MARGIN)), H = Math.round(hgt * (1 + 2 * MARGIN));
        const R = this.raster;
        if (R.width !== Math.round(W * dpr) || R.height !== Math.round(H * dpr)) {
            R.width = Math.round(W * dpr); R.height = Math.round(H * dpr);
        }
        const g = R.getContext('2d');
        g.setTransform(dpr, 0, 0, dpr, 0, 0);
        g.clearRect(0, 0, W, H);
        this.rasterView = this.x ? { ...this.view, W, H } : null;
        if (!this.x) return 0;
        const { cx, cy, scale } = this.view;
        // Screen y grows downwards; x2 (height) grows upwards.
        const ox = W / 2 - cx * scale, oy = H / 2 + cy * scale;
        const bins = Array.from({ length: BINS }, () => new Path2D());
        const { x, y, r, values } = this;
        for (let i = 0; i < x.length; ++i) {
            const px = ox + x[i] * scale, py = oy - y[i] * scale, pr = r[i] * scale;
            if (px + pr < 0 || px - pr > W || py + pr < 0 || py - pr > H) continue;
            const b = this.binOf(values[i]);
            bins[b].moveTo(px + pr, py);
            bins[b].arc(px, py, pr, 0, 2 * Math.PI);
        }
        const palette = PALETTES[this.signed ? 'signed' : 'magnitude'];
        for (let b = 0; b < BINS; ++b) {
            g.fillStyle = palette[b];
            g.fill(bins[b]);
        }
        // Outlines only when disks are large enough to show them.
        if (scale > 6) {
            g.strokeStyle = 'rgba(0,0,0,.35)';
            g.lineWidth = 0.5;
            for (const p of bins) g.stroke(p);
        }
        this.drawMs = performance.now() - t0;
        const c = this.canvas;
        c.dataset.drawMs = this.drawMs.toFixed(1);
        c.dataset.disks = String(x.length);
        c.dataset.draws = String(Number(c.dataset.draws || 0) + 1);  // lets tests and benches wait for a draw
        return this.drawMs;
    }

    /// One frame: the raster moved and scaled from its view to the current one, then the cell
    /// outline and the selected disk as vectors (cheap: a handful of paths).
    composite() {
        const t0 = performance.now();
        const { w, hgt, dpr } = this.size();
        const g = this.canvas.getContext('2d');
        g.setTransform(dpr, 0, 0, dpr, 0, 0);
        g.fillStyle = '#fff';
        g.fillRect(0, 0, w, hgt);
        const rv = this.rasterView;
        if (!this.x || !rv) return;
        const v = this.view;
        const k = v.scale / rv.scale;
        const dx = w / 2 - (rv.W / 2) * k + (rv.cx - v.cx) * v.scale;
        const dy = hgt / 2 - (rv.H / 2) * k - (rv.cy - v.cy) * v.scale;
        g.imageSmoothingEnabled = true;
        g.drawImage(this.raster, dx, dy, rv.W * k, rv.H * k);
        const sx = (a) => w / 2 + (a - v.cx) * v.scale, sy = (a) => hgt / 2 - (a - v.cy) * v.scale;
        if (this.cell) this.outlineCell(g, sx, sy);
        if (this.selected >= 0) {
            const i = this.selected, pr = Math.max(3, this.r[i] * v.scale);
            g.save();
            g.lineWidth = 3; g.strokeStyle = '#fff';
            g.beginPath(); g.arc(sx(this.x[i]), sy(this.y[i]), pr + 1.5, 0, 2 * Math.PI); g.stroke();
            g.lineWidth = 1.5; g.strokeStyle = '#000';
            g.beginPath(); g.arc(sx(this.x[i]), sy(this.y[i]), pr + 1.5, 0, 2 * Math.PI); g.stroke();
            g.restore();
        }
        const c = this.canvas;
        this.frames += 1;
        c.dataset.frames = String(this.frames);
        c.dataset.frameMs = (performance.now() - t0).toFixed(2);
        c.dataset.view = JSON.stringify({ cx: v.cx, cy: v.cy, scale: v.scale, w, h: hgt });
    }

    /// A frame at the next animation frame (one per frame however many events arrive), and a
    /// sharp raster once the gesture rests.
    requestFrame({ settle = true } = {}) {
        if (!this.pending) {
            this.pending = requestAnimationFrame(() => { this.pending = 0; this.composite(); });
        }
        if (settle) {
            clearTimeout(this.settle);
            this.settle = setTimeout(() => { this.settle = null; this.draw(); }, SETTLE_MS);
        }
    }

    /// Zoom by k about the screen point (mx, my) measured from the canvas centre.
    zoom(k, mx = 0, my = 0) {
        const v = this.view;
        v.cx += mx / v.scale - mx / (v.scale * k);
        v.cy -= my / v.scale - my / (v.scale * k);
        v.scale *= k;
        this.requestFrame();
    }

    /// The disk under the canvas point (px, py) (CSS pixels from its top-left), or −1.
    diskAt(px, py) {
        if (!this.x || !this.view) return -1;
        const { w, hgt } = this.size();
        const v = this.view;
        const X = v.cx + (px - w / 2) / v.scale, Y = v.cy - (py - hgt / 2) / v.scale;
        let best = -1, bd = Infinity;
        for (let i = 0; i < this.x.length; ++i) {
            const dx = this.x[i] - X, dy = this.y[i] - Y, d = dx * dx + dy * dy;
            if (d <= this.r[i] * this.r[i] && d < bd) { bd = d; best = i; }
        }
        return best;
    }

    select(i) {
        this.selected = Number.isInteger(i) && i >= 0 && this.x && i < this.x.length ? i : -1;
        this.canvas.dataset.selected = String(this.selected);
        this.requestFrame({ settle: false });
        if (this.onselect) this.onselect(this.selected);
    }

    /// From the selected disk (or the view's centre) to the nearest disk in a direction.
    step(dirX, dirY) {
        if (!this.x) return;
        const from = this.selected >= 0 ? [this.x[this.selected], this.y[this.selected]] : [this.view.cx, this.view.cy];
        let best = -1, bd = Infinity;
        for (let i = 0; i < this.x.length; ++i) {
            if (i === this.selected) continue;
            const dx = this.x[i] - from[0], dy = this.y[i] - from[1];
            const along = dx * dirX + dy * dirY;
            if (this.selected >= 0 && along <= 0.5 * Math.hypot(dx, dy)) continue;  // a 60° cone ahead
            const d = dx * dx + dy * dy;
            if (d < bd) { bd = d; best = i; }
        }
        if (best < 0) return;
        this.select(best);
        // Keep the selected disk in view.
        const { w, hgt } = this.size();
        const v = this.view, px = (this.x[best] - v.cx) * v.scale, py = (this.y[best] - v.cy) * v.scale;
        if (Math.abs(px) > 0.45 * w || Math.abs(py) > 0.45 * hgt) { v.cx = this.x[best]; v.cy = this.y[best]; this.requestFrame(); }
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
            // Keep the point under the cursor fixed.
            this.zoom(Math.exp(-e.deltaY * 0.0015), e.clientX - rect.left - rect.width / 2, e.clientY - rect.top - rect.height / 2);
        }, { passive: false });
        let drag = null;
        c.addEventListener('pointerdown', (e) => {
            drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY };
            c.setPointerCapture(e.pointerId);
        });
        c.addEventListener('pointermove', (e) => {
            if (!drag || !this.view) return;
            this.view.cx -= (e.clientX - drag.x) / this.view.scale;
            this.view.cy += (e.clientY - drag.y) / this.view.scale;
            drag.x = e.clientX; drag.y = e.clientY;
            this.requestFrame();
        });
        c.addEventListener('pointerup', (e) => {
            // A click (no drag): inspect the disk under it.
            if (drag && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 4) {
                const rect = c.getBoundingClientRect();
                this.select(this.diskAt(e.clientX - rect.left, e.clientY - rect.top));
            }
            drag = null;
        });
        c.addEventListener('dblclick', () => { if (this.bounds) { this.fit(); this.draw(); } });
        c.addEventListener('keydown', (e) => {
            if (!this.view) return;
            const dirs = { ArrowRight: [1, 0], ArrowLeft: [-1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
            if (dirs[e.key]) this.step(...dirs[e.key]);
            else if (e.key === '+' || e.key === '=') this.zoom(1.25);
            else if (e.key === '-') this.zoom(0.8);
            else if (e.key === '0') { this.fit(); this.draw(); }
            else if (e.key === 'Enter') { if (this.selected < 0) this.step(0, 0); else this.select(this.selected); }
            else if (e.key === 'Escape') this.select(-1);
            else return;
            e.preventDefault();
        });
    }

    savePng(name) { this.canvas.toBlob((b) => saveBlob(b, `${name}.png`)); }

    /// The whole snapshot as SVG circles (data coordinates, y flipped), with the same colours.
    saveSvg(name) {
        const { x0, x1, y0, y1 } = this.bounds;
        const palette = PALETTES[this.signed ? 'signed' : 'magnitude'];
        const parts = [`<svg xmlns="http://www.w3.org/2000/svg" viewBox="${x0} ${-y1} ${x1 - x0} ${y1 - y0}">`];
        for (let i = 0; i < this.x.length; ++i) {
            parts.push(`<circle cx="${this.x[i].toFixed(4)}" cy="${(-this.y[i]).toFixed(4)}" r="${this.r[i].toFixed(4)}" fill="${palette[this.binOf(this.values[i])]}"/>`);
        }
        parts.push('</svg>');
        saveBlob(new Blob([parts.join('\n')], { type: 'image/svg+xml' }), `${name}.svg`);
    }
}

/// Polygons (void cells) filled by value on a plain canvas, fitted to the view: one path per
/// colour bin of `palette` ({colours, binOf(value), ramp, ticks}), cell edges in grey, the
/// periodic cell dashed.
export class PolygonView {
    constructor(label = 'void cells') {
        this.canvas = h('canvas', { 'data-testid': 'void-canvas', role: 'img', 'aria-label': label });
        this.bar = colourBar();
        this.colourBar = this.bar.el;
        this.legend = h('div.legend');
        this.el = h('div.particles', {}, this.canvas);
        this.canvas.polygonView = this;  // tests read where a cell is drawn (centreOf)
        new ResizeObserver(() => { if (this.polys) this.draw(); }).observe(this.canvas);
    }

    /// Where polygon k's area centroid was last drawn (CSS px from the canvas' corner), or null.
    centreOf(k) {
        const p = this.polys?.[k];
        if (!p || !this.toScreen) return null;
        let a = 0, x = 0, y = 0;
        for (let i = 0; i < p.length; ++i) {
            const [x0, y0] = p[i], [x1, y1] = p[(i + 1) % p.length];
            const c = x0 * y1 - x1 * y0;
            a += c; x += (x0 + x1) * c; y += (y0 + y1) * c;
        }
        return this.toScreen(x / (3 * a), y / (3 * a));
    }

    /// values: one per polygon (null polygons are skipped), coloured by palette.binOf(value);
    /// caption: what the colour bar shows.
    setData({ polys, values, label, caption, palette, cell = null }) {
        this.polys = polys; this.values = values; this.cell = cell; this.palette = palette;
        this.bar.setScale(palette, caption);
        const n = polys.filter(Boolean).length;
        this.canvas.setAttribute('aria-label', `${n} void cells coloured by ${label}`);
        this.canvas.dataset.cells = String(n);
        return this.draw();
    }

    draw() {
        const t0 = performance.now();
        const c = this.canvas, dpr = window.devicePixelRatio || 1;
        const w = c.clientWidth || 800, hgt = c.clientHeight || 560;
        c.width = Math.round(w * dpr); c.height = Math.round(hgt * dpr);
        const g = c.getContext('2d');
        g.setTransform(dpr, 0, 0, dpr, 0, 0);
        g.fillStyle = '#fff';
        g.fillRect(0, 0, w, hgt);
        let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
        for (const p of this.polys) if (p) for (const [a, b] of p) { x0 = Math.min(x0, a); x1 = Math.max(x1, a); y0 = Math.min(y0, b); y1 = Math.max(y1, b); }
        if (!(x1 > x0)) return 0;
        const scale = 0.95 * Math.min(w / (x1 - x0), hgt / (y1 - y0));
        const sx = (a) => w / 2 + (a - (x0 + x1) / 2) * scale, sy = (b) => hgt / 2 - (b - (y0 + y1) / 2) * scale;
        this.toScreen = (a, b) => [sx(a), sy(b)];
        c.dataset.view = JSON.stringify({ cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale, w, h: hgt });
        const { colours, binOf } = this.palette;
        const bins = colours.map(() => new Path2D());
        const edges = new Path2D();
        this.polys.forEach((p, k) => {
            if (!p) return;
            const b = binOf(this.values[k]);
            for (const path of [bins[b], edges]) {
                path.moveTo(sx(p[0][0]), sy(p[0][1]));
                for (let q = 1; q < p.length; ++q) path.lineTo(sx(p[q][0]), sy(p[q][1]));
                path.closePath();
            }
        });
        bins.forEach((path, b) => { g.fillStyle = colours[b]; g.fill(path); });
        g.strokeStyle = 'rgba(0,0,0,.3)';
        g.lineWidth = 0.5;
        g.stroke(edges);
        if (this.cell) ParticleView.prototype.outlineCell.call(this, g, sx, sy);
        c.dataset.draws = String(Number(c.dataset.draws || 0) + 1);
        return performance.now() - t0;
    }

    savePng(name) { this.canvas.toBlob((b) => saveBlob(b, `${name}.png`)); }
}
