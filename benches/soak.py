#!/usr/bin/env python3
"""The soak: one long live run at 60 Hz with a random pipeline service killed (SIGKILL) every
KILL_EVERY seconds, its labels recorded. Every SAMPLE seconds it notes each process's resident
memory and open file descriptors (the supervisor's too), the ledger's and the recording's
bytes, and the run's shared-memory files. At the end: the report's exact accounting (every
frame published classified or counted lost, the restart log summing to the loss), the kills
against the restarts, the files left, and the latency per window (`seeker latency`), so drift
and leaks over the hour show.

    benches/soak.py [--minutes 60] [--kill-every 30] [--window-s 300] [--out target/soak]

Binaries: target/timing (`cargo build --profile timing --bins --workspace`, which the script
runs). Writes samples.csv, kills.json, report.json, windows.json and summary.md under --out.
"""
import argparse
import csv
import glob
import json
import os
import random
import subprocess
import sys
import threading
import time

from procs import pid_of, run_files

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVICES = ["vision-sim", "ekf-tracker", "feature-server", "crf-classifier", "recorder"]


def rss_kib(pid):
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def fds(pid):
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None


def size(paths):
    return sum(os.path.getsize(p) for p in paths if os.path.exists(p))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--kill-every", type=float, default=30.0, help="seconds between kills")
    parser.add_argument("--sample", type=float, default=10.0, help="seconds between samples")
    parser.add_argument("--window-s", type=float, default=300.0, help="latency windows, seconds")
    parser.add_argument("--seed", type=int, default=1, help="which services are killed")
    parser.add_argument("--bin", default="target/timing")
    parser.add_argument("--out", default="target/soak")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    subprocess.run(["cargo", "build", "--profile", "timing", "-q", "--bins", "--workspace"], cwd=ROOT, check=True)
    rec = os.path.abspath(os.path.join(args.out, "labels.mcap"))
    for old in glob.glob(rec.replace(".mcap", "*.mcap")):
        os.remove(old)
    seconds = int(args.minutes * 60)
    sup = subprocess.Popen(
        [f"{args.bin}/supervisor", "--config", "deploy/pipeline.toml", "--json", "--seconds", str(seconds),
         "--record", rec, "--record-topics", "labels"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=open(os.path.join(args.out, "supervisor.log"), "w"), text=True,
    )
    # The report comes on stdout at the end; read it as it comes, so a long one never blocks.
    stdout = []
    reader = threading.Thread(target=lambda: stdout.append(sup.stdout.read()))
    reader.start()
    deadline = time.time() + 60
    while any(pid_of(sup.pid, s) is None for s in SERVICES):
        if time.time() > deadline or sup.poll() is not None:
            sys.exit("the pipeline did not start: see supervisor.log")
        time.sleep(0.05)
    rng = random.Random(args.seed)
    started = time.time()
    next_kill, next_sample = started + args.kill_every, started
    kills, samples = [], []
    while sup.poll() is None:
        now = time.time()
        if now >= next_sample:
            shm, tmp = run_files(sup.pid)
            ledgers = [p for d in tmp for p in glob.glob(os.path.join(d, "*", "*.seg"))]
            row = {"t_s": round(now - started, 1), "shm_files": len(shm),
                   "ledger_bytes": size(ledgers),
                   "recording_bytes": size(glob.glob(rec.replace(".mcap", "*.mcap"))),
                   "supervisor_rss_kib": rss_kib(sup.pid), "supervisor_fds": fds(sup.pid)}
            for s in SERVICES:
                p = pid_of(sup.pid, s)
                row[f"{s}_rss_kib"] = rss_kib(p) if p else None
                row[f"{s}_fds"] = fds(p) if p else None
            samples.append(row)
            next_sample += args.sample
        # No kill in the last stretch: the run's end must not race a restart.
        if now >= next_kill and now - started < seconds - 2 * args.kill_every:
            service = rng.choice(SERVICES)
            old = pid_of(sup.pid, service)
            if old:
                os.kill(old, 9)
                kills.append({"t_s": round(now - started, 1), "service": service})
                restart_by = time.time() + 60
                while pid_of(sup.pid, service) in (None, old) and sup.poll() is None and time.time() < restart_by:
                    time.sleep(0.01)
            next_kill += args.kill_every
        time.sleep(0.05)
    reader.join()
    report = json.loads(stdout[0])
    shm, tmp = run_files(sup.pid)
    windows = json.loads(subprocess.run(
        [f"{args.bin}/seeker", "latency", rec, "--window-s", str(args.window_s), "--json"],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout)
    with open(os.path.join(args.out, "samples.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(samples[0]))
        w.writeheader()
        w.writerows(samples)
    for name, value in (("kills", kills), ("report", report), ("windows", windows)):
        with open(os.path.join(args.out, f"{name}.json"), "w") as f:
            json.dump(value, f, indent=1)

    restarts = report["restarts_by_service"]
    killed = {s: sum(k["service"] == s for k in kills) for s in SERVICES}
    # The recorder's entries count what the recording missed, not frames the pipeline lost.
    logged = sum(e["frames_lost"] for e in report["restart_log"] if e["service"] != "recorder")
    # The samples while the run's files were there (the last may fall after its cleanup).
    during = [r for r in samples if r["ledger_bytes"] > 0] or samples

    def growth(key):
        a, b = during[0], during[-1]
        hours = max(b["t_s"] - a["t_s"], 1e-9) / 3600
        return f"{b[key]:,} bytes at {b['t_s']:.0f} s ({(b[key] - a[key]) / hours / 1e6:,.1f} MB an hour)"

    lines = [
        f"soak: {args.minutes:g} min at 60 Hz, a random service killed every {args.kill_every:g} s "
        f"({len(kills)} kills), sampled every {args.sample:g} s",
        f"- status {report['status']}{': ' + report['error'] if report['error'] else ''}; "
        f"{report['frames_published']} published = {report['frames_classified']} classified + "
        f"{report['frames_lost']} lost (restart log: {logged}); {report['deadline_misses']} deadline misses",
        f"- kills / restarts per service: " + ", ".join(f"{s} {killed[s]}/{restarts.get(s, 0)}" for s in SERVICES),
        f"- files left after the run: {len(shm)} shared-memory, {len(tmp)} run directories",
        f"- ledger at most {max(r['ledger_bytes'] for r in during):,} bytes, {growth('ledger_bytes')}; "
        f"{report.get('ledger_segments_folded', 0)} segments folded; recording {growth('recording_bytes')}; shared-memory "
        f"files {min(r['shm_files'] for r in during)}–{max(r['shm_files'] for r in during)} during the run",
        "",
        "| process | RSS first → last (max) MiB | fds first → last (max) |",
        "|---|---|---|",
    ]
    for s in ["supervisor"] + SERVICES:
        rss = [r[f"{s}_rss_kib"] for r in samples if r[f"{s}_rss_kib"] is not None]
        fd = [r[f"{s}_fds"] for r in samples if r[f"{s}_fds"] is not None]
        if rss:
            lines.append(f"| {s} | {rss[0] / 1024:.1f} → {rss[-1] / 1024:.1f} ({max(rss) / 1024:.1f}) | "
                         f"{fd[0]} → {fd[-1]} ({max(fd)}) |")
    lines += ["", "| window from s | labels | misses | to publish p50 / p99 / max µs | to receipt p50 / p99 / max µs |",
              "|---|---|---|---|---|"]
    for w in windows:
        q = lambda x: f"{x['p50']:.1f} / {x['p99']:.1f} / {x['max']:.1f}"
        lines.append(f"| {w['start_s']:.0f} | {w['labels']} | {w['deadline_misses']} | {q(w['to_publish'])} | {q(w['to_receipt'])} |")
    summary = "\n".join(lines)
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write(summary + "\n")
    print(summary)
    exact = (report["frames_classified"] + report["frames_lost"] == report["frames_published"]
             and logged == report["frames_lost"] and not shm and not tmp and report["status"] == "ok")
    sys.exit(0 if exact else 1)


if __name__ == "__main__":
    main()
