// The particle view's geometry (client/web/src/particle_math.js: nearest images in the sheared
// cell, contacts from overlaps, the non-affine displacement, void-cell polygons and their areas)
// and the void cells' palette (particles.js: the shear ratio against its mean).
// Plain node, no browser: node geometry_test.mjs
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { nearestImage, contactsOf, nonAffine, deformation, lessMean, voidPolygons, inferOffset, polygonArea, areaWeightedMean } from '../../client/web/src/particle_math.js';
import { shearColour, SHEAR_PALETTE } from '../../client/web/src/particles.js';

const near = (a, b, tol = 1e-9, what = '') => assert.ok(Math.abs(a - b) <= tol, `${what} ${a} != ${b}`);
let seed = 7;
const rand = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);

// A sheared cell: A = 0.3 (offset 0.3 l2, reduced into [−l1/2, l1/2]), l2 grown by 1 %.
const ref = { l1: 20, l2: 30, A: 0, offset: 0 };
const A = 0.3, l2 = 30.3, shift = A * l2;
const cell = { l1: 20, l2, A, offset: shift - Math.round(shift / 20) * 20 };

// Nearest image: a separation across the sheared seam is the short one.
{
    const [dx, dy] = nearestImage(0.5 + cell.offset, 0.2 - l2 + l2, cell);  // plain short vector
    near(Math.hypot(dx, dy), Math.hypot(0.5 + cell.offset, 0.2));
    // Upper disk at the top seam, lower at the bottom, 0.4 apart through the seam.
    const [ex, ey] = nearestImage(cell.offset + 0.1 - 0.0, l2 - 0.3, cell);
    near(ex, 0.1, 1e-12, 'dx through the seam'); near(ey, -0.3, 1e-12, 'dy through the seam');
}

// Contacts: touch exactly when they overlap, also through the periodic seam.
{
    const x = [1, 1.95, 5, 1 + cell.offset + 0.05], y = [0.5, 0.5, 5, 0.5 + l2 - 0.98], r = [0.5, 0.5, 0.5, 0.5];
    // 0 touches 1 (0.95 < 1) and 3 (through the top seam: 0.05, −0.98 → 0.981 < 1); 2 touches nobody.
    assert.deepEqual(contactsOf(0, x, y, r, cell), [1, 3]);
    assert.deepEqual(contactsOf(2, x, y, r, cell), []);
    assert.deepEqual(contactsOf(1, x, y, r, cell), [0]);  // 1–3: |(−0.9, −0.98)| > 1
}

// Non-affine displacement: reference positions (some outside the reference cell, as after a
// compaction that let disks cross the seam), a known fluctuation, the affine map of the cell, then
// wrapped into the current cell as a snapshot stores them.
{
    const F = deformation(ref, cell);
    near(F.f11, 1); near(F.f22, l2 / 30); near(F.f12, A * l2 / 30);
    const n = 400;
    const X = [], Y = [], w1 = [], w2 = [], x = [], y = [], u1 = [], u2 = [], x0 = [], y0 = [];
    const wrap = (px, py, c) => {
        const k2 = Math.floor(py / c.l2);
        px -= k2 * c.offset; py -= k2 * c.l2;
        return [px - Math.floor((px - c.offset * py / c.l2) / c.l1) * c.l1, py];
    };
    for (let i = 0; i < n; ++i) {
        const inside = i % 10 !== 0;
        X.push(rand() * 20 + (inside ? 0 : 20 * Math.round(rand() * 2 - 1)));
        Y.push(rand() * 30 + (inside ? 0 : 30 * (rand() < 0.5 ? -1 : 1)));
        w1.push(0.2 * (rand() - 0.5)); w2.push(0.2 * (rand() - 0.5));
        const cx = F.f11 * X[i] + F.f12 * Y[i] + w1[i], cy = F.f22 * Y[i] + w2[i];
        u1.push(cx - X[i]); u2.push(cy - Y[i]);
        const [a, b] = wrap(cx, cy, cell);
        x.push(a); y.push(b);
        const [c, d] = wrap(X[i], Y[i], ref);
        x0.push(c); y0.push(d);
    }
    // With the reference snapshot's centres: exact for every disk.
    const exact = nonAffine({ x, y, u1, u2, cell, ref, x0, y0 });
    for (let i = 0; i < n; ++i) { near(exact.u1[i], w1[i], 1e-9, `u1 of ${i}`); near(exact.u2[i], w2[i], 1e-9, `u2 of ${i}`); }
    // Without: exact for the disks whose reference lies in the reference cell.
    const est = nonAffine({ x, y, u1, u2, cell, ref });
    for (let i = 0; i < n; ++i) if (i % 10) { near(est.u1[i], w1[i], 1e-9, `u1 of ${i}`); near(est.u2[i], w2[i], 1e-9, `u2 of ${i}`); }
    // An affine deformation (no fluctuation) is all zeros; plain u1 is not.
    assert.ok(Math.max(...u1.map(Math.abs)) > 1);
    near(lessMean([1, 2, 3])[0], -1);
}

