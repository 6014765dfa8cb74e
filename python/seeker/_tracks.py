"""Tracks: frames × agents of tracked state, as numpy views over the TrackFrame records the
pipeline's tracker publishes and its recordings hold. Nothing is copied to look at them."""

from __future__ import annotations

import os
from typing import Iterable, Optional, Sequence

import numpy as np

from . import _seeker

_LAYOUT = _seeker.layout()
FRAME_BYTES: int = _LAYOUT["frame_bytes"]
MAX_AGENTS: int = _LAYOUT["max_agents"]
#: The label of a frame in which nobody holds the role.
LABEL_NONE: int = _LAYOUT["label_none"]
#: The label of a frame whose truth is not known (not scored, refused by training).
LABEL_UNKNOWN: int = _LAYOUT["label_unknown"]

#: The per-agent fields of :attr:`Tracks.tracks`, in order: millimetres, radians, per second;
#: the last three are the tracker's uncertainty (mm, rad, mm/s).
TRACK_FIELDS = ("x", "y", "theta", "vx", "vy", "omega", "sigma_xy", "sigma_theta", "sigma_v")
#: The fields of :attr:`Tracks.ball`: millimetres and millimetres per second.
BALL_FIELDS = ("x", "y", "z", "vx", "vy", "sigma_xy")

_ACTIVITY_LAYOUT = _seeker.activity_layout()
ACTIVITY_FRAME_BYTES: int = _ACTIVITY_LAYOUT["frame_bytes"]


