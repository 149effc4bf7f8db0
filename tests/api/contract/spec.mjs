// api/openapi.yaml as the contract test reads it: the operations, the schema of each response
// and request, and an ajv validator (JSON Schema 2020-12, the dialect of OpenAPI 3.1) for them.

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repo = path.resolve(here, '..', '..', '..');
export const specFile = path.join(repo, 'api', 'openapi.yaml');
const require = createRequire(path.join(repo, 'web', 'package.json'));
const YAML = require('yaml');
const Ajv2020 = require('ajv/dist/2020').default;
const addFormats = require('ajv-formats').default;

const ROOT = 'ddrive-openapi';  // the $id the component schemas live under in ajv
const METHODS = ['get', 'put', 'post', 'delete', 'patch', 'head', 'options'];

// '#/components/schemas/X' -> 'ddrive-openapi#/$defs/X', in a deep copy.
function rewriteRefs(node) {
  if (Array.isArray(node)) return node.map(rewriteRefs);
  if (node === null || typeof node !== 'object') return node;
  const out = {};
  for (const [key, value] of Object.entries(node)) {
    if (key === '$ref' && typeof value === 'string' && value.startsWith('#/components/schemas/')) {
      out[key] = `${ROOT}#/$defs/${value.slice('#/components/schemas/'.length)}`;
    } else {
      out[key] = rewriteRefs(value);
    }
  }
  return out;
}

