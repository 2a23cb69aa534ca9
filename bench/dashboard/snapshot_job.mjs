// The dashboard benchmarks' scene: a 10,020-disk assembly given inline (xyr, disks on a 60 × 167
// grid, no compaction by the spec; the runner brings it to p0) sheared by 1e-6 with snapshots at
// 0 and 1e-6, run to success by a real demlabd. Returns the job's id.
const cols = 60, rows = 167, pitch = 1.45;  // 60 × 167 = 10,020 disks

function snapshotSpec(label) {
    let seed = 12345;
    const rand = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
    const lines = [`box ${cols * pitch} ${rows * pitch}`, `particles ${cols * rows}`];
    for (let j = 0; j < rows; ++j) {
        for (let i = 0; i < cols; ++i) lines.push(`${(i + 0.5) * pitch} ${(j + 0.5) * pitch} ${(0.45 + 0.95 * rand()) / 2}`);
    }
    return {
        schema_version: 1, series: 'II', seed: 1, label,
        assembly: { import: { format: 'xyr', content: lines.join('\n') + '\n' } },
        loading: { gamma_max: 1e-6 }, outputs: { snapshots: [0, 1e-6], profile_interval: 1e-6, timeseries_interval: 1e-6, slices: 16 },
    };
}

export async function runSnapshotJob(daemon, label) {
    const res = await fetch(`${daemon.base}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(snapshotSpec(label)) });
    const job = await res.json();
    if (res.status !== 202) throw new Error(JSON.stringify(job));
    for (;;) {
        const j = await (await fetch(`${daemon.base}/v1/jobs/${job.id}`)).json();
        if (j.state === 'succeeded') return job.id;
        if (['failed', 'cancelled'].includes(j.state)) throw new Error(JSON.stringify(j.error));
        await new Promise((r) => setTimeout(r, 200));
    }
}
