// What the library tests share: a small configuration, the bits of a float32 vector, and the skip
// option for a machine without the library (ctest sets ISC3_LIBRARY to the built one).
'use strict';
const isc3 = require('..');

const SMALL = '[episode]\nlength_slots = 150\nwarmup_slots = 10\n[env]\npsnr_mode = "fixed"\n';
const bits = (f32) => Array.from(new Uint32Array(Float32Array.from(f32).buffer));

function needsLibrary() {
  try {
    isc3.findLibrary();
    return {};
  } catch (e) {
    return { skip: `no libisc3: ${e.message.split('\n')[0]} (set ISC3_LIBRARY)` };
  }
}

module.exports = { SMALL, bits, need: needsLibrary() };
