// `ratchet serve` (serve/server.h): the routes, the port check, the threads and the clean stop.
//
// [SECTION] index
//   port     refusing a port in use (cpp-httplib sets SO_REUSEPORT by default and would share it)
//   routes   the page, /frame, /input, /state, /contacts; errors as one-line text
//   run      the inspector thread, the signal thread, listen, join
#include "serve/server.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <map>
#include <thread>

#include "commands/commands.h"
#include "serve/assets.h"
#include "serve/exchange.h"
#include "serve/inspector.h"
#include "serve/request.h"

// Last: <httplib.h> brings <resolv.h>, whose `_res` macro breaks Eigen's headers included after it.
#include <httplib.h>

namespace ratchet::app::serve {

namespace {

constexpr std::size_t kMaxBody = 64 * 1024;  // any larger request body is refused with 413
constexpr int kDefaultPollMs = 10000, kMaxPollMs = 30000;

std::string url_host(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

// localhost, ::1, or an IPv4 address of 127.0.0.0/8 written as one (four dotted numbers): a name
// that only starts with "127." (127.0.0.1.rebind.example) is another host.
bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

// A Host header naming a loopback address (with or without a port): localhost, 127.x.y.z, [::1].
bool loopback_host(const std::string& host_header) {
  std::string h = host_header;
  if (h.starts_with("[")) {
    const std::size_t close = h.find(']');
    h = close == std::string::npos ? h : h.substr(1, close - 1);
  } else if (const std::size_t colon = h.rfind(':'); colon != std::string::npos) {
    h = h.substr(0, colon);
  }
  for (char& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return is_loopback(h);
}

// [SECTION] port

// Only SO_REUSEADDR (a restarted server may bind while old connections linger in TIME_WAIT), not
// cpp-httplib's default SO_REUSEPORT, with which two servers would share the port silently.
void listener_options(int sock) {
  int yes = 1;
  setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
}

/// Binds host:port once the way the server will, to say precisely why it cannot be had.
void check_port(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found); rc != 0)
    throw UsageError("--host " + host + ": " + gai_strerror(rc));
  int err = 0;
  bool ok = false;
  for (addrinfo* a = found; a && !ok; a = a->ai_next) {
    const int s = socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (s < 0) {
      err = errno;
      continue;
    }
    listener_options(s);
    ok = bind(s, a->ai_addr, a->ai_addrlen) == 0 && listen(s, 1) == 0;
    if (!ok) err = errno;
    close(s);
  }
  freeaddrinfo(found);
  if (ok) return;
  const std::string where = url_host(host) + ":" + std::to_string(port);
  if (err == EADDRINUSE)
    throw UsageError("port " + std::to_string(port) + " on " + host +
                     " is already in use (choose another with --port)");
  if (err == EACCES)
    throw UsageError("cannot listen on " + where + ": permission denied (ports below 1024 need privileges)");
  if (err == EADDRNOTAVAIL) throw UsageError("--host " + host + " is not an address of this machine");
  throw UsageError("cannot listen on " + where + ": " + std::strerror(err));
}

// [SECTION] routes

const char* reason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 413:
      return "Payload Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

void fail(httplib::Response& res, int status, const std::string& why) {
  res.status = status;
  res.set_content(std::to_string(status) + " " + reason(status) + ": " + why + "\n",
                  "text/plain; charset=utf-8");
}

void no_store(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
}

// A route pattern (cpp-httplib matches ECMAScript regular expressions) for an exact path.
std::string exact(const std::string& path) {
  std::string out;
  for (const char c : path) {
    if (std::strchr(".+*?()[]{}|^$\\", c)) out += '\\';
    out += c;
  }
  return out;
}

void add_routes(httplib::Server& svr, Exchange& ex, bool loopback) {
  // The page, from memory: only these exact paths exist; nothing else is ever looked up.
  for (const Asset& a : assets()) {
    const auto serve = [&a](const httplib::Request&, httplib::Response& res) {
      res.set_content(reinterpret_cast<const char*>(a.data), a.size, a.type);
      res.set_header("X-Content-Type-Options", "nosniff");
      no_store(res);
    };
    svr.Get(exact(a.path), serve);
    if (std::string(a.path) == "/index.html") svr.Get("/", serve);
  }

  svr.Get("/frame", [&ex](const httplib::Request& req, httplib::Response& res) {
    std::uint64_t after = 0;
    int timeout = kDefaultPollMs;
    if (req.has_param("after")) {
      const Result<std::uint64_t> v = parse_count(req.get_param_value("after"));
      if (!v) return fail(res, 400, "after: " + v.error());
      after = v.value();
    }
    if (req.has_param("timeout")) {
      const Result<std::uint64_t> v = parse_count(req.get_param_value("timeout"));
      if (!v) return fail(res, 400, "timeout: " + v.error());
      timeout = static_cast<int>(std::min<std::uint64_t>(v.value(), kMaxPollMs));
    }
    no_store(res);
    const std::optional<PublishedFrame> f = ex.wait_frame(after, std::chrono::milliseconds(timeout));
    if (!f) {
      if (ex.stopping()) return fail(res, 503, "the server is stopping");
      res.status = 204;
      res.set_header("X-Frame-Seq", std::to_string(ex.frame_seq()));
      return;
    }
    // The changed parts' JPEGs one after the other; X-Frame-Parts says where each goes and how
    // long it is: "NAME X Y WIDTH HEIGHT BYTES", comma-separated, in body order.
    std::string body, parts;
    for (const FramePart& p : f->parts) {
      if (!parts.empty()) parts += ",";
      parts += p.name + " " + std::to_string(p.x) + " " + std::to_string(p.y) + " " +
               std::to_string(p.width) + " " + std::to_string(p.height) + " " +
               std::to_string(p.jpeg->size());
      body.append(reinterpret_cast<const char*>(p.jpeg->data()), p.jpeg->size());
    }
    res.set_header("X-Frame-Seq", std::to_string(f->seq));
    res.set_header("X-Input-Applied", std::to_string(f->input_applied));
    res.set_header("X-Frame-Size", std::to_string(f->width) + "x" + std::to_string(f->height));
    res.set_header("X-Frame-Parts", parts);
    res.set_content(std::move(body), "application/octet-stream");
  });

  svr.Post("/input", [&ex](const httplib::Request& req, httplib::Response& res) {
    const std::string type = req.get_header_value("Content-Type");
    std::map<std::string, std::string> fields;
    if (type.starts_with("application/x-www-form-urlencoded")) {
      for (const auto& [k, v] : req.params) fields[k] = v;  // cpp-httplib parsed the body into params
    } else if (type.empty() || type.starts_with("application/json") || type.starts_with("text/plain")) {
      Result<std::map<std::string, std::string>> parsed = parse_flat_json(req.body);
      if (!parsed) return fail(res, 400, parsed.error());
      fields = std::move(parsed).value();
    } else {
      return fail(res, 415,
                  "send JSON (application/json) or form fields (application/x-www-form-urlencoded)");
    }
    const Result<InputEvent> e = input_event(fields);
    if (!e) return fail(res, 400, e.error());
    const std::optional<std::uint64_t> id = ex.push_input(e.value());
    if (!id) return fail(res, 503, ex.stopping() ? "the server is stopping" : "too many queued events");
    no_store(res);
    res.set_content("{\"id\":" + std::to_string(*id) + "}", "application/json");
  });

  svr.Get("/state", [&ex](const httplib::Request&, httplib::Response& res) {
    no_store(res);
    res.set_content(ex.state_json(), "application/json");
  });
  svr.Get("/contacts", [&ex](const httplib::Request&, httplib::Response& res) {
    no_store(res);
    res.set_content(ex.contacts_json(), "application/json");
  });

  // Before a request is routed (and before its body is read):
  // - from a browser, only this page's own requests: a POST from another site's page (browsers
  //   send text/plain and form POSTs across sites without asking) and a Host other than this
  //   server's loopback names (DNS rebinding) are refused when listening on loopback;
  // - a body only with a Content-Length of at most the limit: a chunked body (cpp-httplib reads
  //   it whole, past the limit) and a POST without a length (it would wait for the read timeout)
  //   are refused at once; a body announced larger than the limit too (cpp-httplib would first
  //   read and discard all of it), and the connection is closed.
  svr.set_pre_routing_handler([loopback](const httplib::Request& req, httplib::Response& res) {
    const auto refuse = [&](int status, const std::string& why) {
      fail(res, status, why);
      res.set_header("Connection", "close");
      return httplib::Server::HandlerResponse::Handled;
    };
    if (loopback) {
      const std::string host = req.get_header_value("Host");
      if (!host.empty() && !loopback_host(host)) return refuse(403, "Host " + host + " is not this server's");
      const std::string origin = req.get_header_value("Origin");
      if (!origin.empty() && origin != "null" && origin != "http://" + host)
        return refuse(403, "a request from " + origin + ", another site's page");
    }
    // (cpp-httplib would answer a Range of many parts with the whole body once per part.)
    if (req.has_header("Range")) return refuse(400, "range requests are not served");
    if (req.has_header("Transfer-Encoding"))
      return refuse(411, "send the body with a Content-Length (a chunked body is not taken)");
    const std::string length = req.get_header_value("Content-Length");
    if (length.empty())
      return req.method == "POST" ? refuse(411, "a POST needs a Content-Length")
                                  : httplib::Server::HandlerResponse::Unhandled;
    const Result<std::uint64_t> n = parse_count(length);
    if (n && n.value() <= kMaxBody) return httplib::Server::HandlerResponse::Unhandled;
    fail(res, n ? 413 : 400,
         n ? "the body is over " + std::to_string(kMaxBody / 1024) + " KiB" : "bad Content-Length");
    res.set_header("Connection", "close");
    return httplib::Server::HandlerResponse::Handled;
  });

  // Every error answer is one line of text (cpp-httplib's own 400, 404, 413, 414 included).
  svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty())
      res.set_content(std::to_string(res.status) + " " + reason(res.status) + "\n",
                      "text/plain; charset=utf-8");
  });
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    fail(res, 500, what);
  });
}

