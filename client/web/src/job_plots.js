// The plots of one result, physics first: σ21/p0 and dilation against γ, then the profiles at a
// strain chosen with a slider (measured beside imposed) and the γ–γ′ phase plane, then a
// snapshot's particles. Raw void-cell arrays and the dataset table are behind folds, fetched
// only when opened.
import { get, dataset, datasetCsv } from './api.js';
import { h, clear, fmt, saveBlob } from './dom.js';
import { plotPanel, lineOption, heatOption } from './charts.js';
import { ParticleView, PolygonView, SHEAR_PALETTE } from './particles.js';
import { areaWeightedMean, contactsOf, inferOffset, lessMean, nonAffine, polygonArea, voidPolygons } from './particle_math.js';
import { problemText } from './problem.js';

const zip = (xs, ys) => xs.map((x, i) => [x, ys[i]]);
const IMPOSED = '#c0392b';

/// CSV text of named columns (equal lengths), for the CSV button of a plot.
export function csvOf(columns) {
    const names = Object.keys(columns);
    const n = Math.max(...names.map((k) => columns[k].length));
    const lines = [names.join(',')];
    for (let i = 0; i < n; ++i) lines.push(names.map((k) => columns[k][i] ?? '').join(','));
    return new Blob([lines.join('\n') + '\n'], { type: 'text/csv' });
}