class Tracks:
    """A sequence of TrackFrames: `len(tracks)` frames of up to :attr:`agents` agents.

    Made by :func:`read` and :func:`simulate`; the arrays are read-only views over its bytes.
    """

    __slots__ = ("_raw", "metadata", "_activities")

    def __init__(self, raw: bytes, metadata: Optional[dict] = None, activities: Optional[bytes] = None):
        if not isinstance(raw, bytes):
            raise TypeError(f"Tracks takes the bytes of TrackFrame records, found {type(raw).__name__}")
        if len(raw) % FRAME_BYTES:
            raise ValueError(
                f"{len(raw)} bytes is not a whole number of {FRAME_BYTES}-byte TrackFrame records"
            )
        self._raw = raw
        self.metadata = dict(metadata or {})
        if activities is not None and len(activities) != len(self) * ACTIVITY_FRAME_BYTES:
            raise ValueError(
                f"{len(activities)} bytes of activities for {len(self)} frames: expected one "
                f"{ACTIVITY_FRAME_BYTES}-byte ActivityFrame record per frame"
            )
        self._activities = activities

    # -- views -------------------------------------------------------------------------------
    def _view(self, offset: int, dtype, tail_shape=(), tail_strides=()) -> np.ndarray:
        return np.ndarray(
            shape=(len(self), *tail_shape),
            dtype=dtype,
            buffer=self._raw,
            offset=offset,
            strides=(FRAME_BYTES, *tail_strides),
        )

    def _agent_view(self, field: str, dtype, tail_shape=(), tail_strides=()) -> np.ndarray:
        if len(self) == 0:
            return np.zeros((0, self.agents, *tail_shape), dtype=dtype)
        return self._view(
            _LAYOUT["agents"] + _LAYOUT[field],
            dtype,
            (self.agents, *tail_shape),
            (_LAYOUT["agent_bytes"], *tail_strides),
        )

    def __len__(self) -> int:
        return len(self._raw) // FRAME_BYTES

    @property
    def raw(self) -> bytes:
        """The TrackFrame records, as the pipeline's bus and recordings carry them."""
        return self._raw

    @property
    def times(self) -> np.ndarray:
        """Each frame's capture time on the vision clock, seconds (float64)."""
        return self._view(_LAYOUT["t_frame"], np.float64)

    @property
    def labels(self) -> np.ndarray:
        """Each frame's label (uint8): the slot that holds the role, :data:`LABEL_NONE` or
        :data:`LABEL_UNKNOWN`."""
        return self._view(_LAYOUT["truth_label"], np.uint8)

    @property
    def seq(self) -> np.ndarray:
        """The source's frame counter (uint64)."""
        return self._view(_LAYOUT["seq"], np.uint64)

    @property
    def num_agents(self) -> np.ndarray:
        """Slots in use in each frame (uint32)."""
        return self._view(_LAYOUT["num_agents"], np.uint32)

    @property
    def agents(self) -> int:
        """The widest frame's slots: the second axis of :attr:`tracks`."""
        return int(self.num_agents.max()) if len(self) else 0

    @property
    def tracks(self) -> np.ndarray:
        """frames × agents × :data:`TRACK_FIELDS` (float32). An absent agent's row is
        meaningless: see :attr:`present`."""
        return self._agent_view("agent_x", np.float32, (len(TRACK_FIELDS),), (4,))

    @property
    def status(self) -> np.ndarray:
        """frames × agents (uint8): 0 untracked (absent), 1 updated, 2 coasting."""
        return self._agent_view("agent_status", np.uint8)

    @property
    def present(self) -> np.ndarray:
        """frames × agents (bool): the slot holds an agent in that frame."""
        present = self.status != _LAYOUT["untracked"]
        # A frame with fewer slots in use than the widest: the rest are absent.
        present &= np.arange(self.agents)[None, :] < self.num_agents[:, None]
        return present

    @property
    def team(self) -> np.ndarray:
        """frames × agents (uint8)."""
        return self._agent_view("agent_team", np.uint8)

    @property
    def robot_id(self) -> np.ndarray:
        """frames × agents (uint8)."""
        return self._agent_view("agent_robot_id", np.uint8)

    @property
    def ball(self) -> np.ndarray:
        """frames × :data:`BALL_FIELDS` (float32); see :attr:`ball_present`."""
        return self._view(_LAYOUT["ball"] + _LAYOUT["ball_x"], np.float32, (len(BALL_FIELDS),), (4,))

    @property
    def ball_present(self) -> np.ndarray:
        return self._view(_LAYOUT["ball"] + _LAYOUT["ball_status"], np.uint8) != _LAYOUT["untracked"]

    # -- per-agent activities ----------------------------------------------------------------
    @property
    def has_activities(self) -> bool:
        """Whether every agent's activity is known per frame (a soccer game's tracks)."""
        return self._activities is not None

    @property
    def activity_classes(self) -> list:
        """The activity classes' names, in the order of their values in :attr:`activities`."""
        names = self.metadata.get("activity_classes", "")
        return names.split(",") if names else []

    def _activity_view(self, field: str) -> np.ndarray:
        if self._activities is None:
            raise ValueError(
                "these tracks carry no per-agent activities (from seeker.simulate(world=\"soccer\"))"
            )
        view = np.ndarray(
            shape=(len(self), self.agents),
            dtype=np.uint8,
            buffer=self._activities,
            offset=_ACTIVITY_LAYOUT[field],
            strides=(ACTIVITY_FRAME_BYTES, 1),
        )
        # 254 (none) and 255 (unknown) both read as -1: no class, no target.
        out = view.astype(np.int16)
        out[view >= LABEL_NONE] = -1
        return out

    @property
    def activities(self) -> np.ndarray:
        """frames × agents (int16): each agent's class (an index into :attr:`activity_classes`),
        -1 where unknown."""
        return self._activity_view("activity")

    @property
    def targets(self) -> np.ndarray:
        """frames × agents (int16): the slot an agent's activity concerns (whom it marks, to whom
        it passes), -1 where it has none."""
        return self._activity_view("target")

    # -- slicing and labels ------------------------------------------------------------------
    def __getitem__(self, index) -> "Tracks":
        if not isinstance(index, slice):
            raise TypeError("Tracks are sliced by frames, tracks[a:b]; for arrays use .tracks, .times, …")
        start, stop, step = index.indices(len(self))
        if step != 1:
            raise ValueError("Tracks take contiguous slices only (a step of 1)")
        activities = None
        if self._activities is not None:
            activities = self._activities[start * ACTIVITY_FRAME_BYTES : max(start, stop) * ACTIVITY_FRAME_BYTES]
        return Tracks(self._raw[start * FRAME_BYTES : max(start, stop) * FRAME_BYTES], self.metadata, activities)

    def split(self, lengths: Sequence[int]) -> list:
        """Consecutive sequences of these lengths, which must sum to len(self)."""
        lengths = [int(n) for n in np.asarray(lengths).ravel()]
        if any(n <= 0 for n in lengths):
            raise ValueError(f"lengths must be positive frame counts, found {min(lengths)}")
        if sum(lengths) != len(self):
            raise ValueError(f"lengths sum to {sum(lengths)} frames, the tracks have {len(self)}")
        out, start = [], 0
        for n in lengths:
            out.append(self[start : start + n])
            start += n
        return out

    def with_labels(self, labels) -> "Tracks":
        """A copy whose frames carry `labels` (one per frame: a slot, LABEL_NONE or LABEL_UNKNOWN)."""
        y = np.asarray(labels)
        if y.ndim != 1 or len(y) != len(self):
            raise ValueError(f"expected {len(self)} labels, one per frame, found shape {y.shape}")
        if not np.issubdtype(y.dtype, np.integer):
            raise ValueError(f"labels must be integers (slots), found dtype {y.dtype}")
        if len(y) and (y.min() < 0 or y.max() > 255):
            raise ValueError(f"labels must be slots 0..{MAX_AGENTS - 1}, LABEL_NONE or LABEL_UNKNOWN, found {y.min()}..{y.max()}")
        raw = bytearray(self._raw)
        view = np.ndarray((len(self),), np.uint8, raw, _LAYOUT["truth_label"], (FRAME_BYTES,))
        view[:] = y
        return Tracks(bytes(raw), self.metadata, self._activities)

    def to_pandas(self):
        """One row per frame and present agent: frame, t, label, agent, team, robot_id and the
        :data:`TRACK_FIELDS`. Needs pandas."""
        import pandas as pd

        frame, agent = np.nonzero(self.present)
        columns = {
            "frame": frame,
            "t": self.times[frame],
            "label": self.labels[frame],
            "agent": agent,
            "team": self.team[frame, agent],
            "robot_id": self.robot_id[frame, agent],
        }
        values = self.tracks[frame, agent]
        for k, name in enumerate(TRACK_FIELDS):
            columns[name] = values[:, k]
        return pd.DataFrame(columns)

    def __repr__(self) -> str:
        return f"Tracks({len(self)} frames, {self.agents} agents)"


