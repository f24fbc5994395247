// The ground display in a real browser (Debian's chromium, headless, driven by puppeteer-core):
// the bridge, a real-time freefloat-fw run of the paper scenario with one invalid measurement at
// 3 s, and the Open MCT page. Checks that
//   1. live values arrive and change (through Open MCT's telemetry API and in a plot);
//   2. the injected fault (invalid_measurement) shows in the event list within one second of the
//      event's arrival at the bridge, and the mode shows degraded;
//   3. pressing Acknowledge reaches the controller and comes back: the ack accepted, the command
//      event "acknowledge accepted", and the mode shown back to nominal.
// Screenshots go to BUILD_DIR/ground/; --update-figure also copies the last one to
// docs/figures/ground_display.png. Prints "N passed, M failed"; exits 1 on any failure.
//
//   node tests/ground/ground_display_test.mjs BUILD_DIR [--fake] [--update-figure]
//     --fake: tools/ground/fake_controller.js instead of freefloat-fw (the bridge and the page only)
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const GROUND = path.join(ROOT, 'tools', 'ground');
const require = createRequire(path.join(GROUND, 'package.json'));

const args = process.argv.slice(2);
const fake = args.includes('--fake');
const updateFigure = args.includes('--update-figure');
const build = args.find((a) => !a.startsWith('--'));
if (!build) {
  console.error('usage: node tests/ground/ground_display_test.mjs BUILD_DIR [--fake] [--update-figure]');
  process.exit(2);
}
const BUILD = path.resolve(build);
const OUT = path.join(BUILD, 'ground');
fs.rmSync(OUT, { recursive: true, force: true });  // this run's screenshots and logs only
fs.mkdirSync(OUT, { recursive: true });
const CHROMIUM = process.env.FF_CHROMIUM || '/usr/bin/chromium';
const FW = path.join(BUILD, 'tools', 'freefloat', 'freefloat-fw');
const SCENARIO = path.join(ROOT, 'sim', 'scenarios', 'paper.yaml');
const INJECT_AT = 3;
const DURATION = 12;
const TOTAL_LIMIT_MS = 120000;  // the whole test, whatever hangs

