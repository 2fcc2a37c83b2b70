// The inspector page: long-polls JPEG frames from the server (GET /frame?after=<seq>) and posts
// pointer events back (POST /input), in frame pixels. The server draws everything else, the ImGui
// control panel included. window.inspector exposes counters and the input → frame latencies for
// scripts and tests.
'use strict';
(() => {
  const view = document.getElementById('view');
  let img = document.getElementById('frame');  // replaced by each new frame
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

  // [SECTION] frames: the next request goes out while the last frame decodes; the newest frame
  // received is decoded next (older ones waiting are dropped), then swapped in for the shown one.
  let asked = 0;  // the newest seq received
  let fpsCount = 0, fpsSince = performance.now(), fps = 0;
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

  let waiting = null, decoding = false;
  function show(frame) {
    waiting = frame;
    if (!decoding) drain();
  }
  async function drain() {
    decoding = true;
    while (waiting) {
      const f = waiting;
      waiting = null;
      if (f.seq <= state.seq) continue;
      const url = URL.createObjectURL(f.blob);
      const next = new Image();
      next.alt = img.alt;
      next.draggable = false;
      next.src = url;
      try {
        await next.decode();
      } catch (e) {
        URL.revokeObjectURL(url);
        continue;
      }
      const old = img;
      next.id = 'frame';
      old.replaceWith(next);
      img = next;
      if (old.src.startsWith('blob:')) URL.revokeObjectURL(old.src);
      state.seq = f.seq;
      state.inputApplied = f.applied;
      state.framesShown += 1;
      state.connected = true;
      const now = performance.now();
      settle(now);
      ++fpsCount;
      if (now - fpsSince >= 1000) fps = (1000 * fpsCount) / (now - fpsSince), fpsCount = 0, fpsSince = now;
      showStatus();
    }
    decoding = false;
  }

  async function pollFrames() {
    for (;;) {
      try {
        const r = await fetch(`/frame?after=${asked}&timeout=10000`, { cache: 'no-store' });
        if (r.status === 204) continue;
        if (!r.ok) throw new Error(`HTTP ${r.status}`);
        const seq = Number(r.headers.get('X-Frame-Seq'));
        const applied = Number(r.headers.get('X-Input-Applied'));
        const blob = await r.blob();
        asked = Math.max(asked, seq);
        show({ seq, applied, blob });
      } catch (e) {
        state.connected = false;
        statusLine.textContent = `disconnected (${e.message}); retrying…`;
        await sleep(1000);
      }
    }
  }

  function showStatus() {
    const m = median(state.latencies.slice(-50));
    statusLine.textContent = `frame ${state.seq} · ${fps.toFixed(1)} frames/s` +
      (Number.isFinite(m) ? ` · input → frame ${m.toFixed(0)} ms (median of the last ${Math.min(50, state.latencies.length)})` : '') +
      ' · click a grain or a contact to select it';
  }

  // [SECTION] input: sent one at a time, in order; a move waiting to be sent is replaced by a newer one
  const queue = [];
  let sending = false;

  function framePoint(e) {
    const r = img.getBoundingClientRect();
    if (!img.naturalWidth || r.width <= 0 || r.height <= 0) return null;
    return {
      x: ((e.clientX - r.left) * img.naturalWidth) / r.width,
      y: ((e.clientY - r.top) * img.naturalHeight) / r.height,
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
