// Campaign analysis computed in the page from the slice endpoints (no campaign-analysis endpoint
// exists). These are JavaScript ports of src/analysis/phase_fold.cpp (Series III: fold, bin by
// gradient ratio, average on a strain grid) and src/analysis/incremental_moduli.cpp (Series IV
// Table 2) and follow their rules; the C++ library stays the reference (demlab analyze).

/// Folds one slice's history onto γ >= 0, γ' >= 0 (phase_fold.hpp): the sign of γ at the end
/// decides; ratio_p = median |γ'/γ| over the points with |γ| > minGamma.
export function foldCurve(gamma, gammaP, sigma21, minGamma = 1e-6) {
    const s = Math.sign(gamma[gamma.length - 1]) || 1;
    const ratios = [];
    const g = [], sig = [], gp = [];
    for (let i = 0; i < gamma.length; ++i) {
        g.push(s * gamma[i]);
        sig.push(s * sigma21[i]);
        gp.push(Math.abs(gammaP[i]));
        if (Math.abs(gamma[i]) > minGamma) ratios.push(Math.abs(gammaP[i] / gamma[i]));
    }
    ratios.sort((a, b) => a - b);
    const ratio = ratios.length ? ratios[Math.floor(ratios.length / 2)] : NaN;
    return { ratio_p: ratio, gamma: g, gamma_p: gp, sigma21: sig };
}

function interp(xs, ys, x) {
    if (x < xs[0] || x > xs[xs.length - 1]) return NaN;
    let i = 1;
    while (i < xs.length && xs[i] < x) ++i;
    if (i >= xs.length) return ys[ys.length - 1];
    const t = xs[i] === xs[i - 1] ? 0 : (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return ys[i - 1] + t * (ys[i] - ys[i - 1]);
}

/// Mean curve (and standard error) of the curves in each ratio bin [edges[k], edges[k+1]).
export function averageCurves(curves, edges, grid, maxSamples = 128) {
    const out = [];
    for (let k = 0; k + 1 < edges.length; ++k) {
        const mine = curves.filter((c) => c.ratio_p >= edges[k] && c.ratio_p < edges[k + 1] && c.gamma.length > 1).slice(0, maxSamples);
        if (!mine.length) continue;
        const mean = [], se = [], count = [];
        for (const x of grid) {
            const v = mine.map((c) => interp(c.gamma, c.sigma21, x)).filter(Number.isFinite);
            const m = v.reduce((a, b) => a + b, 0) / (v.length || 1);
            const sd = v.length > 1 ? Math.sqrt(v.reduce((a, b) => a + (b - m) ** 2, 0) / (v.length - 1)) : 0;
            mean.push(v.length ? m : NaN); se.push(sd / Math.sqrt(v.length || 1)); count.push(v.length);
        }
        out.push({ lo: edges[k], hi: edges[k + 1], samples: mine.length, gamma: grid, mean, se, count });
    }
    return out;
}

/// Mean σ21 of all folded points in each cell of an nx × ny grid over γ–|γ'|.
export function contourGrid(curves, nx, ny) {
    // About 4 points per cell on average, between 4 × 4 and 24 × 24 cells.
    const points = curves.reduce((a, c) => a + c.gamma.length, 0);
    nx = ny = nx || Math.max(4, Math.min(24, Math.round(Math.sqrt(points / 4))));
    let gmax = 0, pmax = 0;
    for (const c of curves) for (let i = 0; i < c.gamma.length; ++i) { gmax = Math.max(gmax, c.gamma[i]); pmax = Math.max(pmax, c.gamma_p[i]); }
    gmax = gmax || 1; pmax = pmax || 1;
    const sum = new Float64Array(nx * ny), n = new Uint32Array(nx * ny);
    for (const c of curves) {
        for (let i = 0; i < c.gamma.length; ++i) {
            if (c.gamma[i] < 0) continue;
            const a = Math.min(nx - 1, Math.floor(c.gamma[i] / gmax * nx)), b = Math.min(ny - 1, Math.floor(c.gamma_p[i] / pmax * ny));
            sum[b * nx + a] += c.sigma21[i]; n[b * nx + a] += 1;
        }
    }
    const cells = [];
    for (let b = 0; b < ny; ++b) for (let a = 0; a < nx; ++a) if (n[b * nx + a]) cells.push([a, b, sum[b * nx + a] / n[b * nx + a]]);
    const centre = (k, m, max) => ((k + 0.5) * max / m).toPrecision(3);
    return { cells, xs: Array.from({ length: nx }, (_, k) => centre(k, nx, gmax)), ys: Array.from({ length: ny }, (_, k) => centre(k, ny, pmax)) };
}

/// The imposed increment of a Series IV run from its canonical spec (reproduce::imposed_increment).
export function imposedIncrement(spec, summary) {
    const l = spec.loading, inc = l.increment || {};
    const size = inc.size ?? 0, ratio = inc.gradient_ratio ?? 0.4, sign = inc.sign ?? 1;
    const x = { gamma_o: l.gamma_o, condition: l.condition, dgamma: 0, dgamma_p: 0, dgamma_pp: 0, dsigma21: summary.dsigma21,
        hold: inc.hold === true, seed: spec.seed ?? 0 };
    if (x.condition === 1) x.dgamma = sign * size;
    else if (x.condition === 2) x.dgamma_p = size;
    else if (x.condition === 3) x.dgamma_pp = sign * size;
    else if (x.condition === 4) { x.dgamma = size; x.dgamma_p = ratio * size; }
    else if (x.condition === 5) { x.dgamma = -size; x.dgamma_p = ratio * size; }
    return x;
}

function estimate(v) {
    const n = v.length;
    if (!n) return { mean: NaN, se: 0, n: 0 };
    const m = v.reduce((a, b) => a + b, 0) / n;
    const se = n > 1 ? Math.sqrt(v.reduce((a, b) => a + (b - m) ** 2, 0) / (n - 1) / n) : 0;
    return { mean: m, se, n };
}

const direction = (s) => (s.gamma_o < 0 ? -1 : 1);

/// An increment whose reading levels stop straining (dγ = 0: conditions 2 and 3) holds the relaxation
/// of the state at rest, which its hold measures; the others (1, 4, 5) are read as measured.
export const needsHold = (s) => s.dgamma === 0;

function separateB1(s, G) {
    if (!s.length || !G.n) return estimate([]);
    const e = estimate(s.map((p) => direction(p) * (p.dsigma21 - G.mean * p.dgamma) / p.dgamma_p));
    const lever = s.reduce((a, p) => a + direction(p) * p.dgamma / p.dgamma_p, 0) / s.length;
    e.se = Math.hypot(e.se, lever * G.se);
    return e;
}

/// Table 2 rows (incremental_moduli.hpp): G± (condition 1), B1 (2; 4 and 5 after G±), B2± (3);
/// each increment whose reading levels stop straining less the relaxation of its hold (same seed,
/// γo and condition) where one is given; B1 is taken in the stage's direction.
export function incrementalModuli(all) {
    const same = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b));
    const levels = [];
    for (const s of all) if (!levels.some((g) => same(g, s.gamma_o))) levels.push(s.gamma_o);
    levels.sort((a, b) => a - b);
    const samples = all.filter((s) => !s.hold).map((s) => {
        if (!needsHold(s)) return { ...s, reading: 'measured' };
        const h = all.find((x) => x.hold && x.seed === s.seed && x.condition === s.condition && same(x.gamma_o, s.gamma_o));
        return { ...s, dsigma21: h ? s.dsigma21 - h.dsigma21 : s.dsigma21, reading: h ? 'held' : 'without' };
    });
    return levels.map((g) => {
        const gp = [], gm = [], b1 = [], b2p = [], b2m = [], c4 = [], c5 = [];
        const count = { held: 0, without: 0, measured: 0 };
        for (const s of samples.filter((x) => same(x.gamma_o, g))) {
            ++count[s.reading];
            const dir = direction(s);
            if (s.condition === 1) (dir * s.dgamma > 0 ? gp : gm).push(s.dsigma21 / s.dgamma);
            else if (s.condition === 2) b1.push(dir * s.dsigma21 / s.dgamma_p);
            else if (s.condition === 3) (dir * s.dgamma_pp > 0 ? b2p : b2m).push(s.dsigma21 / s.dgamma_pp);
            else if (s.condition === 4) c4.push(s);
            else if (s.condition === 5) c5.push(s);
        }
        const G_plus = estimate(gp), G_minus = estimate(gm);
        return { gamma_o: g, G_plus, G_minus, B1_zero: estimate(b1), B1_plus: separateB1(c4, G_plus),
            B1_minus: separateB1(c5, G_minus), B2_plus: estimate(b2p), B2_minus: estimate(b2m),
            holds_subtracted: count.held, without_hold: count.without, read_as_measured: count.measured };
    });
}

