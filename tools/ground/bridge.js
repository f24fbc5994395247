#!/usr/bin/env node
'use strict';
// freefloat's ground bridge: the controller's UDP ground link on one side, browsers (the Open MCT
// display) over WebSocket on the other.
//
//   controller --UDP telemetry, events, acks--> bridge --WebSocket JSON--> browser
//   controller <--UDP commands------------------ bridge <--WebSocket JSON--- browser
//
// Every datagram is decoded with docs/dictionary.json (codec.js); every command from a browser is
// checked against the dictionary and encoded the same way, then sent from the socket the
// telemetry arrives on (the controller answers each command to its sender: the ack comes back
// here and is relayed to every browser). Losses are counted from the gaps in each kind's header
// sequence. A bounded history of what arrived (and a run's CSV files with --history DIR) is served
// to the display's historical provider. The page, the plugin and Open MCT itself are served over
// HTTP on the loopback only: the display needs no other network.

const dgram = require('dgram');
const fs = require('fs');
const http = require('http');
const path = require('path');
const { URL } = require('url');
const { WebSocketServer } = require('ws');

const { Codec, CodecError } = require('./codec.js');
const { loadHistory } = require('./history.js');

const HERE = __dirname;
const ROOT = path.resolve(HERE, '..', '..');

const USAGE = `usage: node bridge.js [options]
  --dictionary FILE      the dictionary (default: docs/dictionary.json of this checkout)
  --udp HOST:PORT        where the controller's telemetry and events arrive (freefloat-fw
                         --ground HOST:PORT); default 127.0.0.1:5700, port 0: any free port
  --controller HOST:PORT the controller's command port (freefloat-fw --ground-listen); default:
                         the address the controller's datagrams come from (its one socket)
  --http HOST:PORT       the display's page and WebSocket (/ws), loopback only; default
                         127.0.0.1:8090, port 0: any free port
  --history DIR          also serve a run's telemetry.csv, log.csv, events.csv, commands.csv
                         (freefloat run SCENARIO --out DIR) as history
  --history-size N       telemetry samples kept in memory (default 30000: 10 min at 50 Hz)
  --ack-timeout-ms MS    a command without an ack after this is reported as unanswered (default 2000)
  --first-sequence N     the first command's sequence number (default: the Unix time in seconds,
                         so that a restarted bridge's numbers are still above the last ones)
  --quiet                print only the ready line and errors
  -h, --help             this text`;

class UsageError extends Error {}

function parseHostPort(text, what) {
  const m = /^(\[[^\]]+\]|[^:]+):(\d+)$/.exec(text || '');
  if (!m) throw new UsageError(`${what} ${JSON.stringify(text)}: expected HOST:PORT`);
  const port = Number(m[2]);
  if (port > 65535) throw new UsageError(`${what} ${text}: port ${port} is over 65535`);
  return { host: m[1].replace(/^\[|\]$/g, ''), port };
}

function isLoopback(host) {
  return host === 'localhost' || host === '::1' || /^127\.\d+\.\d+\.\d+$/.test(host);
}

// A Host header naming the loopback ("127.0.0.1:8090", "localhost:8090", "[::1]:8090").
function loopbackHost(host) {
  const m = /^(\[[^\]]+\]|[^:]+)(:\d+)?$/.exec(host || '');
  return !!m && isLoopback(m[1].replace(/^\[|\]$/g, ''));
}

