// The inspector page: long-polls frames from the server (GET /frame?after=<seq>: the JPEGs of the
// parts that changed, the world and the panel) and draws each part where it goes on one canvas;
// posts pointer events back (POST /input), in frame pixels. The server draws everything else, the
// ImGui control panel included. window.inspector exposes counters and the input → frame latencies
// for scripts and tests.
'use strict';
(() => {
  const view = document.getElementById('view');
  const canvas = document.getElementById('frame');  // the whole frame, in frame pixels
  const ctx = canvas.getContext('2d', { alpha: false });
  const statusLine = document.getElementById('status');
  const state = {
    seq: 0,             // the last frame shown
    inputApplied: 0,    // the last input id that frame shows
    framesShown: 0,
    latencies: [],      // ms from sending a button event to showing a frame that shows it
    connected: false,
  };
  window.inspector = state;

  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  const median = (a) => {
    if (!a.length) return NaN;
    const s = [...a].sort((x, y) => x - y);
    return s.length % 2 ? s[(s.length - 1) / 2] : 0.5 * (s[s.length / 2 - 1] + s[s.length / 2]);
  };

  // [SECTION] frames: the next request goes out while the last frame decodes; the frames received
  // meanwhile are merged (the newest version of each part) and decoded next, then drawn at once,
  // so the canvas always shows one whole frame.
  let waiting = null, decoding = false;
  let asked = 0;  // the newest seq received (0: send every part)
  let fpsCount = 0, fpsSince = performance.now(), fps = 0, statusAt = -Infinity;
  // Parts lost (a part that did not decode, a new size, a server restarted): what was received
  // until now is dropped, and the next answer brings every part.
  let epoch = 0;
  const resync = () => {
    asked = 0;
    state.seq = 0;
    waiting = null;
    ++epoch;
  };
  const awaiting = [];  // button events sent: {sent, id}; id is null until the server answers

  function settle(now) {
    for (let k = awaiting.length - 1; k >= 0; --k) {
      const a = awaiting[k];
      if (a.id !== null && a.id <= state.inputApplied) {
        state.latencies.push(now - a.sent);
        awaiting.splice(k, 1);
      }
    }
  }

  function show(frame) {
    if (frame.epoch !== epoch) return;
    if (waiting) for (const [name, part] of waiting.parts) if (!frame.parts.has(name)) frame.parts.set(name, part);
    waiting = frame;
    if (!decoding) drain();
  }
  async function drain() {
    decoding = true;
    while (waiting) {
      const f = waiting;
      waiting = null;
      if (f.seq <= state.seq) continue;
      let decoded;
      try {
        decoded = await Promise.all([...f.parts.values()].map(async (p) => ({ p, bitmap: await createImageBitmap(p.blob) })));
      } catch (e) {
        resync();
        continue;
      }
      if (f.epoch !== epoch) continue;
      if (canvas.width !== f.width || canvas.height !== f.height) {
        const first = !canvas.width;
        canvas.width = f.width;  // which clears it
        canvas.height = f.height;
        if (!first) {
          resync();
          continue;
        }
      }
      for (const { p, bitmap } of decoded) {
        ctx.drawImage(bitmap, p.x, p.y);
        bitmap.close();
      }
      state.seq = f.seq;
      state.inputApplied = f.applied;
      state.framesShown += 1;
      state.connected = true;
      const now = performance.now();
      settle(now);
      ++fpsCount;
      if (now - fpsSince >= 1000) fps = (1000 * fpsCount) / (now - fpsSince), fpsCount = 0, fpsSince = now;
      if (now - statusAt >= 250) statusAt = now, showStatus();  // a new line costs the page a layout
    }
    decoding = false;
  }

  // X-Frame-Parts: "NAME X Y WIDTH HEIGHT BYTES", comma-separated, in the body's order.
  function parts(header, blob) {
    const out = new Map();
    let at = 0;
    for (const item of (header || '').split(',')) {
      const f = item.trim().split(' ');
      if (f.length !== 6) continue;
      const [x, y, bytes] = [Number(f[1]), Number(f[2]), Number(f[5])];
      out.set(f[0], { x, y, blob: blob.slice(at, at + bytes, 'image/jpeg') });
      at += bytes;
    }
    return out;
  }

  // A page in a background tab does not poll: a browser opens at most six connections to one
  // server, each poll holds one for up to its timeout, and six inspector tabs held them all, so a
  // click in the seventh waited seconds for a free one. It polls again when shown.
  const shown = () => new Promise((resolve) => {
    if (!document.hidden) return resolve();
    const on = () => { if (!document.hidden) document.removeEventListener('visibilitychange', on), resolve(); };
    document.addEventListener('visibilitychange', on);
  });

  async function pollFrames() {
    for (;;) {
      try {
        await shown();
        const after = asked, since = epoch;
        const r = await fetch(`/frame?after=${after}&timeout=4000`, { cache: 'no-store' });
        if (r.status === 204) {
          if (Number(r.headers.get('X-Frame-Seq')) < after) resync();  // a new server
          continue;
        }
        if (!r.ok) throw new Error(`HTTP ${r.status}`);
        const seq = Number(r.headers.get('X-Frame-Seq'));
        const applied = Number(r.headers.get('X-Input-Applied'));
        const [width, height] = (r.headers.get('X-Frame-Size') || '0x0').split('x').map(Number);
        const blob = await r.blob();
        if (since !== epoch) continue;  // asked before a resync
        asked = Math.max(asked, seq);
        show({ seq, applied, width, height, epoch: since, parts: parts(r.headers.get('X-Frame-Parts'), blob) });
      } catch (e) {
        state.connected = false;
        resync();
        statusLine.textContent = `disconnected (${e.message}); retrying…`;
        await sleep(1000);
      }
    }
  }

  // The status line also on a timer: drawn only with frames at most every 250 ms, it kept an older
  // frame number and latency count while the view was idle.
  setInterval(() => { if (state.connected && !document.hidden) showStatus(); }, 500);

  function showStatus() {
    const m = median(state.latencies.slice(-50));
    statusLine.textContent = `frame ${state.seq} · ${fps.toFixed(1)} frames/s` +
      (Number.isFinite(m) ? ` · input → frame ${m.toFixed(0)} ms (` + (state.latencies.length === 1 ? 'one click' : `median of the last ${Math.min(50, state.latencies.length)}`) + ')' : '') +
      ' · click a grain or a contact to select it';
  }

  // [SECTION] input: sent one at a time, in order; a move waiting to be sent is replaced by a newer one
  const queue = [];
  let sending = false;

  function framePoint(e) {
    const r = canvas.getBoundingClientRect();
    if (!canvas.width || r.width <= 0 || r.height <= 0) return null;
    return {
      x: ((e.clientX - r.left) * canvas.width) / r.width,
      y: ((e.clientY - r.top) * canvas.height) / r.height,
    };
  }

  function send(event) {
    const last = queue[queue.length - 1];
    if (event.type === 'move' && last && last.body.type === 'move') last.body = event;
    else queue.push({ body: event, sent: null });
    pump();
  }

  async function pump() {
    if (sending) return;
    sending = true;
    while (queue.length) {
      const item = queue.shift();
      const button = item.body.type === 'down' || item.body.type === 'up';
      const pending = button ? { sent: performance.now(), id: null } : null;
      if (pending) awaiting.push(pending);
      try {
        const r = await fetch('/input', {
          method: 'POST',
          headers: { 'Content-Type': 'application/json' },
          body: JSON.stringify(item.body),
        });
        if (r.ok && pending) {
          pending.id = (await r.json()).id;
          settle(performance.now());
        }
      } catch (e) {
        if (pending) awaiting.splice(awaiting.indexOf(pending), 1);
      }
    }
    sending = false;
  }

  view.addEventListener('pointerdown', (e) => {
    if (e.button !== 0) return;
    const p = framePoint(e);
    if (!p) return;
    view.setPointerCapture(e.pointerId);
    e.preventDefault();
    send({ type: 'down', x: p.x, y: p.y, button: 0 });
  });
  view.addEventListener('pointerup', (e) => {
    if (e.button !== 0) return;
    const p = framePoint(e);
    if (!p) return;
    send({ type: 'up', x: p.x, y: p.y, button: 0 });
  });
  view.addEventListener('pointermove', (e) => {
    const p = framePoint(e);
    if (p) send({ type: 'move', x: p.x, y: p.y });
  });
  view.addEventListener('pointerleave', () => send({ type: 'leave' }));
  view.addEventListener('wheel', (e) => {
    const p = framePoint(e);
    if (!p) return;
    e.preventDefault();
    const steps = Math.max(-10, Math.min(10, -e.deltaY / 100));
    send({ type: 'wheel', x: p.x, y: p.y, dy: steps });
  }, { passive: false });
  view.addEventListener('contextmenu', (e) => e.preventDefault());

  pollFrames();
})();
