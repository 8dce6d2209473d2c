// What the library tests share: a small configuration, the bits of a float32 vector, the check that a
// call throws the library's error with a status, and the skip option for a machine without the library
// (ctest sets ISC3_LIBRARY to the built one).
'use strict';
const assert = require('node:assert/strict');
const isc3 = require('..');

const SMALL = '[episode]\nlength_slots = 150\nwarmup_slots = 10\n[env]\npsnr_mode = "fixed"\n';
const bits = (f32) => Array.from(new Uint32Array(Float32Array.from(f32).buffer));

// fn throws an Isc3Error with this C status (and a message matching pattern, when given).
function throwsIsc3(fn, status, pattern) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof isc3.Isc3Error, `${e && e.name}: ${e && e.message}`);
    assert.equal(e.status, status, e.message);
    if (pattern) assert.match(e.message, pattern);
    return true;
  });
}

function needsLibrary() {
  try {
    isc3.findLibrary();
    return {};
  } catch (e) {
    return { skip: `no libisc3: ${e.message.split('\n')[0]} (set ISC3_LIBRARY)` };
  }
}

module.exports = { SMALL, bits, throwsIsc3, need: needsLibrary() };
