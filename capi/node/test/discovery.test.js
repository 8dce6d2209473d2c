// Where the package finds libisc3 (ISC3_LIBRARY, the source tree, the install prefixes, the dynamic
// linker) and what it says when none has it. Nothing is loaded here except in the child processes.
'use strict';
const test = require('node:test');
const assert = require('node:assert/strict');
const fs = require('fs');
const os = require('os');
const path = require('path');
const { spawnSync } = require('child_process');
const isc3 = require('..');

function tmpTree() {
  const root = fs.mkdtempSync(path.join(os.tmpdir(), 'isc3-node-'));
  const pkg = path.join(root, 'tree', 'capi', 'node');
  fs.mkdirSync(pkg, { recursive: true });
  return { root, pkg, treeLib: path.join(root, 'tree', 'build', 'lib', 'libisc3.so'), prefix: path.join(root, 'prefix') };
}

function touch(p) {
  fs.mkdirSync(path.dirname(p), { recursive: true });
  fs.writeFileSync(p, '');
  return p;
}

test('the source tree library is ../../build/lib of the package', () => {
  assert.equal(isc3.sourceTreeLibrary('/r/capi/node'), '/r/build/lib/libisc3.so');
  assert.equal(isc3.sourceTreeLibrary(), path.resolve(__dirname, '..', '..', '..', 'build', 'lib', 'libisc3.so'));
});

test('the default prefixes are node\'s and /usr/local', () => {
  const got = isc3.installPrefixLibraries();
  const nodePrefix = path.dirname(path.dirname(process.execPath));
  assert.ok(got.includes(path.join(nodePrefix, 'lib', 'libisc3.so')), got.join());
  assert.ok(got.includes('/usr/local/lib/libisc3.so'), got.join());
  assert.ok(got.some((p) => /-linux-gnu/.test(p)), got.join());
});

test('the order: ISC3_LIBRARY, source tree, install prefix, system', (t) => {
  const d = tmpTree();
  t.after(() => fs.rmSync(d.root, { recursive: true, force: true }));
  const find = (env = {}, systemLookup = () => false) =>
    isc3.findLibrary({ env, packageDir: d.pkg, prefixes: [d.prefix], systemLookup });
  assert.throws(() => find(), isc3.LibraryNotFoundError);
  assert.deepEqual(find({}, (name) => name === 'libisc3.so.0'), { path: 'libisc3.so.0', where: 'system' });
  const multiarch = isc3.installPrefixLibraries([d.prefix])[1];
  touch(multiarch);
  assert.deepEqual(find({}, () => true), { path: multiarch, where: 'install prefix' });
  touch(path.join(d.prefix, 'lib', 'libisc3.so'));
  assert.deepEqual(find(), { path: path.join(d.prefix, 'lib', 'libisc3.so'), where: 'install prefix' });
  touch(d.treeLib);
  assert.deepEqual(find(), { path: d.treeLib, where: 'source tree' });
  assert.deepEqual(find({ ISC3_LIBRARY: '/elsewhere/libisc3.so' }), { path: '/elsewhere/libisc3.so', where: 'ISC3_LIBRARY' });
  assert.deepEqual(find({ ISC3_LIBRARY: '' }), { path: d.treeLib, where: 'source tree' });
});

test('the error names every place it looked', (t) => {
  const d = tmpTree();
  t.after(() => fs.rmSync(d.root, { recursive: true, force: true }));
  const err = (() => {
    try {
      isc3.findLibrary({ env: {}, packageDir: d.pkg, prefixes: [d.prefix], systemLookup: () => false });
    } catch (e) {
      return e;
    }
    return null;
  })();
  assert.ok(err instanceof isc3.LibraryNotFoundError);
  assert.match(err.message, /\$ISC3_LIBRARY: not set/);
  assert.ok(err.message.includes(`the source tree: ${d.treeLib} (not there)`), err.message);
  for (const p of isc3.installPrefixLibraries([d.prefix])) assert.ok(err.message.includes(p), p);
  assert.match(err.message, /libisc3\.so\.0/);
  assert.match(err.message, /cmake --install/);
});

// The folder koffi is installed in (capi/node/node_modules, or one on NODE_PATH): the copies of the package
// made below find it through NODE_PATH.
const koffiModules = (() => {
  try {
    return path.dirname(path.dirname(require.resolve('koffi/package.json')));
  } catch (e) {
    return null;
  }
})();
const lib = process.env.ISC3_LIBRARY;
const needKoffi = koffiModules ? {} : { skip: 'koffi is not installed (npm install in capi/node)' };
const needLib = !koffiModules ? needKoffi : lib ? {} : { skip: 'ISC3_LIBRARY is not set' };

function node(code, env, cwd) {
  return spawnSync(process.execPath, ['-e', code], { env, cwd, encoding: 'utf8', timeout: 60000 });
}

test('loading through ISC3_LIBRARY, the source tree and an install prefix', needLib, (t) => {
  const d = tmpTree();
  t.after(() => fs.rmSync(d.root, { recursive: true, force: true }));
  const base = Object.assign({}, process.env, {
    NODE_PATH: [koffiModules, process.env.NODE_PATH].filter(Boolean).join(path.delimiter),
  });
  delete base.ISC3_LIBRARY;
  const here = path.resolve(__dirname, '..');
  // ISC3_LIBRARY
  let out = node(`const i = require(${JSON.stringify(here)}); console.log(i.libraryPath(), i.version().abi)`,
    Object.assign({}, base, { ISC3_LIBRARY: lib }), d.root);
  assert.equal(out.status, 0, out.stderr);
  assert.equal(out.stdout.trim(), `${lib} 3`);  // the ABI of this binding (index.js) and of the library
  // The source tree: a copy of the package beside build/lib/libisc3.so.
  fs.copyFileSync(path.join(here, 'index.js'), path.join(d.pkg, 'index.js'));
  fs.mkdirSync(path.dirname(d.treeLib), { recursive: true });
  fs.symlinkSync(lib, d.treeLib);
  out = node(`console.log(require(${JSON.stringify(path.join(d.pkg, 'index.js'))}).libraryPath())`, base, d.root);
  assert.equal(out.status, 0, out.stderr);
  assert.equal(out.stdout.trim(), d.treeLib);
  // An install prefix: the copy without a tree, the library under <prefix>/lib (prefixes given explicitly).
  fs.unlinkSync(d.treeLib);
  fs.mkdirSync(path.join(d.prefix, 'lib'), { recursive: true });
  fs.symlinkSync(lib, path.join(d.prefix, 'lib', 'libisc3.so'));
  out = node(`const i = require(${JSON.stringify(path.join(d.pkg, 'index.js'))});
    const f = i.findLibrary({ prefixes: [${JSON.stringify(d.prefix)}] }); console.log(f.where, i.loadLibrary(f.path).path)`,
  base, d.root);
  assert.equal(out.status, 0, out.stderr);
  assert.equal(out.stdout.trim(), `install prefix ${path.join(d.prefix, 'lib', 'libisc3.so')}`);
});

test('a bad ISC3_LIBRARY is an error naming it, not a fallback', needKoffi, () => {
  const env = Object.assign({}, process.env, { ISC3_LIBRARY: '/nonexistent/libisc3.so' });
  const out = node(`try { require(${JSON.stringify(path.resolve(__dirname, '..'))}).loadLibrary(); }
    catch (e) { console.log(e.message); process.exit(3); }`, env, os.tmpdir());
  assert.equal(out.status, 3, out.stderr);
  assert.match(out.stdout, /\/nonexistent\/libisc3\.so \(from \$ISC3_LIBRARY\)/);
});
