// The bridge without a browser or the firmware: the codec against hand-made bytes of the layouts
// in docs/ground-link.md, the sequence-gap loss count, the bridge against the fake controller
// (telemetry, losses, a command and its ack, bad input from a browser), and a run's CSV history.
//   node --test tests/ground/bridge_test.mjs
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';
import test from 'node:test';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const GROUND = path.join(ROOT, 'tools', 'ground');
const require = createRequire(path.join(GROUND, 'package.json'));
const { Codec } = require('./codec.js');
const { Bridge, parseArgs, SequenceTracker } = require('./bridge.js');
const WebSocket = require('ws');

const DICTIONARY = process.env.FF_DICTIONARY || path.join(ROOT, 'docs', 'dictionary.json');
const codec = Codec.fromFile(DICTIONARY);
const dict = codec.dictionary;

test('a command datagram is the header, the id, then the arguments (acknowledge, goto)', () => {
  const ack = codec.encodeCommand('acknowledge', 10, {});
  const id = dict.commands.find((c) => c.name === 'acknowledge').id;
  assert.equal(ack.toString('hex'), `46460103${'0a000000'}${id.toString(16).padStart(2, '0')}`);
  const go = codec.encodeCommand('goto', 0x01020304, {
    frame: 1, position: [0.5, -0.25, 0], keep_orientation: 1, orientation_wxyz: [1, 0, 0, 0],
    rotation_axis: [0, 0, 1], rotation_angle: 0, duration_s: 4,
  });
  // header 8, id 1, frame 1, position 24, keep 1, quaternion 32, axis 24, angle 8, duration 8
  assert.equal(go.length, 107);
  assert.equal(go.readUInt32LE(4), 0x01020304);
  assert.equal(go[9], 1);
  assert.equal(go.readDoubleLE(10), 0.5);
  assert.equal(go.readDoubleLE(18), -0.25);
  assert.equal(go[34], 1);
  assert.equal(go.readDoubleLE(99), 4);
});

test('bad command arguments are refused with every problem named', () => {
  assert.throws(() => codec.encodeCommand('fly', 1, {}), /unknown command "fly"/);
  assert.throws(() => codec.encodeCommand('goto', 1, { frame: 2.5 }), (e) =>
    /frame .*not an integer/.test(e.message) && /position .*missing/.test(e.message) && /duration_s .*missing/.test(e.message));
  assert.throws(() => codec.encodeCommand('goto', 1, { frame: 0, position: [1, 2], keep_orientation: 1, orientation_wxyz: [1, 0, 0, 0], rotation_axis: [0, 0, 1], rotation_angle: 0, duration_s: 1 }),
    /position .*list of 3 numbers/);
  assert.throws(() => codec.encodeCommand('hold', 1, { extra: 1 }), /no argument 'extra'/);
  assert.throws(() => codec.encodeCommand('hold', -1, {}), /sequence -1/);
});

test('an ack and a fault event decode from their bytes, with the dictionary\'s names', () => {
  const refusal = dict.refusals.find((r) => r.name === 'fault_present');
  const cmd = dict.commands.find((c) => c.name === 'acknowledge');
  const ack = Buffer.from([0x46, 0x46, 1, dict.protocol.kinds.ack, 7, 0, 0, 0, 0x2a, 0, 0, 0, cmd.id, refusal.code]);
  const a = codec.decode(ack);
  assert.equal(a.kind, 'ack');
  assert.equal(a.sequence, 7);
  assert.deepEqual(a.fields, { command_sequence: 42, command: cmd.id, reason: refusal.code });
  assert.equal(a.names.reason, 'fault_present');
  assert.equal(a.names.command, 'acknowledge');

  const fault = dict.faults.find((f) => f.name === 'invalid_measurement');
  const degraded = dict.modes.find((m) => m.name === 'degraded').id;
  const e = Buffer.alloc(8 + 8 + 8 + 1 + 1 + 1 + 1 + 8);
  e.writeUInt16LE(0x4646, 0); e[2] = 1; e[3] = dict.protocol.kinds.event; e.writeUInt32LE(3, 4);
  e.writeBigUInt64LE(5n, 8); e.writeBigUInt64LE(3000n, 16); e[24] = 1; e[25] = fault.id; e.writeInt8(0, 26); e[27] = degraded;
  e.writeDoubleLE(NaN, 28);
  const m = codec.decode(e, 3);
  assert.equal(m.log, 'fault');
  assert.equal(m.frame, 3000);
  assert.equal(m.names.fault, 'invalid_measurement');
  assert.equal(m.names.mode, 'degraded');
  assert.equal(m.names.source, 'joint 1');
  e[25] = 255;
  assert.equal(codec.decode(e, 3).names.fault_special, true);  // a mode change
  assert.throws(() => codec.decode(e.subarray(0, e.length - 1)), /short|bytes/);
  const other = Buffer.from(e);
  other[2] = 9;
  assert.throws(() => codec.decode(other), /version 9/);
});

