// `ratchet serve` in a real browser: headless Chromium driven by playwright-core (issue 6, §3).
//
//   node serve.test.mjs --ratchet BUILD/app/ratchet --src SRCDIR --work WORKDIR [--chromium PATH]
//
// Every click goes through the page as a person's would (Chromium's pointer events → POST /input →
// the server's ImGui panel); the server's GET /state says what it did, and screenshots of the frame
// say whether the picture changed. Prints one line per check, the input → frame latencies, and
// "N passed, M failed"; exits 1 if any check failed.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { chromium } from 'playwright-core';

// [SECTION] arguments, checks
const argv = process.argv.slice(2);
const arg = (name, fallback) => {
  const k = argv.indexOf(`--${name}`);
  return k >= 0 && k + 1 < argv.length ? argv[k + 1] : fallback;
};
const RATCHET = arg('ratchet');
const SRC = arg('src');
const WORK = arg('work');
const CHROMIUM = arg('chromium', '/usr/bin/chromium');
const LATENCY_CLICKS = Number(arg('latency-clicks', '12'));
if (!RATCHET || !SRC || !WORK) {
  console.error('usage: node serve.test.mjs --ratchet RATCHET --src SRCDIR --work WORKDIR [--chromium PATH]');
  process.exit(2);
}
fs.rmSync(WORK, { recursive: true, force: true });
fs.mkdirSync(WORK, { recursive: true });

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) ++passed;
  else ++failed;
  console.log(`${ok ? 'ok' : 'FAILED'} - ${name}${detail ? ` (${detail})` : ''}`);
  return ok;
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const median = (a) => {
  const s = [...a].sort((x, y) => x - y);
  return s.length === 0 ? NaN : s.length % 2 ? s[(s.length - 1) / 2] : 0.5 * (s[s.length / 2 - 1] + s[s.length / 2]);
};
async function waitFor(what, fn, timeoutMs = 15000, everyMs = 50) {
  const until = Date.now() + timeoutMs;
  let last;
  while (Date.now() < until) {
    last = await fn();
    if (last) return last;
    await sleep(everyMs);
  }
  throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}`);
}

// [SECTION] the server
// A server asked for port 0 takes a free one and prints it; asking for a port found free first
// would race with any other process taking it in between.
const servers = [];  // killed at the end whatever happened
function startServer(target, port = 0, extra = []) {
  const proc = spawn(RATCHET, ['serve', target, '--port', String(port), ...extra], {
    cwd: SRC,
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  const server = { proc, port, out: '', err: '', code: null, signal: null };
  servers.push(server);
  proc.stdout.on('data', (d) => (server.out += d));
  proc.stderr.on('data', (d) => (server.err += d));
  server.exited = new Promise((resolve) =>
    proc.on('exit', (code, signal) => {
      server.code = code;
      server.signal = signal;
      resolve(code);
    }));
  server.ready = waitFor(`${target} to serve`, () => {
    if (server.code !== null) throw new Error(`ratchet serve exited ${server.code}: ${server.err.trim()}`);
    const m = /ratchet serve: http:\/\/[^:/]+:(\d+)\//.exec(server.out);
    if (m) server.port = Number(m[1]);
    return m !== null;
  }, 60000);
  server.ready.catch(() => {});  // awaited by the caller when it matters
  return server;
}

async function getJson(port, p) {
  const r = await fetch(`http://127.0.0.1:${port}${p}`);
  if (!r.ok) throw new Error(`GET ${p}: HTTP ${r.status}`);
  return r.json();
}
const state = (port) => getJson(port, '/state');

// One raw HTTP request over a socket, exactly as written (no URL normalisation): the status code
// and the body's first bytes.
function raw(port, text, timeoutMs = 5000) {
  return new Promise((resolve) => {
    const sock = net.connect(port, '127.0.0.1');
    let data = Buffer.alloc(0);
    const done = () => {
      sock.destroy();
      const s = data.toString('latin1');
      const m = /^HTTP\/1\.[01] (\d{3})/.exec(s);
      resolve({ status: m ? Number(m[1]) : 0, text: s });
    };
    sock.setTimeout(timeoutMs, done);
    sock.on('data', (d) => {
      data = Buffer.concat([data, d]);
      if (/\r\n\r\n/.test(data.toString('latin1'))) setTimeout(done, 50);
    });
    sock.on('error', done);
    sock.on('close', done);
    sock.write(text);
  });
}

