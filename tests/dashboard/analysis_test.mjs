// The page's campaign analysis (client/web/src/campaign_analysis.js) against the cases of the C++
// library it ports (tests/unit/analysis/test_incremental_moduli.cpp, test_phase_fold.cpp).
// Plain node, no browser: node analysis_test.mjs
import assert from 'node:assert/strict';
import { foldCurve, averageCurves, contourGrid, imposedIncrement, incrementalModuli, needsHold } from '../../client/web/src/campaign_analysis.js';

const near = (a, b, tol = 1e-9) => assert.ok(Math.abs(a - b) <= tol, `${a} != ${b}`);

// Table 2 of a synthetic material with known moduli: exact increments give them exactly.
function campaign(m, gammaO) {
    const s = 1e-3;
    const respond = (dg, dgp, dgpp) => (dg >= 0 ? m.Gp : m.Gm) * dg + m.B1 * dgp + (dgpp >= 0 ? m.B2p : m.B2m) * dgpp;
    return [[1, s, 0, 0], [1, -s, 0, 0], [2, 0, s, 0], [3, 0, 0, s], [3, 0, 0, -s], [4, s, 0.4 * s, 0], [5, -s, 0.4 * s, 0]]
        .map(([condition, dgamma, dgamma_p, dgamma_pp]) => ({ gamma_o: gammaO, condition, dgamma, dgamma_p, dgamma_pp, dsigma21: respond(dgamma, dgamma_p, dgamma_pp) }));
}
const rows = incrementalModuli([...campaign({ Gp: 40, Gm: 150, B1: -14, B2p: -100, B2m: -16 }, 0.01),
    ...campaign({ Gp: 90, Gm: 160, B1: -3, B2p: -50, B2m: -20 }, 0.005)]);
assert.equal(rows.length, 2);
assert.equal(rows[0].gamma_o, 0.005);  // sorted by gamma_o
const r = rows[1];
near(r.G_plus.mean, 40); near(r.G_minus.mean, 150); near(r.B1_zero.mean, -14);
near(r.B1_plus.mean, -14); near(r.B1_minus.mean, -14); near(r.B2_plus.mean, -100); near(r.B2_minus.mean, -16);
assert.equal(r.G_plus.n, 1);
assert.equal(r.G_plus.se, 0);
near(rows[0].B1_zero.mean, -3);
// No condition 1 sample: B1 at ±0.4 cannot be separated (n = 0), as in the library.
assert.equal(incrementalModuli(campaign({ Gp: 1, Gm: 1, B1: 1, B2p: 1, B2m: 1 }, 0.01).filter((x) => x.condition !== 1))[0].B1_plus.n, 0);
// Holds (test_incremental_moduli.cpp's HoldsRemoveTheRelaxation...): each seed's and condition's
// relaxation is subtracted from the increments whose reading levels stop straining (conditions 2
// and 3), not from those that go on straining them (1, 4, 5), which do not relax; a hold of
// another seed is not applied, and holds are not samples.
const relaxed = (seed, shift) => campaign({ Gp: 40, Gm: 150, B1: -14, B2p: -100, B2m: -16 }, 0.01)
    .map((x) => ({ ...x, seed, dsigma21: x.dsigma21 + (needsHold(x) ? shift * x.condition : 0) }));
const holds = (seed, shift) => [1, 2, 3, 4, 5].map((condition) =>
    ({ gamma_o: 0.01, condition, dgamma: 0, dgamma_p: 0, dgamma_pp: 0, dsigma21: shift * condition, hold: true, seed }));
const held = incrementalModuli([...relaxed(1, -0.004), ...relaxed(2, -0.003), ...holds(1, -0.004), ...holds(2, -0.003)])[0];
near(held.B2_plus.mean, -100); near(held.G_minus.mean, 150); near(held.B1_minus.mean, -14);
near(held.G_plus.mean, 40); near(held.B1_plus.mean, -14);
near(held.B1_zero.mean, -14); near(held.B2_minus.mean, -16);
assert.equal(held.G_plus.n, 2); assert.equal(held.holds_subtracted, 6); assert.equal(held.without_hold, 0);
assert.equal(held.read_as_measured, 8);
const half = incrementalModuli([...relaxed(1, -0.004), ...relaxed(2, -0.003), ...holds(1, -0.004)])[0];
assert.equal(half.holds_subtracted, 3); assert.equal(half.without_hold, 3); assert.ok(Math.abs(half.B2_plus.mean + 100) > 1);
// A mirrored campaign (γo < 0, increments and dσ21 negated) gives the same table, B1 included.
const mirrored = incrementalModuli(campaign({ Gp: 40, Gm: 150, B1: -14, B2p: -100, B2m: -16 }, 0.01)
    .map((x) => ({ ...x, gamma_o: -x.gamma_o, dgamma: -x.dgamma, dgamma_pp: -x.dgamma_pp, dsigma21: -x.dsigma21 })))[0];
near(mirrored.G_plus.mean, 40); near(mirrored.G_minus.mean, 150); near(mirrored.B1_zero.mean, -14);
near(mirrored.B1_plus.mean, -14); near(mirrored.B1_minus.mean, -14); near(mirrored.B2_plus.mean, -100);
assert.equal(mirrored.read_as_measured, 4);
assert.equal(imposedIncrement({ seed: 4, loading: { gamma_o: 0.01, condition: 3, increment: { size: 1e-4, hold: true } } }, { dsigma21: 0 }).hold, true);

// The imposed increment from a canonical spec (reproduce::imposed_increment).
const inc = (condition, extra = {}) => imposedIncrement({ loading: { gamma_o: 0.01, condition, increment: { size: 1e-3, sign: -1, ...extra } } }, { dsigma21: 0.5 });
assert.deepEqual([inc(1).dgamma, inc(2).dgamma_p, inc(3).dgamma_pp], [-1e-3, 1e-3, -1e-3]);
near(inc(4, { gradient_ratio: 0.4 }).dgamma_p, 4e-4); assert.equal(inc(5).dgamma, -1e-3);

// Folding: a negative proportional path is mirrored; the ratio is the median |γ'/γ|.
const f = foldCurve([0, -1, -2, -3], [0, 0.5, 1, 1.5], [0, -0.1, -0.2, -0.3]);
assert.deepEqual(f.gamma, [-0, 1, 2, 3]);
assert.deepEqual(f.sigma21, [-0, 0.1, 0.2, 0.3]);
near(f.ratio_p, 0.5);
// Averaging two curves of one bin on a grid; a map cell holds the mean of its points.
const g = foldCurve([0, 1, 2], [0, 1, 2], [0, 1, 2]), h2 = foldCurve([0, 1, 2], [0, 1, 2], [0, 3, 6]);
const avg = averageCurves([g, h2], [0.5, 2], [0, 1, 2]);
assert.equal(avg.length, 1);
assert.deepEqual(avg[0].mean, [0, 2, 4]);
assert.equal(avg[0].samples, 2);
const map = contourGrid([g], 2, 2);
assert.equal(map.cells.length, 2);
console.log('campaign analysis: ok');
