"""Peak RSS of demlabd under N concurrent maximum-size hostile bodies (issue 26 item 8).

Starts a demlabd (fake runner) on a fresh data directory, sends N bodies at once of the daemon's
--max-body size, each `{"zz":[[],[],...]}` (the shape that took the daemon from 41 MB to 2.7 GB
before the parse budget), and prints the status codes and the daemon's VmHWM (peak resident
set) before and after.

    /usr/bin/python3 bench/service/body_rss.py [DEMLABD] [N]
"""
import collections
import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time

demlabd = sys.argv[1] if len(sys.argv) > 1 else "build/server/demlabd"
n = int(sys.argv[2]) if len(sys.argv) > 2 else 16


def vm(pid, key):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0  # MiB
    return float("nan")


def post(port, body, out):
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=120)
        s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n")
        view = memoryview(body)
        for i in range(0, len(body), 1 << 20):
            s.sendall(view[i:i + (1 << 20)])
        head = s.recv(4096).decode(errors="replace")
        m = re.match(r"HTTP/1\.1 (\d+)", head)
        out.append(m.group(1) if m else "closed")
    except OSError as e:
        out.append("closed")  # the daemon may close on a refused body: that is an answer too
    finally:
        try:
            s.close()
        except Exception:
            pass


data = tempfile.mkdtemp()
proc = subprocess.Popen([demlabd, "--data", data, "--port", "0", "--runner", "fake"],
                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
port = None
for line in proc.stdout:
    m = re.search(r'"port":\s*(\d+)', line)
    if m:
        port = int(m.group(1))
        break
if port is None:
    sys.exit("demlabd did not start")
threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()
max_body = 32 << 20  # the default --max-body
body = b'{"zz":[' + b"[]," * ((max_body - 16) // 3) + b"[]]}"
body = body[:max_body]
before = vm(proc.pid, "VmRSS")
codes = []
threads = [threading.Thread(target=post, args=(port, body, codes)) for _ in range(n)]
t0 = time.monotonic()
for t in threads:
    t.start()
for t in threads:
    t.join()
wall = time.monotonic() - t0
peak = vm(proc.pid, "VmHWM")
after = vm(proc.pid, "VmRSS")
proc.terminate()
proc.wait(timeout=30)
print(f"body_rss  bodies={n} size={len(body) / 2**20:.1f}MiB answers={dict(collections.Counter(codes))} "
      f"wall={wall:.1f}s rss_before={before:.0f}MiB peak={peak:.0f}MiB rss_after={after:.0f}MiB")
print(f"# reproduce: /usr/bin/python3 bench/service/body_rss.py {demlabd} {n}")
