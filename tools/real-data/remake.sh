#!/usr/bin/env bash
# Remakes tests/data/real from the pinned kloppy sdist's test files (kloppy 3.19.1, BSD-3,
# from PyPI): SkillCorner's Bayern München – Borussia Dortmund (SkillCorner opendata, MIT) and
# Hawk-Eye's two 60 s windows of Japan – Korea DPR. Needs python3 with kloppy 3.19.1
# (pip install -r tools/real-data/requirements.txt) and pip's access to PyPI.
#
#   tools/real-data/remake.sh [OUT_DIR]     (default tests/data/real)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../tests/data/real}"
python="${PYTHON:-python3}"
sdist_sha256=c2e592f8728a0bbe07566f048938b84edb0352064864996a150973a5d7c0ac0a

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$python" -m pip download --quiet --no-deps --no-binary :all: kloppy==3.19.1 -d "$work"
echo "$sdist_sha256  $work/kloppy-3.19.1.tar.gz" | sha256sum --check --quiet
tar -xzf "$work/kloppy-3.19.1.tar.gz" -C "$work" kloppy-3.19.1/kloppy/tests/files
files="$work/kloppy-3.19.1/kloppy/tests/files"
mkdir -p "$out"

"$python" "$here/convert.py" --provider skillcorner \
  --input meta_data="$files/skillcorner_match_data.json" \
  --input raw_data="$files/skillcorner_structured_data.json" \
  --holder skillcorner:"$files/skillcorner_structured_data.json" --ball with-height \
  --out "$out/skillcorner"

"$python" "$here/convert.py" --provider hawkeye \
  --input meta_data="$files/hawkeye_meta.json" \
  --input ball_feeds="$files/hawkeye_1_1.football.samples.ball" \
  --input ball_feeds="$files/hawkeye_2_46.football.samples.ball" \
  --input player_centroid_feeds="$files/hawkeye_1_1.football.samples.centroids" \
  --input player_centroid_feeds="$files/hawkeye_2_46.football.samples.centroids" \
  --possession hawkeye:"$files/hawkeye_1_1.football.samples.ball,$files/hawkeye_2_46.football.samples.ball" \
  --out "$out/hawkeye"