// Follows a '#/components/...' reference inside the document.
function resolve(doc, node) {
  let current = node;
  for (let hops = 0; current && current.$ref && hops < 10; ++hops) {
    const parts = current.$ref.replace(/^#\//, '').split('/').map((p) => p.replace(/~1/g, '/').replace(/~0/g, '~'));
    current = parts.reduce((at, part) => (at ? at[part] : undefined), doc);
  }
  return current;
}

const mediaType = (contentType) => (contentType || '').split(';')[0].trim().toLowerCase();

export class Spec {
  constructor(text = fs.readFileSync(specFile, 'utf8')) {
    this.text = text;
    this.doc = YAML.parse(text);
    // Strict, so that a misspelt keyword in the spec is an error rather than no check; but a
    // `required` may name properties that a sibling of an allOf defines (EffectiveConfig), and
    // a required name nobody sends fails against the server's responses anyway.
    this.ajv = new Ajv2020({ allErrors: true, strict: true, strictRequired: false, allowUnionTypes: true });
    addFormats(this.ajv);
    this.ajv.addSchema({ $id: ROOT, $defs: rewriteRefs(this.doc.components.schemas) });
    this.compiled = new Map();

    // Every operation: {operationId, method (upper case), path, op, responses, security}.
    this.operations = [];
    for (const [route, item] of Object.entries(this.doc.paths)) {
      for (const method of METHODS) {
        const op = item[method];
        if (!op) continue;
        const responses = {};
        for (const [status, response] of Object.entries(op.responses || {})) {
          responses[status] = resolve(this.doc, response);
        }
        this.operations.push({
          operationId: op.operationId,
          method: method.toUpperCase(),
          path: route,
          op,
          responses,
          needsToken: !(Array.isArray(op.security) && op.security.length === 0),
          requestBody: op.requestBody ? resolve(this.doc, op.requestBody) : null,
          websocket: Boolean(op.responses && op.responses['101']),
        });
      }
    }
    this.byId = new Map(this.operations.map((o) => [o.operationId, o]));
  }

  operation(operationId) {
    const op = this.byId.get(operationId);
    if (!op) throw new Error(`no operation '${operationId}' in api/openapi.yaml`);
    return op;
  }

  // The methods a path takes, as the spec lists them (upper case).
  methods(route) {
    return METHODS.filter((m) => this.doc.paths[route][m]).map((m) => m.toUpperCase());
  }

  validator(schema) {
    const key = JSON.stringify(schema);
    if (!this.compiled.has(key)) this.compiled.set(key, this.ajv.compile(rewriteRefs(schema)));
    return this.compiled.get(key);
  }

  component(name) {
    const schema = this.doc.components.schemas[name];
    if (!schema) throw new Error(`no schema '${name}' in components/schemas`);
    return { $ref: `#/components/schemas/${name}` };
  }

  // Validates `value` against `schema`: null when it conforms, else the errors as text.
  check(schema, value) {
    const validate = this.validator(schema);
    if (validate(value)) return null;
    return this.ajv.errorsText(validate.errors, { separator: '\n  ', dataVar: 'body' });
  }

  // The response object the spec declares for an operation and status, or null.
  response(operationId, status) {
    return this.operation(operationId).responses[String(status)] || null;
  }

  // The schema for a response's media type, or undefined when the type is not declared.
  responseSchema(response, contentType) {
    if (!response.content) return undefined;
    const entry = response.content[mediaType(contentType)];
    return entry ? entry.schema || {} : undefined;
  }

  requestSchema(operationId, contentType = 'application/json') {
    const body = this.operation(operationId).requestBody;
    if (!body || !body.content) return null;
    const entry = body.content[mediaType(contentType)];
    return entry ? entry.schema || {} : null;
  }

  // The branches of a oneOf component (e.g. the messages of a stream), by schema name.
  branches(name) {
    const schema = this.doc.components.schemas[name];
    return (schema.oneOf || []).map((branch) => {
      const ref = branch.$ref || '';
      return { name: ref.split('/').pop(), schema: branch };
    });
  }

  // The schema name of the 101 response of a WebSocket operation (its messages' union).
  streamUnion(operationId) {
    const response = this.response(operationId, 101);
    const schema = response && this.responseSchema(response, 'application/json');
    if (!schema || !schema.$ref) throw new Error(`${operationId}: no message schema on its 101 response`);
    return schema.$ref.split('/').pop();
  }

  // Object schemas reachable from what the server sends that would let an undescribed field
  // through: every schema with `properties` must say additionalProperties: false or
  // unevaluatedProperties: false, or be a fragment that only such a schema composes (allOf).
  openObjects() {
    const open = new Set();
    const seen = new Set();
    const walk = (node, where, closedAbove) => {
      if (!node || typeof node !== 'object') return;
      if (node.$ref) {
        const key = `${node.$ref}|${closedAbove}`;
        if (seen.has(key)) return;
        seen.add(key);
        walk(resolve(this.doc, node), node.$ref, closedAbove);
        return;
      }
      const closedHere = node.additionalProperties === false || node.unevaluatedProperties === false;
      if (node.properties && !closedHere && !closedAbove) open.add(where);
      for (const [name, child] of Object.entries(node.properties || {})) walk(child, `${where}/properties/${name}`, false);
      if (node.items) walk(node.items, `${where}/items`, false);
      if (node.additionalProperties && typeof node.additionalProperties === 'object') {
        walk(node.additionalProperties, `${where}/additionalProperties`, false);
      }
      // Every branch of an allOf holds of the whole object, so one closed branch closes the
      // others; the branches of oneOf and anyOf are closed only from above.
      const closes = (branch) => {
        const b = resolve(this.doc, branch) || {};
        return b.additionalProperties === false || b.unevaluatedProperties === false;
      };
      const closedAll = closedHere || closedAbove || (node.allOf || []).some(closes);
      (node.allOf || []).forEach((child, i) => walk(child, `${where}/allOf/${i}`, closedAll));
      for (const keyword of ['oneOf', 'anyOf']) {
        (node[keyword] || []).forEach((child, i) => walk(child, `${where}/${keyword}/${i}`, closedHere || closedAbove));
      }
    };
    for (const o of this.operations) {
      for (const [status, response] of Object.entries(o.responses)) {
        for (const [type, entry] of Object.entries(response.content || {})) {
          walk(entry.schema, `${o.operationId} ${status} ${type}`, false);
        }
      }
    }
    return [...open].sort();
  }
}

export { mediaType };
