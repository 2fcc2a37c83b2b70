// `ratchet serve`: the inspector in the browser. One HTTP server (cpp-httplib) on a loopback port
// by default, one inspector thread that steps, draws and encodes, and a thread that turns SIGINT
// and SIGTERM into a clean stop.
//
// Routes (everything else is 404; bodies over 64 KiB are 413; malformed input is 400):
//   GET  /, /index.html, /inspector.js, /inspector.css   the page (from memory)
//   GET  /frame?after=<seq>[&timeout=<ms>]   the next frame after seq (long poll, ≤ 30 s): the
//        JPEGs of the parts (world, panel) that changed after seq, one after the other; headers
//        X-Frame-Seq, X-Input-Applied, X-Frame-Size ("1320x760") and X-Frame-Parts ("world 0 0
//        920 760 BYTES,panel 920 0 400 760 BYTES": name, x, y, width, height, length, in body
//        order; empty when the picture did not change); 204 when none came in time
//   POST /input   a pointer event: JSON {"type": "down", "x": 10, "y": 20, "button": 0} or the same
//        as form fields; answers {"id": n}
//   GET  /state   the inspector's state as JSON (playing, step, layers, selection, frame seq, …)
//   GET  /contacts   the shown frame's contacts with where they are drawn (frame pixels)
#pragma once

#include <string>

namespace ratchet::app::serve {

struct ServeOptions {
  std::string target;  ///< a scene file (live) or a run directory (replay)
  int port = 8765;     ///< 0: any free port (printed)
  std::string host = "127.0.0.1";
  int threads = 1;  ///< the contact loop's threads (live)
};

/// Serves until SIGINT or SIGTERM; returns 0 then. Throws UsageError (exit 2) for a bad target or
/// a port that cannot be had, other exceptions (exit 1) for a failure while serving.
int run_serve(const ServeOptions& options);

}  // namespace ratchet::app::serve