test('telemetry: every channel in order, joint channels one value per joint', () => {
  const values = { frame: 1234, time: 1.234, mode: 1, fault_mask: 1 << 7, command_active: -1, joint_rate: [0.1, -0.2, 0.3], bus_load: NaN };
  const buf = codec.encodeTelemetry(9, 3, values);
  const perJoint = dict.telemetry.filter((c) => c.count === 'joints').length;
  const fixed = dict.telemetry.filter((c) => c.count !== 'joints').reduce((n, c) => n + c.count * dict.protocol.types[c.type], 0);
  assert.equal(buf.length, 8 + 1 + fixed + 3 * 8 * perJoint);
  const m = codec.decode(buf);
  assert.equal(m.joints, 3);
  assert.equal(m.values.frame, 1234);
  assert.equal(m.values.command_active, -1);
  assert.equal(m.values.joint_rate_2, -0.2);
  assert.ok(Number.isNaN(m.values.bus_load));
  assert.deepEqual(codec.points(3).filter((p) => p.channel === 'joint_rate').map((p) => p.key), ['joint_rate_1', 'joint_rate_2', 'joint_rate_3']);
  assert.throws(() => codec.decode(buf.subarray(0, buf.length - 8)), /telemetry/);
});

test('the codec follows the dictionary: a channel or an argument added there is decoded and encoded', () => {
  const d = structuredClone(dict);
  d.telemetry.push({ id: 99, name: 'extra', type: 'i32', count: 2, unit: '', description: 'a channel the firmware does not have' });
  d.commands.find((c) => c.name === 'hold').arguments.push({ name: 'margin', type: 'u8', count: 1, unit: '', range: '0..255' });
  const c = new Codec(d);
  const m = c.decode(c.encodeTelemetry(1, 2, { extra: [-5, 7], joint_rate: [1, 2] }));
  assert.equal(m.values.extra_1, -5);
  assert.equal(m.values.extra_2, 7);
  assert.equal(m.values.joint_rate_2, 2);
  assert.ok(c.points(2).some((p) => p.key === 'extra_2'));
  const hold = c.encodeCommand('hold', 3, { margin: 9 });
  assert.equal(hold.length, 8 + 1 + 1);
  assert.equal(hold[9], 9);
  assert.throws(() => c.encodeCommand('hold', 3, {}), /margin .*missing/);
  // The real dictionary's telemetry is not what the modified one's decoder reads.
  assert.throws(() => codec.decode(c.encodeTelemetry(1, 2, {})), /telemetry/);
});

test('losses are counted from the sequence gaps, across the u32 wrap and a restart', () => {
  const t = new SequenceTracker();
  for (const s of [0, 1, 2, 5, 6, 8]) t.see(s);
  assert.equal(t.lost, 3);
  const w = new SequenceTracker();
  for (const s of [0xfffffffe, 0xffffffff, 0, 2]) w.see(s);
  assert.equal(w.lost, 1);
  const r = new SequenceTracker();
  for (const s of [5000, 5001, 0, 1]) r.see(s);
  assert.equal(r.restarts, 1);
  assert.equal(r.lost, 0);
});

