// proto/openapi.yaml is a valid OpenAPI 3.1 document (swagger-parser validates it against the
// official OpenAPI 3.1 schema and resolves every $ref, proto/schemas/*.json included), every
// schema in it compiles as JSON Schema 2020-12 (ajv: patterns, formats, keywords), and it keeps
// the habits the live check relies on: each operation has an operationId, declares 405, and,
// unless it is public (security: []), declares 401.
// Usage: node openapi_lint.mjs OPENAPI.yaml
import { loadContract, compileSchema, METHODS } from './openapi_contract.mjs';

const file = process.argv[2];
if (!file) {
    console.error('usage: node openapi_lint.mjs OPENAPI.yaml');
    process.exit(2);
}
const problems = [];
let api;
try {
    api = await loadContract(file);
} catch (e) {
    console.error(`${file}: not a valid OpenAPI document:\n${e.message}`);
    process.exit(1);
}
let operations = 0, schemas = 0;
const tryCompile = (where, schema) => {
    try {
        compileSchema(schema);
        ++schemas;
    } catch (e) {
        problems.push(`${where}: schema does not compile: ${e.message}`);
    }
};
const ids = new Set();
for (const [path, item] of Object.entries(api.paths)) {
    for (const method of METHODS) {
        const op = item[method];
        if (!op) continue;
        ++operations;
        const where = `${method.toUpperCase()} ${path}`;
        if (!op.operationId) problems.push(`${where}: no operationId`);
        else if (ids.has(op.operationId)) problems.push(`${where}: operationId ${op.operationId} twice`);
        else ids.add(op.operationId);
        const security = op.security ?? api.security ?? [];
        const isPublic = security.length === 0 || security.every((s) => Object.keys(s).length === 0);
        if (!op.responses['405']) problems.push(`${where}: no 405 (every path answers other methods with 405)`);
        if (!isPublic && !op.responses['401']) problems.push(`${where}: needs a token but declares no 401`);
        for (const p of [...(item.parameters ?? []), ...(op.parameters ?? [])]) {
            if (p.schema) tryCompile(`${where} parameter ${p.name}`, p.schema);
        }
        for (const [type, media] of Object.entries(op.requestBody?.content ?? {})) {
            if (media.schema) tryCompile(`${where} request ${type}`, media.schema);
        }
        for (const [status, r] of Object.entries(op.responses)) {
            if (!/^[1-5][0-9][0-9]$/.test(status)) problems.push(`${where}: response key ${status}`);
            for (const [name, h] of Object.entries(r.headers ?? {})) {
                if (h.schema) tryCompile(`${where} ${status} header ${name}`, h.schema);
            }
            for (const [type, media] of Object.entries(r.content ?? {})) {
                if (media.schema) tryCompile(`${where} ${status} ${type}`, media.schema);
            }
        }
    }
}
for (const p of problems) console.error(p);
console.log(`openapi lint: ${operations} operations, ${schemas} schemas compiled, ${problems.length} problems`);
process.exit(problems.length ? 1 : 0);
