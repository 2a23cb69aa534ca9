// The plots of one result: stress–strain and dilation, profiles at a strain chosen with a slider,
// the γ–γ′ phase plane, a snapshot's particles, the void-cell map, and the dataset list.
import { get, dataset, datasetCsv } from './api.js';
import { h, fmt, saveBlob } from './dom.js';
import { plotPanel, lineOption, heatOption } from './charts.js';
import { ParticleView } from './particles.js';
import { problemText } from './problem.js';

const zip = (xs, ys) => xs.map((x, i) => [x, ys[i]]);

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
    const grid = h('div.plots');
    root.append(h('h2', {}, 'Plots'), grid);
    const errors = h('div.error');
    root.append(errors);
    const guard = (p) => p.catch((e) => errors.append(h('p', {}, problemText(e))));

    if (has('timeseries/gamma') && has('timeseries/sigma21')) guard(timeseriesPlots(grid, id, ds));
    if (has('profiles/gamma') && has('profiles/x2')) guard(profilePlots(root, grid, id, ds));
    const snaps = [...new Set([...ds.keys()].filter((p) => /^snapshots\/\d{4}\/x$/.test(p)).map((p) => p.split('/')[1]))].sort();
    root.append(h('h2', {}, 'Particles'));
    if (snaps.length) guard(particlePanel(root, id, ds, snaps, res.spec));
    else root.append(h('p.muted', { 'data-testid': 'no-snapshots' }, 'No snapshot recorded (outputs.snapshots is empty in the spec).'));
    voidPanel(root, id, ds, grid);
    datasetTable(root, id, list.datasets);
}

async function timeseriesPlots(grid, id, ds) {
    const [g, s, v] = await Promise.all([dataset(id, 'timeseries/gamma'), dataset(id, 'timeseries/sigma21'),
        ds.has('timeseries/volumetric_strain') ? dataset(id, 'timeseries/volumetric_strain') : null]);
    const ss = plotPanel('σ21/p0 against γ', { name: 'stress_strain',
        csv: () => saveBlob(csvOf({ gamma: g.data, sigma21: s.data }), 'stress_strain.csv') });
    grid.append(ss.el);
    ss.set(lineOption({ x: 'γ', y: `σ21 (${s.units})`, series: [{ name: 'σ21/p0', data: zip(g.data, s.data) }] }));
    ss.el.dataset.testid = 'stress-strain';
    ss.el.dataset.points = String(g.data.length);
    if (v) {
        const dil = plotPanel('Dilation (volumetric strain) against γ', { name: 'dilation',
            csv: () => saveBlob(csvOf({ gamma: g.data, volumetric_strain: v.data }), 'dilation.csv') });
        grid.append(dil.el);
        dil.set(lineOption({ x: 'γ', y: `volumetric strain (${v.units})`, series: [{ name: 'dilation', data: zip(g.data, v.data), color: '#b5651d' }] }));
    }
}

async function profilePlots(root, grid, id, ds) {
    const gammas = (await dataset(id, 'profiles/gamma')).data;
    const rows = gammas.length;
    if (!rows) return;
    const pick = (...names) => names.find((n) => ds.has(`profiles/${n}`));
    const fields = [
        ['u1', 'u1(x2)', pick('u1')],
        ['gamma', 'γ(x2)', pick('gamma_measured', 'gamma_imposed')],
        ['sigma21', 'σ21(x2)', pick('sigma21_strip', 'sigma21_surface')],
    ].filter((f) => f[2]);
    const slider = h('input', { type: 'range', min: 0, max: rows - 1, value: rows - 1, style: { width: '320px' }, 'data-testid': 'strain-slider' });
    const label = h('span');
    const bar = h('div.card.row', {}, 'Profiles at output ', slider, label);
    grid.before(bar);
    const panels = fields.map(([key, title, name]) => {
        const p = plotPanel(`${title} — profiles/${name}`, { name: `profile_${key}` });
        grid.append(p.el);
        return { key, name, p };
    });
    const gp = pick('gamma_measured'), gpp = pick('gamma_p_measured');
    const phase = gp && gpp ? plotPanel('Phase plane γ–γ′ (every slice; the chosen output highlighted)', { name: 'phase_plane' }) : null;
    if (phase) grid.append(phase.el);
    // The whole γ and γ′ histories (rows × slices), fetched once if not too large.
    let history = null;
    const dims = ds.get(`profiles/${gp}`)?.dims || [0, 0];
    if (phase && dims[0] * (dims[1] || 1) <= 200000) {
        const [a, b] = await Promise.all([dataset(id, `profiles/${gp}`), dataset(id, `profiles/${gpp}`)]);
        history = a.data.flatMap((row, i) => row.map((v, j) => [v, b.data[i][j]]));
    }
    let pending = 0;
    async function drawRow(k) {
        const mine = ++pending;
        label.textContent = `${k + 1} of ${rows}: γ = ${fmt(gammas[k])}`;
        const rowsQ = `${k}:${k + 1}`;
        const x2 = (await dataset(id, 'profiles/x2', { rows: rowsQ })).data[0];
        const vals = await Promise.all(panels.map(({ name }) => dataset(id, `profiles/${name}`, { rows: rowsQ })));
        if (mine !== pending) return;  // the slider moved on
        panels.forEach(({ key, name, p }, i) => {
            const v = vals[i].data[0];
            p.set({ ...lineOption({ x: `${name} (${vals[i].units})`, y: 'x2 (D50)', series: [{ name, data: zip(v, x2) }] }) });
            p.setCsv(() => saveBlob(csvOf({ x2, [name]: v }), `profile_${key}_row${k}.csv`));
        });
        if (phase) {
            const [a, b] = await Promise.all([dataset(id, `profiles/${gp}`, { rows: rowsQ }), dataset(id, `profiles/${gpp}`, { rows: rowsQ })]);
            const now = zip(a.data[0], b.data[0]);
            const series = [];
            if (history) series.push({ name: 'all outputs', data: history, scatter: true, symbolSize: 2, color: '#b8c4d0' });
            series.push({ name: `γ = ${fmt(gammas[k])}`, data: now, scatter: true, symbolSize: 6, color: '#c0392b' });
            phase.set(lineOption({ x: 'γ', y: `γ′ (${b.units})`, series, scatter: true }));
            phase.setCsv(() => saveBlob(csvOf({ gamma: a.data[0], gamma_p: b.data[0] }), `phase_plane_row${k}.csv`));
        }
    }
    let t = null;
    slider.addEventListener('input', () => { clearTimeout(t); t = setTimeout(() => drawRow(Number(slider.value)), 120); });
    await drawRow(rows - 1);
}

