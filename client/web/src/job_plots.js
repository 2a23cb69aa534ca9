// The plots of one result, physics first: σ21/p0 and dilation against γ, then the profiles at a
// strain chosen with a slider (measured beside imposed) and the γ–γ′ phase plane, then a
// snapshot's particles. Raw void-cell arrays and the dataset table are behind folds, fetched
// only when opened.
import { get, dataset, datasetCsv } from './api.js';
import { h, fmt, saveBlob } from './dom.js';
import { plotPanel, lineOption, heatOption } from './charts.js';
import { ParticleView } from './particles.js';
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
    root.append(h('h2', {}, 'Stress and dilation'), response, profiles, particles, errors);

    if (has('timeseries/gamma') && has('timeseries/sigma21')) guard(timeseriesPlots(response, id, ds));
    // Series I is free shear: its payload's targets are zeros that nothing imposed.
    const constrained = res?.spec?.series !== 'I';
    if (has('profiles/gamma') && has('profiles/x2')) guard(profilePlots(profiles, id, ds, constrained));
    const snaps = [...new Set([...ds.keys()].filter((p) => /^snapshots\/\d{4}\/x$/.test(p)).map((p) => p.split('/')[1]))].sort();
    if (snaps.length) guard(particlePanel(particles, id, ds, snaps, res));
    else particles.append(h('p.muted', { 'data-testid': 'no-snapshots' }, 'No snapshot recorded (outputs.snapshots is empty in the spec).'));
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

const COLOURS = [['u1', 'displacement u1'], ['u2', 'displacement u2'], ['rotation', 'rotation'], ['body_force', 'body force b1']];

/// The periodic cell a snapshot's wrapped centres live in: basis (l1, 0), (offset, l2), with
/// the offset A·l2 reduced into [−l1/2, l1/2] (src/dem/cell.hpp). l1 is the assembly's (fixed
/// under shear); l2 and A are the time series' at the row nearest the snapshot's strain.
async function cellAt(id, ds, res, gamma) {
    const l1 = res.summary?.assembly?.l1;
    if (!l1 || !ds.has('timeseries/l2') || !ds.has('timeseries/gamma')) return null;
    const [g, l2s, as] = await Promise.all(['gamma', 'l2', 'A'].map((k) => (ds.has(`timeseries/${k}`) ? dataset(id, `timeseries/${k}`) : null)));
    let k = 0;
    g.data.forEach((v, i) => { if (Math.abs(v - gamma) < Math.abs(g.data[k] - gamma)) k = i; });
    const l2 = l2s.data[k], shift = (as ? as.data[k] : 0) * l2;
    return { l1, l2, offset: shift - Math.round(shift / l1) * l1 };
}

async function particlePanel(section, id, ds, snaps, res) {
    const strains = (res.spec?.outputs?.snapshots || []).slice().sort((a, b) => a - b);
    // The last snapshot opens: the first is usually the reference (γ = 0), where every
    // displacement is 0 and every disk the same colour.
    const snapSel = h('select', { 'data-testid': 'snapshot' }, snaps.map((s, i) => h('option', { value: s }, `${s} (γ = ${fmt(strains[i])})`)));
    snapSel.value = snaps.at(-1);
    const colourSel = h('select', { 'data-testid': 'colour' });
    const time = h('span.muted', { 'data-testid': 'draw-time' });
    const view = new ParticleView();
    const name = () => `snapshot_${snapSel.value}_${colourSel.value}`;
    const tools = h('div.row', {}, h('label', {}, 'snapshot ', snapSel), h('label', {}, 'colour ', colourSel),
        h('button', { onclick: () => view.savePng(name()) }, 'PNG'),
        h('button', { onclick: () => view.saveSvg(name()) }, 'SVG'),
        h('button', { onclick: async () => saveBlob(await datasetCsv(id, `snapshots/${snapSel.value}/${colourSel.value}`), `${name()}.csv`) }, 'CSV'), time);
    section.append(h('div.card', { 'data-testid': 'particle-view' }, tools, view.el, view.colourBar, view.legend));
    const cache = new Map();
    const fetchCol = (p) => { if (!cache.has(p)) cache.set(p, dataset(id, p)); return cache.get(p); };
    function fillColours() {
        const cur = colourSel.value;
        colourSel.replaceChildren(...COLOURS.filter(([k]) => ds.has(`snapshots/${snapSel.value}/${k}`)).map(([k, l]) => h('option', { value: k }, l)));
        if ([...colourSel.options].some((o) => o.value === cur)) colourSel.value = cur;
    }
    async function draw() {
        const s = snapSel.value, c = colourSel.value;
        const [x, y, r, v] = await Promise.all(['x', 'y', 'r', c].map((k) => fetchCol(`snapshots/${s}/${k}`)));
        const cell = await cellAt(id, ds, res, strains[snaps.indexOf(s)] ?? 0).catch(() => null);
        const ms = view.setData({ x: x.data, y: y.data, r: r.data, values: v.data, label: COLOURS.find((e) => e[0] === c)[1], units: v.units, cell });
        time.textContent = `drawn in ${ms.toFixed(0)} ms`;
    }
    snapSel.addEventListener('change', () => { fillColours(); draw(); });
    colourSel.addEventListener('change', draw);
    fillColours();
    await draw();
}

/// Void-cell tables (any dataset whose path has "void"), folded: raw per-cell arrays, 2-D ones
/// as heat maps and 1-D ones as curves, fetched and drawn the first time the fold opens.
function voidFold(id, ds) {
    const voids = [...ds.keys()].filter((p) => /void/i.test(p));
    if (!voids.length) return h('p.muted', { 'data-testid': 'void-cells' }, 'Void cells are not recorded in this payload.');
    const grid = h('div.plots');
    const fold = h('details.fold', { 'data-testid': 'void-fold' }, h('summary', {}, `Void cells (${voids.length} raw arrays)`), grid);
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