test('the display is served on the loopback only', () => {
  assert.throws(() => parseArgs(['--http', '0.0.0.0:8090']), /loopback only/);
  assert.throws(() => parseArgs(['--udp', 'nonsense']), /HOST:PORT/);
  assert.equal(parseArgs(['--http', 'localhost:0']).httpAddr.port, 0);
});

// Every message a socket received, from its opening on; `wait(pred)` finds the first one from
// index `from` on that matches, now or within `ms`.
function inbox(ws) {
  const seen = [];
  const waiters = new Set();
  ws.on('message', (data) => {
    seen.push(JSON.parse(data));
    for (const w of [...waiters]) w();
  });
  const wait = (pred, from = 0, ms = 3000) => new Promise((resolve, reject) => {
    let i = from;
    const look = () => {
      for (; i < seen.length; ++i) if (pred(seen[i])) { waiters.delete(look); clearTimeout(timer); resolve(seen[i]); return true; }
      return false;
    };
    const timer = setTimeout(() => { waiters.delete(look); reject(new Error(`no matching message within ${ms} ms (${pred})`)); }, ms);
    if (!look()) waiters.add(look);
  });
  return { seen, wait };
}

test('the bridge against the fake controller: telemetry, losses, a command and its ack, bad input', async () => {
  const bridge = new Bridge(parseArgs(['--dictionary', DICTIONARY, '--udp', '127.0.0.1:0', '--http', '127.0.0.1:0', '--quiet', '--ack-timeout-ms', '500']));
  await bridge.start();
  // The browser's side first, so that it sees everything the fake sends from its start on.
  const ws = new WebSocket(`${bridge.url.replace('http', 'ws')}ws`);
  const box = inbox(ws);
  let fake = null;
  try {
    await new Promise((r, j) => { ws.once('open', r); ws.once('error', j); });
    fake = spawn(process.execPath, [path.join(GROUND, 'fake_controller.js'), '--dictionary', DICTIONARY,
      '--ground', `127.0.0.1:${bridge.udpPort}`, '--inject-invalid-at', '0.3', '--duration', '3', '--drop-every', '5'], { stdio: 'ignore' });
    const tel = await box.wait((m) => m.type === 'telemetry', 0, 5000);
    assert.equal(tel.joints, 3);
    assert.ok('position_error' in tel.values && 'joint_rate_limit_3' in tel.values);
    const fault = await box.wait((m) => m.type === 'event' && m.names.fault === 'invalid_measurement');
    assert.equal(fault.names.mode, 'degraded');

    const ask = (text, pred) => {
      const from = box.seen.length;
      ws.send(text);
      return box.wait(pred, from);
    };
    assert.match((await ask('{not json', (m) => m.type === 'error')).message, /not JSON/);
    assert.match((await ask(JSON.stringify({ type: 'command', command: 'fly', request_id: 'a' }), (m) => m.type === 'error' && m.request_id === 'a')).message, /unknown command/);
    assert.match((await ask(JSON.stringify({ type: 'command', command: 'goto', args: { frame: 0 }, request_id: 'b' }), (m) => m.type === 'error' && m.request_id === 'b')).message, /position.*missing/);
    assert.match((await ask(JSON.stringify({ type: 'launch' }), (m) => m.type === 'error')).message, /unknown message type/);
    assert.match((await ask(JSON.stringify([1, 2]), (m) => m.type === 'error')).message, /JSON object/);

    // The fault lasts 10 ms in the fake; then acknowledge is taken.
    await new Promise((r) => setTimeout(r, 100));
    const ack = await ask(JSON.stringify({ type: 'command', command: 'acknowledge', request_id: 'c' }), (m) => m.type === 'ack' && m.request_id === 'c');
    assert.equal(ack.names.reason, 'accepted');
    assert.equal(ack.accepted, true);
    await box.wait((m) => m.type === 'event' && m.names.fault_special && m.names.mode === 'nominal');
    // Acknowledge again: nominal now, so the fake refuses it (wrong_mode), and the ack says so.
    const again = await ask(JSON.stringify({ type: 'command', command: 'acknowledge', request_id: 'd' }), (m) => m.type === 'ack' && m.request_id === 'd');
    assert.equal(again.names.reason, 'wrong_mode');
    assert.ok(again.fields.command_sequence > ack.fields.command_sequence);

    const status = await (await fetch(`${bridge.url}api/status`)).json();
    assert.ok(status.telemetry.lost > 0, 'the fake drops every 5th telemetry: the bridge must count it');
    assert.ok(Math.abs(status.telemetry.lost - status.telemetry.received / 4) <= 2, `lost ${status.telemetry.lost} of ${status.telemetry.received}`);
    const h = await (await fetch(`${bridge.url}api/telemetry?key=joint_rate_1&size=10`)).json();
    assert.ok(h.points.length > 0 && h.points.length <= 10);
    assert.equal((await fetch(`${bridge.url}api/telemetry?key=no_such_channel`)).status, 404);
    assert.equal((await fetch(`${bridge.url}plugin/..%2f..%2f..%2fREADME.md`)).status, 403);
    // fetch() does not let a Host header be set: a plain request does (a DNS-rebinding page's).
    const rebound = await new Promise((resolve, reject) => {
      http.get(`${bridge.url}api/status`, { headers: { Host: 'example.invalid' } }, (r) => { r.resume(); resolve(r.statusCode); }).on('error', reject);
    });
    assert.equal(rebound, 403);
  } finally {
    ws.close();
    if (fake) fake.kill();
    bridge.stop();
  }
});