function parseArgs(argv) {
  const o = {
    dictionary: path.join(ROOT, 'docs', 'dictionary.json'),
    udp: '127.0.0.1:5700',
    controller: null,
    http: '127.0.0.1:8090',
    history: null,
    historySize: 30000,
    ackTimeoutMs: 2000,
    firstSequence: null,
    quiet: false,
  };
  const value = (i, name) => {
    if (i + 1 >= argv.length) throw new UsageError(`${name} needs a value`);
    return argv[i + 1];
  };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const positive = (name, v) => {
      const n = Number(v);
      if (!Number.isInteger(n) || n <= 0) throw new UsageError(`${name} ${v}: expected a positive integer`);
      return n;
    };
    switch (a) {
      case '-h': case '--help': o.help = true; break;
      case '--dictionary': o.dictionary = value(i++, a); break;
      case '--udp': o.udp = value(i++, a); break;
      case '--controller': o.controller = value(i++, a); break;
      case '--http': o.http = value(i++, a); break;
      case '--history': o.history = value(i++, a); break;
      case '--history-size': o.historySize = positive(a, value(i++, a)); break;
      case '--ack-timeout-ms': o.ackTimeoutMs = positive(a, value(i++, a)); break;
      case '--first-sequence': o.firstSequence = positive(a, value(i++, a)); break;
      case '--quiet': o.quiet = true; break;
      default: throw new UsageError(`unknown option ${a}`);
    }
  }
  o.udpAddr = parseHostPort(o.udp, '--udp');
  o.httpAddr = parseHostPort(o.http, '--http');
  if (!isLoopback(o.httpAddr.host)) throw new UsageError(`--http ${o.http}: the display is served on the loopback only (127.0.0.1, ::1, localhost)`);
  if (o.controller) o.controllerAddr = parseHostPort(o.controller, '--controller');
  return o;
}

// A bounded FIFO: the oldest entry goes when a new one would exceed the capacity.
class Ring {
  constructor(capacity) { this.capacity = capacity; this.items = []; this.start = 0; }
  push(x) {
    if (this.items.length - this.start >= this.capacity) this.start++;
    this.items.push(x);
    // Compact now and then rather than shifting on every push.
    if (this.start > this.capacity) { this.items = this.items.slice(this.start); this.start = 0; }
  }
  toArray() { return this.items.slice(this.start); }
  get length() { return this.items.length - this.start; }
  *[Symbol.iterator]() { for (let i = this.start; i < this.items.length; ++i) yield this.items[i]; }
}

// Counts one kind's losses from the gaps in its header sequence (u32, wrapping). A sequence that
// goes back a long way is a restarted controller: counted, and counting starts over.
class SequenceTracker {
  constructor() { this.last = null; this.received = 0; this.lost = 0; this.reordered = 0; this.restarts = 0; }
  see(seq) {
    this.received++;
    if (this.last === null) { this.last = seq; return 0; }
    const ahead = (seq - this.last) >>> 0;  // mod 2^32
    if (ahead === 0) { this.reordered++; return 0; }
    if (ahead < 0x80000000) {
      const gap = ahead - 1;
      this.lost += gap;
      this.last = seq;
      return gap;
    }
    const back = (this.last - seq) >>> 0;
    if (back > 1000) { this.restarts++; this.last = seq; return 0; }
    this.reordered++;  // a late datagram, already counted as lost: it arrived after all
    if (this.lost > 0) this.lost--;
    return 0;
  }
  toJSON() { return { received: this.received, lost: this.lost, reordered: this.reordered, restarts: this.restarts, last: this.last }; }
}

const CONTENT_TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.json': 'application/json; charset=utf-8', '.map': 'application/json',
  '.png': 'image/png', '.svg': 'image/svg+xml', '.woff': 'font/woff', '.woff2': 'font/woff2', '.ttf': 'font/ttf',
  '.ico': 'image/x-icon', '.gif': 'image/gif', '.jpg': 'image/jpeg',
};

class Bridge {
  constructor(options, log = console.log) {
    this.o = options;
    this.log = options.quiet ? () => {} : log;
    this.codec = Codec.fromFile(options.dictionary);
    this.history = options.history ? loadHistory(options.history, this.codec) : null;
    if (this.history) for (const n of this.history.notes) this.log(`freefloat-ground: history: ${n}`);
    this.telemetry = new Ring(options.historySize);
    this.events = new Ring(2000);
    this.acks = new Ring(500);
    this.trackers = { telemetry: new SequenceTracker(), event: new SequenceTracker(), ack: new SequenceTracker() };
    this.rejected = { total: 0, byReason: {} };
    this.joints = this.history ? this.history.joints : null;
    this.controller = options.controllerAddr || null;
    this.controllerLearned = null;
    this.nextSequence = options.firstSequence || Math.floor(Date.now() / 1000);
    this.pending = new Map();  // command sequence -> {client, requestId, command, sentAt, timer}
    this.commandsSent = 0;
    this.clients = new Set();
    this.lastDatagramAt = null;
  }

