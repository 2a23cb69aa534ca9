// Bundles the dashboard: node build.mjs OUT.js (run by CMake; see server/CMakeLists.txt).
// One ES module with ECharts and the experiment schema inside: demlabd serves it, nothing is
// fetched from elsewhere at run time.
import { build } from 'esbuild';

const out = process.argv[2] || 'dist/app.js';
await build({
    entryPoints: [new URL('./src/main.js', import.meta.url).pathname],
    bundle: true, minify: true, format: 'esm', target: 'es2020', outfile: out,
    legalComments: 'eof', logLevel: 'warning',
});
