// isc3.Model: one definition read once, shared by new Env({ model }) and new VectorEnv(n, { model }). Their
// envs play bit for bit like envs made from the same options (the plain config and the learned modules of
// assets/models), outlive the model's close(), and wrong options are refused.
'use strict';
const test = require('node:test');
const assert = require('node:assert/strict');
const path = require('path');
const isc3 = require('..');

const { SMALL, bits, throwsIsc3, need } = require('./support');
const MODELS = path.resolve(__dirname, '..', '..', '..', 'assets', 'models');
// Every learned module: MINE SFE, streaming LSTM SFR, the D3QN update and TD3 gain agents of hr-madrl.
const LEARNED = SMALL +
  [['sfe_model', 'sfe_mine.isc3nn'], ['sfr_model', 'sfr_lstm.isc3nn'], ['update_model', 'hr-madrl_update.isc3nn'],
    ['gain_model', 'hr-madrl_gain.isc3nn']].map(([key, file]) => `${key} = '${path.join(MODELS, file)}'\n`).join('') +
  'update_policy = "model"\ngain_policy = "model"\n';

// Everything one episode of seed returns, with fixed actions (floats as their bits).
function rollout(env, seed) {
  const out = [bits(env.reset(seed))];
  for (let t = 0; ; t++) {
    const { updateObs, gainObs, info } = env.step(t % 3 === 0 ? 1 : 0, 0.4 * ((t % 5) - 2));
    out.push([bits(updateObs), bits(gainObs), info]);
    if (info.terminated || info.truncated) return out;
  }
}

function vectorRollout(vec, seed, slots) {
  const out = [bits(vec.reset(seed))];
  const n = vec.numEnvs;
  for (let t = 0; t < slots; t++) {
    const a = Array.from({ length: n }, (_, i) => (t + i) % 2);
    const k = Array.from({ length: n }, (_, i) => 0.25 * (i % 3));
    const r = vec.step(a, k);
    out.push([bits(r.updateObs), bits(r.gainObs), Array.from(r.rewardUpdate), Array.from(r.rewardGain), r.infos]);
  }
  return out;
}


for (const [name, config] of [['plain', SMALL], ['learned', LEARNED]]) {
  test(`${name}: envs of a model play like envs of the same options`, need, () => {
    const model = new isc3.Model({ configToml: config });
    const a = new isc3.Env({ model }), b = new isc3.Env({ configToml: config });
    assert.deepEqual(a.spaces, b.spaces);
    const want = rollout(b, 3);
    assert.equal(want.length, 151);  // reset and 150 slots
    assert.deepEqual(rollout(a, 3), want);
    assert.deepEqual(rollout(a, 4), rollout(b, 4));  // a second episode: nothing carried over
    const second = new isc3.Env({ model });  // a new env of the model after another one ran
    assert.deepEqual(rollout(second, 3), want);
    const vm = new isc3.VectorEnv(3, { threads: 2, model }), vd = new isc3.VectorEnv(3, { threads: 2, configToml: config });
    assert.deepEqual(vectorRollout(vm, 11, 320), vectorRollout(vd, 11, 320));  // two auto-resets
    for (const x of [a, b, second, vm, vd, model]) x.close();
  });
}

test('envs outlive their model', need, () => {
  const model = new isc3.Model({ configToml: LEARNED });
  const env = new isc3.Env({ model }), vec = new isc3.VectorEnv(2, { model });
  env.reset(5);
  for (let t = 0; t < 30; t++) env.step(1, 0);
  model.close();
  model.close();  // again: nothing
  assert.equal(model.closed, true);
  for (let t = 30; t < 150; t++) env.step(1, 0);  // the episode goes on after the model's close
  const ref = new isc3.Env({ configToml: LEARNED }), vref = new isc3.VectorEnv(2, { configToml: LEARNED });
  assert.deepEqual(rollout(env, 6), rollout(ref, 6));
  assert.deepEqual(vectorRollout(vec, 7, 200), vectorRollout(vref, 7, 200));
  throwsIsc3(() => new isc3.Env({ model }), isc3.Status.STALE_HANDLE, /isc3_env_create_from_model: stale/);
  throwsIsc3(() => new isc3.VectorEnv(2, { model }), isc3.Status.STALE_HANDLE, /isc3_vec_create_from_model: stale/);
  for (const x of [env, vec, ref, vref]) x.close();
});

test('wrong options are refused; bad definitions are the library\'s errors', need, () => {
  const model = new isc3.Model({ configToml: SMALL });
  assert.throws(() => new isc3.Env({ model: 'not a model' }), TypeError);
  assert.throws(() => new isc3.Env({ model: {} }), TypeError);
  assert.throws(() => new isc3.Env({ model, configToml: SMALL }), /give model or configToml, not both/);
  assert.throws(() => new isc3.VectorEnv(2, { model, psnrDb: 30 }), /psnrDb/);
  throwsIsc3(() => new isc3.VectorEnv(0, { model }), isc3.Status.INVALID_ARGUMENT, /n = 0/);
  assert.throws(() => new isc3.Model({ threads: 2 }), TypeError);
  assert.throws(() => new isc3.Model({ model }), TypeError);
  assert.throws(() => new isc3.Model({ config: SMALL }), TypeError);  // an unknown option
  throwsIsc3(() => new isc3.Model({ configToml: '[channel]\nloss_p = 3\n' }), isc3.Status.CONFIG,
    /isc3_model_create: .*channel\.loss_p/);
  throwsIsc3(() => new isc3.Model({ configPath: '/nonexistent/c.toml' }), isc3.Status.IO, /nonexistent/);
  model.close();
  const fixed = new isc3.Model({ configToml: SMALL, episodeSlots: 30, psnrDb: 40, updatePolicy: 'always',
    gainPolicy: 'fixed' });
  const env = new isc3.Env({ model: fixed });
  env.reset(1);
  let info;
  for (let t = 0; t < 30; t++) ({ info } = env.step(0, -1));  // both actions ignored: built-in policies
  assert.equal(info.terminated, true);
  assert.equal(info.psnrDb, 40);
  assert.equal(info.dc, 1);
  env.close();
  fixed.close();
});