const t0 = Date.now();
const log = (s) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1).padStart(5)} s] ${s}`);
const children = [];
let browser = null;

function fatal(message) {
  console.error(`ground_display_test: error: ${message}`);
  teardown();
  console.log('0 passed, 3 failed');
  process.exit(1);
}

function teardown() {
  for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGTERM');
  if (browser) browser.process()?.kill('SIGKILL');
}

const watchdog = setTimeout(() => fatal(`the test did not end within ${TOTAL_LIMIT_MS / 1000} s`), TOTAL_LIMIT_MS);

// A child whose stdout lines are kept (and written to OUT/NAME.log); `until(re, ms)` waits for a line.
function start(name, cmd, argv, env = {}) {
  const c = spawn(cmd, argv, { cwd: ROOT, env: { ...process.env, ...env }, stdio: ['ignore', 'pipe', 'pipe'] });
  children.push(c);
  const file = fs.createWriteStream(path.join(OUT, `${name}.log`));
  c.lines = [];
  c.waiters = [];
  let rest = '';
  const take = (chunk) => {
    file.write(chunk);
    rest += chunk.toString();
    const parts = rest.split('\n');
    rest = parts.pop();
    for (const line of parts) {
      c.lines.push(line);
      for (const w of c.waiters.slice()) {
        const m = w.re.exec(line);
        if (m) { c.waiters.splice(c.waiters.indexOf(w), 1); clearTimeout(w.timer); w.resolve(m); }
      }
    }
  };
  c.stdout.on('data', take);
  c.stderr.on('data', take);
  c.exited = new Promise((resolve) => c.on('exit', (code, signal) => { file.end(); resolve({ code, signal }); }));
  c.until = (re, ms) => new Promise((resolve, reject) => {
    const seen = c.lines.map((l) => re.exec(l)).find(Boolean);
    if (seen) { resolve(seen); return; }
    const w = { re, resolve };
    w.timer = setTimeout(() => {
      c.waiters.splice(c.waiters.indexOf(w), 1);
      reject(new Error(`${name}: no line matching ${re} within ${ms} ms (see ${path.join(OUT, `${name}.log`)})`));
    }, ms);
    c.waiters.push(w);
    c.exited.then(() => setTimeout(() => reject(new Error(`${name} exited before a line matching ${re}`)), 50));
  });
  return c;
}

const results = [];
async function check(name, body) {
  const s = Date.now();
  try {
    const detail = await body();
    results.push({ name, ok: true });
    log(`PASS ${name}${detail ? `: ${detail}` : ''} (${Date.now() - s} ms)`);
  } catch (e) {
    results.push({ name, ok: false });
    log(`FAIL ${name}: ${e.message}`);
  }
}

function assert(cond, message) {
  if (!cond) throw new Error(message);
}

async function main() {
  let puppeteer;
  try {
    puppeteer = require('puppeteer-core');
  } catch (e) {
    fatal(`puppeteer-core is not installed in tools/ground (npm ci there): ${e.message}`);
  }
  if (!fs.existsSync(CHROMIUM)) fatal(`${CHROMIUM} is missing (apt-get install chromium)`);
  if (!fake && !fs.existsSync(FW)) fatal(`${FW} is not built (ninja -C ${BUILD} freefloat-fw), or give --fake`);

  // The dictionary: the checked-in one, else generated from this build.
  let dictionary = process.env.FF_DICTIONARY || path.join(ROOT, 'docs', 'dictionary.json');
  if (!fs.existsSync(dictionary)) {
    const gen = path.join(BUILD, 'tools', 'dictionary', 'freefloat-dictionary');
    dictionary = path.join(OUT, 'dictionary.json');
    const r = spawnSync(gen, ['--out', dictionary], { encoding: 'utf8' });
    if (r.status !== 0) fatal(`docs/dictionary.json is missing and ${gen} could not write one: ${r.error || r.stderr}`);
  }
  const dict = JSON.parse(fs.readFileSync(dictionary, 'utf8'));

  const bridge = start('bridge', process.execPath, [path.join(GROUND, 'bridge.js'), '--dictionary', dictionary, '--udp', '127.0.0.1:0', '--http', '127.0.0.1:0']);
  const ready = await bridge.until(/ready: (http:\/\/\S+) \(telemetry on udp ([\d.]+):(\d+)/, 10000).catch((e) => fatal(e.message));
  const url = ready[1];
  const udpPort = Number(ready[3]);
  log(`bridge at ${url}, telemetry on udp ${udpPort}`);

  browser = await puppeteer.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run', '--no-default-browser-check'],
    defaultViewport: { width: 1600, height: 1000 },
  }).catch((e) => fatal(`chromium did not start: ${e.message}`));
  const page = await browser.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url, { waitUntil: 'load', timeout: 30000 }).catch((e) => fatal(`${url}: ${e.message}`));
  // Open MCT is up, connected to the bridge, with the events and commands views shown.
  await page.waitForFunction(() => document.querySelector('[data-ff="events"]') && document.querySelector('[data-ff-value="mode"]'), { timeout: 30000 })
    .catch(async () => fatal(`the display did not come up within 30 s (${await page.$eval('#ff-wait', (e) => e.textContent).catch(() => '?')})`));
  log('display up, connected to the bridge');

  // The controller: the real firmware (or the fake one), sending to the bridge.
  const fwArgs = [SCENARIO, '--bus', 'direct', '--realtime', '--ground', `127.0.0.1:${udpPort}`,
    '--inject-invalid-at', String(INJECT_AT), '--duration', String(DURATION)];
  // The plant on the loop's own thread: a plant thread of SCHED_OTHER beside a busy browser on two
  // cores falls behind, and the loop's stale measurements end the run in safe hold. Without the
  // privilege for SCHED_FIFO the loop runs as SCHED_OTHER.
  // And no slip limit: on this 2-core machine beside the browser, wake-up latencies make runs of
  // two slips in a row (measured), one short of the default limit, whose slip_run fault would end
  // the run in safe hold; the loop's timing is the benchmarks' subject, not this test's.
  fwArgs.push('--plant', 'inline', '--slip-limit', '0');
  if (process.getuid && process.getuid() !== 0) fwArgs.push('--priority', '0');
  const fw = fake
    ? start('controller', process.execPath, [path.join(GROUND, 'fake_controller.js'), '--dictionary', dictionary, '--ground', `127.0.0.1:${udpPort}`,
      '--inject-invalid-at', String(INJECT_AT), '--duration', String(DURATION)])
    : start('controller', FW, fwArgs);
  const fwStarted = Date.now();
  const commandsOn = await fw.until(/ground link: telemetry and events to \S+, commands on (\S+)/, 10000).catch((e) => fatal(e.message));
  log(`controller: commands on ${commandsOn[1]}`);

  // Watched from now on, on every change of the page: when the fault's row first appears (the
  // page's clock), whatever the checks before it are doing meanwhile.
  const faultTimeout = (INJECT_AT + 15) * 1000;
  const faultShown = page.waitForFunction(
    () => (document.querySelector('.ff-event[data-fault="invalid_measurement"]') ? Date.now() : false),
    { polling: 'mutation', timeout: faultTimeout }).then((h) => h.jsonValue(), () => null);
  const text = (sel) => page.$eval(sel, (e) => e.textContent).catch(() => null);
  const MODE = '[data-ff-value="mode"]';
  const FRAME = '[data-ff-value="frame"]';

  await check('live values arrive and change', async () => {
    await page.waitForFunction((s) => /^\d+$/.test(document.querySelector(s)?.textContent || ''), { timeout: 15000 }, FRAME)
      .catch(() => { throw new Error('no frame shown within 15 s of the start of the run'); });
    log(`first telemetry shown ${((Date.now() - fwStarted) / 1000).toFixed(1)} s after the run started`);
    const a = Number(await text(FRAME));
    const ta = await text('[data-ff-value="time"]');
    await new Promise((r) => setTimeout(r, 600));
    const b = Number(await text(FRAME));
    const tb = await text('[data-ff-value="time"]');
    assert(b > a, `the frame shown did not advance in 600 ms (${a} then ${b})`);
    assert(ta !== tb, `the time shown did not change (${ta})`);
    // The tracking error plot has samples: with the pointer over it, its legend shows the value
    // nearest the pointer, which differs between two places along the time axis.
    const area = await page.evaluateHandle(() => {
      const f = [...document.querySelectorAll('.c-so-view')].find((x) => /Tracking error/.test(x.querySelector('.c-object-label__name')?.textContent || ''));
      return f && f.querySelector('.gl-plot-chart-area canvas, .gl-plot-chart-wrapper canvas');
    });
    const box = area.asElement() ? await area.asElement().boundingBox() : null;
    assert(box, 'the tracking error plot has no chart');
    const legendAt = async (fx) => {
      await page.mouse.move(box.x + fx * box.width, box.y + box.height / 2);
      await new Promise((r) => setTimeout(r, 300));
      return page.evaluate(() => {
        const f = [...document.querySelectorAll('.c-so-view')].find((x) => /Tracking error/.test(x.querySelector('.c-object-label__name')?.textContent || ''));
        const v = f && f.querySelector('.plot-legend-item .plot-series-value');
        return v && /\d/.test(v.textContent) ? v.textContent.trim() : null;
      });
    };
    const legends = [];
    for (const fx of [0.97, 0.93, 0.89, 0.85]) legends.push(await legendAt(fx));
    await page.mouse.move(0, 0);
    const shown = legends.filter(Boolean);
    assert(shown.length > 0, 'the tracking error plot shows no value under the pointer');
    assert(new Set(shown).size > 1, `the tracking error plot shows one value along its last seconds: ${shown[0]}`);
    const legend = shown.join(', ');
    const status = await (await fetch(`${url}api/status`)).json();
    assert(status.telemetry.received > 0, 'the bridge counted no telemetry');
    await page.screenshot({ path: path.join(OUT, 'ground_live.png') });
    return `frame ${a} -> ${b} in 600 ms, plot under the pointer ${legend}; bridge: ${status.telemetry.received} telemetry, ${status.telemetry.lost} lost`;
  });

  await check(`the injected fault shows in the event list within 1 s of its arrival at the bridge`, async () => {
    const shownAt = await faultShown;
    if (shownAt === null) throw new Error(`no invalid_measurement row in the event list within ${faultTimeout / 1000} s of the run's start`);
    const seenByTest = Date.now();
    const events = (await (await fetch(`${url}api/events?source=live`)).json()).events;
    const e = events.find((x) => x.log === 'fault' && x.names.fault === 'invalid_measurement');
    assert(e, 'the bridge has no invalid_measurement event');
    const delay = shownAt - e.utc;
    log(`fault event: at the bridge ${e.utc}, in the list ${shownAt} (+${delay} ms; the test saw it +${seenByTest - e.utc} ms)`);
    assert(delay <= 1000, `the event showed ${delay} ms after it reached the bridge (limit 1000 ms)`);
    assert(delay >= -50, `the event showed before it reached the bridge (${delay} ms): clocks disagree`);
    const f = dict.faults.find((x) => x.name === 'invalid_measurement');
    assert(f, 'the dictionary has no fault invalid_measurement');
    await page.waitForFunction((s) => document.querySelector(s)?.textContent === 'degraded', { timeout: 2000 }, MODE)
      .catch(async () => { throw new Error(`the mode shown is ${await text(MODE)}, not degraded`); });
    await page.screenshot({ path: path.join(OUT, 'ground_fault.png') });
    return `shown ${delay} ms after its arrival at the bridge; mode degraded`;
  });

  await check('Acknowledge reaches the controller and comes back (ack, command event, mode nominal)', async () => {
    // The injected fault lasts one frame; acknowledge once it is gone (else: fault_present).
    await page.waitForFunction(() => document.querySelector('[data-ff-value="faults"]')?.textContent === 'none', { timeout: 3000 })
      .catch(async () => { throw new Error(`the faults shown stay ${await text('[data-ff-value="faults"]')}`); });
    assert(await text(MODE) === 'degraded', `the mode shown is ${await text(MODE)} before acknowledge, not degraded`);
    const clicked = Date.now();
    await page.click('button[data-command="acknowledge"]');
    const ack = await page.waitForSelector('.ff-ack[data-command="acknowledge"]', { timeout: 5000 })
      .catch(() => { throw new Error('no ack of acknowledge shown within 5 s'); });
    const ackShown = Date.now() - clicked;
    const reason = await ack.evaluate((e) => e.getAttribute('data-reason'));
    const sequence = await ack.evaluate((e) => e.getAttribute('data-sequence'));
    assert(reason === 'accepted', `acknowledge was refused: ${reason}`);
    await page.waitForSelector('.ff-event[data-log="command"][data-command="acknowledge"][data-kind="accepted"]', { timeout: 5000 })
      .catch(() => { throw new Error('no command event "acknowledge accepted" in the event list within 5 s'); });
    const eventShown = Date.now() - clicked;
    await page.waitForFunction((s) => document.querySelector(s)?.textContent === 'nominal', { timeout: 5000 }, MODE)
      .catch(async () => { throw new Error(`the mode shown stays ${await text(MODE)} 5 s after the acknowledge`); });
    const modeShown = Date.now() - clicked;
    await new Promise((r) => setTimeout(r, 1500));  // a little more of the plots for the picture
    await page.screenshot({ path: path.join(OUT, 'ground_display.png') });
    return `after the click: ack #${sequence} accepted shown at ${ackShown} ms, the command event at ${eventShown} ms, mode nominal at ${modeShown} ms`;
  });

  const end = await Promise.race([fw.exited, new Promise((r) => setTimeout(() => r(null), (DURATION + 15) * 1000 - (Date.now() - fwStarted)))]);
  if (end === null) log('the controller did not end on time: stopped');
  else log(`controller exited with ${end.code ?? end.signal}`);
  const report = fw.lines.find((l) => /ground link: \d+ telemetry/.test(l));
  if (report) log(`controller: ${report.trim()}`);
  if (consoleErrors.length) {
    fs.writeFileSync(path.join(OUT, 'browser_console.log'), consoleErrors.join('\n') + '\n');
    log(`browser console: ${consoleErrors.length} errors (${path.join(OUT, 'browser_console.log')})`);
  }
  if (updateFigure && results.every((r) => r.ok)) {
    fs.copyFileSync(path.join(OUT, 'ground_display.png'), path.join(ROOT, 'docs', 'figures', 'ground_display.png'));
    log('docs/figures/ground_display.png updated');
  }
  await browser.close().catch(() => {});
  browser = null;
  teardown();
  clearTimeout(watchdog);
  const passed = results.filter((r) => r.ok).length;
  log(`screenshots in ${OUT}`);
  console.log(`${passed} passed, ${results.length - passed} failed`);
  process.exit(passed === results.length ? 0 : 1);
}

main().catch((e) => fatal(e.stack || e.message));
