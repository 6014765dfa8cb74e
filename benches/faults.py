#!/usr/bin/env python3
"""Restart downtime under kill -9, per service: REPEATS live 60 Hz runs of 10 s per service,
each killing the service once 3 s in (vision-sim and crf-classifier twice, 3 s apart), with
the labels recorded. Prints, per service, the median and range of `downtime_ms` from the
report's restart_log (from the supervisor reaping the dead process to the restarted one's
first frame out), the frames each restart lost, the runs' status, and how many iceoryx2
files the runs left. The correctness of these figures is tested in
tests/faults.rs; their size is measured here.

    benches/faults.py [REPEATS] [BIN_DIR]      (binaries: target/timing by default)
"""
import json, os, statistics, subprocess, sys, tempfile, time

from procs import pid_of, run_files

REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 5
BIN = sys.argv[2] if len(sys.argv) > 2 else "target/timing"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVICES = [("vision-sim", 2), ("ekf-tracker", 1), ("feature-server", 1),
            ("crf-classifier", 2), ("recorder", 1), ("replay", 1)]


def leftovers(pid):
    shm, tmp = run_files(pid)
    return shm + tmp



def one_run(service, kills, work):
    labels = os.path.join(work, "labels.mcap")
    args = [f"{BIN}/supervisor", "--config", "deploy/pipeline.toml", "--json", "--record", labels]
    if service == "replay":
        args += ["--source", f"replay:{work}/replay.mcap"]
    else:
        args += ["--seconds", "10"]
    sup = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    deadline = time.time() + 30
    while pid_of(sup.pid, service) is None or pid_of(sup.pid, "replay" if service == "replay" else "vision-sim") is None:
        assert time.time() < deadline, "pipeline did not start"
        time.sleep(0.02)
    for _ in range(kills):
        time.sleep(3)
        old = pid_of(sup.pid, service)
        os.kill(old, 9)
        while pid_of(sup.pid, service) in (None, old):
            time.sleep(0.01)
    report = json.loads(sup.communicate()[0])
    return report, leftovers(sup.pid)


def main():
    work = tempfile.mkdtemp(prefix="seeker-faults-")
    subprocess.run([f"{BIN}/seeker", "dataset", "--source", "vision", "--seed", "91", "--seconds", "10",
                    "--with-vision", "--out", f"{work}/replay.mcap"], cwd=ROOT, check=True, capture_output=True)
    print(f"{'service':<15} {'kills':>5} {'downtime ms: median':>20} {'min':>7} {'max':>7}"
          f" {'frames lost: median':>20} {'max':>5} {'status':>7} {'files left':>10}")
    for service, kills in SERVICES:
        downtimes, lost, statuses, left = [], [], set(), 0
        for _ in range(REPEATS):
            report, files = one_run(service, kills, work)
            statuses.add(report["status"])
            left += len(files)
            for entry in report["restart_log"]:
                if entry["service"] == service and entry["downtime_ms"] is not None:
                    downtimes.append(entry["downtime_ms"])
                    lost.append(entry["frames_lost"])
        print(f"{service:<15} {kills:>5} {statistics.median(downtimes):>20.1f} {min(downtimes):>7.1f}"
              f" {max(downtimes):>7.1f} {statistics.median(lost):>20.0f} {max(lost):>5}"
              f" {'/'.join(sorted(statuses)):>7} {left:>10}")


if __name__ == "__main__":
    main()
