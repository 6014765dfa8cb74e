#!/usr/bin/env python3
"""The kernel's floor under any IPC hop: one process writes its CLOCK_MONOTONIC time into a
pipe at a fixed period, a second blocks on read() and takes the difference on waking. No
iceoryx2, no Seeker: what waking a sleeping process costs on this machine at that period.

    benches/pipe_wakeup.py PERIOD_US FRAMES      prints one JSON object (microseconds)
"""
import json
import os
import struct
import sys
import time


def percentiles(values):
    values = sorted(values)
    at = lambda q: round(values[round((len(values) - 1) * q)], 1)
    return {"n": len(values), "p50": at(0.5), "p99": at(0.99), "p999": at(0.999), "max": at(1.0)}


def main():
    if len(sys.argv) != 3:
        sys.exit(f"usage: {sys.argv[0]} PERIOD_US FRAMES (got {sys.argv[1:]})")
    period = int(sys.argv[1]) / 1e6
    frames = int(sys.argv[2])
    read_end, write_end = os.pipe()
    report_read, report_write = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(write_end)
        wakes = []
        for _ in range(frames):
            sent = struct.unpack("q", os.read(read_end, 8))[0]
            wakes.append((time.monotonic_ns() - sent) / 1e3)
        os.write(report_write, json.dumps(percentiles(wakes)).encode())
        os._exit(0)
    os.close(read_end)
    os.close(report_write)
    deadline = time.monotonic() + period
    for _ in range(frames):
        time.sleep(max(0.0, deadline - time.monotonic()))
        deadline += period
        os.write(write_end, struct.pack("q", time.monotonic_ns()))
    os.waitpid(child, 0)
    hop = json.loads(os.read(report_read, 4096))
    print(json.dumps({"period_us": int(sys.argv[1]), "pipe_wake_us": hop}))


if __name__ == "__main__":
    main()