test('a run\'s CSV files as history: points from log.csv and telemetry.csv, named events', async () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ff-history-'));
  fs.writeFileSync(path.join(dir, 'telemetry.csv'), 'sequence,t,mode,faults,status,command...\n0,0.000000,nominal,0x00000,0,1,2,3\n1,0.001000,degraded,0x00080,0,4,5,6\n');
  fs.writeFileSync(path.join(dir, 'log.csv'), 't,q1,q2,q3,dq1,dq2,dq3,pE_x,pE_y,pE_z,pd_x,pd_y,pd_z,eP_norm,eO_norm\n0,0,0,0,0.1,0.2,0.3,1,2,0,1,2,0,0.001,0\n0.001,0,0,0,0.4,0.5,0.6,1,2,0,1,2,0,0.002,0\n');
  fs.writeFileSync(path.join(dir, 'events.csv'), 'event,frame,t,fault,source,value,mode\n0,1,0.001000,invalid_measurement,0,nan,degraded\n1,1,0.001000,mode,-1,0,degraded\n');
  fs.writeFileSync(path.join(dir, 'commands.csv'), 'event,frame,t,kind,command,source,sequence,reason\n0,1,0.001000,refused,goto,ground,3,out_of_workspace\n');
  const bridge = new Bridge(parseArgs(['--dictionary', DICTIONARY, '--udp', '127.0.0.1:0', '--http', '127.0.0.1:0', '--quiet', '--history', dir]));
  await bridge.start();
  try {
    const get = async (q) => (await fetch(`${bridge.url}${q}`)).json();
    const rate = await get('api/telemetry?key=joint_rate_2');
    assert.deepEqual(rate.points.map((p) => p.value), [0.2, 0.5]);
    assert.equal(rate.points[1].utc - rate.points[0].utc, 1);
    assert.deepEqual((await get('api/telemetry?key=mode')).points.map((p) => p.value), [0, 1]);
    assert.deepEqual((await get('api/telemetry?key=fault_mask')).points.map((p) => p.value), [0, 0x80]);
    assert.deepEqual((await get('api/telemetry?key=joint_command_3')).points.map((p) => p.value), [3, 6]);
    const ev = (await get('api/events?source=history')).events;
    assert.equal(ev.length, 3);
    assert.ok(ev.some((e) => e.names.fault === 'invalid_measurement' && e.names.source === 'joint 1'));
    assert.ok(ev.some((e) => e.names.fault_special && e.names.mode === 'degraded'));
    assert.ok(ev.some((e) => e.log === 'command' && e.names.reason === 'out_of_workspace'));
    const s = await get('api/status');
    assert.equal(s.joints, 3);
    assert.ok(s.history.end > s.history.start);
  } finally {
    bridge.stop();
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
