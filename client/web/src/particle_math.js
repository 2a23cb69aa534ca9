// Geometry of a snapshot in its periodic, sheared cell, for the particle view: nearest periodic
// images, contacts from the geometry, and the non-affine (fluctuation) displacement. Pure
// functions (no DOM): tests/dashboard/analysis_test.mjs checks them in plain node.
//
// A cell is {l1, l2, offset, A}: lattice basis (l1, 0), (offset, l2), offset = A·l2 reduced into
// [−l1/2, l1/2] (src/dem/cell.hpp); A is the total shear (not reduced).

/// The nearest periodic image of the separation (dx, dy) in the cell: [dx, dy].
export function nearestImage(dx, dy, { l1, l2, offset }) {
    const n2 = Math.round(dy / l2);
    dx -= n2 * offset; dy -= n2 * l2;
    dx -= Math.round(dx / l1) * l1;
    // A sheared cell: the image found above may not be the nearest; look at its 8 neighbours.
    let bx = dx, by = dy, best = dx * dx + dy * dy;
    for (let b = -1; b <= 1; ++b) {
        for (let a = -1; a <= 1; ++a) {
            const ex = dx + a * l1 + b * offset, ey = dy + b * l2, d = ex * ex + ey * ey;
            if (d < best) { best = d; bx = ex; by = ey; }
        }
    }
    return [bx, by];
}

/// The disks that touch disk i: linear springs without cohesion carry a force exactly when the
/// disks overlap, so a contact is a nearest-image centre distance below r_i + r_j.
export function contactsOf(i, x, y, r, cell) {
    const out = [];
    for (let j = 0; j < x.length; ++j) {
        if (j === i) continue;
        const reach = r[i] + r[j];
        const [dx, dy] = nearestImage(x[j] - x[i], y[j] - y[i], cell);
        if (dx * dx + dy * dy < reach * reach) out.push(j);
    }
    return out;
}

/// F = h h_ref⁻¹ of the cell against the reference cell (as Simulation::fluctuation_displacement):
/// x1' = f11 x1 + f12 x2, x2' = f22 x2.
export function deformation(ref, cell) {
    const f11 = cell.l1 / ref.l1, f22 = cell.l2 / ref.l2;
    return { f11, f22, f12: ((cell.A ?? 0) * cell.l2 - f11 * (ref.A ?? 0) * ref.l2) / ref.l2 };
}

/// Non-affine (fluctuation) displacement of every disk, x(t) − F X_ref, as two Float64Arrays.
/// x, y: the snapshot's wrapped centres; u1, u2: its displacements since the reference; cell and
/// ref: the cells now and at the reference. With the reference snapshot's wrapped centres (x0,
/// y0: a snapshot at γ = 0, where every displacement is 0) the result is exact: x − F x0 differs
/// from it by a lattice vector of the current cell, and the nearest image removes it. Without
/// them the reference position is x − u moved by whole cell periods into the reference cell —
/// exact unless a disk had left the cell before the reference was taken.
export function nonAffine({ x, y, u1, u2, cell, ref, x0 = null, y0 = null }) {
    const n = x.length;
    const F = deformation(ref, cell);
    const v1 = new Float64Array(n), v2 = new Float64Array(n);
    const refOffset = ref.offset ?? 0;
    for (let i = 0; i < n; ++i) {
        if (x0 && y0) {
            const [a, b] = nearestImage(x[i] - (F.f11 * x0[i] + F.f12 * y0[i]), y[i] - F.f22 * y0[i], cell);
            v1[i] = a; v2[i] = b;
        } else {
            let X = x[i] - u1[i], Y = y[i] - u2[i];
            // Whole periods of the current cell (x − u is off by one of them) into the reference cell.
            const k2 = Math.floor(Y / ref.l2);
            X -= k2 * cell.offset; Y -= k2 * cell.l2;
            X -= Math.floor((X - refOffset * Y / ref.l2) / cell.l1) * cell.l1;
            v1[i] = u1[i] - ((F.f11 - 1) * X + F.f12 * Y);
            v2[i] = u2[i] - (F.f22 - 1) * Y;
        }
    }
    return { u1: v1, u2: v2 };
}

/// Each value less the mean of all (e.g. rotations about the assembly's mean rotation).
export function lessMean(v) {
    const m = v.reduce((a, b) => a + b, 0) / (v.length || 1);
    return Float64Array.from(v, (a) => a - m);
}

