// freefloat's Open MCT plugin: the controller's telemetry, events and commands, all described by
// docs/dictionary.json (served by the bridge as /dictionary.json).
//
// It adds a root "freefloat" with
//   - one telemetry point per channel of the dictionary (a vector channel one per component, a
//     joint channel one per joint), with a realtime provider (the bridge's WebSocket) and a
//     historical provider (the bridge's /api/telemetry: what arrived live, and a run's CSV files);
//   - overlay plots of the tracking error, of the joint rates against their limits, of the bus load;
//   - a Commands view: the mode and the fault mask as names, the link's counters, a button for every
//     command without arguments and a form for goto generated from its arguments; each command goes
//     through the bridge to the controller, which checks it, and its ack (accepted, or the refusal's
//     name) is shown;
//   - an Events view: fault and command events, newest first, named from the dictionary;
//   - a display layout with all of it.
// Plain browser JavaScript (no build step): index.html loads Open MCT, then this file, then calls
// FreefloatPlugin.boot().
(function () {
  'use strict';

  const NS = 'freefloat';
  const TELEMETRY_TYPE = 'freefloat.telemetry';

  // The suffixes of a channel's components, as the bridge's codec names them.
  function componentSuffixes(count) {
    if (count === 3) return ['x', 'y', 'z'];
    if (count === 4) return ['w', 'x', 'y', 'z'];
    return Array.from({ length: count }, (_, i) => String(i + 1));
  }

  // The flat points of the dictionary's channels for a joint count (the bridge's codec.points()).
  function points(dictionary, joints) {
    const out = [];
    for (const c of dictionary.telemetry) {
      const n = c.count === 'joints' ? joints : c.count;
      if (n === 1 && c.count !== 'joints') {
        out.push({ key: c.name, channel: c, label: c.name });
        continue;
      }
      const suffixes = c.count === 'joints' ? Array.from({ length: n }, (_, i) => String(i + 1)) : componentSuffixes(n);
      suffixes.forEach((s, i) => out.push({
        key: `${c.name}_${s}`, channel: c, index: i,
        label: c.count === 'joints' ? `${c.name} joint ${s}` : `${c.name} ${s}`,
      }));
    }
    return out;
  }

  // The names of the faults whose bits are set in a fault mask (bit i = faults[].id i).
  function faultNames(dictionary, mask) {
    if (mask === null || mask === undefined) return [];
    return dictionary.faults.filter((f) => ((mask >>> f.id) & 1) === 1).map((f) => f.name);
  }

  function modeName(dictionary, id) {
    const m = dictionary.modes.find((x) => x.id === id);
    return m ? m.name : `mode ${id}`;
  }

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === undefined || v === null) continue;
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = v;
      else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v);
    }
    for (const c of children) if (c !== null && c !== undefined) e.append(c);
    return e;
  }

  function clock(utc) {
    const d = new Date(utc);
    return d.toISOString().slice(11, 23);
  }

  // ---- the link to the bridge: one WebSocket, shared by every view and provider ----

  class Client {
    constructor(url) {
      this.url = url;
      this.listeners = new Set();
      this.telemetryListeners = new Set();
      this.events = [];        // newest last; bounded
      this.journal = [];       // commands sent, acks, errors: newest last; bounded
      this.latest = null;      // the last telemetry message
      this.status = null;
      this.joints = null;
      this.nextRequest = 1;
      this.requests = new Map();
      this.connected = false;
    }

    connect() {
      const ws = new WebSocket(this.url);
      this.ws = ws;
      ws.onopen = () => { this.connected = true; this.notify('connection'); };
      ws.onclose = () => {
        this.connected = false;
        this.notify('connection');
        setTimeout(() => this.connect(), 1000);  // the bridge restarted: try again
      };
      ws.onmessage = (m) => {
        let msg;
        try { msg = JSON.parse(m.data); } catch (e) { return; }
        this.onMessage(msg);
      };
    }

    onMessage(msg) {
      switch (msg.type) {
        case 'hello':
          this.status = msg.status;
          if (msg.joints) this.joints = msg.joints;
          // A reconnection brings the bridge's events and acks again: they replace what was kept.
          this.events = (msg.events || []).slice();
          this.journal = this.journal.filter((j) => j.kind !== 'ack').concat((msg.acks || []).map((a) => ({ kind: 'ack', msg: a })));
          if (msg.latest) this.latest = msg.latest;
          this.notify('hello');
          this.notify('events');
          this.notify('journal');
          break;
        case 'telemetry':
          this.latest = msg;
          if (!this.joints) { this.joints = msg.joints; this.notify('joints'); }
          for (const f of this.telemetryListeners) f(msg);
          this.notify('telemetry');
          break;
        case 'event':
          this.events.push(msg);
          if (this.events.length > 2000) this.events.shift();
          this.notify('event', msg);
          break;
        case 'ack':
        case 'sent':
        case 'error':
        case 'ack_timeout':
          this.journal.push({ kind: msg.type, msg });
          if (this.journal.length > 200) this.journal.shift();
          this.notify('journal', msg);
          break;
        case 'status':
          this.status = msg.status;
          this.notify('status');
          break;
        default:
          break;
      }
    }

    on(f) { this.listeners.add(f); return () => this.listeners.delete(f); }
    notify(what, detail) { for (const f of this.listeners) f(what, detail); }

    // Sends a command; the bridge answers "sent" (or "error"), then the controller's ack follows.
    command(name, args) {
      const request_id = `ui-${this.nextRequest++}`;
      const text = JSON.stringify({ type: 'command', command: name, args: args || {}, request_id });
      if (!this.ws || this.ws.readyState !== WebSocket.OPEN) {
        this.onMessage({ type: 'error', request_id, message: `${name}: not sent: no connection to the bridge` });
        return request_id;
      }
      this.ws.send(text);
      return request_id;
    }
  }

  // ---- the objects: the root, the points, the plots, the views, the layout ----

  function buildObjects(dictionary, joints) {
    const objects = {};
    const id = (key) => ({ namespace: NS, key });
    const add = (o) => { objects[o.identifier.key] = o; return o; };
    const pts = points(dictionary, joints);
    for (const p of pts) {
      const c = p.channel;
      const range = { key: 'value', name: p.label, hints: { range: 1 } };
      if (c.unit) range.unit = c.unit;
      const values = [{ key: 'utc', source: 'utc', name: 'Time', format: 'utc', hints: { domain: 1 } }, range];
      if (c.name === 'mode') {
        range.format = 'enum';
        range.enumerations = dictionary.modes.map((m) => ({ value: m.id, string: m.name }));
      } else if (c.name === 'fault_mask') {
        values.push({ key: 'names', name: 'faults', format: 'string' });
      }
      add({
        identifier: id(`point.${p.key}`), name: p.label, type: TELEMETRY_TYPE, location: `${NS}:channels`,
        notes: c.description, telemetry: { key: p.key, values },
      });
    }
    const pointId = (key) => id(`point.${key}`);
    const has = (key) => !!objects[`point.${key}`];
    const plot = (key, name, keys) => add({
      identifier: id(key), name, type: 'telemetry.plot.overlay', location: `${NS}:root`,
      composition: keys.filter(has).map(pointId), configuration: { series: [] },
    });
    plot('plot.tracking', 'Tracking error', ['position_error']);
    const rateKeys = [];
    for (let i = 1; i <= joints; ++i) rateKeys.push(`joint_rate_${i}`, `joint_rate_limit_${i}`);
    plot('plot.rates', 'Joint rates and limits', rateKeys);
    plot('plot.bus', 'Bus load', ['bus_load']);
    add({ identifier: id('commands'), name: 'Commands', type: 'freefloat.commands', location: `${NS}:root` });
    add({ identifier: id('events'), name: 'Events', type: 'freefloat.events', location: `${NS}:root` });
    add({
      identifier: id('channels'), name: 'Channels', type: 'folder', location: `${NS}:root`,
      composition: pts.map((p) => pointId(p.key)),
    });
    // The layout, on a 10 px grid: commands and events on the left, the plots on the right.
    const item = (key, x, y, width, height, extra) => ({
      id: `ff-${key}`, type: 'subobject-view', identifier: id(key), x, y, width, height, hasFrame: true,
      fontSize: 'default', font: 'default', ...extra,
    });
    const items = [
      item('commands', 0, 0, 46, 46),
      item('events', 0, 46, 46, 36),
      item('plot.tracking', 47, 0, 76, 27),
      item('plot.rates', 47, 27, 76, 28),
      item('plot.bus', 47, 55, 76, 27),
    ];
    add({
      identifier: id('display'), name: 'Ground display', type: 'layout', location: `${NS}:root`,
      composition: items.map((i) => i.identifier),
      configuration: { items, layoutGrid: [10, 10] },
    });
    add({
      identifier: id('root'), name: 'freefloat', type: 'folder', location: 'ROOT',
      composition: ['display', 'commands', 'events', 'plot.tracking', 'plot.rates', 'plot.bus', 'channels'].map(id),
    });
    return objects;
  }

  // ---- the telemetry providers ----

  function telemetryProvider(client, dictionary) {
    const datum = (key, utc, value) => {
      const d = { utc, value };
      if (key === 'fault_mask') d.names = faultNames(dictionary, value).join(', ') || 'none';
      return d;
    };
    return {
      supportsRequest: (o) => o.type === TELEMETRY_TYPE,
      supportsSubscribe: (o) => o.type === TELEMETRY_TYPE,
      async request(o, options) {
        const key = o.telemetry.key;
        const q = new URLSearchParams({ key });
        if (options && Number.isFinite(options.start)) q.set('start', options.start);
        if (options && Number.isFinite(options.end)) q.set('end', options.end);
        if (options && options.size) q.set('size', options.size);
        else q.set('size', 2000);
        const r = await fetch(`/api/telemetry?${q}`, { signal: options && options.signal });
        if (!r.ok) return [];
        const body = await r.json();
        const out = [];
        for (const p of body.points) if (p.value !== null) out.push(datum(key, p.utc, p.value));
        if (options && options.strategy === 'latest') return out.slice(-1);
        return out;
      },
      subscribe(o, callback) {
        const key = o.telemetry.key;
        const f = (msg) => {
          const v = msg.values[key];
          if (v !== undefined && v !== null) callback(datum(key, msg.utc, v));
        };
        client.telemetryListeners.add(f);
        return () => client.telemetryListeners.delete(f);
      },
    };
  }

  // ---- the Commands view ----

  // "0 absolute (...), 1 relative (...)" or "1: keep ..., 0: turn" -> [{value, label}]: the
  // choices a u8 argument's range names.
  function choices(range) {
    const out = [];
    for (const m of (range || '').matchAll(/(?:^|,\s*)(\d+):?\s+([A-Za-z_]+)/g)) out.push({ value: Number(m[1]), label: m[2] });
    return out;
  }

  // Starting values of the goto form; any argument not here starts at 0 (or its first choice).
  const FORM_DEFAULTS = { frame: 1, position: [0.1, 0, 0], keep_orientation: 1, orientation_wxyz: [1, 0, 0, 0], rotation_axis: [0, 0, 1], duration_s: 5 };

  function commandsView(openmct, client, dictionary) {
    let root = null;
    const unsub = [];
    const values = {};
    const set = (key, text, cls) => {
      const e = values[key];
      if (!e) return;
      e.textContent = text;
      if (cls !== undefined) e.className = `ff-value ${cls}`;
    };
    const refusal = (name) => dictionary.refusals.find((r) => r.name === name);

    function statusBlock() {
      const row = (label, key, title) => el('div', { class: 'ff-row' },
        el('span', { class: 'ff-label', text: label, title }), values[key] = el('span', { class: 'ff-value', 'data-ff-value': key, text: '—' }));
      return el('div', { class: 'ff-status' },
        row('mode', 'mode', 'safety mode (modes[] of the dictionary)'),
        row('faults', 'faults', 'the fault mask, bit i = faults[i]'),
        row('frame', 'frame'),
        row('time', 'time'),
        row('goto', 'command_active', 'sequence number of the goto being followed'),
        row('queued', 'commands_queued'),
        row('‖e_P‖', 'position_error'),
        row('link', 'link', 'telemetry received / lost (from the sequence gaps), last datagram'),
        row('controller', 'controller'));
    }

    function buttons() {
      const box = el('div', { class: 'ff-buttons' });
      for (const c of dictionary.commands.filter((x) => x.arguments.length === 0)) {
        const label = c.name.charAt(0).toUpperCase() + c.name.slice(1);
        box.append(el('button', {
          class: 'c-button ff-command', 'data-command': c.name, title: c.description, text: label,
          onclick: () => client.command(c.name, {}),
        }));
      }
      return box;
    }

    // A form for every command with arguments, from its argument list.
    function forms() {
      const out = [];
      for (const c of dictionary.commands.filter((x) => x.arguments.length > 0)) {
        const inputs = [];
        const main = el('div', { class: 'ff-args' });
        const folded = el('div', { class: 'ff-args' });
        for (const a of c.arguments) {
          const dflt = FORM_DEFAULTS[a.name];
          const opts = a.type !== 'f64' ? choices(a.range) : [];
          const field = el('div', { class: 'ff-arg', title: `${a.name}: ${a.type}${a.count > 1 ? ` × ${a.count}` : ''}${a.unit ? `, ${a.unit}` : ''}; ${a.range}` },
            el('span', { class: 'ff-label', text: a.name + (a.unit ? ` (${a.unit})` : '') }));
          if (opts.length && a.count === 1) {
            const s = el('select', { 'data-arg': a.name, name: `${c.name}-${a.name}` });
            for (const o of opts) s.append(el('option', { value: o.value, text: o.label }));
            s.value = String(dflt !== undefined ? dflt : opts[0].value);
            field.append(s);
            inputs.push({ arg: a, elements: [s] });
          } else {
            const els = componentSuffixes(a.count).slice(0, a.count).map((sfx, i) => {
              const v = Array.isArray(dflt) ? dflt[i] : dflt !== undefined ? dflt : 0;
              return el('input', { type: 'number', step: 'any', value: v, size: 6, 'data-arg': a.name, 'data-index': i,
                name: `${c.name}-${a.name}${a.count > 1 ? `-${sfx}` : ''}`, title: a.count > 1 ? `${a.name} ${sfx}` : a.name });
            });
            field.append(...els);
            inputs.push({ arg: a, elements: els });
          }
          // Arguments that apply only to one frame's orientation turn are folded away.
          (/^(absolute|relative):/.test(a.range) ? folded : main).append(field);
        }
        const send = el('button', {
          class: 'c-button c-button--major ff-command', 'data-command': c.name, title: c.description, text: `Send ${c.name}`,
          onclick: (ev) => {
            ev.preventDefault();
            const args = {};
            const bad = [];
            for (const { arg, elements } of inputs) {
              const v = elements.map((e) => Number(e.value));
              v.forEach((x, i) => { if (!Number.isFinite(x) || elements[i].value === '') bad.push(`${arg.name}${arg.count > 1 ? `[${i}]` : ''}`); });
              args[arg.name] = arg.count === 1 ? v[0] : v;
            }
            if (bad.length) {
              client.onMessage({ type: 'error', request_id: null, message: `${c.name}: not a number: ${bad.join(', ')}` });
              return;
            }
            client.command(c.name, args);
          },
        });
        out.push(el('form', { class: 'ff-form', 'data-form': c.name, onsubmit: (e) => e.preventDefault() },
          el('div', { class: 'ff-form-title', text: c.name, title: c.description }), main,
          el('details', {}, el('summary', { text: 'orientation arguments (when not kept)' }), folded), send));
      }
      return out;
    }

    function journalEntry(j) {
      const m = j.msg;
      if (j.kind === 'ack') {
        const reason = m.names.reason;
        const r = refusal(reason);
        return el('div', {
          class: `ff-ack ${m.accepted ? 'ff-ok' : 'ff-refused'}`, 'data-command': m.names.command, 'data-reason': reason,
          'data-sequence': m.fields.command_sequence, title: r ? r.description : '',
        }, `${clock(m.utc)} ${m.names.command} #${m.fields.command_sequence}: ${reason}${m.latency_ms !== undefined ? ` (${m.latency_ms} ms)` : ''}`);
      }
      if (j.kind === 'sent') return el('div', { class: 'ff-sent', 'data-command': m.command }, `${clock(m.utc)} ${m.command} #${m.command_sequence} sent`);
      if (j.kind === 'ack_timeout') return el('div', { class: 'ff-refused', 'data-command': m.command }, `${m.command} #${m.command_sequence}: no ack in ${m.after_ms} ms`);
      return el('div', { class: 'ff-error' }, `error: ${m.message}`);
    }

    return {
      show(element) {
        const journal = el('div', { class: 'ff-journal', 'data-ff': 'journal' });
        root = el('div', { class: 'ff-commands' },
          statusBlock(), buttons(), ...forms(),
          el('div', { class: 'ff-section', text: 'acks (newest first)' }), journal);
        element.append(root);
        const renderJournal = () => {
          journal.replaceChildren(...client.journal.slice(-30).reverse().map(journalEntry));
        };
        const renderLink = () => {
          const s = client.status;
          if (!s) return;
          const t = s.telemetry;
          const age = s.last_datagram_ms_ago === null ? 'none yet' : `${(s.last_datagram_ms_ago / 1000).toFixed(1)} s ago`;
          set('link', `${client.connected ? '' : 'bridge down; '}${t.received} received, ${t.lost} lost, last ${age}`, t.lost ? 'ff-warn' : '');
          set('controller', s.controller || 'unknown');
        };
        // The values come through Open MCT's own telemetry API (the realtime provider above).
        // The latest value in the time conductor's span first (a run's history has no live
        // values), then every new one.
        const live = (key, f) => {
          openmct.objects.get({ namespace: NS, key: `point.${key}` }).then((o) => {
            if (!root) return;
            let fresh = false;
            unsub.push(openmct.telemetry.subscribe(o, (d) => { fresh = true; f(d.value, d); }));
            openmct.telemetry.request(o, { strategy: 'latest', size: 1 }).then((r) => {
              if (root && !fresh && r && r.length) f(r[r.length - 1].value, r[r.length - 1]);
            }).catch(() => {});
          });
        };
        live('mode', (v) => set('mode', modeName(dictionary, v), `ff-mode-${modeName(dictionary, v)}`));
        live('fault_mask', (v) => {
          const n = faultNames(dictionary, v);
          set('faults', n.length ? n.join(', ') : 'none', n.length ? 'ff-warn' : '');
        });
        live('frame', (v) => set('frame', String(v)));
        live('time', (v) => set('time', `${v.toFixed(3)} s`));
        live('command_active', (v) => set('command_active', v < 0 ? 'none' : `#${v}`));
        live('commands_queued', (v) => set('commands_queued', String(v)));
        live('position_error', (v) => set('position_error', `${(v * 1e3).toFixed(3)} mm`));
        renderJournal();
        renderLink();
        unsub.push(client.on((what) => {
          if (what === 'journal' || what === 'hello') renderJournal();
          if (what === 'status' || what === 'connection' || what === 'hello') renderLink();
        }));
      },
      destroy() {
        for (const u of unsub) u();
        if (root) root.remove();
        root = null;
      },
    };
  }

  // ---- the Events view ----

  function eventsView(client, dictionary) {
    let root = null;
    let off = null;
    const row = (m) => {
      const n = m.names;
      const attrs = { class: `ff-event ff-sev-${(m.log === 'fault' ? n.fault_severity : n.kind_severity) || 'info'}`, 'data-log': m.log };
      let what;
      let name;
      if (m.log === 'fault') {
        if (n.fault_special) {
          attrs['data-mode'] = n.mode;
          name = 'mode';
          what = `mode → ${n.mode}`;
        } else {
          attrs['data-fault'] = n.fault;
          name = n.fault;
          const v = m.fields.value === null || m.fields.value === undefined ? 'NaN' : m.fields.value;
          what = `${n.fault} (${n.source}, value ${v}) → ${n.mode}`;
        }
      } else {
        attrs['data-command'] = n.command;
        attrs['data-kind'] = n.kind;
        name = n.command;
        const reason = n.kind === 'refused' ? `: ${n.reason}` : '';
        what = `${n.command} ${n.kind}${reason} (${n.source} #${m.fields.command_sequence})`;
      }
      attrs['data-received'] = m.utc;
      attrs.title = m.log === 'fault' && !n.fault_special
        ? (dictionary.faults.find((f) => f.name === name) || {}).reaction || '' : '';
      return el('tr', attrs,
        el('td', { text: clock(m.utc) }), el('td', { text: String(m.frame) }),
        el('td', { text: m.log }), el('td', { text: what }));
    };
    return {
      show(element) {
        const body = el('tbody', { 'data-ff': 'events' });
        root = el('div', { class: 'ff-events' },
          el('table', {}, el('thead', {}, el('tr', {}, el('th', { text: 'received' }), el('th', { text: 'frame' }), el('th', { text: 'log' }), el('th', { text: 'event' }))), body));
        element.append(root);
        // The live events newest first, then a run's history (events.csv, commands.csv) below
        // them when the bridge has one.
        const all = () => {
          body.replaceChildren(...client.events.slice(-500).reverse().map(row));
          fetch('/api/events?source=history').then((r) => r.json()).then((b) => {
            if (!root || !b.events.length) return;
            for (const m of b.events.slice(-500).reverse()) body.append(row(m));
          }).catch(() => {});
        };
        all();
        off = client.on((what, m) => {
          if (what === 'event') {
            body.prepend(row(m));
            while (body.children.length > 600) body.lastChild.remove();
          } else if (what === 'hello') {
            all();
          }
        });
      },
      destroy() {
        if (off) off();
        if (root) root.remove();
        root = null;
      },
    };
  }

  // ---- the plugin ----

  // `joints`: a promise of the joint count. The objects that do not depend on it (the layout, the
  // commands and events views, the points of the scalar and vector channels, the plots of those)
  // are there at once; the others (a point per joint, the joint rates plot, the Channels folder)
  // are handed out when the first telemetry (or the history) has told the count.
  function FreefloatPlugin(client, dictionary, joints) {
    return function install(openmct) {
      let objects = buildObjects(dictionary, 0);
      const perJoint = new Set(['plot.rates', 'channels']);
      let known = false;
      const ready = joints.then((n) => {
        const full = buildObjects(dictionary, n);
        // What Open MCT has changed meanwhile (a plot's series colours) is kept.
        for (const [k, o] of Object.entries(objects)) if (!perJoint.has(k)) full[k] = o;
        objects = full;
        known = true;
      });
      const lookup = (identifier) => {
        const o = objects[identifier.key];
        return o ? Promise.resolve(structuredClone(o)) : Promise.reject(new Error(`${identifier.key}: no such object`));
      };
      openmct.types.addType(TELEMETRY_TYPE, { name: 'freefloat telemetry point', description: 'a channel of the controller\'s ground link', cssClass: 'icon-telemetry' });
      openmct.types.addType('freefloat.commands', { name: 'freefloat commands', description: 'the mode, the faults and the commands', cssClass: 'icon-command' });
      openmct.types.addType('freefloat.events', { name: 'freefloat events', description: 'fault and command events', cssClass: 'icon-list-view' });
      openmct.objects.addRoot({ namespace: NS, key: 'root' });
      // The objects live in this page only: Open MCT may change them (a plot stores its series'
      // colours, an operator may rearrange the layout), and the change lasts until the page reloads.
      openmct.objects.addProvider(NS, {
        get: (identifier) => {
          const waits = !known && (perJoint.has(identifier.key) || !objects[identifier.key]);
          return waits ? ready.then(() => lookup(identifier)) : lookup(identifier);
        },
        create: (o) => { objects[o.identifier.key] = structuredClone(o); return Promise.resolve(true); },
        update: (o) => { objects[o.identifier.key] = structuredClone(o); return Promise.resolve(true); },
      });
      openmct.telemetry.addProvider(telemetryProvider(client, dictionary));
      openmct.objectViews.addProvider({
        key: 'freefloat.commands-view', name: 'Commands', cssClass: 'icon-command',
        canView: (o) => o.type === 'freefloat.commands', view: () => commandsView(openmct, client, dictionary), priority: () => 1,
      });
      openmct.objectViews.addProvider({
        key: 'freefloat.events-view', name: 'Events', cssClass: 'icon-list-view',
        canView: (o) => o.type === 'freefloat.events', view: () => eventsView(client, dictionary), priority: () => 1,
      });
    };
  }

  // Waits for what the plugin needs (the dictionary, the joint count from the bridge's first
  // telemetry or its history), then installs Open MCT's plugins and ours and starts.
  async function boot(openmct, options = {}) {
    const splash = document.getElementById('ff-wait');
    const say = (t) => { if (splash) splash.textContent = t; };
    say('freefloat: loading the dictionary …');
    const r = await fetch('/dictionary.json');
    if (!r.ok) { say(`freefloat: /dictionary.json: ${r.status} (${(await r.text()).slice(0, 200)})`); return null; }
    const dictionary = await r.json();
    const client = new Client(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
    window.freefloat = { client, dictionary, openmct };
    client.connect();
    say('freefloat: waiting for the bridge …');
    // The bridge's hello says whether it has history and live telemetry (the time conductor's
    // starting mode); the joint count may come later, with the controller's first telemetry.
    await new Promise((resolve) => {
      const off = client.on((what) => { if (what === 'hello') { off(); resolve(); } });
    });
    say('');
    const joints = new Promise((resolve) => {
      const check = () => { if (client.joints) { off(); resolve(client.joints); } };
      const off = client.on(check);
      check();
    });
    const status = client.status || {};
    const hist = status.history;
    const liveNow = status.live || client.latest;
    const min = 60 * 1000;
    const realtime = { name: 'Realtime', timeSystem: 'utc', clock: 'local', clockOffsets: { start: -0.5 * min, end: 3000 },
      presets: [1, 5, 15, 60].map((m) => ({ label: `${m} min`, bounds: { start: -m * min, end: 3000 } })) };
    const fixed = { name: 'Fixed', timeSystem: 'utc',
      bounds: hist && hist.start ? { start: hist.start - 1000, end: hist.end + 1000 } : { start: Date.now() - 15 * min, end: Date.now() } };
    openmct.setAssetPath('/openmct/');
    openmct.install(openmct.plugins.Espresso());
    openmct.install(openmct.plugins.UTCTimeSystem());
    // A run's history alone opens on its span; anything live opens in realtime.
    const historyOnly = hist && hist.start && !liveNow;
    openmct.install(openmct.plugins.Conductor({ menuOptions: historyOnly ? [fixed, realtime] : [realtime, fixed] }));
    // The conductor applies its realtime offsets to the fixed span it starts with: set the span
    // again once Open MCT runs (unless the URL brings time settings of its own).
    if (historyOnly && !/[?&]tc\.mode=/.test(location.hash)) openmct.on('start', () => openmct.time.setMode('fixed', fixed.bounds));
    openmct.install(openmct.plugins.DisplayLayout({}));
    openmct.install(openmct.plugins.LADTable());
    openmct.install(FreefloatPlugin(client, dictionary, joints));
    if (!location.hash || location.hash === '#/' || location.hash === '#') location.hash = `#/browse/${NS}:root/${NS}:display?hideInspector=true`;
    openmct.start(options.element || document.body);
    return window.freefloat;
  }

  window.FreefloatPlugin = { boot, FreefloatPlugin, Client, points, faultNames, buildObjects };
}());
