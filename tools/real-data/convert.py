#!/usr/bin/env python3
"""Converts a provider's tracking files into Seeker's import format, reading them with kloppy.

kloppy (https://kloppy.pysport.org, BSD-3) reads the tracking formats of the field's providers
(SkillCorner, Hawk-Eye, Tracab, Second Spectrum, Metrica, StatsPerform, ...) into one dataset
model, so this script serves every provider kloppy reads: name its loader and its files.

    python3 tools/real-data/convert.py --provider skillcorner \\
        --input meta_data=match_data.json --input raw_data=structured_data.json \\
        --holder skillcorner:structured_data.json --out tests/data/real/skillcorner

writes, per period P of the match (each half is its own stream):

    OUT-pP.tracks.csv.gz   t_s,team,agent_id,x,y     (metres; team "ball" for the ball)
    OUT-pP.team.csv.gz     t_s,label                  (home / away / none / empty: unknown)
    OUT-pP.holder.csv.gz   t_s,label                  (home:ID / away:ID / none / empty)

Coordinates are centred on the pitch's middle, in metres, and the home team attacks +x in
both periods (kloppy's STATIC_HOME_AWAY), so "forward" means the same thing all match.
kloppy carries the team in possession (`ball_owning_team`) but not the player holding the
ball, and not Hawk-Eye's possession: those are read from the provider's own files (`--holder`,
`--possession`), matched by frame.

SkillCorner gives the ball with a height on 15,329 frames of this match and without one on
15,526 more; its files do not say which positions are detections. `--ball with-height` keeps
the first kind only, as "the ball is seen" (the measurements that motivated this work counted
so); the others are left out, so a frame without a seen ball has no ball row. The output is byte for byte the same for the same input
(gzip without a timestamp), so its hashes can be checked.
"""

import argparse
import gzip
import importlib
import io
import json
import math
import sys

import kloppy
from kloppy.domain import Orientation

PINNED_KLOPPY = "3.19.1"


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--provider", required=True, help="kloppy's loader: skillcorner, hawkeye, tracab, ...")
    p.add_argument("--input", action="append", default=[], metavar="KEY=PATH",
                   help="a keyword of the loader and its file; repeat a key for a list (Hawk-Eye's feeds)")
    p.add_argument("--holder", metavar="skillcorner:RAW",
                   help="the player in possession from SkillCorner's structured data (kloppy drops it)")
    p.add_argument("--possession", metavar="hawkeye:BALL[,BALL...]",
                   help="the team in possession from Hawk-Eye's ball feeds (kloppy drops it)")
    p.add_argument("--ball", choices=["all", "with-height"], default="all",
                   help="which ball positions to keep: all, or only those with a height (see below)")
    p.add_argument("--out", required=True, help="prefix of the files written")
    return p.parse_args(argv)


def loader_kwargs(inputs):
    kwargs = {}
    for item in inputs:
        key, sep, path = item.partition("=")
        if not sep or not key or not path:
            sys.exit(f"--input expects KEY=PATH, found {item!r}")
        kwargs.setdefault(key, []).append(path)
    return {k: v[0] if len(v) == 1 and not k.endswith("_feeds") else v for k, v in kwargs.items()}


def skillcorner_holders(raw_path, meta_path):
    """Frame id -> the player id (kloppy's) holding the ball, or None (nobody)."""
    with open(meta_path) as f:
        # The frames name a trackable object; kloppy names the player by its id.
        player_of = {p["trackable_object"]: str(p["id"]) for p in json.load(f)["players"]}
    with open(raw_path) as f:
        frames = json.load(f)
    holders = {}
    for fr in frames:
        holder = (fr.get("possession") or {}).get("trackable_object")
        holders[fr["frame"]] = None if holder is None else player_of.get(holder, f"object-{holder}")
    return holders


def hawkeye_possession(ball_paths):
    """(period, time in ms) -> "home" / "away" / "none" (out of play), or "" (in play, no
    team named), from Hawk-Eye's ball samples."""
    out = {}
    for path in ball_paths:
        with open(path) as f:
            feed = json.load(f)
        home = {t["id"]["heId"]: ("home" if t["home"] else "away") for t in feed["details"]["teams"]}
        period = feed["sequences"]["segment"]
        for s in feed["samples"]["ball"]:
            if s.get("play") == "Out":
                label = "none"
            else:
                team = ((s.get("possession") or {}).get("teamId") or {}).get("heId")
                label = home.get(team, "")
            out[(period, round(s["time"] * 1000))] = label
    return out


