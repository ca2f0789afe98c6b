"""Check the Ray backend against a real two-node cluster on this machine, and against the local backend.

    python scripts/ray_cluster_check.py [--episodes 4] [--no-tune] [--keep]

Starts a head node and a second node (``ray start --block``, one CPU each, each with its own temp
dir, ports and a fresh auth token) in a temporary folder, checks with ``ray status`` that the cluster
has two nodes, then:

(a) ``sparus-gym evaluate --backend ray --address`` on the cluster and ``--backend local``: the
    episodes (everything but the decision times) must be equal, and Ray's task records must show
    the episodes ran on both nodes;
(b) a two-trial ``sparus-gym tune`` sweep (a grid over the learning rate, no scheduler) on the
    cluster and on a local Ray: both must finish, and each trial's validations (but their wall
    times) and final weights must be equal to the local trial of the same learning rate.

Prints a PASS/FAIL line per check and the verdict (exit status 0 or 1). The cluster is always stopped:
only the process groups this script started, and leftovers that name its folder, are signalled, so
other Ray instances on the machine (a ``ray stop`` would end them all) are left alone.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

BIN = Path(sys.executable).parent
#: Per-episode columns that are timings (they differ run to run, the rest must not).
TIMINGS = ("decision_ms_median",)
#: The tiny sweep: the shipped mixed sweep cut to 512 steps, two trials that differ by learning rate only.
SWEEP = {
    "train": "mixed",
    "overrides": {"total_timesteps": 512, "n_envs": 4, "hyperparams.n_steps": 32, "hyperparams.batch_size": 64,
                  "hyperparams.n_epochs": 2, "hyperparams.policy_kwargs": {"net_arch": [32, 32]},
                  "eval.freq": 256, "eval.episodes": 1, "checkpoint_freq": 256},
    "space": {"hyperparams.learning_rate": {"grid": [1.0e-4, 1.0e-3]}},
    "seeds": [0],
    "num_samples": 1,
    "metric": "success_rate",
    "scheduler": "none",  # ASHA's stops depend on which trial reaches a rung first: timing
    "cpus_per_trial": 1,
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def other_ray_processes(root: Path | None = None) -> list[str]:
    """``pid command`` of the raylets and GCS servers on this machine that are not under ``root``."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if any(f"/{name} " in cmd for name in ("raylet", "gcs_server")) and (root is None or str(root) not in cmd):
            found.append(f"{proc.name} {cmd[:120]}")
    return found


class TwoNodeCluster:
    """A head and a worker node started with ``ray start --block`` under ``root``; a context manager.

    Both nodes run on this machine with separate temp dirs and no fixed port shared: the GCS, Ray
    Client, dashboard and agent ports are drawn free, worker ports random. Token authentication (on
    by default in Ray 2.61) uses a token file in ``root``: :attr:`env` points drivers at it.
    """

    def __init__(self, root: Path, cpus: int = 1, timeout: float = 120.0) -> None:
        self.root, self.cpus, self.timeout = root, cpus, timeout
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        token = root / "auth_token"
        token.write_text(secrets.token_hex(32))
        token.chmod(0o600)
        self.env = {k: v for k, v in os.environ.items() if k not in ("RAY_ADDRESS", "RAY_AUTH_TOKEN", "RAY_AUTH_MODE")}
        self.env.update(RAY_AUTH_TOKEN_PATH=str(token), RAY_USAGE_STATS_ENABLED="0")
        self.nodes: list[subprocess.Popen[bytes]] = []

    def _start(self, name: str, *args: str) -> None:
        agent = ["--dashboard-agent-listen-port", str(_free_port()), "--dashboard-agent-grpc-port", str(_free_port())]
        cmd = [str(BIN / "ray"), "start", "--block", *args, "--num-cpus", str(self.cpus),
               "--temp-dir", str(self.root / name), "--min-worker-port", "0", "--max-worker-port", "0",
               *agent, "--disable-usage-stats"]
        with open(self.root / f"{name}.log", "wb") as log:
            # A session of its own: its process group holds the node's processes and nothing else.
            self.nodes.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                               start_new_session=True))

    def start(self) -> TwoNodeCluster:
        self._start("head", "--head", "--port", str(self.port), "--include-dashboard", "false",
                    "--dashboard-port", str(_free_port()), "--ray-client-server-port", str(_free_port()))
        self._wait(1)
        self._start("worker", "--address", self.address)
        self._wait(2)
        return self

    def status(self) -> str:
        """``ray status`` of the cluster."""
        out = subprocess.run([str(BIN / "ray"), "status", "--address", self.address], env=self.env,
                             capture_output=True, text=True, timeout=60)
        return out.stdout + out.stderr

    def active_nodes(self) -> int:
        """Nodes ``ray status`` lists as active."""
        text = self.status()
        if "Active:" not in text:
            return 0
        block = text.split("Active:", 1)[1].split("Pending:", 1)[0]
        return sum(1 for line in block.splitlines() if "node_" in line)

    def _wait(self, nodes: int) -> None:
        end = time.monotonic() + self.timeout
        while time.monotonic() < end:
            dead = [p for p in self.nodes if p.poll() is not None]
            if dead:
                raise RuntimeError(f"a ray start exited with {dead[0].returncode}: see {self.root}/*.log")
            if (self.root / "head" / "ray_current_cluster").is_file() and self.active_nodes() >= nodes:
                return
            time.sleep(2)
        raise RuntimeError(f"the cluster did not reach {nodes} nodes in {self.timeout:.0f} s: see {self.root}/*.log")

    def stop(self) -> list[str]:
        """End the nodes (the worker, then the head); ``pid command`` of processes that had to be killed."""
        for p in reversed(self.nodes):
            # ray start --block drains its node (up to 30 s) and ends its processes on SIGTERM; its
            # processes must not get the signal themselves: a GCS gone first leaves the drain waiting.
            p.terminate()
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(45)
        killed = []
        for pid, cmd in self._leftovers():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
                killed.append(f"{pid} {cmd[:100]}")
        if killed:
            time.sleep(1)
        return killed

    def alive(self) -> int:
        """Processes of the cluster still running (0 once :meth:`stop` has done its work)."""
        return sum(1 for _ in self._leftovers())

    def _leftovers(self) -> Iterator[tuple[int, str]]:
        groups = {p.pid for p in self.nodes}
        for proc in Path("/proc").glob("[0-9]*"):
            try:
                cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                group = os.getpgid(int(proc.name))
            except (OSError, ProcessLookupError):
                continue
            # An empty command line: a zombie its parent has yet to reap, not running.
            if cmd and int(proc.name) != os.getpid() and (group in groups or str(self.root) in cmd):
                yield int(proc.name), cmd

    def __enter__(self) -> TwoNodeCluster:
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc: object) -> None:
        self.stop()


