// isc3.Env against the library: the episode equals episode.js's (which capi.node checks against the C
// client bit for bit), the two-phase and fused steps, spaces, rendering, and every error as an Isc3Error
// with the C status.
'use strict';
const test = require('node:test');
const assert = require('node:assert/strict');
const path = require('path');
const { execFileSync } = require('child_process');
const isc3 = require('..');

const { SMALL, bits, throwsIsc3, need } = require('./support');
const hex = (f32) => bits(f32).map((u) => u.toString(16).padStart(8, '0')).join(' ');


test('an episode equals episode.js\'s, observation for observation', need, () => {
  const config = '[episode]\nlength_slots = 120\nwarmup_slots = 10\n[env]\npsnr_mode = "fixed"\n';
  const episodeJs = path.resolve(__dirname, '..', 'episode.js');
  const lib = isc3.libraryPath();
  const want = execFileSync(process.execPath, [episodeJs, '--obs', '60', lib], { encoding: 'utf8' }).trim().split('\n');
  const summary = execFileSync(process.execPath, [episodeJs, lib], { encoding: 'utf8' }).trim();
  const env = new isc3.Env({ configToml: config });
  let uo = env.reset(7);
  const got = [];
  let slots = 0, sent = 0, errSum = 0, info;
  for (;;) {
    if (slots < 60) got.push(`update ${slots} ${hex(uo)}`);
    const go = env.stepUpdate(slots % 3 === 0 ? 1 : 0);
    if (slots < 60) got.push(`gain ${slots} ${hex(go)}`);
    ({ updateObs: uo, info } = env.stepGain(0.25));
    sent += info.a;
    errSum += info.eMm;
    slots += 1;
    if (info.terminated || info.truncated) break;
  }
  env.close();
  assert.deepEqual(got, want);
  assert.equal(`episode: ${slots} slots, ${sent} sent (dc ${info.dc.toFixed(4)}), mean error ${(errSum / slots).toFixed(4)} mm`,
    summary);
});

test('spaces, slot rate, episode length', need, () => {
  const env = new isc3.Env({ configToml: SMALL });
  assert.deepEqual(env.spaces.update.action, { name: 'update.action', dtype: 'int32', discrete: true, shape: [1], n: 2,
    low: [0], high: [1] });
  assert.equal(env.spaces.update.observation.name, 'update.observation');
  assert.deepEqual(env.spaces.update.observation.shape, [3]);
  assert.equal(env.spaces.update.observation.low[0], -Infinity);
  assert.equal(env.spaces.update.observation.high[1], 150);  // tau_i <= the episode length
  assert.deepEqual(env.spaces.gain.observation.shape, [5]);
  assert.deepEqual(env.spaces.gain.action.low, [-1]);
  assert.deepEqual(env.spaces.gain.action.high, [1]);
  assert.equal(env.slotHz, 120);
  env.reset(1);  // the slots of the current episode: known once an episode has started
  assert.equal(env.episodeSlots, 150);
  env.close();
});

test('the fused step equals the two phases; info fields', need, () => {
  const two = new isc3.Env({ configToml: SMALL }), fused = new isc3.Env({ configToml: SMALL });
  assert.deepEqual(bits(two.reset(3)), bits(fused.reset(3)));
  for (let t = 0; t < 150; t++) {
    const a = t % 4 === 0 ? 1 : 0, k = ((t % 7) - 3) / 3;
    const go = two.stepUpdate(a);
    const r2 = two.stepGain(k);
    const r1 = fused.step(a, [k]);
    assert.deepEqual(bits(r1.gainObs), bits(go));
    assert.deepEqual(bits(r1.updateObs), bits(r2.updateObs));
    assert.deepEqual(r1.info, r2.info);
    assert.equal(r1.info.slot, t);
    assert.equal(r1.info.warmup, t < 10);
    if (t < 10) assert.equal(r1.info.a, 1);  // the warm-up sends whatever a says
    assert.equal(r1.info.xBar.length, 3);
    assert.ok(Number.isFinite(r1.info.rewardGain) && r1.info.rewardGain <= 0);
    assert.equal(r1.info.terminated, t === 149);
  }
  throwsIsc3(() => fused.step(1, 0), isc3.Status.STATE);  // the episode ended
  assert.equal(fused.nextGainObs().length, 5);
  two.close();
  fused.close();
});

