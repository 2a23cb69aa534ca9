// The contract (proto/openapi.yaml) loaded and checked by swagger-parser, and a validator of one
// HTTP answer against it: its status is declared for the operation, its content type is one the
// operation declares and its body matches that schema, every header it sends is declared (and
// matches the header's schema), every required header is there.
import SwaggerParser from '@apidevtools/swagger-parser';
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';

export const METHODS = ['get', 'put', 'post', 'delete', 'options', 'head', 'patch', 'trace'];

// Framing and transport headers, which an OpenAPI document does not declare (Content-Type is
// the content map's key; OpenAPI ignores a Content-Type header entry).
const FRAMING = new Set(['content-type', 'content-length', 'connection', 'keep-alive',
    'transfer-encoding', 'date', 'server']);

/// swagger-parser's validate: the document against the OpenAPI 3.1 schema, every $ref resolved
/// (proto/schemas/*.json relative to the file), and the dereferenced document returned.
export async function loadContract(file) {
    return SwaggerParser.validate(file);
}

const ajv = new Ajv2020({ strict: true, strictRequired: false, allErrors: true, allowUnionTypes: true });
addFormats(ajv);
// Annotations: OpenAPI's `example` and demlab's x- keywords (x-series and so on, which
// demlab::spec enforces) are known to ajv, so strict mode still catches a misspelt keyword.
ajv.addVocabulary(['example']);
const compiled = new WeakMap();
const extensions = new Set();

// proto/schemas/*.json say "$schema": draft-07 and use no keyword that differs in 2020-12; the
// OpenAPI 3.1 dialect is 2020-12, so the embedded copies lose their $schema.
function withoutSchemaKeyword(s, seen = new Map()) {
    if (Array.isArray(s)) return s.map((x) => withoutSchemaKeyword(x, seen));
    if (!s || typeof s !== 'object') return s;
    if (seen.has(s)) return seen.get(s);
    const out = {};
    seen.set(s, out);
    for (const [k, v] of Object.entries(s)) {
        if (k === '$schema') continue;
        if (k.startsWith('x-') && !extensions.has(k)) {
            extensions.add(k);
            ajv.addKeyword(k);
        }
        out[k] = withoutSchemaKeyword(v, seen);
    }
    return out;
}

export function compileSchema(schema) {
    let v = compiled.get(schema);
    if (!v) {
        v = ajv.compile(withoutSchemaKeyword(schema));
        compiled.set(schema, v);
    }
    return v;
}

function mediaType(h) {
    return (h ?? '').split(';')[0].trim().toLowerCase();
}

function headerValue(schema, raw) {
    if (schema?.type === 'integer' || schema?.type === 'number') {
        return /^-?[0-9]+(\.[0-9]+)?$/.test(raw) ? Number(raw) : raw;
    }
    return raw;
}

/// The operation of `method` on the document's `path` (a template), or, for a method the path
/// does not have, every operation's 405 answer stands for it.
export function operationOf(api, path, method) {
    const item = api.paths[path];
    if (!item) throw new Error(`no path ${path} in the contract`);
    const op = item[method.toLowerCase()];
    if (op) return { op, id: op.operationId, methods: METHODS.filter((m) => item[m]) };
    const some = METHODS.map((m) => item[m]).find((o) => o?.responses?.['405']);
    return {
        op: some ? { responses: { 405: some.responses['405'] } } : { responses: {} },
        id: `${method.toUpperCase()} ${path}`, methods: METHODS.filter((m) => item[m]), other: true,
    };
}

/// Problems of one answer `res` ({status, headers (lower-case names), body: Buffer}) to `method`
/// on the documented `path`; an empty list when it matches the contract.
export function checkAnswer(api, path, method, res) {
    const { op } = operationOf(api, path, method);
    const problems = [];
    const r = op.responses[String(res.status)] ?? op.responses.default;
    if (!r) return [`status ${res.status} is not declared`];
    // Headers: each sent one declared, each required one sent, each value as its schema says.
    const declared = new Map(Object.entries(r.headers ?? {}).map(([k, h]) => [k.toLowerCase(), h]));
    for (const [name, value] of Object.entries(res.headers)) {
        if (FRAMING.has(name)) continue;
        const h = declared.get(name);
        if (!h) {
            problems.push(`header ${name} is not declared`);
            continue;
        }
        if (h.schema) {
            const v = compileSchema(h.schema);
            if (!v(headerValue(h.schema, value))) {
                problems.push(`header ${name}: '${value}' ${ajv.errorsText(v.errors)}`);
            }
        }
    }
    for (const [name, h] of declared) {
        if (h.required && !(name in res.headers)) problems.push(`required header ${name} missing`);
    }
    // Content: none declared means no body; else the type is declared and the body matches.
    const head = method.toUpperCase() === 'HEAD';
    const content = r.content ?? {};
    if (head || res.status === 304 || res.status === 204) {
        if (res.body.length) problems.push(`${res.body.length} body bytes on a ${head ? 'HEAD' : res.status} answer`);
        return problems;
    }
    const type = mediaType(res.headers['content-type']);
    if (Object.keys(content).length === 0) {
        if (res.body.length) problems.push(`body (${type}, ${res.body.length} bytes) but no content declared`);
        return problems;
    }
    const media = content[type] ?? content[`${type.split('/')[0]}/*`] ?? content['*/*'];
    if (!media) {
        problems.push(`content type '${type}' is not declared (declared: ${Object.keys(content).join(', ')})`);
        return problems;
    }
    if (!media.schema) return problems;
    let value;
    if (type === 'application/json' || type.endsWith('+json')) {
        try {
            value = JSON.parse(res.body.toString('utf8'));
        } catch {
            problems.push(`body is not JSON: ${res.body.toString('utf8').slice(0, 200)}`);
            return problems;
        }
    } else {
        value = media.schema.type === 'string' ? res.body.toString('latin1') : res.body;
    }
    const v = compileSchema(media.schema);
    if (!v(value)) problems.push(`body: ${ajv.errorsText(v.errors)}`);
    return problems;
}