// [SECTION] the browser
const FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];
let profiles = 0;
const contexts = [];  // closed at the end whatever happened
// A browser of its own with a fresh --user-data-dir (a persistent context is one browser process).
async function openBrowser(port) {
  const dir = path.join(WORK, `profile-${++profiles}`);
  fs.mkdirSync(dir, { recursive: true });
  const context = await chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM,
    args: FLAGS,
    headless: true,
    viewport: { width: 1400, height: 900 },
  });
  contexts.push(context);
  const page = context.pages()[0] || (await context.newPage());
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.waitForFunction(() => window.inspector && window.inspector.framesShown > 0, null, { timeout: 30000 });
  return { context, page };
}
const shown = (page) => page.evaluate(() => ({ ...window.inspector, latencies: [...window.inspector.latencies] }));

// A click at frame pixel (x, y), through the page: Chromium's pointer events, the page's POSTs.
// The page draws the frame's parts on one canvas of the frame's size (in frame pixels).
async function clickFrame(page, x, y) {
  const box = await page.evaluate(() => {
    const canvas = document.getElementById('frame');
    const r = canvas.getBoundingClientRect();
    return { left: r.left, top: r.top, width: r.width, height: r.height, nw: canvas.width, nh: canvas.height };
  });
  await page.mouse.click(box.left + (x * box.width) / box.nw, box.top + (y * box.height) / box.nh);
}
async function clickWidget(page, port, name) {
  const s = await state(port);
  const r = s.widgets[name];
  if (!r) throw new Error(`no widget "${name}" in /state (has ${Object.keys(s.widgets).join(', ')})`);
  await clickFrame(page, 0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3]));
}
// The frame as the page shows it, once it shows the server's newest frame.
async function frameShot(page, port) {
  const seq = (await state(port)).seq;
  await waitFor(`frame ${seq} in the page`, async () => (await shown(page)).seq >= seq);
  return page.locator('#view').screenshot();
}
const differs = (a, b) => !a.equals(b);

// Clicks a layer toggle `clicks` times while the simulation plays; the page measures each press and
// release from sending it to showing a frame that shows it. Returns the latencies (ms).
// Also collects the server's share: an input's arrival to its frame's publication (state.input_ms).
async function measureLatency(page, port, clicks) {
  const before = (await shown(page)).latencies.length;
  const server = [];
  for (let k = 0; k < clicks; ++k) {
    const s = await state(port);
    await clickWidget(page, port, 'layer:walls');
    const t = await waitFor('the toggle', async () => { const u = await state(port); return u.layers.walls !== s.layers.walls && u; }, 10000, 10);
    server.push(Number(t.input_ms));
    await waitFor('the latencies', async () => (await shown(page)).latencies.length >= before + 2 * (k + 1), 10000, 10);
    await sleep(120);
  }
  const lat = (await shown(page)).latencies.slice(before);
  lat.server = server;
  return lat;
}

