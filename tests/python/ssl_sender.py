"""An independent ssl-vision: builds SSL_WrapperPackets with the league's own .proto files,
compiled by protoc (not by Seeker's build), and sends them to a multicast group.

    python ssl_sender.py --protos DIR --interface-address ADDR --frames N --seed S --out SENT.json

It writes what it sent (every detection, as the float32 values on the wire) to SENT.json, so a
test can check that the live source decoded exactly that."""

import argparse
import json
import pathlib
import random
import socket
import struct
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
PROTOS = ROOT / "shared" / "league" / "proto"


def compile_protos(out):
    """The league's vision messages as Python modules, by Debian's protoc."""
    files = sorted(str(p.relative_to(PROTOS)) for p in (PROTOS / "vision").glob("*.proto"))
    subprocess.run(
        ["protoc", f"--proto_path={PROTOS}", f"--python_out={out}", *files], check=True
    )
    sys.path.insert(0, str(out))
    from vision import ssl_vision_wrapper_pb2

    return ssl_vision_wrapper_pb2


def f32(x):
    """x as the float32 the wire carries."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--group", default="224.5.23.2")
    parser.add_argument("--port", type=int, default=10006)
    parser.add_argument("--interface-address", required=True)
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as generated:
        wrapper = compile_protos(pathlib.Path(generated))
        rng = random.Random(args.seed)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
        sock.setsockopt(
            socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(args.interface_address)
        )
        sent = []
        t0 = 1_700_000_000.0
        for n in range(1, args.frames + 1):
            camera = n % 2
            packet = wrapper.SSL_WrapperPacket()
            d = packet.detection
            d.frame_number = n
            d.t_capture = t0 + n / 120.0
            d.t_sent = d.t_capture + 0.01
            d.camera_id = camera
            for team in ("blue", "yellow"):
                for robot_id in rng.sample(range(16), rng.randint(0, 6)):
                    r = (d.robots_blue if team == "blue" else d.robots_yellow).add()
                    r.confidence = rng.uniform(0.5, 1.0)
                    r.robot_id = robot_id
                    r.x = rng.uniform(-6000, 6000)
                    r.y = rng.uniform(-4500, 4500)
                    if rng.random() < 0.9:
                        r.orientation = rng.uniform(-3.14, 3.14)
                    r.pixel_x = 1.0
                    r.pixel_y = 1.0
                    sent.append(
                        {
                            "t_capture_s": d.t_capture,
                            "camera": camera,
                            "team": team,
                            "robot_id": robot_id,
                            "x_mm": f32(r.x),
                            "y_mm": f32(r.y),
                            "theta_rad": f32(r.orientation) if r.HasField("orientation") else None,
                            "confidence": f32(r.confidence),
                        }
                    )
            sock.sendto(packet.SerializeToString(), (args.group, args.port))
            time.sleep(1 / 120.0)
    pathlib.Path(args.out).write_text(json.dumps({"frames": args.frames, "detections": sent}))


if __name__ == "__main__":
    main()
