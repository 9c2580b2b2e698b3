// pkg/README.md, the JS API reference, documents every export of pkg/cascal.js under its own
// heading, and no heading names something that does not exist. Run: node --test tests/node/
//
// Headings the test reads (code spans only; other headings are prose):
//   ### `fitGp(request)`            a function: the name before "("
//   ### `GpModel`                   a class; the #### headings after it, up to the next ###,
//   #### `model.predict(xq, o?)`      are its members: an instance method or getter after
//   #### `GpModel.fromJSON(file)`     "<lower-case name>.", a static one after "<Class>."
// wasm-bindgen's own exports (the default `init`, `initSync`) and `free()` on every class
// are documented once in the "Loading" and "Memory" sections, not per export.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as cascal from '../../pkg/cascal.node.js';

const GENERATED = new Set(['default', 'initSync']);
const GENERATED_MEMBERS = new Set(['constructor', 'free']);
const isClass = (v) => typeof v === 'function' && /^class\b/.test(Function.prototype.toString.call(v));

/** The API as the module exports it: {functions: [name], classes: {Name: {statics, members}}}. */
function api() {
  const functions = [];
  const classes = {};
  for (const [name, v] of Object.entries(cascal)) {
    if (GENERATED.has(name)) continue;
    if (!isClass(v)) { functions.push(name); continue; }
    const statics = Object.getOwnPropertyNames(v).filter((s) => !['length', 'name', 'prototype'].includes(s) && !s.startsWith('__'));
    const members = Object.getOwnPropertyNames(v.prototype).filter((p) => !GENERATED_MEMBERS.has(p) && !p.startsWith('__'));
    classes[name] = { statics: statics.sort(), members: members.sort() };
  }
  return { functions: functions.sort(), classes };
}

/** The reference's headings, read as {functions, classes: {Name: {statics, members}}}. */
export function headings(markdown) {
  const functions = [];
  const classes = {};
  const problems = [];
  let current = null;
  let fenced = false;
  for (const [i, line] of markdown.split('\n').entries()) {
    if (/^(`{3,}|~{3,})/.test(line)) fenced = !fenced;
    if (fenced) continue;
    const h = /^(#{2,4})\s+`([^`]+)`/.exec(line);
    const level = /^(#{1,6})\s/.exec(line)?.[1].length;
    if (level && level <= 3 && !h) current = null;
    if (!h) continue;
    const [, hashes, code] = h;
    if (hashes.length === 3) {
      const fn = /^(\w+)\(/.exec(code);
      const cls = /^([A-Z]\w*)$/.exec(code);
      if (fn) { functions.push(fn[1]); current = null; } else if (cls) { current = cls[1]; classes[current] = { statics: [], members: [] }; } else problems.push(`line ${i + 1}: ### \`${code}\` is neither name(args) nor a class`);
    } else if (hashes.length === 4) {
      const m = /^(\w+)\.(\w+)/.exec(code);
      if (!current || !m) { problems.push(`line ${i + 1}: #### \`${code}\` is not a member under a ### class heading`); continue; }
      (m[1] === current ? classes[current].statics : classes[current].members).push(m[2]);
    }
  }
  for (const c of Object.values(classes)) { c.statics.sort(); c.members.sort(); }
  return { functions: functions.sort(), classes, problems };
}

const reference = headings(readFileSync(new URL('../../pkg/README.md', import.meta.url), 'utf8'));
const actual = api();

test('pkg/README.md headings are all readable as a function, a class or a class member', () => {
  assert.deepEqual(reference.problems, []);
});

test('every function export of pkg/cascal.js has a heading in pkg/README.md, and every function heading exists', () => {
  assert.deepEqual(actual.functions.filter((f) => !reference.functions.includes(f)), [], 'exports without a ### `name(...)` heading');
  assert.deepEqual(reference.functions.filter((f) => !actual.functions.includes(f)), [], 'headings for functions pkg/cascal.js does not export');
  assert.equal(new Set(reference.functions).size, reference.functions.length, 'a function documented twice');
});

test('every class and each of its static and instance members has a heading, and every member heading exists', () => {
  assert.deepEqual(Object.keys(actual.classes).sort(), Object.keys(reference.classes).sort(), 'classes documented vs exported');
  for (const [name, c] of Object.entries(actual.classes)) {
    const doc = reference.classes[name];
    assert.deepEqual(doc.statics, c.statics, `${name}: static members documented (####  \`${name}.x(...)\`) vs exported`);
    assert.deepEqual(doc.members, c.members, `${name}: instance members documented (#### \`obj.x(...)\`) vs exported`);
  }
});

test('the heading reader', () => {
  const md = '## Intro\n### `fitGp(request)`\n### `GpModel`\n#### `GpModel.fromJSON(file)`\n#### `model.predict(xq)`\n```js\n### `notAHeading()`\n```\n## Other\n#### `x.y()`\n';
  const h = headings(md);
  assert.deepEqual(h.functions, ['fitGp']);
  assert.deepEqual(h.classes, { GpModel: { statics: ['fromJSON'], members: ['predict'] } });
  assert.equal(h.problems.length, 1);
});