  start() {
    return new Promise((resolve, reject) => {
      this.udp = dgram.createSocket(this.o.udpAddr.host.includes(':') ? 'udp6' : 'udp4');
      this.udp.on('message', (buf, rinfo) => this.onDatagram(buf, rinfo));
      this.udp.on('error', (e) => this.log(`freefloat-ground: udp: ${e.message}`));
      this.udp.once('error', reject);
      this.udp.bind(this.o.udpAddr.port, this.o.udpAddr.host, () => {
        this.udp.removeListener('error', reject);
        this.server = http.createServer((req, res) => this.onHttp(req, res));
        this.wss = new WebSocketServer({ noServer: true, maxPayload: 64 * 1024 });
        this.server.on('upgrade', (req, socket, head) => this.onUpgrade(req, socket, head));
        this.server.once('error', reject);
        this.server.listen(this.o.httpAddr.port, this.o.httpAddr.host, () => {
          this.statusTimer = setInterval(() => this.broadcast({ type: 'status', status: this.status() }), 1000);
          const h = this.server.address();
          const u = this.udp.address();
          this.url = `http://${h.family === 'IPv6' ? `[${h.address}]` : h.address}:${h.port}/`;
          this.udpPort = u.port;
          resolve();
        });
      });
    });
  }

  stop() {
    clearInterval(this.statusTimer);
    for (const p of this.pending.values()) clearTimeout(p.timer);
    for (const c of this.clients) c.terminate();
    if (this.wss) this.wss.close();
    if (this.server) this.server.close();
    if (this.udp) this.udp.close();
  }

  // ---- the controller's side ----

  onDatagram(buf, rinfo) {
    const now = Date.now();
    let msg;
    try {
      msg = this.codec.decode(buf, this.joints);
    } catch (e) {
      const reason = e instanceof CodecError ? e.message.split(':')[0] : 'error';
      this.rejected.total++;
      this.rejected.byReason[reason] = (this.rejected.byReason[reason] || 0) + 1;
      if (this.rejected.total <= 5) this.log(`freefloat-ground: datagram from ${rinfo.address}:${rinfo.port} rejected: ${e.message}`);
      return;
    }
    if (msg.kind === 'command') {  // not something the controller sends
      this.rejected.total++;
      this.rejected.byReason.command = (this.rejected.byReason.command || 0) + 1;
      return;
    }
    this.lastDatagramAt = now;
    if (!this.o.controllerAddr) {
      const from = { host: rinfo.address, port: rinfo.port };
      if (!this.controller || this.controller.host !== from.host || this.controller.port !== from.port) {
        this.log(`freefloat-ground: controller at ${from.host}:${from.port} (commands go there)`);
        this.controller = from;
      }
      this.controllerLearned = from;
    }
    msg.type = msg.kind;  // every message to a browser has a type
    msg.utc = now;
    msg.gap = this.trackers[msg.kind].see(msg.sequence);
    if (msg.kind === 'telemetry') {
      this.joints = msg.joints;
      delete msg.channels;  // the flat values are what the display plots
      this.telemetry.push(msg);
    } else if (msg.kind === 'event') {
      msg.text = describeEvent(msg);
      this.events.push(msg);
      this.log(`freefloat-ground: event ${msg.event_sequence} at ${now}: ${msg.text}`);
    } else if (msg.kind === 'ack') {
      this.onAck(msg);
    }
    this.broadcast(msg);
  }

  onAck(msg) {
    const seq = msg.fields.command_sequence;
    const p = this.pending.get(seq);
    msg.accepted = msg.names.reason === this.codec.dictionary.refusals.find((r) => r.code === 0).name;
    if (p) {
      clearTimeout(p.timer);
      this.pending.delete(seq);
      msg.request_id = p.requestId;
      msg.latency_ms = msg.utc - p.sentAt;
    }
    this.acks.push(msg);
    this.log(`freefloat-ground: ack of ${msg.names.command} #${seq}: ${msg.names.reason}`);
  }

