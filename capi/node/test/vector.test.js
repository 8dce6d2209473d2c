// isc3.VectorEnv: env i equals an Env seeded seed + i, auto-reset with seed + i + n * episode, the fused step
// equals the two phases, bad input is an Isc3Error and changes nothing.
'use strict';
const test = require('node:test');
const assert = require('node:assert/strict');
const isc3 = require('..');

const { SMALL, bits, need } = require('./support');
const N = 3, SEED = 11, SLOTS = 320;  // 320 slots cross two ends of the 150-slot episodes

function actions(t) {
  const a = [], k = [];
  for (let i = 0; i < N; i++) {
    a.push((t * 7 + i * 3) % 5 < 2 ? 1 : 0);
    k.push((((t + i) % 9) - 4) / 4);
  }
  return { a, k };
}

test('env i equals a single env seeded seed + i, with auto-reset', need, () => {
  const vec = new isc3.VectorEnv(N, { threads: 2, configToml: SMALL });
  assert.equal(vec.numEnvs, N);
  const singles = Array.from({ length: N }, () => new isc3.Env({ configToml: SMALL }));
  const episodes = new Array(N).fill(0);
  let uo = vec.reset(SEED);
  assert.equal(uo.length, N * 3);
  singles.forEach((env, i) => assert.deepEqual(bits(uo.subarray(3 * i, 3 * i + 3)), bits(env.reset(SEED + i))));
  let ends = 0;
  for (let t = 0; t < SLOTS; t++) {
    const { a, k } = actions(t);
    const go = vec.stepUpdate(a);
    const r = vec.stepGain(k);
    assert.equal(r.infos.length, N);
    singles.forEach((env, i) => {
      assert.deepEqual(bits(go.subarray(5 * i, 5 * i + 5)), bits(env.stepUpdate(a[i])), `t ${t} env ${i}`);
      let { updateObs, info } = env.stepGain(k[i]);
      assert.equal(r.rewardUpdate[i], info.rewardUpdate);
      assert.equal(r.rewardGain[i], info.rewardGain);
      assert.deepEqual(r.infos[i], info);
      assert.equal(r.terminated[i], info.terminated);
      if (info.terminated || info.truncated) {
        ends++;
        episodes[i]++;
        updateObs = env.reset(SEED + i + N * episodes[i]);
      }
      assert.deepEqual(bits(r.updateObs.subarray(3 * i, 3 * i + 3)), bits(updateObs), `t ${t} env ${i}`);
    });
  }
  assert.equal(ends, 2 * N);
  vec.close();
  singles.forEach((env) => env.close());
});

test('the fused step equals the two phases', need, () => {
  const two = new isc3.VectorEnv(N, { configToml: SMALL }), fused = new isc3.VectorEnv(N, { configToml: SMALL });
  two.reset(SEED);
  fused.reset(SEED);
  for (let t = 0; t < 40; t++) {
    const { a, k } = actions(t);
    const go = two.stepUpdate(Int32Array.from(a));
    const r2 = two.stepGain(Float32Array.from(k));
    const r1 = fused.step(a, k);
    assert.deepEqual(bits(r1.gainObs), bits(go));
    assert.deepEqual(bits(r1.updateObs), bits(r2.updateObs));
    assert.deepEqual(Array.from(r1.rewardGain), Array.from(r2.rewardGain));
    assert.deepEqual(r1.infos, r2.infos);
  }
  two.close();
  fused.close();
});

test('bad input is an Isc3Error and the vector env survives', need, () => {
  const vec = new isc3.VectorEnv(2, { configToml: SMALL });
  assert.throws(() => vec.stepUpdate([1, 1]), (e) => e instanceof isc3.Isc3Error && e.status === isc3.Status.STATE);
  vec.reset(1);
  assert.throws(() => vec.stepUpdate([1]), (e) => e.status === isc3.Status.INVALID_ARGUMENT && /1 actions for 2/.test(e.message));
  assert.throws(() => vec.stepUpdate([1, 2]), (e) => e.status === isc3.Status.INVALID_ARGUMENT);
  assert.throws(() => vec.stepUpdate({ 0: 1, 1: 1 }), TypeError);
  vec.stepUpdate([1, 0]);
  assert.throws(() => vec.stepGain([0, NaN]), (e) => e.status === isc3.Status.INVALID_ARGUMENT);
  const r = vec.stepGain([0, 0.5]);  // still usable after the refused calls
  assert.ok(Array.from(r.updateObs).every(Number.isFinite));
  vec.close();
  assert.throws(() => vec.reset(1), (e) => e.status === isc3.Status.STALE_HANDLE);
  assert.throws(() => new isc3.VectorEnv(0, { configToml: SMALL }), (e) => e.status === isc3.Status.INVALID_ARGUMENT);
  assert.throws(() => new isc3.VectorEnv(2, { threads: 0 }), (e) => e.status === isc3.Status.INVALID_ARGUMENT);
});
