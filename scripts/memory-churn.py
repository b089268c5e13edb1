#!/usr/bin/env python3
"""Cache churn, measured: the server's resident memory against its cache budgets.

Starts `carcass serve` on a free loopback port with a temporary data directory and
small cache budgets (CACHE_MIB factorizations, CONTACT_MIB prepared contacts,
REPORT_MIB rendered reports; the nonlinear road cache off), then for DURATION seconds
keeps WORKERS clients asking what makes every cache fill and evict over and over:
inflation summaries and profiles on ever other grids and pressures (factorizations,
reports, full grids among them), axle forces at ever other pressures (prepared contacts), and a new tire
now and then. Meanwhile it samples the server's resident set (VmRSS of
/proc/<pid>/status) every SAMPLE seconds.

It prints the baseline (idle, after start-up), the peak and the last sample, the
bytes each cache says it holds at the end (from /metrics), and checks

    peak RSS <= CACHE_MIB + CONTACT_MIB + REPORT_MIB + OVERHEAD_MIB

where OVERHEAD_MIB (96) is the stated fixed overhead: the idle process (12 MiB),
the solves in flight (one per compute slot, two on this machine, each within its
grid's memory bound: at most 32 MiB for the grids asked here, an axle force on
61 x 90 with its window) and the allocator's slack (20 MiB). Exits non-zero when
the check fails or a request fails in a way the service should never answer (a
5xx other than a 503/504 load shed).

Loopback only, bounded in time; the server is stopped at the end.

  scripts/memory-churn.py                                   # target/release/carcass
  CARCASS_BIN=path/to/carcass DURATION=30 scripts/memory-churn.py
  SERVER_ENV="MALLOC_ARENA_MAX=1" scripts/memory-churn.py    # the server's environment
  SERVER_ENV="LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2" scripts/memory-churn.py
"""
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("CARCASS_BIN", os.path.join(ROOT, "target", "release", "carcass"))
DURATION = float(os.environ.get("DURATION", "45"))
WORKERS = int(os.environ.get("WORKERS", "4"))
SAMPLE = float(os.environ.get("SAMPLE", "0.1"))
CACHE_MIB = int(os.environ.get("CACHE_MIB", "64"))
CONTACT_MIB = int(os.environ.get("CONTACT_MIB", "128"))
REPORT_MIB = int(os.environ.get("REPORT_MIB", "16"))
OVERHEAD_MIB = int(os.environ.get("OVERHEAD_MIB", "96"))
SEED = int(os.environ.get("SEED", "1"))
SERVER_ENV = dict(kv.split("=", 1) for kv in os.environ.get("SERVER_ENV", "").split() if "=" in kv)


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def request(base, method, path, body=None, timeout=120):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method)
    if data is not None:
        req.add_header("content-type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def main():
    if not os.access(BIN, os.X_OK):
        sys.exit(f"no binary at {BIN}: build it (cargo build --release --locked) or set CARCASS_BIN")
    with open(os.path.join(ROOT, "cases", "brewer-32x8.8.json")) as f:
        brewer = json.load(f)
    data = tempfile.mkdtemp(prefix="carcass-churn.")
    log_path = os.path.join(data, "server.log")
    env = dict(os.environ, RUST_LOG="warn,carcass::service::app=info", **SERVER_ENV)
    args = [
        BIN, "serve", "--bind", "127.0.0.1:0", "--data-dir", data,
        "--cache-mib", str(CACHE_MIB), "--contact-cache-mib", str(CONTACT_MIB),
        "--report-cache-mib", str(REPORT_MIB), "--nonlinear-cache-mib", "0",
        "--request-timeout", "120s",
    ]
    log = open(log_path, "w")
    server = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        return churn(server, log_path, brewer)
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()
        shutil.rmtree(data, ignore_errors=True)


def churn(server, log_path, brewer):
    addr = None
    for _ in range(200):
        with open(log_path) as f:
            m = re.search(r"addr=(127\.0\.0\.1:\d+)", f.read())
        if m:
            addr = m.group(1)
            break
        if server.poll() is not None:
            sys.exit(open(log_path).read() + "\nthe server did not start")
        time.sleep(0.05)
    if addr is None:
        sys.exit("the server did not report its address")
    base = f"http://{addr}"
    time.sleep(0.5)
    baseline = rss_kib(server.pid)

    lock = threading.Lock()
    tires = []
    counts = {}
    failures = []

    def register(k):
        spec = dict(brewer, name=f"{brewer['name']} (churn {k})")
        status, body = request(base, "POST", "/v1/tires", spec)
        if status not in (200, 201):
            failures.append(f"register: {status} {body[:200]!r}")
            return
        with lock:
            tires.append(json.loads(body)["id"])

    for k in range(3):
        register(k)
    stop = time.monotonic() + DURATION
    samples = []

    def sampler():
        while time.monotonic() < stop + 1 and server.poll() is None:
            samples.append(rss_kib(server.pid))
            time.sleep(SAMPLE)

    def client(w):
        rnd = random.Random(SEED * 1000 + w)
        k = 1000 * (w + 1)
        while time.monotonic() < stop:
            with lock:
                tire = rnd.choice(tires)
            pick = rnd.random()
            if pick < 0.05:
                k += 1
                register(k)
                what = "register"
                status = 201
            elif pick < 0.75:
                n_phi, n_xi = rnd.randrange(21, 101, 2), rnd.choice([36, 48, 60, 72, 90, 120, 144, 180, 240])
                pressure = rnd.randrange(20, 150)
                detail = rnd.choice(["summary", "summary", "profile", "full"])
                if detail == "full":
                    # A rendered full grid of a few MiB: the report cache churns too.
                    n_xi = min(n_xi, 72)
                what = f"inflation {detail}"
                status, body = request(
                    base, "GET",
                    f"/v1/tires/{tire}/inflation?pressure={pressure}&detail={detail}&n_phi={n_phi}&n_xi={n_xi}",
                )
            else:
                n_phi, n_xi = rnd.randrange(21, 62, 2), rnd.choice([36, 48, 60, 72, 90])
                pressure = rnd.randrange(40, 150)
                what = "axle-force"
                status, body = request(
                    base, "GET",
                    f"/v1/tires/{tire}/axle-force?pressure={pressure}&vertical_load={rnd.randrange(500, 3000)}"
                    f"&n_phi={n_phi}&n_xi={n_xi}",
                )
            with lock:
                counts[(what, status)] = counts.get((what, status), 0) + 1
            if status >= 500 and status not in (503, 504):
                failures.append(f"{what}: {status} {body[:300]!r}")

    threads = [threading.Thread(target=sampler)] + [
        threading.Thread(target=client, args=(w,)) for w in range(WORKERS)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    end = rss_kib(server.pid) if server.poll() is None else 0
    _, metrics = request(base, "GET", "/metrics")
    held = {}
    for line in metrics.decode().splitlines():
        m = re.match(r"(carcass_\w*cache_bytes)\{.*\} (\S+)", line)
        if m:
            held[m.group(1)] = float(m.group(2)) / 2**20
    evictions = {}
    for line in metrics.decode().splitlines():
        m = re.match(r"(carcass_\w*cache_evictions_total)\{.*\} (\S+)", line)
        if m:
            evictions[m.group(1)] = int(float(m.group(2)))

    budget = CACHE_MIB + CONTACT_MIB + REPORT_MIB
    peak = max(samples) / 1024
    print(f"binary: {BIN}")
    print(f"server environment: {SERVER_ENV or 'as inherited'}")
    print(f"budgets: {CACHE_MIB} + {CONTACT_MIB} + {REPORT_MIB} = {budget} MiB; stated overhead {OVERHEAD_MIB} MiB")
    print(f"duration {DURATION:.0f} s, {WORKERS} clients, load average {os.getloadavg()[0]:.2f}")
    for (what, status), n in sorted(counts.items()):
        print(f"  {what:20} {status}: {n}")
    for name, mib in sorted(held.items()):
        print(f"  {name}: {mib:.1f} MiB at the end")
    for name, n in sorted(evictions.items()):
        print(f"  {name}: {n}")
    print(f"RSS baseline {baseline / 1024:.1f} MiB, peak {peak:.1f} MiB, end {end / 1024:.1f} MiB "
          f"({len(samples)} samples)")
    ok = True
    if failures:
        ok = False
        print(f"FAIL: {len(failures)} requests failed as the service never should, first: {failures[0]}")
    if peak > budget + OVERHEAD_MIB:
        ok = False
        print(f"FAIL: peak RSS {peak:.1f} MiB > budgets {budget} + overhead {OVERHEAD_MIB} MiB")
    else:
        print(f"ok: peak RSS {peak:.1f} MiB <= budgets {budget} + overhead {OVERHEAD_MIB} MiB")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