  // ---- the browsers' side ----

  onUpgrade(req, socket, head) {
    const url = new URL(req.url, 'http://localhost');
    // A page of another origin must not command the arm: only this server's own pages (or a
    // client that sends no Origin, as node's and curl's do) may open the socket.
    const origin = req.headers.origin;
    const host = req.headers.host;
    if (url.pathname !== '/ws' || !loopbackHost(host) || (origin && origin !== `http://${host}`)) {
      socket.write('HTTP/1.1 403 Forbidden\r\nConnection: close\r\n\r\n');
      socket.destroy();
      return;
    }
    this.wss.handleUpgrade(req, socket, head, (ws) => this.onClient(ws));
  }

  onClient(ws) {
    this.clients.add(ws);
    ws.on('close', () => this.clients.delete(ws));
    ws.on('error', () => this.clients.delete(ws));
    ws.on('message', (data, isBinary) => this.onClientMessage(ws, data, isBinary));
    this.send(ws, {
      type: 'hello',
      joints: this.joints,
      status: this.status(),
      events: this.events.toArray(),
      acks: this.acks.toArray(),
      latest: this.telemetry.length ? this.telemetry.items[this.telemetry.items.length - 1] : null,
    });
  }

  send(ws, msg) {
    if (ws.readyState === ws.OPEN) ws.send(JSON.stringify(msg));
  }

  broadcast(msg) {
    const text = JSON.stringify(msg);
    for (const c of this.clients) if (c.readyState === c.OPEN) c.send(text);
  }

  // Any message from a browser: a command, or a clear error back. Nothing a browser sends can
  // throw out of here.
  onClientMessage(ws, data, isBinary) {
    let req;
    const fail = (message, requestId = null) => this.send(ws, { type: 'error', request_id: requestId, message });
    try {
      if (isBinary) return fail('binary messages are not taken: send JSON text');
      try {
        req = JSON.parse(data.toString('utf8'));
      } catch (e) {
        return fail(`not JSON: ${e.message}`);
      }
      if (!req || typeof req !== 'object' || Array.isArray(req)) return fail('expected a JSON object {"type": "command", ...}');
      const requestId = typeof req.request_id === 'string' || typeof req.request_id === 'number' ? req.request_id : null;
      if (req.type === 'ping') return this.send(ws, { type: 'pong', request_id: requestId, status: this.status() });
      if (req.type !== 'command') return fail(`unknown message type ${JSON.stringify(req.type)} (expected "command" or "ping")`, requestId);
      this.command(ws, req, requestId, fail);
    } catch (e) {
      fail(`bridge error: ${e.message}`);
    }
  }

  command(ws, req, requestId, fail) {
    if (typeof req.command !== 'string' && typeof req.command !== 'number') return fail('"command" must be a command name of the dictionary', requestId);
    if (!this.controller) return fail('no controller yet: no datagram has arrived and no --controller was given', requestId);
    const sequence = this.nextSequence;
    let buf;
    try {
      buf = this.codec.encodeCommand(req.command, sequence, req.args || {});
    } catch (e) {
      if (e instanceof CodecError) return fail(e.message, requestId);
      throw e;
    }
    this.nextSequence = (this.nextSequence + 1) >>> 0 || 1;
    const name = typeof req.command === 'number' ? this.codec.commandsById[req.command].name : req.command;
    const sentAt = Date.now();
    const timer = setTimeout(() => {
      this.pending.delete(sequence);
      this.broadcast({ type: 'ack_timeout', request_id: requestId, command: name, command_sequence: sequence, after_ms: this.o.ackTimeoutMs });
      this.log(`freefloat-ground: ${name} #${sequence}: no ack in ${this.o.ackTimeoutMs} ms`);
    }, this.o.ackTimeoutMs);
    this.pending.set(sequence, { client: ws, requestId, command: name, sentAt, timer });
    this.udp.send(buf, this.controller.port, this.controller.host, (err) => {
      if (err) {
        clearTimeout(timer);
        this.pending.delete(sequence);
        fail(`${name}: not sent to ${this.controller.host}:${this.controller.port}: ${err.message}`, requestId);
      }
    });
    this.commandsSent++;
    this.log(`freefloat-ground: ${name} #${sequence} to ${this.controller.host}:${this.controller.port}`);
    this.send(ws, { type: 'sent', request_id: requestId, command: name, command_sequence: sequence, utc: sentAt });
  }