// [SECTION] the checks
async function liveChecks() {
  const srv = startServer('assets/scenes/paper_small.toml');
  await srv.ready;
  const port = srv.port;
  check('serve prints its URL', srv.out.includes(`http://127.0.0.1:${port}/`), srv.out.trim());
  const a = await openBrowser(port);
  let s = await state(port);
  check('a live simulation, paused at step 0', s.mode === 'live' && !s.playing && s.sim_step === 0, JSON.stringify({ mode: s.mode, playing: s.playing, step: s.sim_step }));

  // Play, then pause.
  const first = await frameShot(a.page, port);
  await clickWidget(a.page, port, 'play');
  s = await waitFor('playing', async () => { const t = await state(port); return t.playing && t.sim_step > 0 && t; });
  check('play: the state says playing and the simulation steps', s.playing && s.sim_step > 0, `step ${s.sim_step}`);
  const seq0 = (await shown(a.page)).seq;
  await waitFor('frames while playing', async () => (await shown(a.page)).seq >= seq0 + 5);
  check('play: the page gets new frames and the picture changes', differs(first, await frameShot(a.page, port)));
  await clickWidget(a.page, port, 'play');
  s = await waitFor('paused', async () => { const t = await state(port); return !t.playing && t; });
  const paused = s.sim_step;
  await sleep(600);
  s = await state(port);
  check('pause: the simulation stops', !s.playing && s.sim_step === paused, `step ${paused} then ${s.sim_step}`);

  // Single step.
  const beforeStep = await frameShot(a.page, port);
  await clickWidget(a.page, port, 'step');
  s = await waitFor('one step', async () => { const t = await state(port); return t.sim_step !== paused && t; });
  check('step: exactly one step', s.sim_step === paused + 1 && s.step === paused + 1 && !s.playing, `step ${paused} -> ${s.sim_step}`);
  check('step: the frame changed', differs(beforeStep, await frameShot(a.page, port)));

  // A layer toggle and the colour-by menu.
  const withForces = await frameShot(a.page, port);
  await clickWidget(a.page, port, 'layer:forces');
  s = await waitFor('forces off', async () => { const t = await state(port); return !t.layers.forces && t; });
  check('layer toggle: the state says forces off', s.layers.forces === false);
  check('layer toggle: the frame changed', differs(withForces, await frameShot(a.page, port)));
  await clickWidget(a.page, port, 'fill');
  await waitFor('the colour-by menu', async () => (await state(port)).widgets['fill:mean stress']);
  const plain = await frameShot(a.page, port);
  await clickWidget(a.page, port, 'fill:mean stress');
  s = await waitFor('fill by mean stress', async () => { const t = await state(port); return t.fill === 'mean stress' && t; });
  check('colour by: mean stress, and the frame changed', s.fill === 'mean stress' && differs(plain, await frameShot(a.page, port)));

  // Select the contact with the largest normal force by clicking on it (paused, once the grains
  // have come to touch).
  await clickWidget(a.page, port, 'play');
  await waitFor('contacts', async () => (await getJson(port, '/contacts')).length >= 10, 30000);
  await clickWidget(a.page, port, 'play');
  await waitFor('paused', async () => !(await state(port)).playing);
  await frameShot(a.page, port);
  const contacts = await getJson(port, '/contacts');
  // The walls in /state, in the same pixels as /contacts: a grain-wall contact's point (the overlap's
  // centroid, well under a pixel deep at this zoom) lies on its wall's line within 1.5 px.
  {
    const walls = (await state(port)).walls;
    const sides = ['bottom', 'top', 'left', 'right'];
    const onWall = contacts.filter((c) => c.j < 0);
    const off = onWall.filter((c) => {
      const w = walls[sides[-1 - c.j]];
      return !w || Math.abs((-1 - c.j <= 1 ? c.y : c.x) - w.pixel) > 1.5;
    });
    check('state: the walls, in pixels, pass through their contacts',
      sides.every((k) => walls[k] && Number.isFinite(walls[k].at)) && walls.bottom.pixel > walls.top.pixel &&
        walls.left.pixel < walls.right.pixel && onWall.length > 0 && off.length === 0,
      `${JSON.stringify(walls)}; ${onWall.length} wall contacts, off their wall: ${JSON.stringify(off.slice(0, 3))}`);
  }
  const strongest = contacts.reduce((m, c) => (c.fn > m.fn ? c : m), contacts[0]);
  const unselected = await frameShot(a.page, port);
  await clickFrame(a.page, strongest.x, strongest.y);
  s = await waitFor('a selected contact', async () => { const t = await state(port); return t.selected && t; });
  check('click on a contact: the state has it selected', s.selected.kind === 'contact' && s.selected.i === strongest.i && s.selected.j === strongest.j,
    JSON.stringify(s.selected));
  check('selection: the frame changed (highlight, plots)', differs(unselected, await frameShot(a.page, port)));
  await clickWidget(a.page, port, 'play');
  s = await waitFor('the contact history', async () => { const t = await state(port); return t.history >= 10 && t; });
  check('selected contact: its history grows while playing', s.history >= 10, `${s.history} samples`);

  // Input → frame latency while playing (paper_small).
  const lat = await measureLatency(a.page, port, LATENCY_CLICKS);
  const m = median(lat);
  console.log(`latency paper_small.toml (64 grains, playing): input -> frame in the browser, median ${m.toFixed(1)} ms, ` +
    `min ${Math.min(...lat).toFixed(1)}, max ${Math.max(...lat).toFixed(1)}, n = ${lat.length}; ` +
    `the server's share (arrival to publication of a release) median ${median(lat.server).toFixed(1)} ms`);
  check('latency measured (paper_small)', lat.length === 2 * LATENCY_CLICKS && Number.isFinite(m), `median ${m.toFixed(1)} ms`);

  // Malformed and hostile requests: a 4xx each, and the server answers after each.
  const H = `Host: 127.0.0.1:${port}`;  // this server's own name: another Host is refused (403)
  const post = (body, type = 'application/json') =>
    `POST /input HTTP/1.1\r\n${H}\r\nContent-Type: ${type}\r\nContent-Length: ${Buffer.byteLength(body)}\r\n\r\n${body}`;
  const cases = [
    ['path traversal', `GET /../../etc/passwd HTTP/1.1\r\n${H}\r\n\r\n`],
    ['encoded traversal', `GET /%2e%2e/%2e%2e/etc/passwd HTTP/1.1\r\n${H}\r\n\r\n`],
    ['encoded slashes', `GET /..%2f..%2fetc%2fpasswd HTTP/1.1\r\n${H}\r\n\r\n`],
    ['absolute path', `GET //etc/passwd HTTP/1.1\r\n${H}\r\n\r\n`],
    ['absolute URI', `GET http://127.0.0.1/../etc/passwd HTTP/1.1\r\n${H}\r\n\r\n`],
    ['unknown path', `GET /nothing-here HTTP/1.1\r\n${H}\r\n\r\n`],
    ['bad JSON', post('{"type":,')],
    ['JSON of the wrong shape', post('{"type":"down","x":[1],"y":2}')],
    ['a number out of range', post('{"type":"down","x":1,"y":2e999}')],
    ['unknown event', post('{"type":"explode","x":1,"y":2}')],
    ['unsupported content type', post('<xml/>', 'application/xml')],
    ['oversized body (100 KiB)', post('{"type":"move","x":1,"y":2,"pad":"' + 'a'.repeat(100 * 1024) + '"}')],
    ['oversized Content-Length, no body', `POST /input HTTP/1.1\r\n${H}\r\nContent-Length: 999999999\r\n\r\n`],
    ['bad frame cursor', `GET /frame?after=-1 HTTP/1.1\r\n${H}\r\n\r\n`],
    ['garbage request line', 'HELLO THERE\r\n\r\n'],
    ['overlong URI', `GET /${'a'.repeat(10000)} HTTP/1.1\r\n${H}\r\n\r\n`],
  ];
  // Refused before they are read, each with its own status: a chunked body (cpp-httplib would read
  // it whole, past the 64 KiB limit), a POST without a length (it would wait out the read timeout),
  // a POST from another site's page and a Host that is not this server's (DNS rebinding).
  const move = '{"type":"move","x":1,"y":2}';
  const refused = [
    ['a chunked body', 411, `POST /input HTTP/1.1\r\n${H}\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n${move.length.toString(16)}\r\n${move}\r\n0\r\n\r\n`],
    ['a POST without Content-Length', 411, `POST /input HTTP/1.1\r\n${H}\r\n\r\n`],
    ['a POST from another site', 403, `POST /input HTTP/1.1\r\n${H}\r\nOrigin: http://evil.example\r\nContent-Type: text/plain\r\nContent-Length: ${move.length}\r\n\r\n${move}`],
    ['another Host', 403, 'GET /state HTTP/1.1\r\nHost: evil.example\r\n\r\n'],
    // A name that only starts like a loopback address is another host.
    ['a Host that only starts with 127.', 403, 'GET /state HTTP/1.1\r\nHost: 127.0.0.1.rebind.example\r\n\r\n'],
    // A Range of many parts would have the whole answer sent once per part.
    ['a Range request', 400, `GET /state HTTP/1.1\r\n${H}\r\nRange: bytes=0-,0-,0-\r\n\r\n`],
  ];
  for (const [name, status, text] of refused) {
    const t0 = Date.now();
    const r = await raw(port, text, 3000);
    check(`refused at once (${name}): HTTP ${status}`, r.status === status && Date.now() - t0 < 2000,
      `HTTP ${r.status} after ${Date.now() - t0} ms`);
  }
  const same = await raw(port, `POST /input HTTP/1.1\r\n${H}\r\nOrigin: http://127.0.0.1:${port}\r\nContent-Type: text/plain\r\nContent-Length: ${move.length}\r\n\r\n${move}`);
  check('a POST from the page\'s own origin is taken', same.status === 200, `HTTP ${same.status}`);
  for (const [name, text] of cases) {
    const r = await raw(port, text);
    const alive = (await fetch(`http://127.0.0.1:${port}/state`)).status === 200;
    check(`malformed request (${name}): 4xx, and the server still answers`,
      r.status >= 400 && r.status < 500 && r.status !== 403 && alive && !r.text.includes('root:'), `HTTP ${r.status}`);
  }
  const form = await fetch(`http://127.0.0.1:${port}/input`, {
    method: 'POST', headers: { 'Content-Type': 'application/x-www-form-urlencoded' }, body: 'type=move&x=10&y=20',
  });
  check('form fields are accepted as input', form.status === 200, `HTTP ${form.status}`);

  // Two browsers at once: both keep getting frames, and either one controls the simulation.
  const b = await openBrowser(port);
  const [a0, b0] = [(await shown(a.page)).framesShown, (await shown(b.page)).framesShown];
  await sleep(1500);
  const [a1, b1] = [(await shown(a.page)).framesShown, (await shown(b.page)).framesShown];
  check('two browsers: both get frames while playing', a1 >= a0 + 5 && b1 >= b0 + 5, `${a1 - a0} and ${b1 - b0} frames in 1.5 s`);
  s = await state(port);
  const seqA = (await shown(a.page)).seq;
  await clickWidget(b.page, port, 'play');
  const t = await waitFor('paused from the second browser', async () => { const u = await state(port); return !u.playing && u; });
  await waitFor('the first browser to see it', async () => (await shown(a.page)).seq > seqA);
  check('two browsers: the second one pauses, the first one sees the new frames', s.playing && !t.playing);

  // A second server on the same port is refused.
  const twin = startServer('assets/scenes/paper_small.toml', port);
  await twin.exited;
  check('a port in use: exit code 2 and one line', twin.code === 2 && /already in use/.test(twin.err) && twin.err.trim().split('\n').length === 1,
    `exit ${twin.code}: ${twin.err.trim()}`);

  // Ctrl-C.
  await a.context.close();
  await b.context.close();
  srv.proc.kill('SIGINT');
  const stopped = await Promise.race([srv.exited.then(() => true), sleep(10000).then(() => false)]);
  check('SIGINT: a clean stop, exit code 0', stopped && srv.code === 0 && srv.out.includes('stopped (SIGINT)'),
    `exit ${srv.code} ${srv.signal ?? ''} ${srv.err.trim()}`);
  if (!stopped) srv.proc.kill('SIGKILL');
  return m;
}