// [SECTION] run

Inspector::Source open_source(const ServeOptions& o) {
  std::error_code ec;
  if (std::filesystem::is_directory(o.target, ec)) return std::make_unique<Replay>(o.target);
  if (!std::filesystem::exists(o.target, ec))
    throw UsageError(o.target + ": no such scene file or run directory");
  warn_if_oversubscribed(o.threads);
  return std::make_unique<LiveSim>(o.target, o.threads);
}

}  // namespace

int run_serve(const ServeOptions& o) {
  if (o.port != 0) check_port(o.host, o.port);  // before the scene is built: a quick, clear refusal
  Inspector::Source source = open_source(o);
  Exchange ex;
  Inspector inspector(std::move(source), ex);

  httplib::Server svr;
  svr.new_task_queue = [] { return new httplib::ThreadPool(24); };  // long polls hold a worker each
  svr.set_socket_options(listener_options);
  svr.set_tcp_nodelay(true);
  svr.set_payload_max_length(kMaxBody);
  svr.set_keep_alive_max_count(1000);
  svr.set_keep_alive_timeout(1);  // idle connections are closed soon, so a stop is quick
  svr.set_read_timeout(5, 0);
  svr.set_write_timeout(5, 0);
  add_routes(svr, ex, is_loopback(o.host));

  int port = o.port;
  if (port == 0)
    port = svr.bind_to_any_port(o.host);
  else if (!svr.bind_to_port(o.host, port))
    port = -1;
  if (port < 0) throw UsageError("cannot listen on " + url_host(o.host) + ":" + std::to_string(o.port));
  if (!is_loopback(o.host))
    std::fprintf(
        stderr,
        "ratchet serve: warning: listening on %s, not on loopback: anyone who can reach this machine "
        "can see and control the simulation\n",
        o.host.c_str());

  // SIGINT and SIGTERM are taken by one thread (sigtimedwait); every other thread blocks them.
  sigset_t stop_signals, previous;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, &previous);
  std::signal(SIGPIPE, SIG_IGN);  // a browser that goes away mid-frame must not end the server

  std::atomic<bool> listening_done{false};
  std::atomic<int> caught{0};
  std::thread signals([&] {
    bool stop_sent = false;
    const timespec tick{0, 50 * 1000 * 1000};
    while (!listening_done) {
      const int s = sigtimedwait(&stop_signals, nullptr, &tick);
      if (s > 0) caught = s, ex.stop();
      // svr.stop() only takes effect once listening has begun, and must be called once.
      if (ex.stopping() && !stop_sent && svr.is_running()) svr.stop(), stop_sent = true;
    }
  });
  std::exception_ptr failure;
  std::thread worker([&] {
    try {
      inspector.run();
    } catch (...) {
      failure = std::current_exception();
    }
    ex.stop();
  });

  std::printf("ratchet serve: http://%s:%d/ (%s); Ctrl-C stops\n", url_host(o.host).c_str(), port,
              o.target.c_str());
  std::fflush(stdout);
  svr.listen_after_bind();
  ex.stop();
  listening_done = true;
  worker.join();
  signals.join();
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (failure) std::rethrow_exception(failure);
  std::printf("ratchet serve: stopped (%s)\n", caught == SIGINT    ? "SIGINT"
                                               : caught == SIGTERM ? "SIGTERM"
                                                                   : "server closed");
  return 0;
}

}  // namespace ratchet::app::serve