  status() {
    return {
      joints: this.joints,
      controller: this.controller ? `${this.controller.host}:${this.controller.port}` : null,
      controller_learned: !this.o.controllerAddr,
      udp: this.udp ? `${this.o.udpAddr.host}:${this.udpPort ?? this.o.udpAddr.port}` : null,
      last_datagram_ms_ago: this.lastDatagramAt === null ? null : Date.now() - this.lastDatagramAt,
      telemetry: this.trackers.telemetry.toJSON(),
      events: this.trackers.event.toJSON(),
      acks: this.trackers.ack.toJSON(),
      rejected: this.rejected,
      commands_sent: this.commandsSent,
      commands_pending: this.pending.size,
      clients: this.clients.size,
      history: this.history ? { dir: this.history.dir, start: this.history.start, end: this.history.end } : null,
      live: this.telemetry.length ? { start: this.telemetry.items[this.telemetry.start].utc, end: this.telemetry.items[this.telemetry.items.length - 1].utc } : null,
    };
  }

  // ---- HTTP: the page, Open MCT, the dictionary, history ----

  onHttp(req, res) {
    try {
      const url = new URL(req.url, 'http://localhost');
      const p = decodeURIComponent(url.pathname);
      // A name that resolves to the loopback but is not ours (DNS rebinding) gets nothing.
      if (!loopbackHost(req.headers.host)) return this.reply(res, 403, { error: `Host ${req.headers.host}: served to the loopback names only` });
      if (req.method !== 'GET' && req.method !== 'HEAD') return this.reply(res, 405, { error: `${req.method}: only GET` });
      if (p === '/' || p === '/index.html') return this.file(res, path.join(HERE, 'plugin'), 'index.html');
      if (p === '/dictionary.json') return this.file(res, path.dirname(path.resolve(this.o.dictionary)), path.basename(this.o.dictionary));
      if (p.startsWith('/plugin/')) return this.file(res, path.join(HERE, 'plugin'), p.slice('/plugin/'.length));
      if (p.startsWith('/openmct/')) return this.file(res, path.join(HERE, 'node_modules', 'openmct', 'dist'), p.slice('/openmct/'.length));
      if (p === '/api/status') return this.reply(res, 200, this.status());
      if (p === '/api/telemetry') return this.telemetryHistory(res, url.searchParams);
      if (p === '/api/events') return this.eventHistory(res, url.searchParams);
      return this.reply(res, 404, { error: `${p}: not found` });
    } catch (e) {
      return this.reply(res, 400, { error: e.message });
    }
  }

  reply(res, code, body) {
    res.writeHead(code, { 'Content-Type': 'application/json; charset=utf-8', 'Cache-Control': 'no-store' });
    res.end(JSON.stringify(body));
  }

  file(res, root, rel) {
    const full = path.resolve(root, rel);
    if (full !== root && !full.startsWith(root + path.sep)) return this.reply(res, 403, { error: 'outside the served folders' });
    fs.stat(full, (err, st) => {
      if (err || !st.isFile()) {
        const hint = root.includes('node_modules') ? ' (run npm ci in tools/ground)' : '';
        return this.reply(res, 404, { error: `${rel}: not found${hint}` });
      }
      res.writeHead(200, { 'Content-Type': CONTENT_TYPES[path.extname(full)] || 'application/octet-stream', 'Content-Length': st.size });
      fs.createReadStream(full).pipe(res);
    });
  }