async function replayChecks() {
  const dir = path.join(WORK, 'run-small');
  const run = spawn(RATCHET, ['run', 'assets/scenes/paper_small.toml', '-o', dir], { cwd: SRC, stdio: 'ignore' });
  const code = await new Promise((resolve) => run.on('exit', resolve));
  if (!check('a recorded run to replay', code === 0, `ratchet run exit ${code}`)) return;
  const srv = startServer(dir);
  await srv.ready;
  const port = srv.port;
  const a = await openBrowser(port);
  let s = await state(port);
  check('replay: a recorded run with its cycles', s.mode === 'replay' && s.replay.cycles >= 2, JSON.stringify(s.replay));
  // The time slider: a click at its left end goes to the first recorded cycle.
  const r = s.widgets.cycle;
  const last = await frameShot(a.page, port);
  await clickFrame(a.page, r[0] + 3, 0.5 * (r[1] + r[3]));
  s = await waitFor('the first cycle', async () => { const t = await state(port); return t.replay.cycle_index === 0 && t; });
  check('replay: the time slider shows another cycle', s.replay.cycle_index === 0 && differs(last, await frameShot(a.page, port)));
  await clickWidget(a.page, port, 'step');
  s = await waitFor('the next cycle', async () => { const t = await state(port); return t.replay.cycle_index === 1 && t; });
  check('replay: next cycle', s.replay.cycle_index === 1);
  await a.context.close();
  srv.proc.kill('SIGTERM');
  await srv.exited;
  check('SIGTERM: a clean stop, exit code 0', srv.code === 0, `exit ${srv.code}`);
}

