'use strict';
// The ground link's datagrams, decoded and encoded from docs/dictionary.json (written by
// freefloat-dictionary from the firmware's macros). Nothing here names a telemetry channel, a
// command argument, a fault or a refusal: the layouts, the field lists and the names all come from
// the dictionary, so a channel added to the firmware shows up here after the dictionary is
// regenerated. Used by the bridge (decode telemetry, events and acks; encode commands) and by the
// fake controller and the tests (the other direction).

const fs = require('fs');

class CodecError extends Error {}

// A type name of the dictionary ("u8", "i32", "f64", ...) as a reader and a writer of a Buffer.
function scalarType(name, size) {
  const m = /^([uif])(\d+)$/.exec(name);
  if (!m || Number(m[2]) !== 8 * size) throw new CodecError(`dictionary: type ${name} of ${size} bytes is not one this codec knows`);
  const signed = m[1] === 'i';
  const bits = Number(m[2]);
  if (m[1] === 'f') {
    if (bits !== 64) throw new CodecError(`dictionary: float type ${name} is not f64`);
    return {
      name, size, integer: false,
      read: (b, o) => b.readDoubleLE(o),
      write: (b, o, v) => b.writeDoubleLE(v, o),
    };
  }
  if (bits === 64) {
    const min = signed ? -(2n ** 63n) : 0n;
    const max = signed ? 2n ** 63n - 1n : 2n ** 64n - 1n;
    return {
      name, size, integer: true, min: Number(min), max: Number(max),
      // Frames and sequences stay far below 2^53: a Number is exact for them.
      read: (b, o) => Number(signed ? b.readBigInt64LE(o) : b.readBigUInt64LE(o)),
      write: (b, o, v) => {
        const big = BigInt(v);
        if (big < min || big > max) throw new CodecError(`${v} is out of the range of ${name}`);
        if (signed) b.writeBigInt64LE(big, o); else b.writeBigUInt64LE(big, o);
      },
    };
  }
  const min = signed ? -(2 ** (bits - 1)) : 0;
  const max = signed ? 2 ** (bits - 1) - 1 : 2 ** bits - 1;
  return {
    name, size, integer: true, min, max,
    read: (b, o) => (signed ? b.readIntLE(o, size) : b.readUIntLE(o, size)),
    write: (b, o, v) => (signed ? b.writeIntLE(v, o, size) : b.writeUIntLE(v, o, size)),
  };
}

// The suffixes of a channel's values: one per joint ("_1".."_N", as log.csv numbers its joints),
// x y z for a 3-vector, w x y z for a quaternion, else 1-based indices.
function componentSuffixes(count) {
  if (count === 3) return ['x', 'y', 'z'];
  if (count === 4) return ['w', 'x', 'y', 'z'];
  return Array.from({ length: count }, (_, i) => String(i + 1));
}

// "faults[].id; 255: a mode change" -> the table and key a field's value refers to, and the
// special values the note names.
function parseNote(note) {
  const out = { table: null, key: null, specials: {} };
  if (typeof note !== 'string') return out;
  const t = /^(\w+)\[\]\.(\w+)/.exec(note);
  if (t) { out.table = t[1]; out.key = t[2]; }
  for (const m of note.matchAll(/(-?\d+):\s*([^;,]+)/g)) out.specials[m[1]] = m[2].trim();
  return out;
}

// A fault event's source, as the dictionary's note describes it: "joint 0..N-1, navigation N,
// 64+b bus b, -1 none". Joints are numbered from 1 here, as the telemetry points and log.csv do.
function describeSource(v, joints, note) {
  const bus = /(\d+)\+b bus b/.exec(note);
  const busBase = bus ? Number(bus[1]) : 64;
  if (v < 0) return 'none';
  if (v >= busBase) return `bus ${v - busBase}`;
  if (joints != null && v === joints) return 'navigation';
  if (joints != null && v > joints) return `source ${v}`;
  return `joint ${v + 1}`;
}