/// A Table 2 cell: "mean ± se (n)"; a single sample has no standard error, so "mean (one run)".
export function estimateText(e, fmt = (v, d = 4) => Number(v).toPrecision(d)) {
    if (!e || !e.n) return '–';
    if (e.n === 1) return `${fmt(e.mean)} (one run)`;
    return `${fmt(e.mean)} ± ${fmt(e.se, 2)} (${e.n})`;
}

/// The footnote of Table 2: what was done to the increments, from the counts of
/// incrementalModuli's rows (holds subtracted, increments that needed a hold but had none, read
/// as measured), so that it never claims a subtraction that did not happen.
export function moduliNote(rows, increments, skipped = 0) {
    const sum = (k) => rows.reduce((a, r) => a + (r[k] || 0), 0);
    const held = sum('holds_subtracted'), without = sum('without_hold'), measured = sum('read_as_measured');
    const cells = rows.some((r) => ['G_plus', 'G_minus', 'B1_zero', 'B1_plus', 'B1_minus', 'B2_plus', 'B2_minus'].some((k) => r[k]?.n === 1));
    const parts = [`Each cell: mean ± standard error (samples) over ${increments} increment${increments === 1 ? '' : 's'}${cells ? '; "one run": a single sample, no standard error' : ''}${skipped ? `; ${skipped} without dσ21 left out` : ''}.`];
    const one = (n, a, b) => (n === 1 ? a : b);
    if (held + without) {
        const what = [];
        if (held) what.push(`${held} ${one(held, 'has', 'have')} the relaxation measured by ${one(held, 'its', 'their')} hold subtracted (same seed, γo and condition)`);
        if (without) what.push(`${without} ${one(without, 'has', 'have')} no hold in the campaign and ${one(without, 'is', 'are')} read as measured, relaxation included`);
        parts.push(`Of the increments whose reading levels stop straining (dγ = 0: conditions 2, 3), ${what.join('; ')}.`);
    } else {
        parts.push('No increment stops straining its reading levels (conditions 2, 3), so no hold is subtracted.');
    }
    if (measured) parts.push(`${measured} ${one(measured, 'increment that goes', 'increments that go')} on straining them (conditions 1, 4, 5) ${one(measured, 'is', 'are')} read as measured.`);
    return parts.join(' ');
}