// The paper's 400-grain scene: the latency target (≤ 100 ms median) while it runs at full speed
// (5000 steps a frame: a frame must still come every ~50 ms of stepping), once the grains have
// settled into a packing with force chains (or after 40 s of it). The median depends on how busy
// the machine is; the check only catches what would wait for a whole speed batch (≥ 1 s here).
async function paperLatency() {
  const srv = startServer('assets/scenes/paper.toml');
  await srv.ready;
  const port = srv.port;
  const a = await openBrowser(port);
  await clickWidget(a.page, port, 'play');
  const speed = (await state(port)).widgets.speed;
  await clickFrame(a.page, speed[2] - 2, 0.5 * (speed[1] + speed[3]));  // the slider's right end: its maximum
  await waitFor('full speed', async () => { const t = await state(port); return t.playing && t.speed === 5000; });
  const settledBy = Date.now() + 40000;
  let contacts = 0;
  while (Date.now() < settledBy && (contacts = (await getJson(port, '/contacts')).length) < 600) await sleep(1000);
  const lat = await measureLatency(a.page, port, LATENCY_CLICKS);
  const m = median(lat);
  const s = await state(port);
  console.log(`latency paper.toml (400 grains, ${contacts} contacts, playing at ${s.speed} steps a frame; last frame ${s.frame_ms} ms: ` +
    `world ${s.world_ms}, panel ${s.panel_ms}, JPEG ${s.encode_ms}): input -> frame in the browser, median ${m.toFixed(1)} ms, ` +
    `min ${Math.min(...lat).toFixed(1)}, max ${Math.max(...lat).toFixed(1)}, n = ${lat.length}; ` +
    `the server's share median ${median(lat.server).toFixed(1)} ms (target <= 100 ms: ${m <= 100 ? 'met' : 'NOT met'})`);
  check('latency (paper): measured, and no frame waits for a whole speed batch', lat.length === 2 * LATENCY_CLICKS && m < 1000,
    `median ${m.toFixed(1)} ms`);
  await a.context.close();
  srv.proc.kill('SIGINT');
  await srv.exited;
  check('paper.toml: SIGINT stops it cleanly', srv.code === 0, `exit ${srv.code}`);
  return m;
}

try {
  await liveChecks();
  await replayChecks();
  if (!process.env.RATCHET_BROWSER_SKIP_PAPER) await paperLatency();
} catch (e) {
  check('the browser test ran to its end', false, e.stack || String(e));
} finally {
  for (const c of contexts) await c.close().catch(() => {});
  for (const srv of servers) if (srv.code === null && srv.signal === null) srv.proc.kill('SIGKILL');
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