def write_gz(path, text):
    # No name and no time in the gzip header: the same text gives the same bytes.
    with open(path, "wb") as raw:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as gz:
            gz.write(text.encode())


def main(argv):
    args = parse_args(argv)
    if kloppy.__version__ != PINNED_KLOPPY:
        sys.exit(f"expected kloppy {PINNED_KLOPPY} (pip install kloppy=={PINNED_KLOPPY}), found {kloppy.__version__}")
    try:
        load = importlib.import_module(f"kloppy.{args.provider}")
    except ImportError:
        load = None
    if load is None or not hasattr(load, "load"):
        sys.exit(f"kloppy has no provider {args.provider!r}")
    kwargs = loader_kwargs(args.input)
    dataset = load.load(coordinates="skillcorner", **kwargs)
    dataset = dataset.transform(to_orientation=Orientation.STATIC_HOME_AWAY)

    holders = None
    if args.holder:
        kind, _, path = args.holder.partition(":")
        if kind != "skillcorner":
            sys.exit(f"--holder reads skillcorner:RAW, found {args.holder!r}")
        if "meta_data" not in kwargs:
            sys.exit("--holder skillcorner:RAW needs --input meta_data=MATCH_DATA")
        holders = skillcorner_holders(path, kwargs["meta_data"])
    possession = None
    if args.possession:
        kind, _, paths = args.possession.partition(":")
        if kind != "hawkeye":
            sys.exit(f"--possession reads hawkeye:BALL[,BALL...], found {args.possession!r}")
        possession = hawkeye_possession(paths.split(","))

    per_period = {}
    for frame in dataset.frames:
        period = frame.period.id
        out = per_period.setdefault(period, {"tracks": io.StringIO(), "team": io.StringIO(), "holder": io.StringIO(), "frames": 0})
        if out["frames"] == 0:
            out["tracks"].write("t_s,team,agent_id,x,y\n")
            out["team"].write("t_s,label\n")
            out["holder"].write("t_s,label\n")
        t = f"{frame.timestamp.total_seconds():.3f}"
        rows = 0
        seen = {}
        for player, data in frame.players_data.items():
            c = data.coordinates
            if c is None or not (math.isfinite(c.x) and math.isfinite(c.y)):
                # Not located this frame (Hawk-Eye writes NaN): absent, not at a position.
                continue
            ground = player.team.ground.name.lower()
            seen[player.player_id] = ground
            out["tracks"].write(f"{t},{ground},{player.player_id},{c.x:.2f},{c.y:.2f}\n")
            rows += 1
        ball = frame.ball_coordinates
        if (ball is not None and math.isfinite(ball.x) and math.isfinite(ball.y)
                and (args.ball == "all" or getattr(ball, "z", None) is not None)):
            out["tracks"].write(f"{t},ball,,{ball.x:.2f},{ball.y:.2f}\n")
            rows += 1
        if rows == 0:
            # Nothing seen: no frame in the import (the labels follow the frames).
            continue
        out["frames"] += 1
        if possession is not None:
            team = possession.get((period, round(frame.timestamp.total_seconds() * 1000)), "")
        elif frame.ball_owning_team is not None:
            team = frame.ball_owning_team.ground.name.lower()
        else:
            team = "none"
        out["team"].write(f"{t},{team}\n")
        if holders is not None:
            holder = holders.get(frame.frame_id)
            if holder is None:
                label = "none"
            elif holder in seen:
                label = f"{seen[str(holder)]}:{holder}"
            else:
                # Held by a player the broadcast does not show: not a visible player's label.
                label = ""
            out["holder"].write(f"{t},{label}\n")

    for period, out in sorted(per_period.items()):
        base = f"{args.out}-p{period}"
        write_gz(f"{base}.tracks.csv.gz", out["tracks"].getvalue())
        write_gz(f"{base}.team.csv.gz", out["team"].getvalue())
        if holders is not None:
            write_gz(f"{base}.holder.csv.gz", out["holder"].getvalue())
        print(f"{base}: {out['frames']} frames", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
