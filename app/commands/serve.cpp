// `ratchet serve (SCENE | RUN_DIR)`: the inspector in the browser (app/serve).
#include <memory>

#include "commands/commands.h"
#include "serve/server.h"

namespace ratchet::app {

void add_serve_command(CLI::App& app, Runner& run) {
  auto o = std::make_shared<serve::ServeOptions>();
  CLI::App* sub = app.add_subcommand(
      "serve", "Serve an interactive inspector of a live simulation or a recorded run to a browser");
  sub->add_option("target", o->target, "scene file (simulated live) or run directory (its recorded cycles)")
      ->required();
  sub->add_option("--port", o->port, "TCP port (0: any free port, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sub->add_option("--host", o->host, "address to listen on (anything but loopback is reachable by others)")
      ->check(CLI::Validator(
          [](std::string& s) { return s.empty() ? std::string("an empty address") : std::string(); }, "HOST"))
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "threads for the contact loop (live)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  sub->footer(
      "Example: ratchet serve assets/scenes/paper.toml --port 8765\n"
      "then open http://127.0.0.1:8765/ (over SSH: ssh -L 8765:127.0.0.1:8765 host). The frame and its\n"
      "ImGui control panel are drawn by the server: play / pause / step, speed, layers, colour-by; click a\n"
      "grain or a contact to select it (a contact shows its force loop and xi(t)). A run directory\n"
      "(ratchet run ... -o DIR) is replayed with a time slider over its recorded cycles. Ctrl-C stops.");
  sub->callback([o, &run] { run = [o] { return serve::run_serve(*o); }; });
}

}  // namespace ratchet::app
