//! Functions a reader can hold: no function in www/*.js is longer than 100 lines (from the line of
//! its first token to the line of its last). Parsed with acorn; every function counts, nested
//! ones too (a long callback inside a short function fails on its own).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readdirSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parse } from 'acorn';

const WWW = resolve(dirname(fileURLToPath(import.meta.url)), '..', 'www');

export const MAX_LINES = 100;

const FUNCTIONS = new Set(['FunctionDeclaration', 'FunctionExpression', 'ArrowFunctionExpression']);

/** The name of a function node from itself or where it stands (`?` when anonymous). */
function nameOf(node, parent) {
  if (node.id) return node.id.name;
  const key = parent && (parent.key || parent.id || parent.left);
  if (key) return key.name ?? key.value ?? key.property?.name ?? '?';
  return '?';
}

/** Every function of `source` as `{name, start, end, lines}` (1-based lines). */
export function functionsOf(source) {
  const ast = parse(source, { ecmaVersion: 'latest', sourceType: 'module', locations: true });
  const out = [];
  const visit = (node, parent) => {
    if (FUNCTIONS.has(node.type)) {
      const start = node.loc.start.line;
      const end = node.loc.end.line;
      out.push({ name: nameOf(node, parent), start, end, lines: end - start + 1 });
    }
    for (const value of Object.values(node)) {
      const children = Array.isArray(value) ? value : [value];
      for (const child of children) {
        if (child && typeof child.type === 'string') visit(child, node);
      }
    }
  };
  visit(ast, null);
  return out;
}

test('the length check finds long functions, named, nested ones too', () => {
  const body = Array.from({ length: MAX_LINES }, (_, i) => `  x += ${i};`).join('\n');
  const source = `export function short() {\n  const long = () => {\n${body}\n  };\n}\nclass A {\n  m() { return 1; }\n}\n`;
  const found = functionsOf(source);
  const byName = Object.fromEntries(found.map((f) => [f.name, f]));
  assert.equal(byName.long.lines, MAX_LINES + 2);
  assert.equal(byName.short.lines, MAX_LINES + 4);
  assert.equal(byName.m.lines, 1);
});

test(`no function in www/*.js is longer than ${MAX_LINES} lines`, () => {
  const files = readdirSync(WWW).filter((f) => f.endsWith('.js')).sort();
  assert.ok(files.length >= 5, `www/*.js found: ${files}`);
  const long = [];
  for (const file of files) {
    for (const f of functionsOf(readFileSync(join(WWW, file), 'utf8'))) {
      if (f.lines > MAX_LINES) long.push(`www/${file}:${f.name}:${f.start}-${f.end} (${f.lines} lines)`);
    }
  }
  assert.deepEqual(long, [], `functions over ${MAX_LINES} lines:\n${long.join('\n')}`);
});
