'use strict';
// A run's on-board record (freefloat run --out DIR) as ground history: telemetry.csv, log.csv,
// events.csv and commands.csv turned into the same points and events the bridge sends live.
//
// The CSV columns are not the ground link's: a small table below says which column holds which
// dictionary channel. A channel that table maps but the dictionary no longer has is skipped (and
// reported), so the history never invents a channel. The run has no wall clock: its t = 0 is put
// at the log's modification time minus the run's last t, so a run ends when its files were written.

const fs = require('fs');
const path = require('path');

// Which column of which file holds a channel's values. `{i}` is a joint number (1..N); a channel
// found in log.csv (1 kHz plant truth) is taken from there, else from telemetry.csv.
const COLUMNS = {
  'log.csv': {
    position_error: 'eP_norm',
    orientation_error: 'eO_norm',
    ee_position_x: 'pE_x', ee_position_y: 'pE_y', ee_position_z: 'pE_z',
    target_position_x: 'pd_x', target_position_y: 'pd_y', target_position_z: 'pd_z',
    'joint_rate_{i}': 'dq{i}',
  },
  'telemetry.csv': {
    frame: 'sequence',
    time: 't',
    mode: 'mode',          // a name of modes[]
    fault_mask: 'faults',  // hex
    status: 'status',
    'joint_command_{i}': 'command{i}',  // the columns after status, one per joint
  },
};

function readCsv(file) {
  const text = fs.readFileSync(file, 'utf8');
  const lines = text.split('\n').filter((l) => l.length > 0);
  if (lines.length === 0) return { header: [], rows: [] };
  const header = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  return { header, rows };
}

function num(s) {
  if (s === undefined) return null;
  const t = s.trim();
  if (/^0x[0-9a-f]+$/i.test(t)) return parseInt(t, 16);
  const v = Number(t);
  if (t === 'nan' || t === '-nan') return null;
  return Number.isFinite(v) ? v : null;
}

// Loads DIR; returns {points: {key: [{utc, value}]}, events: [...], start, end, notes: [...]}.
function loadHistory(dir, codec) {
  const notes = [];
  const out = { dir, points: {}, events: [], start: null, end: null, joints: null, notes };
  const have = (f) => fs.existsSync(path.join(dir, f));
  if (!fs.existsSync(dir) || !fs.statSync(dir).isDirectory()) throw new Error(`--history ${dir}: not a directory`);
  if (!have('telemetry.csv') && !have('log.csv')) throw new Error(`--history ${dir}: has neither telemetry.csv nor log.csv (write one with freefloat run SCENARIO --out ${dir})`);

  const tel = have('telemetry.csv') ? readCsv(path.join(dir, 'telemetry.csv')) : null;
  const log = have('log.csv') ? readCsv(path.join(dir, 'log.csv')) : null;
  // The joint count: telemetry.csv has one command column per joint after "status".
  if (tel && tel.rows.length) out.joints = tel.rows[0].length - tel.header.indexOf('status') - 1;
  else if (log) out.joints = log.header.filter((h) => /^dq\d+$/.test(h)).length;
  const joints = out.joints || 0;

  const lastT = (csv) => (csv && csv.rows.length ? num(csv.rows[csv.rows.length - 1][csv.header.indexOf('t')]) : 0);
  const stampFile = have('log.csv') ? 'log.csv' : 'telemetry.csv';
  const runEnd = fs.statSync(path.join(dir, stampFile)).mtimeMs;
  const t0 = runEnd - 1000 * Math.max(lastT(log), lastT(tel), 0);
  out.t0 = t0;
  const utcOf = (t) => Math.round(t0 + 1000 * t);

  const keys = new Set(codec.points(joints).map((p) => p.key));
  const expand = (table) => {
    const m = [];
    for (const [key, column] of Object.entries(table)) {
      if (key.includes('{i}')) for (let i = 1; i <= joints; ++i) m.push([key.replace('{i}', i), column.replace('{i}', i)]);
      else m.push([key, column]);
    }
    return m;
  };
  const modeIds = Object.fromEntries((codec.dictionary.modes || []).map((m) => [m.name, m.id]));
  const take = (csv, file) => {
    if (!csv || csv.rows.length === 0) return;
    const ti = csv.header.indexOf('t');
    const statusAt = csv.header.indexOf('status');
    for (const [key, column] of expand(COLUMNS[file])) {
      if (!keys.has(key)) { notes.push(`${file}: ${column} maps to ${key}, which the dictionary does not have: skipped`); continue; }
      if (out.points[key]) continue;  // log.csv first
      let ci = csv.header.indexOf(column);
      // telemetry.csv's header ends in "command...": the i-th column after status is joint i's.
      const cm = /^command(\d+)$/.exec(column);
      if (ci < 0 && cm && statusAt >= 0) ci = statusAt + Number(cm[1]);
      if (ci < 0) { notes.push(`${file}: no column ${column} for ${key}`); continue; }
      const pts = [];
      for (const r of csv.rows) {
        const t = num(r[ti]);
        if (t === null) continue;
        let v;
        if (key === 'mode') v = modeIds[r[ci]] ?? null;
        else v = num(r[ci]);
        pts.push({ utc: utcOf(t), value: v });
      }
      out.points[key] = pts;
    }
  };
  take(log, 'log.csv');
  take(tel, 'telemetry.csv');

  const faultIds = Object.fromEntries((codec.dictionary.faults || []).map((f) => [f.name, f]));
  if (have('events.csv')) {
    const ev = readCsv(path.join(dir, 'events.csv'));
    const col = (n) => ev.header.indexOf(n);
    for (const r of ev.rows) {
      const name = r[col('fault')];
      const f = faultIds[name];
      const t = num(r[col('t')]);
      const isMode = !f;  // "mode": a mode change (the fault log's kCount)
      out.events.push({
        kind: 'event', source: 'history', utc: utcOf(t), t,
        event_sequence: num(r[col('event')]), frame: num(r[col('frame')]), log: 'fault',
        fields: { fault: f ? f.id : null, source: num(r[col('source')]), mode: modeIds[r[col('mode')]] ?? null, value: num(r[col('value')]) },
        names: { fault: isMode ? 'a mode change' : name, fault_special: isMode || undefined, fault_severity: f ? f.severity : undefined,
          source: codec.describeFaultSource(num(r[col('source')]) ?? -1, joints), mode: r[col('mode')] },
      });
    }
  }
  if (have('commands.csv')) {
    const cm = readCsv(path.join(dir, 'commands.csv'));
    const col = (n) => cm.header.indexOf(n);
    const sev = Object.fromEntries((codec.dictionary.command_events || []).map((e) => [e.name, e.severity]));
    for (const r of cm.rows) {
      const t = num(r[col('t')]);
      out.events.push({
        kind: 'event', source: 'history', utc: utcOf(t), t,
        event_sequence: num(r[col('event')]), frame: num(r[col('frame')]), log: 'command',
        fields: { command_sequence: num(r[col('sequence')]) },
        names: { kind: r[col('kind')], kind_severity: sev[r[col('kind')]], command: r[col('command')], source: r[col('source')], reason: r[col('reason')] },
      });
    }
  }
  out.events.sort((a, b) => a.utc - b.utc);
  let start = Infinity;
  let end = -Infinity;
  for (const pts of Object.values(out.points)) {
    if (!pts.length) continue;
    start = Math.min(start, pts[0].utc);
    end = Math.max(end, pts[pts.length - 1].utc);
  }
  if (Number.isFinite(start)) { out.start = start; out.end = end; }
  return out;
}

module.exports = { loadHistory, COLUMNS };