async function particlePanel(root, id, ds, snaps, spec) {
    const strains = (spec?.outputs?.snapshots || []).slice().sort((a, b) => a - b);
    const snapSel = h('select', { 'data-testid': 'snapshot' }, snaps.map((s, i) => h('option', { value: s }, `${s} (γ = ${fmt(strains[i])})`)));
    const colourSel = h('select', { 'data-testid': 'colour' });
    const time = h('span.muted', { 'data-testid': 'draw-time' });
    const view = new ParticleView();
    const name = () => `snapshot_${snapSel.value}_${colourSel.value}`;
    const tools = h('div.row', {}, 'snapshot ', snapSel, ' colour ', colourSel,
        h('button', { onclick: () => view.savePng(name()) }, 'PNG'),
        h('button', { onclick: () => view.saveSvg(name()) }, 'SVG'),
        h('button', { onclick: async () => saveBlob(await datasetCsv(id, `snapshots/${snapSel.value}/${colourSel.value}`), `${name()}.csv`) }, 'CSV'), time);
    root.append(h('div.card', { 'data-testid': 'particle-view' }, tools, view.el, view.legend));
    const cache = new Map();
    const fetchCol = (p) => { if (!cache.has(p)) cache.set(p, dataset(id, p).then((d) => d.data)); return cache.get(p); };
    const COLOURS = [['u1', 'displacement u1'], ['u2', 'displacement u2'], ['rotation', 'rotation'], ['body_force', 'body force']];
    function fillColours() {
        const cur = colourSel.value;
        colourSel.replaceChildren(...COLOURS.filter(([k]) => ds.has(`snapshots/${snapSel.value}/${k}`)).map(([k, l]) => h('option', { value: k }, l)));
        if ([...colourSel.options].some((o) => o.value === cur)) colourSel.value = cur;
    }
    async function draw() {
        const s = snapSel.value, c = colourSel.value;
        const [x, y, r, v] = await Promise.all(['x', 'y', 'r', c].map((k) => fetchCol(`snapshots/${s}/${k}`)));
        const ms = view.setData({ x, y, r, values: v, label: COLOURS.find((e) => e[0] === c)[1] });
        time.textContent = `drawn in ${ms.toFixed(0)} ms`;
    }
    snapSel.addEventListener('change', () => { fillColours(); draw(); });
    colourSel.addEventListener('change', draw);
    fillColours();
    await draw();
}

function voidPanel(root, id, ds, grid) {
    const voids = [...ds.keys()].filter((p) => /void/i.test(p));
    root.append(h('h2', {}, 'Void cells'));
    if (!voids.length) {
        root.append(h('p.muted', { 'data-testid': 'void-cells' }, 'Void cells are not recorded in this payload.'));
        return;
    }
    // Whatever void-cell tables the payload holds: 2-D ones as heat maps, 1-D ones as curves.
    for (const p of voids) {
        const panel = plotPanel(`Void cells — ${p}`, { name: p.replace(/\//g, '_'), csv: async () => saveBlob(await datasetCsv(id, p), `${p.replace(/\//g, '_')}.csv`) });
        grid.append(panel.el);
        dataset(id, p).then((d) => {
            if (Array.isArray(d.data[0])) {
                const cells = d.data.flatMap((row, i) => row.map((v, j) => [j, i, v]));
                panel.set(heatOption({ x: 'column', y: 'row', xs: d.data[0].map((_, j) => j), ys: d.data.map((_, i) => i), cells, label: d.units }));
            } else {
                panel.set(lineOption({ x: 'row', y: d.units, series: [{ name: p, data: d.data.map((v, i) => [i, v]) }] }));
            }
        });
    }
}

function datasetTable(root, id, list) {
    const rows = list.map((d) => h('tr', {},
        h('td', {}, d.path), h('td', {}, d.dims.join(' × ')), h('td', {}, d.dtype), h('td', {}, d.units),
        h('td.muted', {}, d.description),
        h('td', {}, d.dims.length <= 2 ? h('button', { onclick: async () => saveBlob(await datasetCsv(id, d.path.replace(/^\//, '')), `${d.path.replace(/^\//, '').replace(/\//g, '_')}.csv`) }, 'CSV') : '')));
    root.append(h('h2', {}, 'Datasets'), h('table', { 'data-testid': 'datasets' },
        h('thead', {}, h('tr', {}, ['path', 'dims', 'dtype', 'units', 'description', ''].map((t) => h('th', {}, t)))), h('tbody', {}, rows)));
}
