"""What deploy/ promises that no schema checks: run by scripts/check-deploy.sh.

Each check names the file and the promise it breaks.
"""
import pathlib
import re
import sys

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


def load(path):
    return list(yaml.safe_load_all((ROOT / path).read_text()))


def mib(quantity):
    m = re.fullmatch(r"(\d+)(Mi|Gi)", quantity)
    assert m, quantity
    return int(m.group(1)) * (1024 if m.group(2) == "Gi" else 1)


(config,) = load("deploy/k8s/configmap.yaml")
(deployment,) = load("deploy/k8s/deployment.yaml")
env = config["data"]
pod = deployment["spec"]["template"]["spec"]
(container,) = pod["containers"]

check(container["readinessProbe"]["httpGet"]["path"] == "/readyz", "deployment: readiness on /readyz")
check(container["livenessProbe"]["httpGet"]["path"] == "/healthz", "deployment: liveness on /healthz")

sc, psc = container["securityContext"], pod["securityContext"]
check(psc.get("runAsNonRoot") is True and psc.get("runAsUser", 0) != 0, "deployment: runs as non-root")
check(sc.get("readOnlyRootFilesystem") is True, "deployment: read-only root filesystem")
check(sc.get("allowPrivilegeEscalation") is False, "deployment: no privilege escalation")
check(sc.get("capabilities", {}).get("drop") == ["ALL"], "deployment: drops every capability")

db = [e for e in container["env"] if e["name"] == "CARCASS_DATABASE_URL"]
check(len(db) == 1 and "secretKeyRef" in db[0].get("valueFrom", {}), "deployment: database URL from a Secret")
check("CARCASS_DATABASE_URL" not in env, "configmap: no database URL in the ConfigMap")

# Memory: the budgets, one job's factorization, and the process's own 256 MiB.
budget = sum(int(env[k]) for k in ["CARCASS_CACHE_MIB", "CARCASS_CONTACT_CACHE_MIB", "CARCASS_REPORT_CACHE_MIB"])
budget += int(env["CARCASS_WORKERS"]) * int(env["CARCASS_JOB_MEMORY_MIB"]) + 256
resources = container["resources"]
check(mib(resources["requests"]["memory"]) >= budget, f"deployment: memory request covers the budgets ({budget} MiB)")
check(mib(resources["limits"]["memory"]) >= mib(resources["requests"]["memory"]), "deployment: limit at least the request")

# Grace: the longest request, plus the 10 s a running job gets to stop, plus pre-stop.
timeout = int(env["CARCASS_REQUEST_TIMEOUT"].rstrip("s"))
pre_stop = container.get("lifecycle", {}).get("preStop", {}).get("sleep", {}).get("seconds", 0)
check(pod["terminationGracePeriodSeconds"] > timeout + 10 + pre_stop, "deployment: termination grace outlasts a request, a job's stop and pre-stop")

(hpa,) = load("deploy/k8s/hpa.yaml")
(pdb,) = load("deploy/k8s/pdb.yaml")
check(hpa["spec"]["scaleTargetRef"]["name"] == deployment["metadata"]["name"], "hpa: scales the deployment")
check(hpa["spec"]["minReplicas"] >= 2, "hpa: at least two replicas")
check(pdb["spec"]["selector"]["matchLabels"] == deployment["spec"]["selector"]["matchLabels"], "pdb: selects the pods")

(ingress,) = load("deploy/k8s/ingress.yaml")
check(ingress["metadata"]["annotations"].get("nginx.ingress.kubernetes.io/upstream-hash-by") == "$tire", "ingress: hashes on the tire")
(snippet,) = load("deploy/k8s/ingress-nginx-snippet.yaml")
check("map $uri $tire" in snippet["data"]["http-snippet"], "ingress-nginx snippet: defines $tire")

nginx = (ROOT / "deploy/nginx/carcass.conf").read_text()
check("hash $tire consistent;" in nginx, "nginx: consistent hashing on the tire")
check(nginx.count("server carcass-") == 3, "nginx: three replicas")
# A replica's 503 (the shared database down, its backlog full) is passed on: retried,
# it would count as a failure, and an outage of the database would mark every
# replica failed (nginx's own 502, "no live upstreams").
next_upstream = re.search(r"^\s*proxy_next_upstream ([^;]*);", nginx, re.M)
check(next_upstream is not None and "http_503" not in next_upstream.group(1),
      "nginx: a replica's 503 is not retried")
check("proxy-next-upstream" not in " ".join(ingress["metadata"]["annotations"]),
      "ingress: the default proxy-next-upstream (error timeout), a replica's 503 not retried")

(compose,) = load("deploy/compose/compose.yaml")
services = compose["services"]
check({"postgres", "nginx", "carcass-1", "carcass-2", "carcass-3"} <= set(services), "compose: PostgreSQL, three replicas, nginx")
for name in ["carcass-1", "carcass-2", "carcass-3"]:
    check(services[name].get("read_only") is True, f"compose: {name} read-only")
    check("CARCASS_DATABASE_URL" in services[name]["environment"], f"compose: {name} on PostgreSQL")

dockerfile = (ROOT / "deploy/Dockerfile").read_text()
check(len(re.findall(r"^FROM ", dockerfile, re.M)) >= 2, "Dockerfile: multi-stage")
check(re.search(r"^USER (?!0\b|root\b)", dockerfile, re.M) is not None, "Dockerfile: non-root user")
check("HEALTHCHECK" in dockerfile, "Dockerfile: health check")

if failures:
    print("deploy/ breaks its promises:", *failures, sep="\n  ", file=sys.stderr)
    sys.exit(1)
print(f"deploy/ keeps its promises ({budget} MiB budgeted, grace {pod['terminationGracePeriodSeconds']} s)")
