import socket, time, sys, subprocess
port = int(open("/tmp/s23/serve-rev/srv.port").read())
n, dur = int(sys.argv[1]), int(sys.argv[2])
socks = []
for i in range(n):
    s = socket.create_connection(("127.0.0.1", port)); s.sendall(b"GET /state HTTP/1.1\r\nX-Slow: "); socks.append(s)
t0 = time.time(); alive = n
while time.time() - t0 < dur:
    time.sleep(1)
    alive = 0
    for s in socks:
        try: s.send(b"a"); alive += 1
        except Exception: pass
    el = time.time() - t0
    if int(el) % 5 == 0:
        r = subprocess.run(["curl","-s","-m","3","-o","/dev/null","-w","%{http_code} %{time_total}",f"http://127.0.0.1:{port}/state"],capture_output=True,text=True).stdout
        print(f"t={el:.0f}s slow conns alive={alive} /state -> {r}", flush=True)
for s in socks:
    try: s.sendall(b"\r\nConnection: close\r\n\r\n"); d = s.recv(100)
    except Exception as e: d = repr(e)
print("first slow answer:", d[:40] if socks else None)