class Codec {
  constructor(dictionary) {
    const d = dictionary;
    if (!d || typeof d !== 'object' || !d.protocol || !Array.isArray(d.telemetry) || !Array.isArray(d.commands))
      throw new CodecError('dictionary: not a freefloat dictionary (no protocol, telemetry or commands)');
    this.dictionary = d;
    const p = d.protocol;
    this.magic = p.magic;
    this.version = p.version;
    this.maxDatagram = p.max_datagram || 65507;
    this.types = {};
    for (const [name, size] of Object.entries(p.types)) this.types[name] = scalarType(name, size);
    this.header = p.header.map((f) => ({ ...f, t: this.type(f.type) }));
    this.headerSize = this.header.reduce((n, f) => n + f.t.size, 0);
    this.kinds = { ...p.kinds };
    this.kindNames = {};
    for (const [name, id] of Object.entries(p.kinds)) this.kindNames[id] = name;
    // "u8 joints, then every channel in order ...": the joint count's type leads the telemetry.
    const jm = /^(\w+)\s+joints\b/.exec(p.telemetry_layout || '');
    if (!jm) throw new CodecError('dictionary: telemetry_layout does not start with the joint count ("u8 joints, ...")');
    this.jointsType = this.type(jm[1]);
    this.channels = d.telemetry.map((c) => ({ ...c, t: this.type(c.type) }));
    const el = p.event_layout;
    this.eventCommon = el.common.map((f) => ({ ...f, t: this.type(f.type), note: parseNote(f.note), noteText: f.note }));
    const logField = el.common.find((f) => f.values);
    this.logField = logField ? logField.name : null;
    this.logNames = logField ? { ...logField.values } : {};
    this.eventLogs = {};
    for (const [name, fields] of Object.entries(el)) {
      if (name === 'common') continue;
      this.eventLogs[name] = fields.map((f) => ({ ...f, t: this.type(f.type), note: parseNote(f.note), noteText: f.note }));
    }
    this.ackFields = p.ack_layout.map((f) => ({ ...f, t: this.type(f.type), note: parseNote(f.note), noteText: f.note }));
    this.commandIdType = this.type(/^(\w+)\s+command id/.exec(p.command_layout || 'u8 command id')[1]);
    this.commandsByName = {};
    this.commandsById = {};
    for (const c of d.commands) {
      const args = c.arguments.map((a) => ({ ...a, t: this.type(a.type) }));
      const entry = { ...c, args };
      this.commandsByName[c.name] = entry;
      this.commandsById[c.id] = entry;
    }
    this.tables = {};
    for (const name of ['faults', 'modes', 'refusals', 'command_events', 'sources', 'commands']) {
      if (Array.isArray(d[name])) this.tables[name] = d[name];
    }
  }

  // A fault event's source as a name ("joint 2", "navigation", "bus 0", "none").
  describeFaultSource(v, joints) {
    const f = (this.eventLogs.fault || []).find((x) => typeof x.noteText === 'string' && /joint 0\.\.N-1/.test(x.noteText));
    return describeSource(v, joints, f ? f.noteText : '');
  }

  static fromFile(path) {
    let text;
    try {
      text = fs.readFileSync(path, 'utf8');
    } catch (e) {
      throw new CodecError(`dictionary ${path}: cannot be read (${e.code || e.message}); generate it with freefloat-dictionary --out ${path}`);
    }
    let json;
    try {
      json = JSON.parse(text);
    } catch (e) {
      throw new CodecError(`dictionary ${path}: not JSON (${e.message})`);
    }
    return new Codec(json);
  }

  type(name) {
    const t = this.types[name];
    if (!t) throw new CodecError(`dictionary: type ${name} is not in protocol.types`);
    return t;
  }

  // The flat telemetry points for a joint count: one per scalar channel, one per component of a
  // vector channel, one per joint of a joint channel. key: "position_error", "ee_position_x",
  // "joint_rate_2".
  points(joints) {
    const out = [];
    for (const c of this.channels) {
      const n = c.count === 'joints' ? joints : c.count;
      if (n === 1) {
        out.push({ key: c.name, channel: c.name, index: null, unit: c.unit, type: c.type, description: c.description });
        continue;
      }
      const suffixes = c.count === 'joints' ? Array.from({ length: n }, (_, i) => String(i + 1)) : componentSuffixes(n);
      suffixes.forEach((s, i) => out.push({
        key: `${c.name}_${s}`, channel: c.name, index: i, joint: c.count === 'joints' ? i + 1 : null,
        unit: c.unit, type: c.type, description: c.description,
      }));
    }
    return out;
  }