  range(q) {
    const num = (name, dflt) => {
      if (!q.has(name)) return dflt;
      const v = Number(q.get(name));
      if (!Number.isFinite(v)) throw new Error(`${name}=${q.get(name)}: not a number`);
      return v;
    };
    return { start: num('start', -Infinity), end: num('end', Infinity), size: Math.max(1, Math.min(num('size', 5000), 50000)) };
  }

  // One point's samples in [start, end], from the run's CSV history and what arrived live, thinned
  // to at most `size` evenly spaced samples (the last one always kept).
  telemetryHistory(res, q) {
    const key = q.get('key');
    if (!key) return this.reply(res, 400, { error: 'key= is missing' });
    const { start, end, size } = this.range(q);
    const known = this.joints ? this.codec.points(this.joints).some((p) => p.key === key) : true;
    if (!known) return this.reply(res, 404, { error: `${key}: not a telemetry point of the dictionary` });
    let pts = [];
    const hist = this.history && this.history.points[key];
    if (hist) for (const s of hist) if (s.utc >= start && s.utc <= end) pts.push(s);
    for (const m of this.telemetry) {
      if (m.utc < start || m.utc > end) continue;
      const v = m.values[key];
      if (v !== undefined) pts.push({ utc: m.utc, value: v });
    }
    if (pts.length > size) {
      const step = pts.length / size;
      const thin = [];
      for (let i = 0; i < size - 1; ++i) thin.push(pts[Math.floor(i * step)]);
      thin.push(pts[pts.length - 1]);
      pts = thin;
    }
    return this.reply(res, 200, { key, points: pts });
  }

  eventHistory(res, q) {
    const { start, end } = this.range(q);
    const source = q.get('source');  // "history": a run's CSV files only; "live": what arrived
    if (source && source !== 'history' && source !== 'live') return this.reply(res, 400, { error: `source=${source}: history or live` });
    const hist = source === 'live' || !this.history ? [] : this.history.events;
    const all = hist.concat(source === 'history' ? [] : this.events.toArray());
    return this.reply(res, 200, { events: all.filter((e) => e.utc >= start && e.utc <= end) });
  }
}

// One line for an event, from the dictionary's names.
function describeEvent(m) {
  const n = m.names;
  if (m.log === 'fault') {
    if (n.fault_special) return `mode ${n.mode}`;
    const v = m.fields.value === null ? 'NaN' : m.fields.value;
    return `fault ${n.fault} (${n.source}, value ${v}) -> ${n.mode}`;
  }
  if (m.log === 'command') {
    const reason = n.reason && n.kind === 'refused' ? `: ${n.reason}` : '';
    return `${n.command} #${m.fields.command_sequence} ${n.kind}${reason} (${n.source})`;
  }
  return JSON.stringify(m.fields);
}

async function main() {
  let o;
  try {
    o = parseArgs(process.argv.slice(2));
  } catch (e) {
    if (!(e instanceof UsageError)) throw e;
    console.error(`freefloat-ground: error: ${e.message}\n${USAGE}`);
    process.exit(2);
  }
  if (o.help) {
    console.log(USAGE);
    return;
  }
  let bridge;
  try {
    bridge = new Bridge(o);
    await bridge.start();
  } catch (e) {
    const hint = e.code === 'EADDRINUSE' ? ' (in use: give another port, or 0 for any)' : '';
    console.error(`freefloat-ground: error: ${e.message}${hint}`);
    process.exit(1);
  }
  const s = bridge.status();
  console.log(`freefloat-ground: ready: ${bridge.url} (telemetry on udp ${o.udpAddr.host}:${bridge.udpPort}, ` +
    `commands to ${s.controller || 'the sender of the telemetry'}${bridge.history ? `, history ${bridge.history.dir}` : ''})`);
  const quit = () => { bridge.stop(); process.exit(0); };
  process.on('SIGINT', quit);
  process.on('SIGTERM', quit);
}

if (require.main === module) main();

module.exports = { Bridge, parseArgs, SequenceTracker, describeEvent };
