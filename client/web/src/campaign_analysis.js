// Presentation of GET /v1/campaigns/{id}/analysis (src/reproduce/campaign_analysis.cpp computes
// it): labels of the Series III bins, the σ21 map's cells from the binned curves, the texts of
// Table 2's cells and its footnote, and the CSV columns of each panel. Nothing is computed from
// the runs here; every number comes from the server's document.

/// Table 2's columns: the server's key and the header (paper Table 2: G±, B1 at dγ = 0 and ±0.4,
/// B2±).
export const TABLE2_COLUMNS = [['G_plus', 'G+ (p0)'], ['G_minus', 'G− (p0)'], ['B1_zero', 'B1, dγ=0 (D50 p0)'],
    ['B1_plus04', 'B1, +0.4'], ['B1_minus04', 'B1, −0.4'], ['B2_plus', 'B2+ (D50² p0)'], ['B2_minus', 'B2−']];

/// A Table 2 cell (or any {mean, se, n}): "mean ± se (n)"; a single sample has no standard
/// error, so "mean (one run)"; no sample (mean null) is "–".
export function estimateText(e, fmt = (v, d = 4) => Number(v).toPrecision(d)) {
    if (!e || !e.n || e.mean === null || e.mean === undefined) return '–';
    if (e.n === 1) return `${fmt(e.mean)} (one run)`;
    return `${fmt(e.mean)} ± ${fmt(e.se, 2)} (${e.n})`;
}

/// The footnote of Table 2: what was done to the increments, from the server's counts per row
/// (holds_subtracted, without_hold: needed a hold but the campaign has none, read_as_measured),
/// so that it never claims a subtraction that did not happen.
export function moduliNote(rows, increments) {
    const sum = (k) => rows.reduce((a, r) => a + (r[k] || 0), 0);
    const held = sum('holds_subtracted'), without = sum('without_hold'), measured = sum('read_as_measured');
    const cells = rows.some((r) => TABLE2_COLUMNS.some(([k]) => r[k]?.n === 1));
    const parts = [`Each cell: mean ± standard error (samples) over ${increments} increment${increments === 1 ? '' : 's'}${cells ? '; "one run": a single sample, no standard error' : ''}.`];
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

/// Table 2 as CSV columns: γo, then mean, se, n of every modulus, then the row's counts.
export function table2Columns(rows) {
    const cols = { gamma_o: rows.map((r) => r.gamma_o) };
    for (const [k] of TABLE2_COLUMNS) {
        cols[`${k}_mean`] = rows.map((r) => r[k]?.mean ?? '');
        cols[`${k}_se`] = rows.map((r) => r[k]?.se ?? '');
        cols[`${k}_n`] = rows.map((r) => r[k]?.n ?? 0);
    }
    for (const k of ['holds_subtracted', 'without_hold', 'read_as_measured']) cols[k] = rows.map((r) => r[k] ?? 0);
    return cols;
}

const short = (v) => String(Number(v.toPrecision(2))).replace('-', '−');
// The server's last |γ′D50/γ| edge stands for ∞ (1e9).
const OPEN_END = 1e6;

/// A |γ′D50/γ| range: "0.1–0.4", or "≥ 0.4" for the open last bin.
export const ratioPText = ([lo, hi]) => (hi >= OPEN_END ? `≥ ${short(lo)}` : `${short(lo)}–${short(hi)}`);
/// A γ″D50²/γ range.
export const ratioPPText = ([lo, hi]) => `${short(lo)} … ${short(hi)}`;

/// The legend of a Series III bin: both ranges and its samples.
export const binLabel = (b) => `|γ′D50/γ| ${ratioPText(b.ratio_p)}, γ″D50²/γ ${ratioPPText(b.ratio_pp)} (${b.samples})`;

/// The σ21/p0 map from the binned curves: x the strain grid (the union of the bins' γ), y one
/// row per bin (a proportional path, |γ′| ≈ ratio · γ, of the γ–|γ′| plane), each cell that bin's
/// mean at that γ. The rows name the γ″ range only where the bins' ranges differ.
export function binMap(bins) {
    const gammas = [...new Set(bins.flatMap((b) => b.gamma))].sort((a, b) => a - b);
    const at = new Map(gammas.map((g, i) => [g, i]));
    const shapes = new Set(bins.map((b) => ratioPPText(b.ratio_pp)));
    const ys = bins.map((b) => (shapes.size > 1 ? `${ratioPText(b.ratio_p)}; ${ratioPPText(b.ratio_pp)}` : ratioPText(b.ratio_p)));
    const cells = bins.flatMap((b, j) => b.gamma.map((g, i) => [at.get(g), j, b.sigma21_mean[i]]).filter((c) => Number.isFinite(c[2])));
    return { xs: gammas.map((g) => Number(g.toPrecision(3))), ys, cells, gammas, shapes: shapes.size };
}

/// The binned curves as CSV columns, one line per bin and strain (as `demlab analyze` writes them).
export function binColumns(bins) {
    const cols = { ratio_p_lo: [], ratio_p_hi: [], ratio_pp_lo: [], ratio_pp_hi: [], samples: [], gamma: [], sigma21_mean: [], sigma21_se: [], count: [] };
    for (const b of bins) {
        b.gamma.forEach((g, i) => {
            cols.ratio_p_lo.push(b.ratio_p[0]); cols.ratio_p_hi.push(b.ratio_p[1]);
            cols.ratio_pp_lo.push(b.ratio_pp[0]); cols.ratio_pp_hi.push(b.ratio_pp[1]);
            cols.samples.push(b.samples); cols.gamma.push(g);
            cols.sigma21_mean.push(b.sigma21_mean[i]); cols.sigma21_se.push(b.sigma21_se[i]); cols.count.push(b.count[i]);
        });
    }
    return cols;
}

/// A mean curve {gamma, sigma21_mean, sigma21_se, count} as a line series with standard-error
/// bars where more than one sample reaches that strain.
export function curveSeries(name, c) {
    const idx = c.gamma.map((_, i) => i).filter((i) => Number.isFinite(c.sigma21_mean[i]));
    return { name, data: idx.map((i) => [c.gamma[i], c.sigma21_mean[i]]),
        errors: idx.filter((i) => c.count[i] > 1).map((i) => [c.gamma[i], c.sigma21_mean[i] - c.sigma21_se[i], c.sigma21_mean[i] + c.sigma21_se[i]]) };
}

/// A line fit of the document ({slope, se_slope, n, r_squared}) as text.
export function lineText(f, fmt = (v, d = 4) => Number(v).toPrecision(d)) {
    if (!f) return '–';
    return `slope ${fmt(f.slope)} ± ${fmt(f.se_slope, 2)} (${f.n} points, r² ${fmt(f.r_squared, 2)})`;
}

/// A text field of a CSV line (quoted where it holds a comma or a quote).
const csvText = (t) => (/[",\n]/.test(t) ? `"${t.replace(/"/g, '""')}"` : t);

/// The measures table of a series as CSV columns (quantity, unit, mean, se, n, note).
export function measureColumns(rows) {
    return { quantity: rows.map((r) => csvText(r.name)), unit: rows.map((r) => csvText(r.unit || '')),
        mean: rows.map((r) => r.value?.mean ?? r.value?.slope ?? r.value?.r ?? ''), se: rows.map((r) => r.value?.se ?? r.value?.se_slope ?? ''),
        n: rows.map((r) => r.value?.n ?? ''), note: rows.map((r) => csvText(r.why || '')) };
}