test('seeds: numbers and bigints, the same seed the same episode', need, () => {
  const env = new isc3.Env({ configToml: SMALL });
  const rollout = (seed) => {
    const out = bits(env.reset(seed));
    for (let t = 0; t < 20; t++) {
      const { updateObs, gainObs, info } = env.step(t % 2, 0.1);
      out.push(...bits(updateObs), ...bits(gainObs), info.rewardGain);
    }
    return out;
  };
  assert.deepEqual(rollout(5), rollout(5n));
  assert.notDeepEqual(rollout(5), rollout(6));
  env.reset(2n ** 64n - 1n);
  throwsIsc3(() => env.reset(2n ** 64n), isc3.Status.INVALID_ARGUMENT, /seed/);
  throwsIsc3(() => env.reset(-1), isc3.Status.INVALID_ARGUMENT, /seed/);
  assert.throws(() => env.reset(1.5), TypeError);
  assert.throws(() => env.reset('1'), TypeError);
  env.close();
});

test('rendering', need, () => {
  const env = new isc3.Env({ configToml: SMALL });
  throwsIsc3(() => env.render(64, 48), isc3.Status.STATE);  // needs a reset
  env.reset(1);
  for (let t = 0; t < 20; t++) env.step(1, 0);
  const frame = env.render(64, 48);
  assert.equal(frame.width, 64);
  assert.equal(frame.height, 48);
  assert.ok(frame.data instanceof Uint8Array);
  assert.equal(frame.data.length, 64 * 48 * 3);
  assert.ok(Math.max(...frame.data) - Math.min(...frame.data) > 50, 'not blank');
  throwsIsc3(() => env.render(8, 8), isc3.Status.INVALID_ARGUMENT, /render width/);
  env.close();
});

test('errors carry the C status and message; a refused step changes nothing', need, () => {
  throwsIsc3(() => new isc3.Env({ configToml: '[channel]\nloss_p = 3\n' }), isc3.Status.CONFIG, /channel\.loss_p/);
  throwsIsc3(() => new isc3.Env({ configPath: '/nonexistent/c.toml' }), isc3.Status.IO, /nonexistent/);
  throwsIsc3(() => new isc3.Env({ configPath: '/' }), isc3.Status.IO, /not a regular file/);
  throwsIsc3(() => new isc3.Env({ updatePolicy: 'nobody' }), isc3.Status.CONFIG, /update_policy/);
  assert.throws(() => new isc3.Env({ configToml: 3 }), TypeError);
  assert.throws(() => new isc3.Env({ config: SMALL }), TypeError);  // an unknown option
  const env = new isc3.Env({ configToml: SMALL });
  const other = new isc3.Env({ configToml: SMALL });
  throwsIsc3(() => env.stepUpdate(1), isc3.Status.STATE);  // before reset
  env.reset(9);
  other.reset(9);
  for (let t = 0; t < 12; t++) {
    env.step(1, 0);
    other.step(1, 0);
  }
  throwsIsc3(() => env.step(3, 0), isc3.Status.INVALID_ARGUMENT, /a = 3/);
  throwsIsc3(() => env.step(2 ** 32 + 1, 0), isc3.Status.INVALID_ARGUMENT, /4294967297/);  // not truncated to 1
  throwsIsc3(() => env.step(1, NaN), isc3.Status.INVALID_ARGUMENT);
  assert.throws(() => env.step(1, 'fast'), TypeError);
  assert.throws(() => env.step(1, [0, 1]), TypeError);
  throwsIsc3(() => env.stepGain(0), isc3.Status.STATE);  // gain before update
  const a = env.step(0, 0.5), b = other.step(0, 0.5);
  assert.deepEqual(bits(a.updateObs), bits(b.updateObs));
  const e = (() => {
    try {
      env.step(3, 0);
    } catch (err) {
      return err;
    }
    return null;
  })();
  assert.equal(e.name, 'Isc3Error');
  assert.equal(e.statusName, 'invalid argument');
  assert.match(e.detail, /^isc3_env_step: /);  // the library's message names the call
  env.close();
  env.close();  // again: nothing
  throwsIsc3(() => env.reset(1), isc3.Status.STALE_HANDLE);
  other.close();
});

test('built-in policies through the definition', need, () => {
  const env = new isc3.Env({ configToml: SMALL, updatePolicy: 'always', gainPolicy: 'fixed' });
  env.reset(1);
  let info;
  for (let t = 0; t < 150; t++) ({ info } = env.step(0, -1));  // both actions ignored
  assert.equal(info.dc, 1);
  assert.ok(Math.abs(info.gainK - 15) < 1e-9, String(info.gainK));  // [control] fixed_gain
  env.close();
  const short = new isc3.Env({ configToml: SMALL, episodeSlots: 30, psnrDb: 40 });
  short.reset(1);
  for (let t = 0; t < 29; t++) short.step(1, 0);
  const last = short.step(1, 0).info;
  assert.equal(last.terminated, true);
  assert.equal(last.psnrDb, 40);
  short.close();
});