  // The name a value has in the table a field refers to (faults[].id, refusals[].code, ...).
  lookup(table, key, value) {
    const rows = this.tables[table];
    if (!rows) return null;
    const row = rows.find((r) => r[key] === value);
    return row || null;
  }

  // ---- decoding (controller -> ground) ----

  readFields(buf, offset, fields, out) {
    let o = offset;
    for (const f of fields) {
      if (o + f.t.size > buf.length) throw new CodecError(`short: ${buf.length} bytes end inside field ${f.name}`);
      out[f.name] = f.t.read(buf, o);
      o += f.t.size;
    }
    return o;
  }

  // Any datagram from the controller as a plain object: {kind, sequence, ...}. Throws a CodecError
  // naming what is wrong for a datagram that is not this protocol or not of its length. `joints`
  // (the last telemetry's) tells a fault's joint source from the navigation node.
  decode(buf, joints = null) {
    if (!Buffer.isBuffer(buf)) throw new CodecError('not a buffer');
    if (buf.length < this.headerSize) throw new CodecError(`short: ${buf.length} bytes, the header has ${this.headerSize}`);
    const h = {};
    let o = this.readFields(buf, 0, this.header, h);
    if (h.magic !== this.magic) throw new CodecError(`not ours: magic 0x${h.magic.toString(16)}, expected 0x${this.magic.toString(16)}`);
    if (h.version !== this.version) throw new CodecError(`not ours: version ${h.version}, expected ${this.version}`);
    const kind = this.kindNames[h.kind];
    if (!kind) throw new CodecError(`unknown kind ${h.kind}`);
    const msg = { kind, sequence: h.sequence };
    if (kind === 'telemetry') o = this.decodeTelemetry(buf, o, msg);
    else if (kind === 'event') o = this.decodeEvent(buf, o, msg, joints);
    else if (kind === 'ack') o = this.decodeAck(buf, o, msg, joints);
    else if (kind === 'command') o = this.decodeCommand(buf, o, msg);
    if (o !== buf.length) throw new CodecError(`${kind}: ${buf.length} bytes, its layout has ${o}`);
    return msg;
  }

  decodeTelemetry(buf, offset, msg) {
    let o = offset;
    if (o + this.jointsType.size > buf.length) throw new CodecError('telemetry: short: no joint count');
    const joints = this.jointsType.read(buf, o);
    o += this.jointsType.size;
    if (joints < 1) throw new CodecError(`telemetry: ${joints} joints`);
    msg.joints = joints;
    const channels = {};
    const values = {};
    for (const c of this.channels) {
      const n = c.count === 'joints' ? joints : c.count;
      if (o + n * c.t.size > buf.length) throw new CodecError(`telemetry: short: ${buf.length} bytes end inside channel ${c.name}`);
      const v = [];
      for (let i = 0; i < n; ++i, o += c.t.size) v.push(c.t.read(buf, o));
      channels[c.name] = n === 1 && c.count !== 'joints' ? v[0] : v;
      if (n === 1 && c.count !== 'joints') {
        values[c.name] = v[0];
      } else {
        const suffixes = c.count === 'joints' ? v.map((_, i) => String(i + 1)) : componentSuffixes(n);
        v.forEach((x, i) => { values[`${c.name}_${suffixes[i]}`] = x; });
      }
    }
    msg.channels = channels;
    msg.values = values;
    return o;
  }

  decodeEvent(buf, offset, msg, joints) {
    const common = {};
    let o = this.readFields(buf, offset, this.eventCommon, common);
    Object.assign(msg, common);
    const log = this.logNames[String(common[this.logField])];
    const fields = log && this.eventLogs[log];
    if (!fields) throw new CodecError(`event: unknown log ${common[this.logField]}`);
    msg.log = log;
    msg.fields = {};
    o = this.readFields(buf, o, fields, msg.fields);
    msg.names = this.nameFields(fields, msg.fields, joints);
    return o;
  }