def read(path: "os.PathLike | str", robots: int = 3) -> Tracks:
    """The tracks, labels and metadata of a recording (MCAP from `seeker dataset`,
    `seeker import` or the live recorder), or of a league log (`SSL_LOG_FILE`, plain or
    gzipped), whose camera frames go through the EKF as the pipeline's replay of it does:
    blue robots 0..`robots` in the first slots, then every other robot as it appears.
    A log's frames are unlabelled (LABEL_UNKNOWN)."""
    raw, metadata = _seeker.read(os.fspath(path), int(robots))
    return Tracks(raw, metadata)


#: The columns of a tracks table, and of a labels table, for :func:`import_tracks`.
TRACK_COLUMNS = ("t_s", "team", "agent_id", "x", "y")
VELOCITY_COLUMNS = ("vx", "vy")
LABEL_COLUMNS = ("t_s", "label")


def import_tracks(tracks, units: str, labels=None, classes: Optional[Sequence[str]] = None) -> Tracks:
    """Another system's tracks (a lab's motion capture, a sports provider's tracking) as
    labelled :class:`Tracks`, as `seeker import --format tracks` makes them: the same reader,
    the same checks and messages, the same frames.

    `tracks`: a CSV file (plain or gzipped), or a table (a pandas DataFrame or a mapping of
    equal-length columns) with one row per agent and frame: ``t_s`` (seconds), ``team`` (any
    word; ``ball`` for the ball, whose ``agent_id`` is empty), ``agent_id``, ``x``, ``y`` in
    `units` ("m" or "mm"), and optionally ``vx``, ``vy`` (NaN or empty: worked out from the frame
    before). The rows of one ``t_s`` make one frame; an agent without a row is absent from it.

    `labels`: per frame, who or what holds the role: a file or table of ``t_s`` and ``label``
    (``team:agent_id``, a class name, ``none``, or empty/None for unknown); `classes` orders the
    class names (default: sorted).

    A table is read as the CSV it would be, so an error's "line N" is the table's row N − 2
    (line 1 is the header)."""
    units = str(units)
    if classes is not None:
        classes = [str(c) for c in classes]
    raw, metadata = _seeker.import_tracks(
        _table_csv(tracks, TRACK_COLUMNS, VELOCITY_COLUMNS, "tracks"),
        units,
        None if labels is None else _table_csv(labels, LABEL_COLUMNS, (), "labels"),
        classes,
    )
    return Tracks(raw, metadata)


def _table_csv(table, required, optional, what):
    """A path as it is (the reader opens it), or a table as the bytes of its CSV. Floats are
    written as Python's repr, the shortest text that reads back as the same double."""
    if isinstance(table, (str, bytes, os.PathLike)):
        return os.fspath(table) if not isinstance(table, bytes) else table
    if hasattr(table, "columns") and hasattr(table, "__getitem__"):
        names = [str(c) for c in table.columns]
    elif isinstance(table, dict):
        names = [str(c) for c in table]
    else:
        raise TypeError(
            f"{what}: expected a CSV file's path, a pandas DataFrame or a mapping of columns, "
            f"found {type(table).__name__}"
        )
    with_optional = [*required, *optional]
    if sorted(names) not in (sorted(required), sorted(with_optional)):
        expected = ", ".join(required)
        if optional:
            expected += f" (and optionally {', '.join(optional)})"
        raise ValueError(f"{what}: expected the columns {expected}, found {', '.join(names)}")
    columns = [c for c in with_optional if c in names]
    cells = [_cells(np.asarray(table[c]), f"{what}: column {c}", c == "agent_id") for c in columns]
    lengths = {len(c) for c in cells}
    if len(lengths) > 1:
        raise ValueError(f"{what}: the columns have different lengths {sorted(lengths)}")
    lines = [",".join(columns)]
    lines.extend(",".join(row) for row in zip(*cells))
    return ("\n".join(lines) + "\n").encode()


