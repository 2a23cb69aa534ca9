// ECharts, trimmed to what the pages draw (tree-shaken by esbuild): line/scatter plots and heat
// maps, canvas renderer on screen, SVG renderer for SVG downloads.
import * as echarts from 'echarts/core';
import { LineChart, ScatterChart, HeatmapChart, CustomChart } from 'echarts/charts';
import { GridComponent, TooltipComponent, LegendComponent, TitleComponent, DataZoomComponent,
    VisualMapComponent } from 'echarts/components';
import { CanvasRenderer, SVGRenderer } from 'echarts/renderers';
import { h, saveBlob } from './dom.js';

echarts.use([LineChart, ScatterChart, HeatmapChart, CustomChart, GridComponent, TooltipComponent,
    LegendComponent, TitleComponent, DataZoomComponent, VisualMapComponent, CanvasRenderer,
    SVGRenderer]);

const charts = new Set();
window.addEventListener('resize', () => charts.forEach((c) => c.resize()));

/// Disposes the charts of a page that is going away (they hold canvases and listeners).
export function disposeAll() {
    charts.forEach((c) => c.dispose());
    charts.clear();
}

/// Disposes one panel's chart (a page that redraws a section).
export function disposePanel(panel) {
    charts.delete(panel.chart);
    panel.chart.dispose();
}

/// A plot panel: title, chart and its download buttons (PNG, SVG, and CSV of the datasets it
/// shows, via csv()). Returns {el, chart, set(option)}.
export function plotPanel(title, { name, csv, height } = {}) {
    const box = h('div.chart', { role: 'img', 'aria-label': title, style: height ? { height: `${height}px` } : {} });
    const file = name || title.replace(/[^A-Za-z0-9]+/g, '_');
    const panel = { option: null, csv };
    const csvButton = h('button', { onclick: () => panel.csv && panel.csv(), title: 'download the plotted data as CSV', hidden: !csv }, 'CSV');
    // The CSV may be set later (a profile's CSV is the row the slider shows).
    panel.setCsv = (fn) => { panel.csv = fn; csvButton.hidden = false; };
    const tools = h('div.tools', {},
        h('button', { onclick: () => savePng(panel, file), title: 'download PNG' }, 'PNG'),
        h('button', { onclick: () => saveSvg(panel, file), title: 'download SVG' }, 'SVG'), csvButton);
    // An HTML legend (lineOption's htmlLegend): every entry visible, wrapping, whatever the width.
    const legend = h('ul.series-legend', { hidden: true, 'aria-label': `legend of ${title}` });
    panel.el = h('div.plot', { 'data-plot': file }, h('h3', {}, title), legend, box, tools);
    panel.chart = echarts.init(box, null, { renderer: 'canvas' });
    charts.add(panel.chart);
    // The panel is built before it is attached (size 0 then): follow the box's real size.
    new ResizeObserver(() => { if (!panel.chart.isDisposed()) panel.chart.resize(); }).observe(box);
    panel.set = (option) => {
        panel.option = option;
        panel.chart.setOption(option, true);
        // What is drawn, readable without the canvas (tests; and a hint for assistive tools).
        const names = (option.series || []).map((s) => s.name).filter(Boolean);
        panel.el.dataset.series = names.join('|');
        panel.el.dataset.xName = option.xAxis?.name ?? '';
        panel.el.dataset.yName = option.yAxis?.name ?? '';
        box.setAttribute('aria-label', `${title}: ${option.yAxis?.name ?? ''} against ${option.xAxis?.name ?? ''}`);
        panel.el.dataset.errorBars = String((option.series || []).filter((x) => x.type === 'custom').length);
        const vm = option.visualMap;
        if (vm) { panel.el.dataset.vmin = String(vm.min); panel.el.dataset.vmax = String(vm.max); }
        const entries = option.htmlLegend || [];
        legend.hidden = !entries.length;
        legend.replaceChildren(...entries.map((e) => h('li', {}, h('span.swatch', { style: { background: e.color }, 'aria-hidden': 'true' }), e.name)));
    };
    return panel;
}

function savePng(panel, file) {
    const url = panel.chart.getDataURL({ type: 'png', pixelRatio: 2, backgroundColor: '#fff' });
    // Decoded here: fetch() of a data: URL is refused by the page's CSP (connect-src 'self').
    const bin = atob(url.slice(url.indexOf(',') + 1));
    const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
    saveBlob(new Blob([bytes], { type: 'image/png' }), `${file}.png`);
}

/// SVG needs ECharts' SVG renderer: the same option is drawn once more, off screen.
export function svgOf(option, width = 800, height = 480) {
    const div = h('div', { style: { width: `${width}px`, height: `${height}px`, position: 'absolute', left: '-9999px' } });
    document.body.append(div);
    const c = echarts.init(div, null, { renderer: 'svg', width, height });
    // The page's HTML legend is not in the drawing: give the SVG ECharts' own (all entries).
    const legend = option.htmlLegend ? { legend: { top: 0, type: 'plain' }, grid: { ...option.grid, top: 30 + 22 * Math.ceil(option.htmlLegend.length / 3) } } : {};
    c.setOption({ ...option, ...legend, animation: false });
    const svg = c.renderToSVGString();
    c.dispose();
    div.remove();
    return svg;
}

