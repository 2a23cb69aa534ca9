// The dashboard's entry: a hash router over the pages, and the sign-in (a user's bearer token,
// kept for this browser tab only).
import { clear, h } from './dom.js';
import { token, setToken, whoami, onConnection, request, backoff } from './api.js';
import { disposeAll } from './charts.js';
import { problemText } from './problem.js';
import { jobsPage } from './jobs.js';
import { jobPage } from './job.js';
import { campaignPage } from './campaign.js';
import { submitPage } from './submit.js';

const root = document.getElementById('app');
let leave = null;

function signinPage(el) {
    const input = h('input', { type: 'password', name: 'token', size: 70, placeholder: 'token from: demlabd --data DIR user add NAME', autocomplete: 'off' });
    const out = h('p', { 'data-testid': 'signin-result' });
    const form = h('form.card', { onsubmit: async (e) => {
        e.preventDefault();
        setToken(input.value.trim());
        try { out.textContent = `Signed in: the server accepted the request (${await whoami()}).`; out.className = ''; }
        catch (err) { out.textContent = problemText(err); out.className = 'error'; setToken(''); }
        showWho();
    } }, h('label', {}, 'Token ', input), ' ', h('button.primary', { type: 'submit' }, 'Sign in'), ' ',
    h('button', { type: 'button', onclick: () => { setToken(''); input.value = ''; out.textContent = 'Signed out.'; showWho(); } }, 'Sign out'), out);
    clear(el, h('h1', {}, 'Sign in'),
        h('p.muted', {}, 'Requests carry Authorization: Bearer <token>. With no users the daemon runs in quickstart mode and needs none. What you see and may cancel is the server\'s decision.'), form);
}

function showWho() {
    document.getElementById('who').textContent = token() ? 'signed in with a token' : 'no token';
}

function routeTo() {
    if (leave) { leave(); leave = null; }
    disposeAll();
    const [path, q] = location.hash.replace(/^#/, '').split('?');
    const parts = (path || '/jobs').split('/').filter(Boolean);
    const params = new URLSearchParams(q || '');
    window.scrollTo(0, 0);
    if (parts[0] === 'job' && parts[1]) leave = jobPage(root, parts[1]);
    else if (parts[0] === 'campaign' && parts[1]) leave = campaignPage(root, parts[1]);
    else if (parts[0] === 'submit') submitPage(root);
    else if (parts[0] === 'signin') signinPage(root);
    else leave = jobsPage(root, params);
}

// The outage banner: shown while the daemon does not answer. Pages retry on their own; this
// also polls /v1/health so that the banner goes even on a page that sends nothing by itself.
function watchConnection() {
    const banner = document.getElementById('conn');
    let polling = false;
    onConnection(async (up) => {
        banner.hidden = up;
        if (up || polling) return;
        polling = true;
        for (let i = 0; polling; ++i) {
            await new Promise((r) => setTimeout(r, backoff(i)));
            try { await request('GET', '/v1/health'); polling = false; } catch { /* still away */ }
        }
    });
    onConnection((up) => { if (up) polling = false; });
}

window.addEventListener('hashchange', routeTo);
watchConnection();
showWho();
routeTo();
