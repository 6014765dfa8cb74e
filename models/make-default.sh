#!/usr/bin/env bash
# Makes models/default.model, the model the live pipeline runs when given none: the ℓ1 path's
# λ* on the `vision` source (cameras and EKF), 600 s of training and 600 s of hold-out data.
# Deterministic: the same seeds give the same model on any machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p seeker
seeker=target/release/seeker
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
$seeker dataset --source vision --seed 201 --seconds 600 --out "$work/train.mcap"
$seeker dataset --source vision --seed 202 --seconds 600 --out "$work/holdout.mcap"
$seeker path --train "$work/train.mcap" --holdout "$work/holdout.mcap" --out "$work/path" --steps 100
cp "$work/path/best.model" models/default.model
$seeker model show models/default.model | head -3
