#!/usr/bin/env python3
"""Cache affinity, measured: consistent hashing against round-robin in front of
three replicas on one PostgreSQL.

Registers TIRES tires (the Brewer spec under TIRES names: distinct ids, so distinct
cache entries, each as costly as the next), then ROUNDS times, alternating, for
each balancing (`hash`: deploy/nginx/carcass.conf as shipped, `hash $tire
consistent`; `round-robin`: the same file without its hash line) starts three fresh
replicas (cold caches) and nginx in front of them, and sends the same REQUESTS
requests through it from CLIENTS concurrent clients: a seeded mix, each request on a
random tire, half inflation at 35, 65 or 95 psi, half axle force at 65 or 95 psi
under 1000, 3000 or 5000 lbf. It reads
- the throughput: requests over the wall time of the whole mix, cold start included;
- from each replica's /metrics (each series labelled with its replica), the hits,
  misses (builds) and joins (waits on another request's build) of the
  factorization, prepared-contact and rendered-report caches;
- from each answer, `x-carcass-replica`, `x-carcass-cache` and
  `x-carcass-report-cache`: how many replicas served each tire, and the hit rate
  the clients saw.
Prints one JSON document with every round and the medians per balancing. Bounded:
each round stops after LIMIT seconds. Exits non-zero when an answer was not 200.

  CARCASS_BIN=target/release/carcass python3 scripts/affinity.py
"""
from http.client import HTTPConnection, HTTPException
import json
import os
import random
import re
import shutil
import statistics
import sys
import tempfile
import threading
import time

from loopback import ROOT, Replica, http, nginx, psql

TIRES = int(os.environ.get("TIRES", "30"))
REQUESTS = int(os.environ.get("REQUESTS", "1500"))
CLIENTS = int(os.environ.get("CLIENTS", "6"))
ROUNDS = int(os.environ.get("ROUNDS", "2"))
SEED = int(os.environ.get("SEED", "10"))
LIMIT = float(os.environ.get("LIMIT", "300"))
BASE_PORT = int(os.environ.get("BASE_PORT", "18280"))
SCHEMA = f"affinity_{os.getpid()}"
CACHES = {"factorization": "carcass_cache", "prepared_contact": "carcass_contact_cache",
          "report": "carcass_report_cache"}


def mix(ids):
    """The request paths of one round: the same for every round."""
    rng = random.Random(SEED)
    paths = []
    for _ in range(REQUESTS):
        tire = rng.choice(ids)
        if rng.random() < 0.5:
            paths.append(f"/v1/tires/{tire}/inflation?pressure={rng.choice([35, 65, 95])}")
        else:
            paths.append(f"/v1/tires/{tire}/axle-force?pressure={rng.choice([65, 95])}"
                         f"&vertical_load={rng.choice([1000, 3000, 5000])}")
    return paths


def metrics(replica):
    """Counter totals of `replica`'s /metrics by name."""
    st, _, body = http("GET", replica.base() + "/metrics")
    assert st == 200, st
    totals = {}
    for line in body.decode().splitlines():
        m = re.match(r"^([a-z_]+)(?:\{[^}]*\})? ([0-9.eE+-]+)$", line)
        if m:
            totals[m.group(1)] = totals.get(m.group(1), 0) + float(m.group(2))
    return totals


