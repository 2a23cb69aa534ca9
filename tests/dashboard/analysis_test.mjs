// The campaign page's presentation of GET /v1/campaigns/{id}/analysis (client/web/src/
// campaign_analysis.js): Table 2's cell texts ("one run") and footnote (what was done with the
// holds) from the server's counts, the Series III bins' labels and the σ21 map's cells from the
// binned curves, and the CSV columns. Every number is the server's; nothing is computed here.
// Plain node, no browser: node analysis_test.mjs
import assert from 'node:assert/strict';
import { estimateText, moduliNote, table2Columns, binLabel, binMap, binColumns, curveSeries, lineText, measureColumns, TABLE2_COLUMNS }
    from '../../client/web/src/campaign_analysis.js';

const fmt = (v, d = 4) => Number(v).toPrecision(d);

// Table 2 cells: a single sample is "one run", not "± 0 (1)"; no sample (the server's null mean) is "–".
assert.equal(estimateText({ mean: 40, se: 0, n: 1 }, fmt), '40.00 (one run)');
assert.equal(estimateText({ mean: 40, se: 2, n: 3 }, fmt), '40.00 ± 2.0 (3)');
assert.equal(estimateText({ mean: null, se: 0, n: 0 }, fmt), '–');
assert.equal(estimateText(undefined, fmt), '–');

// The footnote from the server's rows (src/reproduce/campaign_analysis.cpp's series_iv.rows).
const est = (mean, n = 1) => ({ mean: n ? mean : null, se: 0, n });
const row = (counts, cells = {}) => ({ gamma_o: 0.002, ...Object.fromEntries(TABLE2_COLUMNS.map(([k]) => [k, est(0, 0)])), ...cells,
    holds_subtracted: 0, without_hold: 0, read_as_measured: 0, ...counts });
// The dashboard test's campaign: conditions 1 and 2, no holds: none said to be subtracted.
const none = moduliNote([row({ without_hold: 1, read_as_measured: 1 }, { G_plus: est(89), B1_zero: est(-136) })], 2);
assert.doesNotMatch(none, /subtracted \(/);
assert.match(none, /1 has no hold in the campaign and is read as measured/);
assert.match(none, /one run/);
assert.match(none, /over 2 increments/);
assert.match(none, /1 increment that goes on straining them \(conditions 1, 4, 5\) is read as measured/);
// With holds: the subtraction is said, with the server's count.
const held = moduliNote([row({ holds_subtracted: 6, read_as_measured: 8 }, { G_plus: { mean: 40, se: 1, n: 2 } })], 14);
assert.match(held, /6 have the relaxation measured by their hold subtracted/);
assert.doesNotMatch(held, /no hold in the campaign/);
assert.doesNotMatch(held, /one run/);
// Rows summed over γo levels; only increments that go on straining: no hold needed or subtracted.
assert.match(moduliNote([row({ holds_subtracted: 1 }), row({ without_hold: 2 })], 3), /1 has the relaxation .* subtracted .*; 2 have no hold/);
assert.match(moduliNote([row({ read_as_measured: 1 })], 1), /no hold is subtracted/);

// Table 2's CSV: every modulus as mean, se, n, then the counts.
const t2 = table2Columns([row({ without_hold: 1 }, { G_plus: { mean: 89, se: 0, n: 1 } })]);
assert.deepEqual(Object.keys(t2).slice(0, 4), ['gamma_o', 'G_plus_mean', 'G_plus_se', 'G_plus_n']);
assert.deepEqual([t2.G_plus_mean[0], t2.B1_plus04_mean[0], t2.without_hold[0]], [89, '', 1]);

// Series III bins as the server serves them (gamma trimmed where no sample reaches it).
const bin = (p, pp, gamma, mean, count) => ({ ratio_p: p, ratio_pp: pp, samples: Math.max(...count), gamma, sigma21_mean: mean,
    sigma21_se: mean.map(() => 0.01), count });
const bins = [bin([0.1, 0.4], [-0.16, -0.054], [0, 0.001, 0.002], [0, 0.2, 0.3], [8, 8, 1]),
    bin([0.4, 1e9], [-0.16, -0.054], [0, 0.001], [0, 0.25], [8, 8])];
assert.equal(binLabel(bins[0]), '|γ′D50/γ| 0.1–0.4, γ″D50²/γ −0.16 … −0.054 (8)');
assert.equal(binLabel(bins[1]), '|γ′D50/γ| ≥ 0.4, γ″D50²/γ −0.16 … −0.054 (8)');
const map = binMap(bins);
assert.deepEqual(map.xs, [0, 0.001, 0.002]);
assert.deepEqual(map.ys, ['0.1–0.4', '≥ 0.4'], 'one shape: the rows name the |γ′/γ| range only');
assert.deepEqual(map.cells, [[0, 0, 0], [1, 0, 0.2], [2, 0, 0.3], [0, 1, 0], [1, 1, 0.25]], 'each cell the bin\'s mean at that γ');
assert.equal(binMap([bins[0], { ...bins[1], ratio_pp: [0, 0.05] }]).ys[1], '≥ 0.4; 0 … 0.05', 'shapes differ: the rows name both');
// Error bars only where more than one sample reaches the strain.
const s = curveSeries('b', bins[0]);
assert.deepEqual(s.data, [[0, 0], [0.001, 0.2], [0.002, 0.3]]);
assert.deepEqual(s.errors.map((e) => e[0]), [0, 0.001]);
const cols = binColumns(bins);
assert.equal(cols.gamma.length, 5);
assert.deepEqual(cols.ratio_p_hi, [0.4, 0.4, 0.4, 1e9, 1e9]);

// Line fits and the measures' CSV (texts with commas quoted).
assert.equal(lineText({ slope: -2, se_slope: 0.5, n: 16, r_squared: 0.25 }, fmt), 'slope -2.000 ± 0.50 (16 points, r² 0.25)');
assert.equal(lineText(null, fmt), '–');
const m = measureColumns([{ name: 'a, b', value: { mean: 1, se: 0.1, n: 2 }, why: 'no "band"' }, { name: 'fit', value: { slope: 3, se_slope: 1, n: 4 } }]);
assert.deepEqual(m.quantity, ['"a, b"', 'fit']);
assert.deepEqual([m.mean, m.se, m.n, m.note], [[1, 3], [0.1, 1], [2, 4], ['"no ""band"""', '']]);
console.log('campaign analysis presentation: ok');
