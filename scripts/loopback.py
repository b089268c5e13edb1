"""Replicas of `carcass serve` and nginx in front of them, on loopback: what the
scripts that measure many replicas (faults.py, affinity.py) share.

nginx runs deploy/nginx/carcass.conf itself, its upstreams pointed at the replicas'
loopback ports and its listener at the balancer's; `hashed=False` drops the
`hash` line, which leaves nginx's default, round-robin.
"""
import json
import os
import re
import signal
import subprocess
import time
import urllib.error
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("CARCASS_BIN", os.path.join(ROOT, "target/debug/carcass"))
PG = os.environ.get("PG", "host=127.0.0.1 port=5432 user=postgres dbname=test")


def psql(sql, schema=None):
    """Runs `sql` (in `schema` when given); the rows, each a list of fields."""
    if schema:
        sql = f"SET search_path = {schema}; {sql}"
    out = subprocess.run(["psql", PG, "-v", "ON_ERROR_STOP=1", "-Atqc", sql],
                         check=True, capture_output=True, text=True).stdout
    return [line.split("|") for line in out.splitlines() if line]


def http(method, url, body=None, timeout=10):
    """(status, headers, body); status None when no answer came."""
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, method=method,
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read()
    except (urllib.error.URLError, OSError) as e:
        return None, {}, str(e).encode()


class Replica:
    """One `carcass serve` on 127.0.0.1:`port`, named `name`, logging to `log_path`."""

    def __init__(self, name, port, args, log_path):
        self.name, self.port, self.args, self.log_path = name, port, args, log_path
        self.proc = None

    def start(self):
        logf = open(self.log_path, "a")
        self.proc = subprocess.Popen(
            [BIN, "serve", "--bind", f"127.0.0.1:{self.port}", "--replica", self.name,
             *self.args],
            stdout=subprocess.DEVNULL, stderr=logf, env={**os.environ, "RUST_LOG": "info"})

    def base(self):
        return f"http://127.0.0.1:{self.port}"

    def wait_ready(self, limit=30):
        """Seconds until /readyz answered 200; exits when it does not within `limit`."""
        t = time.monotonic()
        while time.monotonic() - t < limit:
            if http("GET", self.base() + "/readyz", timeout=2)[0] == 200:
                return time.monotonic() - t
            time.sleep(0.1)
        raise SystemExit(f"{self.name} not ready after {limit} s")

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGCONT)  # a paused one stops too
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def nginx(work, port, replica_ports, hashed=True):
    """Starts nginx on 127.0.0.1:`port` with deploy/nginx/carcass.conf, its three
    upstreams at `replica_ports`; its error log is `work`/nginx.err."""
    conf = open(os.path.join(ROOT, "deploy/nginx/carcass.conf")).read()
    conf = re.sub(r"server carcass-(\d):8080",
                  lambda m: f"server 127.0.0.1:{replica_ports[int(m.group(1)) - 1]}", conf)
    conf = conf.replace("listen 8080;", f"listen 127.0.0.1:{port};")
    if not hashed:
        conf, n = re.subn(r"^\s*hash \$tire consistent;\n", "", conf, flags=re.M)
        assert n == 1, "deploy/nginx/carcass.conf has no `hash $tire consistent;` line"
    open(os.path.join(work, "carcass.conf"), "w").write(conf)
    temp = "".join(f"{k}_temp_path {work}/{k};\n" for k in
                   ["client_body", "proxy", "fastcgi", "uwsgi", "scgi"])
    open(os.path.join(work, "nginx.conf"), "w").write(
        f"pid {work}/nginx.pid;\nerror_log {work}/nginx.err;\nevents {{}}\n"
        f"http {{\naccess_log off;\n{temp}include {work}/carcass.conf;\n}}\n")
    proc = subprocess.Popen(["nginx", "-c", f"{work}/nginx.conf", "-e", f"{work}/nginx.err",
                             "-g", "daemon off;"])
    t = time.monotonic()
    while http("GET", f"http://127.0.0.1:{port}/healthz", timeout=2)[0] is None:
        if time.monotonic() - t > 10 or proc.poll() is not None:
            raise SystemExit(f"nginx did not answer on {port}; see {work}/nginx.err")
        time.sleep(0.1)
    return proc
