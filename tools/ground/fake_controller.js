#!/usr/bin/env node
'use strict';
// A stand-in for freefloat-fw's ground link, for developing and testing the ground tools without
// the firmware: one UDP socket, telemetry at a rate, fault and command events, and an ack for every
// command, all in the datagrams of docs/dictionary.json (the same codec the bridge decodes with, so
// it proves nothing about the firmware's encoder: the browser test runs the real freefloat-fw).
//
// What it models is only what the display shows: a 3-joint arm moving its end effector along a
// straight line, the modes, one injected invalid measurement (fault invalid_measurement, mode
// degraded until acknowledge), and the commands' checks that depend on the mode (wrong_mode,
// fault_present, replayed).
//
//   node fake_controller.js --ground 127.0.0.1:5700 [--listen 127.0.0.1:0] [--rate 50]
//        [--joints 3] [--inject-invalid-at S] [--duration S] [--dictionary FILE] [--drop-every N]

const dgram = require('dgram');
const path = require('path');
const { Codec } = require('./codec.js');

function parse(argv) {
  const o = { ground: null, listen: '127.0.0.1:0', rate: 50, joints: 3, injectAt: null, duration: 15, dropEvery: 0,
    dictionary: path.resolve(__dirname, '..', '..', 'docs', 'dictionary.json') };
  for (let i = 0; i < argv.length; ++i) {
    const v = () => {
      if (i + 1 >= argv.length) throw new Error(`${argv[i]} needs a value`);
      return argv[++i];
    };
    switch (argv[i]) {
      case '--ground': o.ground = v(); break;
      case '--listen': o.listen = v(); break;
      case '--rate': o.rate = Number(v()); break;
      case '--joints': o.joints = Number(v()); break;
      case '--inject-invalid-at': o.injectAt = Number(v()); break;
      case '--duration': o.duration = Number(v()); break;
      case '--drop-every': o.dropEvery = Number(v()); break;  // skip every Nth telemetry (a loss)
      case '--dictionary': o.dictionary = v(); break;
      default: throw new Error(`unknown option ${argv[i]}`);
    }
  }
  if (!o.ground) throw new Error('--ground HOST:PORT is needed');
  return o;
}

function hostPort(s) {
  const i = s.lastIndexOf(':');
  return { host: s.slice(0, i), port: Number(s.slice(i + 1)) };
}