def _cells(column: np.ndarray, what: str, is_id: bool) -> list:
    if column.ndim != 1:
        raise ValueError(f"{what}: expected one value per row, found shape {column.shape}")
    if is_id and column.dtype.kind == "f":
        # pandas makes an integer column float where a cell is missing (the ball's agent_id):
        # 7.0 is the agent 7, as its labels name it.
        return ["" if v != v else str(int(v)) if v.is_integer() else repr(v) for v in column.tolist()]
    if column.dtype.kind == "f":
        return ["" if v != v else repr(v) for v in column.astype(np.float64).tolist()]
    if column.dtype.kind in "iub":
        return [str(int(v)) for v in column.tolist()]
    # Strings and objects: None and NaN are empty cells (the ball's agent_id, an unknown label).
    return ["" if v is None or (isinstance(v, float) and v != v) else str(v) for v in column.tolist()]


def simulate(
    source: Optional[str] = None,
    seed: int = 1,
    seconds: float = 600.0,
    robots: Optional[int] = None,
    world: str = "tag",
    division: str = "b",
) -> Tracks:
    """A simulated game, as `seeker dataset` makes it. `world` "tag" (the paper's game, of
    `robots` robots, 3 by default): `source` "sim" (ideal observations) or "vision" (cameras and
    the EKF, the default).
    `world` "soccer": a robot-soccer game of `division` "b" (6 against 6) or "a" (11 against
    11), `source` "sim" (the true states, the default) or "vision" (the cameras, the EKF and
    the ball filter), whose tracks carry every robot's :attr:`Tracks.activities` and
    :attr:`Tracks.targets`; the frame's label is the ball's holder."""
    if world == "soccer":
        if robots is not None:
            raise ValueError(f"robots={robots} is the tag game's: a soccer game's division sets its robots")
        source = "sim" if source is None else str(source)
        raw, activities, metadata = _seeker.simulate_soccer(str(division), source, int(seed), float(seconds))
        return Tracks(raw, metadata, activities)
    if world != "tag":
        raise ValueError(f"unknown world {world!r}: expected \"tag\" or \"soccer\"")
    source = "vision" if source is None else source
    robots = 3 if robots is None else robots
    raw, metadata = _seeker.simulate(source, int(seed), float(seconds), int(robots))
    return Tracks(raw, metadata)


def features(tracks: Tracks, catalog: str = "full", as_frame: bool = False):
    """The observation functions' values on every frame (the feature server's): an array of
    frames × functions and the functions' names, or a pandas DataFrame with `as_frame`.
    The constant (intercept) function is left out. `catalog`: "full", "state_only" or "extended"."""
    if not isinstance(tracks, Tracks):
        raise TypeError(f"features takes seeker.Tracks, found {type(tracks).__name__}")
    values, names = _seeker.features(tracks.raw, catalog)
    array = np.frombuffer(values, dtype=np.float64).reshape(len(tracks), len(names))
    if as_frame:
        import pandas as pd

        return pd.DataFrame(array, columns=names)
    return array, names


def _as_sequences(X, y=None, lengths=None) -> list:
    """X as a list of Tracks: one Tracks, cut by `lengths`, or a list of them; with `y`, the
    labels in place of theirs."""
    if isinstance(X, Tracks):
        sequences = [X]
        if y is not None:
            sequences = [X.with_labels(y)]
        if lengths is not None:
            sequences = sequences[0].split(lengths)
        return sequences
    if isinstance(X, (list, tuple)) and X and all(isinstance(x, Tracks) for x in X):
        if lengths is not None:
            raise ValueError("lengths cuts one Tracks into sequences; X is already a list of them")
        if y is None:
            return list(X)
        if len(y) != len(X):
            raise ValueError(f"y has {len(y)} label sequences, X has {len(X)} sequences")
        return [x.with_labels(labels) for x, labels in zip(X, y)]
    found = type(X).__name__
    if isinstance(X, np.ndarray):
        found = f"an array of shape {X.shape}"
    raise TypeError(
        "X must be seeker.Tracks (from seeker.read or seeker.simulate) or a non-empty list of "
        f"them, found {found}"
    )


def _concatenate(parts: Iterable[np.ndarray]) -> np.ndarray:
    parts = list(parts)
    return np.concatenate(parts) if parts else np.zeros(0)