def send(paths, port):
    """Sends `paths` from CLIENTS threads, each on one keep-alive connection; per
    request (path, status, headers, seconds), and the wall time."""
    answers = [None] * len(paths)
    next_k = iter(range(len(paths)))
    lock = threading.Lock()
    deadline = time.monotonic() + LIMIT

    def client():
        conn = HTTPConnection("127.0.0.1", port, timeout=60)
        while time.monotonic() < deadline:
            with lock:
                k = next(next_k, None)
            if k is None:
                break
            t = time.monotonic()
            try:
                conn.request("GET", paths[k])
                r = conn.getresponse()
                r.read()
                answers[k] = (paths[k], r.status, {h.lower(): v for h, v in r.getheaders()},
                              time.monotonic() - t)
            except (OSError, HTTPException) as e:
                answers[k] = (paths[k], None, {"error": str(e)}, time.monotonic() - t)
                conn.close()
                conn = HTTPConnection("127.0.0.1", port, timeout=60)
        conn.close()

    t0 = time.monotonic()
    threads = [threading.Thread(target=client) for _ in range(CLIENTS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return answers, time.monotonic() - t0


def one_round(balancing, paths, url, work):
    rwork = tempfile.mkdtemp(prefix=f"{balancing}-", dir=work)
    replicas = [Replica(f"r{k}", BASE_PORT + k,
                        ["--database-url", url, "--workers", "1",
                         "--data-dir", os.path.join(rwork, f"r{k}")],
                        os.path.join(rwork, f"r{k}.log")) for k in (1, 2, 3)]
    lb = None
    try:
        for r in replicas:
            r.start()
        for r in replicas:
            r.wait_ready()
        lb = nginx(rwork, BASE_PORT, [r.port for r in replicas], hashed=balancing == "hash")
        before = {r.name: metrics(r) for r in replicas}
        load = os.getloadavg()[0]
        answers, wall = send(paths, BASE_PORT)
        after = {r.name: metrics(r) for r in replicas}
    finally:
        if lb:
            lb.terminate()
            lb.wait()
        for r in replicas:
            r.stop()
    done = [a for a in answers if a]
    bad = [a for a in done if a[1] != 200]
    served_by = {}
    for path, _, headers, _ in done:
        tire = path.split("/")[3]
        served_by.setdefault(tire, set()).add(headers.get("x-carcass-replica"))
    caches = {}
    for cache, prefix in CACHES.items():
        c = {}
        for what in ("hits", "misses", "joins"):
            name = f"{prefix}_{what}_total"
            c[what] = int(sum(after[r][name] - before[r].get(name, 0) for r in after
                              if name in after[r]))
        looked = sum(c.values())
        c["hit_rate"] = round(c["hits"] / looked, 3) if looked else None
        caches[cache] = c

    def header_counts(h):
        counts = {}
        for _, _, headers, _ in done:
            v = headers.get(h, "none")
            counts[v] = counts.get(v, 0) + 1
        return counts

    latencies = sorted(a[3] for a in done)
    return {
        "balancing": balancing,
        "requests": len(done),
        "not_200": len(bad),
        "wall_s": round(wall, 2),
        "throughput_per_s": round(len(done) / wall, 1),
        "latency_ms": {"median": round(1000 * latencies[len(latencies) // 2], 1),
                       "p95": round(1000 * latencies[int(len(latencies) * 0.95)], 1)},
        "load_average_1m_at_start": round(load, 2),
        "caches": caches,
        "x_carcass_cache": header_counts("x-carcass-cache"),
        "x_carcass_report_cache": header_counts("x-carcass-report-cache"),
        "replicas_per_tire": {str(n): sum(1 for s in served_by.values() if len(s) == n)
                              for n in (1, 2, 3)},
        "requests_per_replica": header_counts("x-carcass-replica"),
    }, bad


def main():
    spec = json.load(open(os.path.join(ROOT, "cases/brewer-32x8.8.json")))
    work = tempfile.mkdtemp(prefix="carcass-affinity-")
    psql(f"CREATE SCHEMA {SCHEMA}")
    url = (f"host=127.0.0.1 port=5432 user=postgres dbname=test "
           f"options='-c search_path={SCHEMA}'")
    rounds, failures = [], []
    try:
        # The tires, registered through one replica; every later one reads them.
        reg = Replica("register", BASE_PORT + 9, ["--database-url", url, "--data-dir",
                                                  os.path.join(work, "register")],
                      os.path.join(work, "register.log"))
        reg.start()
        reg.wait_ready()
        ids = []
        for k in range(TIRES):
            st, _, b = http("POST", reg.base() + "/v1/tires", dict(spec, name=f"affinity-{k}"))
            assert st in (200, 201), (st, b)
            ids.append(json.loads(b)["id"])
        reg.stop()
        assert len(set(ids)) == TIRES
        paths = mix(ids)
        for k in range(ROUNDS):
            for balancing in ("hash", "round-robin"):
                r, bad = one_round(balancing, paths, url, work)
                print(json.dumps(r), file=sys.stderr, flush=True)
                rounds.append(r)
                if bad:
                    failures.append(f"{balancing} round {k + 1}: {len(bad)} answers not 200, "
                                    f"e.g. {bad[0][:2]}")
                if r["requests"] < REQUESTS:
                    failures.append(f"{balancing} round {k + 1}: {r['requests']} of {REQUESTS} "
                                    f"requests within {LIMIT} s")
    finally:
        psql(f"DROP SCHEMA IF EXISTS {SCHEMA} CASCADE")
        if os.environ.get("KEEP"):
            print("logs in", work, file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)
    medians = {}
    for balancing in ("hash", "round-robin"):
        rs = [r for r in rounds if r["balancing"] == balancing]
        if rs:
            medians[balancing] = {
                "throughput_per_s": statistics.median(r["throughput_per_s"] for r in rs),
                **{f"{c}_hit_rate": statistics.median(r["caches"][c]["hit_rate"] or 0
                                                      for r in rs) for c in CACHES},
                **{f"{c}_builds": statistics.median(r["caches"][c]["misses"] for r in rs)
                   for c in CACHES if c != "report"},
            }
    print(json.dumps({"tires": TIRES, "requests": REQUESTS, "clients": CLIENTS,
                      "rounds": rounds, "medians": medians}, indent=2))
    if failures:
        print("FAILED:", *failures, sep="\n  ", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