function main() {
  let o;
  try {
    o = parse(process.argv.slice(2));
  } catch (e) {
    console.error(`fake_controller: error: ${e.message}`);
    process.exit(2);
  }
  const codec = Codec.fromFile(o.dictionary);
  const d = codec.dictionary;
  const id = (table, name, key = 'id') => d[table].find((r) => r.name === name)[key];
  const MODE = Object.fromEntries(d.modes.map((m) => [m.name, m.id]));
  const REFUSAL = Object.fromEntries(d.refusals.map((r) => [r.name, r.code]));
  const EVENT = Object.fromEntries(d.command_events.map((e) => [e.name, e.code]));
  const GROUND = id('sources', 'ground');
  const ground = hostPort(o.ground);
  const listen = hostPort(o.listen);
  const sock = dgram.createSocket('udp4');

  const n = o.joints;
  const state = { frame: 0, mode: MODE.nominal, faults: 0, lastCommandSeq: 0, queued: 0, active: -1 };
  const seq = { telemetry: 0, event: 0, ack: 0 };
  let eventSeq = 0;
  let peer = null;  // the last command's sender: acks go there
  const start = Date.now();
  const p0 = [1.2, 0.4, 0];
  const dp = [-1.5, 1.5, 0];

  const send = (buf, to = ground) => sock.send(buf, to.port, to.host);
  const faultEvent = (faultId, mode, value, source = -1) => {
    send(codec.encodeEvent(seq.event++, { event_sequence: eventSeq++, frame: state.frame }, 'fault', { fault: faultId, source, mode, value }));
  };
  const commandEvent = (kind, commandId, commandSeq, reason) => {
    send(codec.encodeEvent(seq.event++, { event_sequence: eventSeq++, frame: state.frame }, 'command',
      { kind, command: commandId, source: GROUND, command_sequence: commandSeq, reason }));
  };
  const setMode = (m) => {
    if (m === state.mode) return;
    state.mode = m;
    faultEvent(255, m, 0);
  };

  sock.on('message', (buf, rinfo) => {
    peer = { host: rinfo.address, port: rinfo.port };
    let c;
    try {
      c = codec.decode(buf);
    } catch (e) {
      return;  // not answered, as the firmware does for a datagram it cannot read
    }
    if (c.kind !== 'command') return;
    let reason = REFUSAL.accepted;
    if (c.sequence <= state.lastCommandSeq) reason = REFUSAL.replayed;
    else if (c.command === 'acknowledge') {
      if (state.mode !== MODE.degraded) reason = REFUSAL.wrong_mode;
      else if (state.faults !== 0) reason = REFUSAL.fault_present;
    } else if (c.command === 'recover') {
      reason = state.mode === MODE.disabled ? REFUSAL.accepted : REFUSAL.wrong_mode;
    } else if (c.command === 'goto') {
      const a = c.args;
      if (!(a.duration_s > 0) || a.duration_s > 3600) reason = REFUSAL.malformed;
      else if (state.mode !== MODE.nominal) reason = REFUSAL.wrong_mode;
    }
    if (reason !== REFUSAL.replayed) state.lastCommandSeq = c.sequence;
    send(codec.encodeAck(seq.ack++, { command_sequence: c.sequence, command: c.command_id, reason }), peer);
    commandEvent(reason === REFUSAL.accepted ? EVENT.accepted : EVENT.refused, c.command_id, c.sequence, reason);
    if (reason !== REFUSAL.accepted) return;
    if (c.command === 'acknowledge' || c.command === 'recover') setMode(MODE.nominal);
    if (c.command === 'stop') setMode(MODE.safe_hold);
  });

  sock.bind(listen.port, listen.host, () => {
    const a = sock.address();
    console.log(`fake_controller: ground link: telemetry and events to ${o.ground}, commands on ${a.address}:${a.port}`);
  });

  const period = 1000 / o.rate;
  let sent = 0;
  const timer = setInterval(() => {
    const t = (Date.now() - start) / 1000;
    state.frame = Math.round(t * 1000);
    if (o.injectAt !== null && t >= o.injectAt && !state.injected) {
      state.injected = true;
      state.faults = 1 << id('faults', 'invalid_measurement');
      faultEvent(id('faults', 'invalid_measurement'), MODE.degraded, NaN, 0);
      setMode(MODE.degraded);
    } else if (state.injected && state.faults && t >= o.injectAt + 0.01) {
      state.faults = 0;  // present for one frame, as the firmware's injection is
    }
    const s = Math.min(1, t / 10);
    const blend = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5;
    const rate = (k) => 0.3 * Math.sin(0.5 * t + k) * (t < 10 ? 1 : 0);
    const values = {
      frame: state.frame, time: t, mode: state.mode, fault_mask: state.faults, status: 0,
      command_active: state.active, commands_queued: state.queued,
      ee_position: p0.map((p, i) => p + blend * dp[i]),
      target_position: p0.map((p, i) => p + blend * dp[i]),
      position_error: 1e-4 * Math.abs(Math.sin(3 * t)), orientation_error: 1e-5,
      joint_rate: Array.from({ length: n }, (_, k) => rate(k)),
      joint_rate_limit: Array.from({ length: n }, () => 1.0),
      joint_command: Array.from({ length: n }, (_, k) => 100 * rate(k)),
      bus_load: 0.2 + 0.05 * Math.sin(t),
    };
    const buf = codec.encodeTelemetry(seq.telemetry++, n, values);
    if (!(o.dropEvery > 0 && ++sent % o.dropEvery === 0)) send(buf);
    if (t >= o.duration) {
      clearInterval(timer);
      setTimeout(() => { sock.close(); process.exit(0); }, 100);
    }
  }, period);
  const quit = () => { sock.close(); process.exit(0); };
  process.on('SIGINT', quit);
  process.on('SIGTERM', quit);
}

main();
