// One line for a failed request, as the server put it (RFC 9457: status, title, detail, code).
export function problemText(e) {
    if (!e || !e.problem) return String(e && e.message ? e.message : e);
    const p = e.problem;
    const hint = e.status === 401 ? ' — sign in with your token' : '';
    return `${e.status} ${p.title || ''}: ${p.detail || ''}${p.code ? ` (${p.code})` : ''}${hint}`;
}