def sparus_gym(args: list[str], env: dict[str, str], log: Path) -> float:
    """Run the ``sparus-gym`` command (its output into ``log``); its wall time in seconds."""
    start = time.perf_counter()
    with open(log, "w") as f:
        code = subprocess.run([str(BIN / "sparus-gym"), *args], stdout=f, stderr=subprocess.STDOUT, env=env).returncode
    if code != 0:
        raise RuntimeError(f"sparus-gym {' '.join(args)} exited with {code}: see {log}")
    return time.perf_counter() - start


def episodes(folder: Path) -> list[dict[str, str]]:
    """The rows of ``episodes.csv`` without the timing columns."""
    with open(folder / "episodes.csv") as f:
        return [{k: v for k, v in row.items() if k not in TIMINGS} for row in csv.DictReader(f)]


def tasks_by_node(address: str, env: dict[str, str], names: tuple[str, ...]) -> dict[str, dict[str, int]]:
    """Task name → node id → tasks of that name the cluster ran, from Ray's task records in the GCS.

    Read in a child process (a driver of its own) through the reader ``ray.timeline`` uses: Ray's
    public state API needs the dashboard, which needs ``ray[default]``.
    """
    code = f"""
import collections, json, ray
from ray._private import state
ray.init(address={address!r}, include_dashboard=False, log_to_driver=False, configure_logging=False)
nodes = collections.defaultdict(dict)
for event in state.state._get_all_task_events():
    if event.task_info.name in {names!r} and event.HasField("state_updates") and event.state_updates.node_id:
        nodes[event.task_info.name][event.task_id.hex()] = event.state_updates.node_id.hex()
print(json.dumps({{name: collections.Counter(ids.values()) for name, ids in nodes.items()}}))
"""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"cannot read the cluster's task records: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def trials(folder: Path) -> dict[float, dict[str, Any]]:
    """Learning rate → the trial's row of results.csv, validations (no wall time) and weights digest."""
    with open(folder / "results.csv") as f:
        rows = list(csv.DictReader(f))
    found = {}
    for row in rows:
        run = Path(row["run"])
        with open(run / "evaluations.csv") as f:
            validations = [{k: v for k, v in r.items() if k != "time_s"} for r in csv.DictReader(f)]
        with zipfile.ZipFile(run / "final_model.zip") as z:
            weights = z.read("policy.pth")
        found[float(row["hyperparams.learning_rate"])] = {"row": row, "validations": validations,
                                                          "weights": weights}
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="dwa")
    parser.add_argument("--suite", default="rocks-eval")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--no-tune", action="store_true", help="skip the sweep (b)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (logs, outputs)")
    args = parser.parse_args(argv)

    others = other_ray_processes()
    print(f"other Ray instances on this machine: {len(others)} (left alone)")
    root = Path(tempfile.mkdtemp(prefix="rc-", dir="/tmp"))  # short: Ray's socket paths have a length limit
    checks: list[tuple[str, bool, str]] = []

    def check(name: str, ok: bool, detail: str) -> None:
        checks.append((name, ok, detail))
        print(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}", flush=True)

    evaluate = ["evaluate", "--policy", args.policy, "--suite", args.suite, "--episodes", str(args.episodes)]
    sweep = root / "tiny.yaml"
    sweep.write_text(yaml.safe_dump(SWEEP))
    times: dict[str, float] = {}
    start = time.perf_counter()
    try:
        cluster = TwoNodeCluster(root)
        try:
            cluster.start()
            times["cluster start"] = time.perf_counter() - start
            nodes = cluster.active_nodes()
            check("ray status", nodes == 2, f"{nodes} active nodes at {cluster.address}")
            times["evaluate, cluster"] = sparus_gym(
                [*evaluate, "--backend", "ray", "--address", cluster.address, "--out", str(root / "eval-cluster")],
                cluster.env, root / "eval-cluster.log")
            if not args.no_tune:
                times["tune, cluster"] = sparus_gym(["tune", "--config", str(sweep), "--address", cluster.address,
                                                     "--out", str(root / "tune-cluster")], cluster.env,
                                                    root / "tune-cluster.log")
            ran = tasks_by_node(cluster.address, cluster.env, ("_call", "ImplicitFunc.train"))
        finally:
            killed = cluster.stop()
            left = cluster.alive()
            check("cluster stopped", left == 0, f"{left} of its processes running; {len(killed)} needed a SIGKILL "
                  f"{killed or ''}")
        local = {k: v for k, v in cluster.env.items() if k != "RAY_AUTH_TOKEN_PATH"}
        times["evaluate, local"] = sparus_gym([*evaluate, "--backend", "local", "--out", str(root / "eval-local")],
                                              local, root / "eval-local.log")

        there, here = episodes(root / "eval-cluster"), episodes(root / "eval-local")
        outcomes = collections.Counter(r["outcome"] for r in there)
        check("evaluate: same episodes", there == here and len(there) == args.episodes,
              f"{len(there)} episodes on the cluster, {len(here)} local, equal but for {', '.join(TIMINGS)}: "
              f"{there == here} ({dict(outcomes)}, steps {[int(r['steps']) for r in there]}, path lengths "
              f"{[round(float(r['path_length']), 2) for r in there]} m)")
        spread = ran.get("_call", {})
        check("evaluate: tasks on both nodes", len(spread) == 2,
              f"episode tasks per node {({n[:12]: c for n, c in spread.items()})}")

        if not args.no_tune:
            times["tune, local Ray"] = sparus_gym(["tune", "--config", str(sweep), "--out", str(root / "tune-local")],
                                                  local, root / "tune-local.log")
            swept, local_trials = trials(root / "tune-cluster" / "tiny"), trials(root / "tune-local" / "tiny")
            steps = {lr: t["row"]["timesteps"] for lr, t in swept.items()}
            finished = len(swept) == 2 and all(t["row"]["error"] == "" and float(t["row"]["timesteps"]) == 512
                                               for t in swept.values())
            check("tune: trials finished", finished, f"{len(swept)} trials, steps by learning rate {steps}")
            same = sorted(swept) == sorted(local_trials) and all(
                swept[lr][k] == local_trials[lr][k] for lr in swept for k in ("validations", "weights"))
            check("tune: same trials as a local Ray", same,
                  "validations (but wall times) and final weights of each learning rate equal: " + str(same))
            spread = ran.get("ImplicitFunc.train", {})
            check("tune: trials on both nodes", len(spread) == 2,
                  f"trial training calls per node {({n[:12]: c for n, c in spread.items()})}")
    except Exception as exc:  # a failed step is a FAIL with its reason, not a traceback without a verdict
        check("run", False, f"{type(exc).__name__}: {exc}")
    times["total"] = time.perf_counter() - start
    failed = [name for name, ok, _ in checks if not ok]
    keep = args.keep or bool(failed)  # a failure's logs are what explains it
    if not keep:
        shutil.rmtree(root, ignore_errors=True)
    print("times: " + ", ".join(f"{k} {v:.1f} s" for k, v in times.items()))
    print(f"{'FAIL' if failed else 'PASS'}: {len(checks) - len(failed)} of {len(checks)} checks passed"
          + (f"; failed: {', '.join(failed)}" if failed else "") + (f" (logs and outputs in {root})" if keep else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