// Void-cell polygons: a square of four disks across the seam is joined through the images and
// placed on its recorded centroid.
{
    const c = { l1: 10, l2: 10, offset: 0 };
    const x = [9.5, 0.5, 0.5, 9.5], y = [0.5, 0.5, 9.5, 9.5];
    const [poly] = voidPolygons({ offsets: [0, 4], ids: [0, 1, 2, 3], x, y, cell: c, cx: [0], cy: [0] });
    const xs = poly.map((p) => p[0]), ys = poly.map((p) => p[1]);
    near(Math.max(...xs) - Math.min(...xs), 1); near(Math.max(...ys) - Math.min(...ys), 1);
    near(xs.reduce((a, b) => a + b) / 4, 0); near(ys.reduce((a, b) => a + b) / 4, 0);
}

// Void-cell areas and the area-weighted mean of their shear ratios (the mean the palette is
// against, as analysis::microband_measures weighs the cells).
{
    near(polygonArea([[0, 0], [2, 0], [2, 1], [0, 1]]), 2);
    near(polygonArea([[0, 0], [0, 1], [2, 1], [2, 0]]), 2, 1e-12, 'either orientation');
    const polys = [[[0, 0], [1, 0], [1, 1], [0, 1]], null, [[0, 0], [3, 0], [3, 1], [0, 1]]];
    near(areaWeightedMean([2, 100, 1], polys), (2 * 1 + 1 * 3) / 4, 1e-12, 'null polygons skipped');
}

// The void-cell palette: the ratio against the mean, white (neutral) at the mean, the paper's 3×
// level red, by magnitude (the paper counts |ratio| > 2 and > 3), dark from 4×.
{
    assert.equal(shearColour(1), 'rgb(247,247,247)', 'a cell at the mean is neutral');
    assert.equal(shearColour(3), 'rgb(215,48,39)', 'a cell at 3× the mean is red');
    assert.equal(shearColour(2), 'rgb(253,174,97)', '2×: orange');
    assert.equal(shearColour(-3), shearColour(3), 'by magnitude');
    assert.equal(shearColour(9), 'rgb(103,0,31)', '4× and more');
    assert.equal(shearColour(0), 'rgb(209,229,240)', 'at rest: pale blue');
    const rgb = (c) => c.match(/\d+/g).map(Number);
    const green = [0, 1, 1.5, 2, 2.5, 3, 3.5, 4].map((t) => rgb(shearColour(t))[1]);
    assert.deepEqual(green.slice(1), [...green.slice(1)].sort((a, b) => b - a), `darker above the mean: ${green}`);
    assert.deepEqual(SHEAR_PALETTE.ticks.map((t) => t[1]).slice(1, 4), ['1× (mean)', '2×', '3×']);
    assert.deepEqual(SHEAR_PALETTE.marks, [0.5, 0.75]);
}
console.log('particle geometry and the void-cell palette: ok');

// The cell's offset from a snapshot's wrapped centres: a real 200-disk snapshot (data/
// snapshot_200.json, its cell attributes from the payload) whose cell carries the assembly's own
// skew (offset −0.35 D50 where γ·l2 alone would give +0.04).
{
    const snap = JSON.parse(readFileSync(new URL('./data/snapshot_200.json', import.meta.url), 'utf8'));
    const { x, y, r, l1, l2 } = snap;
    const got = inferOffset(x, y, r, l1, l2);
    near(got, snap.offset, 0.002, 'inferred offset');
    const zOf = (o) => x.reduce((a, _, i) => a + contactsOf(i, x, y, r, { l1, l2, offset: o }).length, 0) / x.length;
    near(zOf(got), zOf(snap.offset), 0.021, 'contacts with the inferred offset');
    near(zOf(snap.offset), snap.coordination, 0.03, 'contacts from the geometry against the run\'s coordination');
    assert.ok(zOf(0.002 * l2) < snap.coordination - 0.05, 'γ·l2 as the offset loses contacts at the seam');
}
console.log('offset from the wrapped centres: ok');
