"""Seeker from Python: real-time activity recognition with ℓ1-regularized linear-chain CRFs.

- :func:`read`, :func:`simulate` and :func:`import_tracks` (your own tracks and labels) give
  :class:`Tracks`, numpy views over the pipeline's
  TrackFrames; :func:`features` the feature server's observation values.
- :class:`CRF` trains and decodes the sklearn way; :func:`path` walks the warm-started ℓ1
  path; :meth:`CRF.save` and :func:`load` use the CLI's model files, so a model trained here
  runs in the live classifier (`seeker run --model FILE`), and the reverse.

Everything runs the project's Rust crates, the code the CLI and the live services run.
"""

from ._seeker import __version__
from ._tracks import (
    BALL_FIELDS,
    FRAME_BYTES,
    LABEL_NONE,
    LABEL_UNKNOWN,
    MAX_AGENTS,
    TRACK_FIELDS,
    Tracks,
    features,
    import_tracks,
    read,
    simulate,
)
from ._crf import CRF, NotFittedError, Path, load, path

__all__ = [
    "BALL_FIELDS",
    "CRF",
    "FRAME_BYTES",
    "LABEL_NONE",
    "LABEL_UNKNOWN",
    "MAX_AGENTS",
    "NotFittedError",
    "Path",
    "TRACK_FIELDS",
    "Tracks",
    "__version__",
    "features",
    "import_tracks",
    "load",
    "path",
    "read",
    "simulate",
]