  decodeAck(buf, offset, msg, joints) {
    msg.fields = {};
    const o = this.readFields(buf, offset, this.ackFields, msg.fields);
    msg.names = this.nameFields(this.ackFields, msg.fields, joints);
    return o;
  }

  // A command datagram back to its fields (the fake controller's side).
  decodeCommand(buf, offset, msg) {
    let o = offset;
    if (o + this.commandIdType.size > buf.length) throw new CodecError('command: short: no command id');
    const id = this.commandIdType.read(buf, o);
    o += this.commandIdType.size;
    msg.command_id = id;
    const c = this.commandsById[id];
    if (!c) throw new CodecError(`command: unknown command id ${id}`);
    msg.command = c.name;
    msg.args = {};
    for (const a of c.args) {
      const v = [];
      for (let i = 0; i < a.count; ++i, o += a.t.size) {
        if (o + a.t.size > buf.length) throw new CodecError(`command: short: ends inside argument ${a.name}`);
        v.push(a.t.read(buf, o));
      }
      msg.args[a.name] = a.count === 1 ? v[0] : v;
    }
    return o;
  }

  // The dictionary's names for the fields that refer to a table: a note "faults[].id" or, for a
  // field without a table of its own (mode, command), the table named like it. A fault's source
  // ("joint 0..N-1, navigation N, 64+b bus b, -1 none") is spelled out from that note.
  nameFields(fields, values, joints) {
    const names = {};
    for (const f of fields) {
      const v = values[f.name];
      const note = f.note || { specials: {} };
      if (typeof f.noteText === 'string' && /joint 0\.\.N-1/.test(f.noteText)) {
        names[f.name] = describeSource(v, joints, f.noteText);
        continue;
      }
      let { table, key } = note;
      if (!table && this.tables[`${f.name}s`]) { table = `${f.name}s`; key = 'id'; }
      if (!table) continue;
      const special = note.specials[String(v)];
      const row = this.lookup(table, key, v);
      names[f.name] = row ? row.name : special || `unknown ${f.name} ${v}`;
      if (row && row.severity) names[`${f.name}_severity`] = row.severity;
      if (!row && special) names[`${f.name}_special`] = true;
    }
    return names;
  }

  // ---- encoding (ground -> controller, and the fake controller's telemetry) ----

  writeHeader(buf, kind, sequence) {
    const values = { magic: this.magic, version: this.version, kind: this.kinds[kind], sequence };
    let o = 0;
    for (const f of this.header) {
      f.t.write(buf, o, values[f.name]);
      o += f.t.size;
    }
    return o;
  }

  // The arguments' problems, one message each (empty: the arguments encode).
  checkArguments(command, args) {
    const problems = [];
    const given = args == null ? {} : args;
    if (typeof given !== 'object' || Array.isArray(given)) return [`${command.name}: arguments must be an object of name: value`];
    const known = new Set(command.args.map((a) => a.name));
    for (const k of Object.keys(given)) if (!known.has(k)) problems.push(`${command.name}: no argument '${k}' (it takes: ${[...known].join(', ') || 'none'})`);
    for (const a of command.args) {
      const what = `${command.name}.${a.name} (${a.count === 1 ? '' : `${a.count} × `}${a.type}${a.unit ? `, ${a.unit}` : ''}; ${a.range})`;
      if (!(a.name in given)) { problems.push(`${what}: missing`); continue; }
      let v = given[a.name];
      if (a.count === 1) v = [v];
      else if (!Array.isArray(v) || v.length !== a.count) { problems.push(`${what}: must be a list of ${a.count} numbers`); continue; }
      v.forEach((x, i) => {
        const at = a.count === 1 ? '' : `[${i}]`;
        if (typeof x === 'boolean' && a.t.integer) x = x ? 1 : 0;
        if (typeof x !== 'number' || Number.isNaN(x)) problems.push(`${what}${at}: ${JSON.stringify(x)} is not a number`);
        else if (a.t.integer && (!Number.isInteger(x) || x < a.t.min || x > a.t.max)) problems.push(`${what}${at}: ${x} is not an integer in ${a.t.min}..${a.t.max}`);
      });
    }
    return problems;
  }