function saveSvg(panel, file) {
    if (!panel.option) return;
    saveBlob(new Blob([svgOf(panel.option)], { type: 'image/svg+xml' }), `${file}.svg`);
}

/// Axis tick labels that stay short for tiny strains (1e-6) and large counts alike.
function tick(v) {
    if (v === 0) return '0';
    const a = Math.abs(v);
    return a < 1e-3 || a >= 1e5 ? v.toExponential(1) : String(Number(v.toPrecision(4)));
}

/// Distinct colours for the curves of one plot (the HTML legend names them).
export const CURVE_COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2'];

/// Error bars (a custom series): vertical whiskers with caps at [x, lo, hi].
function errorBars(name, data, color) {
    return {
        type: 'custom', name, data, silent: true, z: 1, tooltip: { show: false }, encode: { x: 0, y: [1, 2] },
        renderItem: (params, api) => {
            const a = api.coord([api.value(0), api.value(1)]), b = api.coord([api.value(0), api.value(2)]);
            const style = { stroke: color, lineWidth: 1 };
            return { type: 'group', children: [
                { type: 'line', shape: { x1: a[0], y1: a[1], x2: b[0], y2: b[1] }, style },
                { type: 'line', shape: { x1: a[0] - 3, y1: a[1], x2: a[0] + 3, y2: a[1] }, style },
                { type: 'line', shape: { x1: b[0] - 3, y1: b[1], x2: b[0] + 3, y2: b[1] }, style }] };
        },
    };
}

/// Line plot option: series = [{name, data: [[x, y], ...], errors?: [[x, lo, hi], ...]}].
/// htmlLegend: the legend as an HTML list above the chart (every entry visible, wrapping),
/// the curves coloured from CURVE_COLOURS unless they name a colour.
export function lineOption({ x, y, series, scatter = false, htmlLegend = false }) {
    if (htmlLegend) series = series.map((s, k) => ({ ...s, color: s.color || CURVE_COLOURS[k % CURVE_COLOURS.length] }));
    const bars = series.filter((s) => s.errors).map((s) => errorBars(s.name, s.errors, s.color));
    return {
        animation: false,
        grid: { left: 70, right: 20, top: series.length > 1 && !htmlLegend ? 50 : 30, bottom: 55 },
        tooltip: { trigger: scatter ? 'item' : 'axis' },
        legend: series.length > 1 && !htmlLegend ? { top: 0, type: 'scroll' } : undefined,
        htmlLegend: htmlLegend ? series.map((s) => ({ name: s.errors ? `${s.name} ± s.e.` : s.name, color: s.color })) : undefined,
        xAxis: { type: 'value', name: x, nameLocation: 'middle', nameGap: 30, scale: true, axisLabel: { formatter: tick } },
        yAxis: { type: 'value', name: y, nameLocation: 'middle', nameGap: 52, scale: true, axisLabel: { formatter: tick } },
        dataZoom: [{ type: 'inside', xAxisIndex: 0 }, { type: 'inside', yAxisIndex: 0 }],
        series: series.map((s) => ({
            type: s.scatter || scatter ? 'scatter' : 'line', name: s.name, data: s.data,
            showSymbol: !!(s.scatter || scatter), symbolSize: s.symbolSize || 4, sampling: 'lttb',
            lineStyle: { width: 1.5, type: s.dashed ? 'dashed' : 'solid' }, itemStyle: s.color ? { color: s.color } : undefined,
            large: s.data.length > 2000,
        })).concat(bars),
    };
}

/// Heat map over a regular grid: cells = [[i, j, value]], xs / ys the bin centres (or labels).
/// diverging: a blue–white–red map centred on 0 (range ± the largest |value|), for signed
/// quantities; left: the room for the y labels (px).
export function heatOption({ x, y, xs, ys, cells, label, diverging = false, left = 95 }) {
    const vals = cells.map((c) => c[2]).filter(Number.isFinite);
    const m = Math.max(...vals.map(Math.abs), 1e-12);
    const range = diverging ? { min: -m, max: m, inRange: { color: ['#313695', '#74add1', '#f7f7f7', '#f46d43', '#a50026'] } }
        : { min: Math.min(...vals, 0), max: Math.max(...vals, 1e-12), inRange: { color: ['#313695', '#74add1', '#e0f3f8', '#fee090', '#f46d43', '#a50026'] } };
    return {
        animation: false,
        grid: { left, right: 90, top: 20, bottom: 55 },
        tooltip: { formatter: (p) => `${x} ${xs[p.data[0]]}<br>${y} ${ys[p.data[1]]}<br>${label} ${p.data[2].toPrecision(4)}` },
        xAxis: { type: 'category', data: xs, name: x, nameLocation: 'middle', nameGap: 30 },
        yAxis: { type: 'category', data: ys, name: y, nameLocation: 'middle', nameGap: left - 17 },
        visualMap: { ...range, calculable: true, precision: 3, orient: 'vertical', right: 0, top: 'middle', text: [label, ''] },
        series: [{ type: 'heatmap', data: cells }],
    };
}