export async function resultPlots(root, id, res) {
    const list = await get(`/v1/results/${id}/data`);
    const ds = new Map(list.datasets.map((d) => [d.path.replace(/^\//, ''), d]));
    const has = (p) => ds.has(p);
    const errors = h('div.error');
    const guard = (p) => p.catch((e) => errors.append(h('p', {}, problemText(e))));
    // Sections are placed now, in reading order, whatever order their fetches finish in.
    const response = h('div.plots');
    const profiles = h('section');
    const particles = h('section', {}, h('h2', {}, 'Particles'));
    const voidCells = h('section');
    root.append(h('h2', {}, 'Stress and dilation'), response, profiles, particles, voidCells, errors);

    if (has('timeseries/gamma') && has('timeseries/sigma21')) guard(timeseriesPlots(response, id, ds));
    // Series I is free shear: its payload's targets are zeros that nothing imposed.
    const constrained = res?.spec?.series !== 'I';
    if (has('profiles/gamma') && has('profiles/x2')) guard(profilePlots(profiles, id, ds, constrained));
    const snaps = [...new Set([...ds.keys()].filter((p) => /^snapshots\/\d{4}\/x$/.test(p)).map((p) => p.split('/')[1]))].sort();
    if (snaps.length) guard(particlePanel(particles, id, ds, snaps, res));
    else particles.append(h('p.muted', { 'data-testid': 'no-snapshots' }, 'No snapshot recorded (outputs.snapshots is empty in the spec).'));
    const voidGroups = [...new Set([...ds.keys()].map((p) => /^snapshots\/(\d{4})\/void_cells\/vertex_ids$/.exec(p)?.[1]).filter(Boolean))].sort();
    if (voidGroups.length) guard(voidCellPanel(voidCells, id, ds, voidGroups, res));
    root.append(voidFold(id, ds), datasetFold(id, list.datasets));
}

async function timeseriesPlots(grid, id, ds) {
    const ss = plotPanel('Shear stress σ21/p0 against γ', { name: 'stress_strain' });
    ss.el.dataset.testid = 'stress-strain';
    grid.append(ss.el);
    const dil = ds.has('timeseries/volumetric_strain') ? plotPanel('Dilation against γ', { name: 'dilation' }) : null;
    if (dil) grid.append(dil.el);
    const [g, s, v] = await Promise.all([dataset(id, 'timeseries/gamma'), dataset(id, 'timeseries/sigma21'),
        dil ? dataset(id, 'timeseries/volumetric_strain') : null]);
    ss.set(lineOption({ x: 'γ', y: 'σ21 (p0)', series: [{ name: 'σ21/p0', data: zip(g.data, s.data) }] }));
    ss.setCsv(() => saveBlob(csvOf({ gamma: g.data, sigma21: s.data }), 'stress_strain.csv'));
    ss.el.dataset.points = String(g.data.length);
    if (dil) {
        dil.set(lineOption({ x: 'γ', y: 'volumetric strain εv', series: [{ name: 'dilation', data: zip(g.data, v.data), color: '#b5651d' }] }));
        dil.setCsv(() => saveBlob(csvOf({ gamma: g.data, volumetric_strain: v.data }), 'dilation.csv'));
    }
}

// The profile panels: what each plots (first dataset present of `measured`), what it is
// compared with (`imposed`, when the payload has it), and the axis title with symbol and unit.
const PROFILES = [
    { key: 'u1', title: 'Displacement u1(x2)', axis: 'u1 (D50)', measured: ['u1'] },
    { key: 'u1_fluct', title: 'u1 about the affine map', axis: 'u1 − affine (D50)', measured: ['u1_fluct'], imposed: 'u1_fluct_target', needsImposed: true },
    { key: 'gamma', title: 'Shear strain γ(x2)', axis: 'γ', measured: ['gamma_measured', 'gamma_imposed'], imposed: 'gamma_imposed' },
    { key: 'sigma21', title: 'Shear stress σ21(x2)', axis: 'σ21 (p0)', measured: ['sigma21_strip', 'sigma21_surface'] },
];

/// The panels this payload can fill: {key, title, axis, measured: name, imposed: name | null}.
function profileFields(ds, constrained) {
    const have = (n) => n && ds.has(`profiles/${n}`);
    return PROFILES.map((f) => {
        const measured = f.measured.find(have);
        const imposed = constrained && have(f.imposed) && f.imposed !== measured ? f.imposed : null;
        return measured && (imposed || !f.needsImposed) ? { ...f, measured, imposed } : null;
    }).filter(Boolean);
}

async function profilePlots(section, id, ds, constrained) {
    const gammas = (await dataset(id, 'profiles/gamma')).data;
    const rows = gammas.length;
    if (!rows) return;
    const fields = profileFields(ds, constrained);
    const slider = h('input', { type: 'range', min: 0, max: rows - 1, value: rows - 1, 'data-testid': 'strain-slider',
        'aria-label': 'profile output (strain)' });
    const label = h('output', { 'aria-live': 'polite' });
    const grid = h('div.plots');
    section.append(h('h2', {}, 'Profiles'), h('div.card.row', {}, h('label', {}, 'Profiles at output ', slider), label), grid);
    const panels = fields.map((f) => {
        const p = plotPanel(f.title, { name: `profile_${f.key}` });
        p.el.dataset.testid = `profile-${f.key}`;
        grid.append(p.el);
        return { ...f, p };
    });
    const gp = ds.has('profiles/gamma_measured') && ds.has('profiles/gamma_p_measured');
    const gpImposed = constrained && ds.has('profiles/gamma_imposed') && ds.has('profiles/gamma_p_imposed');
    const phase = gp ? plotPanel('Phase plane γ–γ′ (every slice; the chosen output highlighted)', { name: 'phase_plane' }) : null;
    if (phase) grid.append(phase.el);
    // The whole γ and γ′ histories (rows × slices), fetched once if not too large.
    let history = null;
    const dims = ds.get('profiles/gamma_measured')?.dims || [0, 0];
    if (phase && dims[0] * (dims[1] || 1) <= 200000) {
        const [a, b] = await Promise.all([dataset(id, 'profiles/gamma_measured'), dataset(id, 'profiles/gamma_p_measured')]);
        history = a.data.flatMap((row, i) => row.map((v, j) => [v, b.data[i][j]]));
    }
    let pending = 0;
    async function drawRow(k) {
        const mine = ++pending;
        label.textContent = `${k + 1} of ${rows}: γ = ${fmt(gammas[k])}`;
        const rowsQ = `${k}:${k + 1}`;
        const names = [...new Set(['x2', ...panels.flatMap((f) => [f.measured, f.imposed]).filter(Boolean),
            ...(phase ? ['gamma_measured', 'gamma_p_measured'] : []), ...(phase && gpImposed ? ['gamma_imposed', 'gamma_p_imposed'] : [])])];
        const got = await Promise.all(names.map((n) => dataset(id, `profiles/${n}`, { rows: rowsQ })));
        if (mine !== pending) return;  // the slider moved on
        const row = Object.fromEntries(names.map((n, i) => [n, got[i].data[0]]));
        const x2 = row.x2;
        for (const f of panels) {
            const series = [{ name: f.imposed ? 'measured' : f.measured, data: zip(row[f.measured], x2) }];
            if (f.imposed) series.push({ name: 'imposed', data: zip(row[f.imposed], x2), color: IMPOSED, dashed: true });
            f.p.set(lineOption({ x: f.axis, y: 'x2 (D50)', series }));
            const cols = { x2, [f.measured]: row[f.measured], ...(f.imposed ? { [f.imposed]: row[f.imposed] } : {}) };
            f.p.setCsv(() => saveBlob(csvOf(cols), `profile_${f.key}_row${k}.csv`));
        }
        if (phase) {
            const series = [];
            if (history) series.push({ name: 'all outputs', data: history, scatter: true, symbolSize: 2, color: '#b8c4d0' });
            series.push({ name: `measured, γ = ${fmt(gammas[k])}`, data: zip(row.gamma_measured, row.gamma_p_measured), scatter: true, symbolSize: 6, color: '#2f6fb0' });
            if (gpImposed) series.push({ name: 'imposed', data: zip(row.gamma_imposed, row.gamma_p_imposed), scatter: true, symbolSize: 6, color: IMPOSED });
            phase.set(lineOption({ x: 'γ', y: 'γ′ (1/D50)', series, scatter: true }));
            phase.setCsv(() => saveBlob(csvOf({ gamma: row.gamma_measured, gamma_p: row.gamma_p_measured }), `phase_plane_row${k}.csv`));
        }
    }
    let t = null;
    slider.addEventListener('input', () => { clearTimeout(t); t = setTimeout(() => drawRow(Number(slider.value)), 120); });
    await drawRow(rows - 1);
}

// Colourings: the snapshot's own datasets, and quantities derived from them in the page (the
// non-affine displacement needs the cell now and at the reference; see particle_math.js).
const COLOURS = [
    { key: 'u1', label: 'displacement u1', needs: ['u1'] },
    { key: 'u2', label: 'displacement u2', needs: ['u2'] },
    { key: 'nonaffine_u1', label: 'non-affine u1 (u1 less the affine map)', needs: ['u1', 'u2'], cell: true, units: 'D50' },
    { key: 'nonaffine_u2', label: 'non-affine u2 (u2 less the affine map)', needs: ['u1', 'u2'], cell: true, units: 'D50' },
    { key: 'nonaffine_mag', label: '|non-affine displacement|', needs: ['u1', 'u2'], cell: true, units: 'D50', signed: false },
    { key: 'rotation', label: 'rotation', needs: ['rotation'] },
    { key: 'rotation_rel', label: 'rotation less the mean rotation', needs: ['rotation'], units: 'rad' },
    { key: 'body_force', label: 'body force b1', needs: ['body_force'] },
];

/// The periodic cell a snapshot's wrapped centres live in: basis (l1, 0), (offset, l2), with
/// the offset A·l2 reduced into [−l1/2, l1/2] (src/dem/cell.hpp). l1 is the assembly's (fixed
/// under shear); l2 and A are the time series' at the row nearest the snapshot's strain.
async function cellAt(id, ds, res, gamma) {
    const l1 = res.summary?.assembly?.l1;
    if (!l1 || !ds.has('timeseries/l2') || !ds.has('timeseries/gamma')) return null;
    const [g, l2s, as] = await Promise.all(['gamma', 'l2', 'A'].map((k) => (ds.has(`timeseries/${k}`) ? dataset(id, `timeseries/${k}`) : null)));
    let k = 0;
    g.data.forEach((v, i) => { if (Math.abs(v - gamma) < Math.abs(g.data[k] - gamma)) k = i; });
    const l2 = l2s.data[k], A = as ? as.data[k] : 0, shift = A * l2;
    return { l1, l2, A, offset: shift - Math.round(shift / l1) * l1 };
}

/// The cell of a snapshot: cellAt's l1, l2 and γ (A, for the affine map), with the offset found
/// from the snapshot's own wrapped centres (inferOffset): the time series' A is γ = A − A_ref,
/// and A_ref·l2 (the assembly's own skew) would shift the outline and the periodic images.
async function snapshotCell(id, ds, res, gamma, x, y, r) {
    const cell = await cellAt(id, ds, res, gamma);
    if (!cell) return null;
    const offset = inferOffset(x, y, r, cell.l1, cell.l2);
    return Number.isFinite(offset) ? { ...cell, offset } : cell;
}

async function particlePanel(section, id, ds, snaps, res) {
    const strains = (res.spec?.outputs?.snapshots || []).slice().sort((a, b) => a - b);
    const strainOf = (s) => strains[snaps.indexOf(s)] ?? 0;
    // The reference snapshot (γ = 0: every displacement 0), whose centres make the non-affine
    // displacement exact.
    const refSnap = snaps.find((s) => strainOf(s) === 0 && ds.has(`snapshots/${s}/x`));
    // The last snapshot opens: the first is usually the reference (γ = 0), where every
    // displacement is 0 and every disk the same colour.
    const snapSel = h('select', { 'data-testid': 'snapshot' }, snaps.map((s) => h('option', { value: s }, `${s} (γ = ${fmt(strainOf(s))})`)));
    snapSel.value = snaps.at(-1);
    const colourSel = h('select', { 'data-testid': 'colour' });
    const time = h('span.muted', { 'data-testid': 'draw-time' });
    const view = new ParticleView();
    const idInput = h('input', { type: 'number', min: 0, step: 1, 'data-testid': 'disk-id', style: { width: '6em' } });
    const info = h('div.disk-info', { 'data-testid': 'disk-info', 'aria-live': 'polite' },
        h('span.muted', {}, 'Click a disk (or focus the view and use the arrow keys, or give its id) to see its id, radius, contacts and values.'));
    const name = () => `snapshot_${snapSel.value}_${colourSel.value}`;
    const rawOf = () => COLOURS.find((e) => e.key === colourSel.value)?.needs[0];
    const tools = h('div.row', {}, h('label', {}, 'snapshot ', snapSel), h('label', {}, 'colour ', colourSel),
        h('label', {}, 'inspect disk id ', idInput),
        h('button', { onclick: () => view.savePng(name()) }, 'PNG'),
        h('button', { onclick: () => view.saveSvg(name()) }, 'SVG'),
        h('button', { onclick: async () => saveBlob(await datasetCsv(id, `snapshots/${snapSel.value}/${rawOf()}`), `snapshot_${snapSel.value}_${rawOf()}.csv`), title: 'the snapshot\'s dataset behind the colouring, as CSV' }, 'CSV'), time);
    section.append(h('div.card', { 'data-testid': 'particle-view' }, tools, view.el, view.colourBar, view.legend, info));
    const cache = new Map();
    const fetchCol = (p) => { if (!cache.has(p)) cache.set(p, dataset(id, p).then((d) => ({ ...d, data: Float64Array.from(d.data) }))); return cache.get(p); };
    const cells = new Map();
    const cellOf = (s) => {
        if (!cells.has(s)) cells.set(s, Promise.all(['x', 'y', 'r'].map((k) => fetchCol(`snapshots/${s}/${k}`)))
            .then(([x, y, r]) => snapshotCell(id, ds, res, strainOf(s), x.data, y.data, r.data)).catch(() => null));
        return cells.get(s);
    };
    const derived = new Map();
    /// Every colouring of snapshot s that its datasets allow: key → {values, units, signed}.
    async function colouring(s, key) {
        const tag = `${s}/${key}`;
        if (derived.has(tag)) return derived.get(tag);
        const c = COLOURS.find((e) => e.key === key);
        const p = (async () => {
            const cols = await Promise.all(c.needs.map((k) => fetchCol(`snapshots/${s}/${k}`)));
            if (key === 'rotation_rel') return { values: lessMean(cols[0].data), units: 'rad' };
            if (!c.cell) return { values: cols[0].data, units: cols[0].units };
            const both = await nonAffineOf(s);
            return { values: key === 'nonaffine_u1' ? both.u1 : key === 'nonaffine_u2' ? both.u2 : both.u1.map((a, i) => Math.hypot(a, both.u2[i])), units: 'D50' };
        })();
        derived.set(tag, p);
        return p;
    }
    const nonAffines = new Map();
    function nonAffineOf(s) {
        if (!nonAffines.has(s)) nonAffines.set(s, (async () => {
            const ref = refSnap && refSnap !== s ? refSnap : null;
            const [x, y, u1, u2, x0, y0, cell, refCell] = await Promise.all([
                ...['x', 'y', 'u1', 'u2'].map((k) => fetchCol(`snapshots/${s}/${k}`)),
                ...(ref ? ['x', 'y'].map((k) => fetchCol(`snapshots/${ref}/${k}`)) : [null, null]),
                cellOf(s), ref ? cellOf(ref) : cellAt(id, ds, res, 0).catch(() => null)]);
            if (!cell || !refCell) throw new Error('the non-affine displacement needs the cell (timeseries/l2, timeseries/A and the assembly\'s l1)');
            return nonAffine({ x: x.data, y: y.data, u1: u1.data, u2: u2.data, cell, ref: refCell, x0: x0?.data, y0: y0?.data });
        })());
        return nonAffines.get(s);
    }
    function fillColours() {
        const cur = colourSel.value;
        const canCell = !!res.summary?.assembly?.l1 && ds.has('timeseries/l2');
        colourSel.replaceChildren(...COLOURS.filter((c) => c.needs.every((k) => ds.has(`snapshots/${snapSel.value}/${k}`)) && (!c.cell || canCell))
            .map((c) => h('option', { value: c.key }, c.label)));
        if ([...colourSel.options].some((o) => o.value === cur)) colourSel.value = cur;
    }
    async function draw() {
        const s = snapSel.value, c = colourSel.value;
        const [x, y, r, v, cell] = await Promise.all([...['x', 'y', 'r'].map((k) => fetchCol(`snapshots/${s}/${k}`)), colouring(s, c), cellOf(s)]);
        if (s !== snapSel.value || c !== colourSel.value) return;  // the choice moved on
        const e = COLOURS.find((q) => q.key === c);
        idInput.max = String(x.data.length - 1);
        const ms = view.setData({ x: x.data, y: y.data, r: r.data, values: v.values, label: e.label, units: v.units, cell, signed: e.signed !== false });
        time.textContent = `drawn in ${ms.toFixed(0)} ms`;
        if (view.selected >= 0) showDisk(view.selected);
    }
    let shown = 0;
    /// The inspected disk: id, radius, contacts (from the geometry) and every value of it.
    async function showDisk(i) {
        const mine = ++shown;
        if (i < 0) { clear(info, h('span.muted', {}, 'No disk there.')); return; }
        idInput.value = String(i);
        const s = snapSel.value;
        const [x, y, r, cell] = await Promise.all([...['x', 'y', 'r'].map((k) => fetchCol(`snapshots/${s}/${k}`)), cellOf(s)]);
        const contacts = cell ? contactsOf(i, x.data, y.data, r.data, cell) : null;
        const rows = [['id', String(i)], ['radius', `${fmt(r.data[i])} D50`],
            ['contacts', contacts ? `${contacts.length}${contacts.length ? ` (with ${contacts.slice(0, 8).join(', ')}${contacts.length > 8 ? ', …' : ''})` : ''}` : '– (no cell to find the periodic images)'],
            ['centre x1, x2', `${fmt(x.data[i])}, ${fmt(y.data[i])} D50`]];
        for (const o of colourSel.options) {
            const got = await colouring(s, o.value).catch(() => null);
            if (got) rows.push([COLOURS.find((q) => q.key === o.value).label, `${fmt(got.values[i])}${got.units && got.units !== '1' ? ` ${got.units}` : ''}`]);
        }
        if (mine !== shown) return;
        clear(info, h('table.kv', { 'data-testid': 'disk-table' }, h('caption', {}, `Disk ${i} of snapshot ${s}`),
            h('tbody', {}, rows.map(([k, v]) => h('tr', { 'data-key': k }, h('th', { scope: 'row' }, k), h('td', {}, v))))));
        info.dataset.disk = String(i);
        info.dataset.contacts = contacts ? String(contacts.length) : '';
    }
    view.onselect = showDisk;
    const pickId = () => { const k = Number(idInput.value); if (idInput.value !== '' && Number.isInteger(k) && k !== view.selected) view.select(k); };
    idInput.addEventListener('change', pickId);
    idInput.addEventListener('keydown', (e) => { if (e.key === 'Enter') pickId(); });
    snapSel.addEventListener('change', () => { fillColours(); draw(); });
    colourSel.addEventListener('change', draw);
    fillColours();
    await draw();
}

/// Void cells drawn as what they are (the paper's microband figure): each cell the polygon through
/// the centres of the disks around it (snapshots/NNNN/void_cells/vertex_ids, CSR by
/// vertex_offsets; the disks' centres from the same snapshot, where the increment starts),
/// coloured by its shearing du1/dx2 over the mean shear increment (shear_ratio) against the
/// area-weighted mean of that ratio: white at the mean, orange and red at the paper's 2× and 3×.
async function voidCellPanel(section, id, ds, groups, res) {
    const strains = (res.spec?.outputs?.snapshots || []).slice().sort((a, b) => a - b);
    const snaps = [...new Set([...ds.keys()].filter((p) => /^snapshots\/\d{4}\/x$/.test(p)).map((p) => p.split('/')[1]))].sort();
    const strainOf = (s) => strains[snaps.indexOf(s)];
    const vc = (g, k) => dataset(id, `snapshots/${g}/void_cells/${k}`);
    // Open on the last increment that sheared (one cut short at the end of the run has none).
    const ratios = await Promise.all(groups.map((g) => vc(g, 'shear_ratio')));
    const sheared = groups.filter((g, k) => ratios[k].data.some((v) => v !== 0));
    const sel = h('select', { 'data-testid': 'void-snapshot' }, groups.map((g) => h('option', { value: g },
        `from snapshot ${g} (γ = ${fmt(strainOf(g))})${sheared.includes(g) ? '' : ' — no shear increment'}`)));
    sel.value = sheared.at(-1) || groups.at(-1);
    const view = new PolygonView();
    const note = h('p.legend', { 'data-testid': 'void-note' });
    section.append(h('h2', {}, 'Void cells'), h('div.card', { 'data-testid': 'void-cell-view' },
        h('div.row', {}, h('label', {}, 'increment ', sel), h('button', { onclick: () => view.savePng(`void_cells_${sel.value}`) }, 'PNG'),
            h('button', { onclick: async () => saveBlob(await datasetCsv(id, `snapshots/${sel.value}/void_cells/shear_ratio`), `void_cells_${sel.value}_shear_ratio.csv`) }, 'CSV')),
        view.el, view.colourBar, note));
    async function draw() {
        const g = sel.value;
        const [off, ids, cx, cy, ratio, x, y, r] = await Promise.all([vc(g, 'vertex_offsets'), vc(g, 'vertex_ids'), vc(g, 'centroid_x'), vc(g, 'centroid_y'),
            vc(g, 'shear_ratio'), dataset(id, `snapshots/${g}/x`), dataset(id, `snapshots/${g}/y`), dataset(id, `snapshots/${g}/r`)]);
        const cell = await snapshotCell(id, ds, res, strainOf(g) ?? 0, x.data, y.data, r.data).catch(() => null);
        if (g !== sel.value) return;
        const box = cell || { l1: Math.max(...x.data) + 1, l2: Math.max(...y.data) + 1, offset: 0 };
        const polys = voidPolygons({ offsets: off.data, ids: ids.data, x: x.data, y: y.data, cell: box, cx: cx.data, cy: cy.data });
        // The ratio against its area-weighted mean (1 for a Series I cell, by construction); an
        // increment without shear (mean 0) is drawn as it is.
        const mean = areaWeightedMean(ratio.data, polys);
        const scale = Number.isFinite(mean) && Math.abs(mean) > 1e-9 ? mean : 1;
        const t = ratio.data.map((v) => v / scale);
        view.setData({ polys, values: t, label: 'void-cell shear against the mean', palette: SHEAR_PALETTE, cell,
            caption: `|du1/dx2| of each cell ÷ the area-weighted mean (shear_ratio ÷ ${scale.toPrecision(3)}); ` +
                'marks at 2× and 3×, the paper\'s microband levels' });
        const area = polys.map((p) => (p ? polygonArea(p) : 0)), total = area.reduce((a, b) => a + b, 0);
        const above = (k) => t.filter((v) => Math.abs(v) > k).length;
        const share = (k) => (100 * t.reduce((a, v, i) => a + (Math.abs(v) > k ? area[i] : 0), 0) / (total || 1)).toFixed(1);
        note.textContent = `${t.length} void cells, the polygons through the centres of the disks around them at γ = ${fmt(strainOf(g))}, ` +
            `coloured by how fast each shears over the next increment as a multiple of the mean (white: the mean; bands of ` +
            `red cells are microbands); ${above(2)} cells (${share(2)} % of the area) above 2×, ${above(3)} (${share(3)} %) above 3×.`;
    }
    sel.addEventListener('change', draw);
    await draw();
}

/// Void-cell tables (any dataset whose path has "void"), folded: raw per-cell arrays, 2-D ones
/// as heat maps and 1-D ones as curves, fetched and drawn the first time the fold opens.
function voidFold(id, ds) {
    const voids = [...ds.keys()].filter((p) => /void/i.test(p));
    if (!voids.length) return h('p.muted', { 'data-testid': 'void-cells' }, 'Void cells are not recorded in this payload.');
    const grid = h('div.plots');
    const fold = h('details.fold', { 'data-testid': 'void-fold' }, h('summary', {}, `Void cells: the raw arrays (${voids.length})`), grid);
    fold.addEventListener('toggle', () => { if (fold.open && !grid.childElementCount) voids.forEach((p) => voidPanel(grid, id, p)); });
    return fold;
}

function voidPanel(grid, id, p) {
    const file = p.replace(/\//g, '_');
    const panel = plotPanel(`Void cells — ${p}`, { name: file, csv: async () => saveBlob(await datasetCsv(id, p), `${file}.csv`) });
    grid.append(panel.el);
    dataset(id, p).then((d) => {
        if (Array.isArray(d.data[0])) {
            const cells = d.data.flatMap((row, i) => row.map((v, j) => [j, i, v]));
            panel.set(heatOption({ x: 'column', y: 'row', xs: d.data[0].map((_, j) => j), ys: d.data.map((_, i) => i), cells, label: d.units }));
        } else {
            panel.set(lineOption({ x: 'row', y: d.units, series: [{ name: p, data: d.data.map((v, i) => [i, v]) }] }));
        }
    }).catch((e) => panel.el.append(h('p.error', {}, problemText(e))));
}

function datasetFold(id, list) {
    const rows = list.map((d) => h('tr', {},
        h('td', {}, d.path), h('td', {}, d.dims.join(' × ')), h('td', {}, d.dtype), h('td', {}, d.units),
        h('td.muted', {}, d.description),
        h('td', {}, d.dims.length <= 2 ? h('button', { 'aria-label': `CSV of ${d.path}`, onclick: async () => saveBlob(await datasetCsv(id, d.path.replace(/^\//, '')), `${d.path.replace(/^\//, '').replace(/\//g, '_')}.csv`) }, 'CSV') : '')));
    return h('details.fold', { 'data-testid': 'datasets-fold' }, h('summary', {}, `Datasets (${list.length})`),
        h('div.table-wrap', {}, h('table', { 'data-testid': 'datasets' },
            h('thead', {}, h('tr', {}, ['path', 'dims', 'dtype', 'units', 'description', 'download'].map((t) => h('th', {}, t)))), h('tbody', {}, rows))));
}