  // A command datagram: `command` a name or id of commands[], `args` {name: value or list}.
  // Throws a CodecError naming every problem of the arguments.
  encodeCommand(command, sequence, args) {
    const c = typeof command === 'number' ? this.commandsById[command] : this.commandsByName[command];
    if (!c) throw new CodecError(`unknown command ${JSON.stringify(command)} (the dictionary has: ${Object.keys(this.commandsByName).join(', ')})`);
    const seq = this.header.find((f) => f.name === 'sequence').t;
    if (!Number.isInteger(sequence) || sequence < seq.min || sequence > seq.max) throw new CodecError(`command sequence ${sequence} is not in ${seq.min}..${seq.max}`);
    const problems = this.checkArguments(c, args);
    if (problems.length) throw new CodecError(problems.join('; '));
    const size = this.headerSize + this.commandIdType.size + c.args.reduce((n, a) => n + a.count * a.t.size, 0);
    const buf = Buffer.alloc(size);
    let o = this.writeHeader(buf, 'command', sequence);
    this.commandIdType.write(buf, o, c.id);
    o += this.commandIdType.size;
    for (const a of c.args) {
      const v = a.count === 1 ? [args[a.name]] : args[a.name];
      for (const x of v) {
        a.t.write(buf, o, typeof x === 'boolean' ? (x ? 1 : 0) : x);
        o += a.t.size;
      }
    }
    return buf;
  }

  // A telemetry datagram from {channel: value or list} (the fake controller's side); a channel
  // left out is zero.
  encodeTelemetry(sequence, joints, channels) {
    const size = this.headerSize + this.jointsType.size +
      this.channels.reduce((n, c) => n + (c.count === 'joints' ? joints : c.count) * c.t.size, 0);
    const buf = Buffer.alloc(size);
    let o = this.writeHeader(buf, 'telemetry', sequence);
    this.jointsType.write(buf, o, joints);
    o += this.jointsType.size;
    for (const c of this.channels) {
      const n = c.count === 'joints' ? joints : c.count;
      let v = channels[c.name];
      if (v === undefined) v = 0;
      if (!Array.isArray(v)) v = [v];
      for (let i = 0; i < n; ++i, o += c.t.size) {
        let x = v[i] === undefined ? 0 : v[i];
        // A negative value of an unsigned channel is sent as its two's complement (command_active
        // -1 travels as 0xffffffff in the firmware's u32 writer when the dictionary says u32).
        if (c.t.integer && x < 0 && c.t.min === 0) x += c.t.max + 1;
        c.t.write(buf, o, x);
      }
    }
    return buf;
  }

  // An event datagram: `log` a name of event_layout ("fault", "command"), `fields` its values.
  encodeEvent(sequence, common, log, fields) {
    const logId = Number(Object.keys(this.logNames).find((k) => this.logNames[k] === log));
    const layout = this.eventLogs[log];
    if (!layout) throw new CodecError(`unknown event log ${log}`);
    const all = this.eventCommon.concat(layout);
    const buf = Buffer.alloc(this.headerSize + all.reduce((n, f) => n + f.t.size, 0));
    let o = this.writeHeader(buf, 'event', sequence);
    const values = { ...common, [this.logField]: logId, ...fields };
    for (const f of all) {
      f.t.write(buf, o, values[f.name] === undefined ? 0 : values[f.name]);
      o += f.t.size;
    }
    return buf;
  }

  encodeAck(sequence, fields) {
    const buf = Buffer.alloc(this.headerSize + this.ackFields.reduce((n, f) => n + f.t.size, 0));
    let o = this.writeHeader(buf, 'ack', sequence);
    for (const f of this.ackFields) {
      f.t.write(buf, o, fields[f.name] === undefined ? 0 : fields[f.name]);
      o += f.t.size;
    }
    return buf;
  }
}

module.exports = { Codec, CodecError, componentSuffixes };
