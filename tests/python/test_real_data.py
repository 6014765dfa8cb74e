"""The committed real data is what the documented remake command makes from the pinned sdist."""

import hashlib
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "real"


def sums(path):
    out = {}
    for line in path.read_text().splitlines():
        digest, name = line.split()
        out[name] = digest
    return out


def test_the_committed_files_match_their_hashes():
    listed = sums(DATA / "SHA256SUMS")
    assert listed, "SHA256SUMS lists no file"
    on_disk = sorted(p.name for p in DATA.glob("*.gz"))
    assert sorted(listed) == on_disk
    for name, digest in listed.items():
        assert hashlib.sha256((DATA / name).read_bytes()).hexdigest() == digest, name


def test_the_remake_command_makes_the_committed_files(tmp_path):
    subprocess.run(
        [str(ROOT / "tools" / "real-data" / "remake.sh"), str(tmp_path)],
        check=True,
        env={**os.environ, "PYTHON": sys.executable},
    )
    made = sorted(p.name for p in tmp_path.glob("*.gz"))
    assert made == sorted(sums(DATA / "SHA256SUMS"))
    for name in made:
        assert (tmp_path / name).read_bytes() == (DATA / name).read_bytes(), name