/// Void cells as polygons (arrays of [x, y]): vertex_ids (CSR by vertex_offsets) name particles
/// whose centres (x, y, by id) are joined around each cell; consecutive vertices are joined
/// through their nearest image, and the polygon is moved by a lattice vector so that its
/// centroid falls on the recorded one (centroid_x, centroid_y, wrapped into the cell).
export function voidPolygons({ offsets, ids, x, y, cell, cx = null, cy = null }) {
    const out = [];
    for (let k = 0; k + 1 < offsets.length; ++k) {
        const a = offsets[k], b = offsets[k + 1];
        if (b - a < 3) { out.push(null); continue; }
        const poly = [[x[ids[a]], y[ids[a]]]];
        for (let q = a + 1; q < b; ++q) {
            const [px, py] = poly[poly.length - 1];
            const [dx, dy] = nearestImage(x[ids[q]] - px, y[ids[q]] - py, cell);
            poly.push([px + dx, py + dy]);
        }
        if (cx && cy) {
            let mx = 0, my = 0;
            for (const [px, py] of poly) { mx += px; my += py; }
            mx /= poly.length; my /= poly.length;
            const [dx, dy] = nearestImage(cx[k] - mx, cy[k] - my, cell);
            const sx = cx[k] - dx - mx, sy = cy[k] - dy - my;  // a lattice vector (to rounding)
            for (const p of poly) { p[0] += sx; p[1] += sy; }
        }
        out.push(poly);
    }
    return out;
}

/// The area of a polygon [[x, y], ...] (shoelace, either orientation).
export function polygonArea(p) {
    let a = 0;
    for (let i = 0; i < p.length; ++i) {
        const [x0, y0] = p[i], [x1, y1] = p[(i + 1) % p.length];
        a += x0 * y1 - x1 * y0;
    }
    return Math.abs(a) / 2;
}

/// The area-weighted mean of per-polygon values (null polygons skipped), as
/// analysis::microband_measures weighs the void cells' shear ratios.
export function areaWeightedMean(values, polys) {
    let s = 0, w = 0;
    polys.forEach((p, k) => { if (p) { const a = polygonArea(p); s += a * values[k]; w += a; } });
    return w > 0 ? s / w : NaN;
}

/// The offset of the cell a snapshot's centres are wrapped into. The API serves the time series'
/// γ = A − A_ref, not the cell's own shear A (the snapshot's attributes are not served), so the
/// offset is found from the snapshot itself: (1) its centres are wrapped into the parallelogram
/// (0 ≤ x − offset·y/l2 < l1), which bounds the offset to an interval; (2) in it, the offset that
/// joins the disks at the top and the bottom seam as the interior is joined: most pairs that
/// overlap no more than the interior's largest overlap, none that overlap more.
export function inferOffset(x, y, r, l1, l2) {
    const n = x.length;
    let lo = -Infinity, hi = Infinity;
    for (let i = 0; i < n; ++i) {
        if (y[i] > 1e-9) {
            hi = Math.min(hi, x[i] * l2 / y[i]);
            lo = Math.max(lo, (x[i] - l1) * l2 / y[i]);
        }
    }
    if (!(hi >= lo)) return null;
    let rmax = 0;
    for (let i = 0; i < n; ++i) rmax = Math.max(rmax, r[i]);
    const band = 2 * rmax + 0.05;
    const top = [], bottom = [];
    for (let i = 0; i < n; ++i) { if (y[i] > l2 - band) top.push(i); if (y[i] < band) bottom.push(i); }
    // The interior's largest overlap (pairs near the seams, not crossing it).
    let omax = 0;
    for (const list of [top, bottom]) {
        for (let a = 0; a < list.length; ++a) {
            for (let b = a + 1; b < list.length; ++b) {
                const i = list[a], j = list[b];
                let dx = x[j] - x[i];
                dx -= Math.round(dx / l1) * l1;
                const o = r[i] + r[j] - Math.hypot(dx, y[j] - y[i]);
                if (o > omax) omax = o;
            }
        }
    }
    omax = Math.max(omax, 1e-6);
    // The pairs that can meet through the seam: vertical gap below the sum of radii.
    const pairs = [];
    for (const i of top) for (const j of bottom) { const dy = y[j] + l2 - y[i]; if (dy < r[i] + r[j] + 1e-9) pairs.push([i, j, dy]); }
    const score = (off) => {
        let good = 0, deep = 0;
        for (const [i, j, dy] of pairs) {
            let dx = x[j] + off - x[i];
            dx -= Math.round(dx / l1) * l1;
            const o = r[i] + r[j] - Math.hypot(dx, dy);
            if (o > 1.5 * omax) ++deep; else if (o > 0) ++good;
        }
        return good - 10 * deep;
    };
    const steps = Math.min(4000, Math.max(50, Math.ceil((hi - lo) / (omax / 4))));
    let best = (lo + hi) / 2, bs = -Infinity, run = [];
    for (let k = 0; k <= steps; ++k) {
        const off = lo + (hi - lo) * k / steps, s = score(off);
        if (s > bs) { bs = s; run = [off]; } else if (s === bs && run.length && run.at(-1) === lo + (hi - lo) * (k - 1) / steps) run.push(off);
        if (s > bs - 1e-12 && s === bs) best = run[Math.floor(run.length / 2)];
    }
    return best - Math.round(best / l1) * l1;
}
