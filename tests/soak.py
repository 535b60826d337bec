"""``make soak``: the simulator and lsvd-host over socketcand in realtime for a long run
(SOAK_SECONDS, 600 by default), sampling the resident memory and the open descriptors of both
processes; fails when either grows. A short form runs in ``make test`` (test_safety).

    .venv/bin/python tests/soak.py --seconds 600 [--out out/soak.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cansim import SimProcess, start_host

# growth allowed from the end of the warm-up (a fifth of the run) to the end
RSS_GROWTH_KIB = {"sim": 256, "host": 2048}


@dataclass
class Samples:
    t: list[float] = field(default_factory=list)
    rss_kib: dict[str, list[int]] = field(default_factory=lambda: {"sim": [], "host": []})
    fds: dict[str, list[int]] = field(default_factory=lambda: {"sim": [], "host": []})


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for process {pid}")


def open_fds(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/fd"))


def run_soak(seconds: float, every: float = 5.0, progress: bool = False) -> tuple[Samples, dict]:
    """Both processes for `seconds`; returns the samples and the verdict."""
    samples = Samples()
    with (
        tempfile.TemporaryDirectory() as tmp,
        SimProcess("--clock", "realtime", "--duration", "0", "--log", "/dev/null") as sim,
    ):
        host = start_host(
            sim.port,
            "--duration",
            str(seconds),
            "--quiet",
            "--log",
            str(Path(tmp) / "host.csv"),
            "--can-log",
            str(Path(tmp) / "host.log"),
        )
        pids = {"sim": sim.proc.pid, "host": host.pid}
        t0 = time.monotonic()
        while host.poll() is None:
            t = time.monotonic() - t0
            try:
                for name, pid in pids.items():
                    samples.rss_kib[name].append(rss_kib(pid))
                    samples.fds[name].append(open_fds(pid))
                samples.t.append(t)
            except (OSError, RuntimeError):
                break  # a process ended between the checks
            if progress and (sys.stderr.isatty() or len(samples.t) % 6 == 1):
                tty = sys.stderr.isatty()
                print(
                    f"{chr(13) if tty else ''}soak: {t:6.0f}/{seconds:.0f} s  sim "
                    f"{samples.rss_kib['sim'][-1]} KiB {samples.fds['sim'][-1]} fds  host "
                    f"{samples.rss_kib['host'][-1]} KiB {samples.fds['host'][-1]} fds   ",
                    end="" if tty else "\n",
                    file=sys.stderr,
                    flush=True,
                )
            time.sleep(every)
        out, err = host.communicate(timeout=60)
        summary = sim.stop()
    if progress and sys.stderr.isatty():
        print(file=sys.stderr)
    return samples, verdict(samples, host.returncode, out + err, summary)


def verdict(s: Samples, host_code: int, host_text: str, sim_summary: dict | None) -> dict:
    n = len(s.t)
    start = max(1, n // 5)  # after the warm-up
    result: dict = {"samples": n, "host_exit": host_code, "problems": []}
    if n < 3:
        result["problems"].append(f"only {n} samples")
        return result
    for name in ("sim", "host"):
        rss = s.rss_kib[name]
        growth = rss[-1] - min(rss[start:])
        result[f"{name}_rss_kib"] = [rss[0], rss[start], rss[-1]]
        result[f"{name}_rss_growth_kib"] = growth
        result[f"{name}_fds"] = [s.fds[name][start], s.fds[name][-1]]
        if growth > RSS_GROWTH_KIB[name]:
            result["problems"].append(
                f"{name}: resident memory grew by {growth} KiB after the warm-up "
                f"(allowed {RSS_GROWTH_KIB[name]})"
            )
        if max(s.fds[name][start:]) > s.fds[name][start]:
            result["problems"].append(f"{name}: open descriptors grew {s.fds[name][start:]}")
    if host_code != 0:
        result["problems"].append(f"lsvd-host exited {host_code}: {host_text[-800:]}")
    if sim_summary is None:
        result["problems"].append("no summary from lsvd-sim")
    else:
        result["sim_cycles"] = sim_summary["cycles"]
        result["sim_stalls"] = sim_summary["stalls"]
        result["sim_missed_periods"] = sim_summary["missed_periods"]
        result["sim_longest_gap_periods"] = sim_summary["longest_gap_periods"]
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0, help="length of the run (600)")
    parser.add_argument("--every", type=float, default=5.0, help="seconds between samples (5)")
    parser.add_argument("--out", type=Path, help="write the samples and the verdict as JSON")
    args = parser.parse_args()
    if not args.seconds >= 60:
        parser.error("--seconds must be at least 60")
    samples, result = run_soak(args.seconds, args.every, progress=True)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"verdict": result, "samples": samples.__dict__}, indent=1))
    print(json.dumps(result))
    for problem in result["problems"]:
        print(f"soak: FAILED: {problem}", file=sys.stderr)
    return 1 if result["problems"] else 0


if __name__ == "__main__":
    sys.exit(main())
