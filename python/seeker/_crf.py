"""The CRF the sklearn way: `seeker.CRF(...).fit(X, y).predict(X)`, the warm-started path,
and the CLI's model files. Training and decoding are the CLI's own code (`seeker train`,
`seeker eval`, `seeker path`), reached through the extension."""

from __future__ import annotations

import inspect
import json
import os
from typing import Optional

import numpy as np

from . import _seeker
from ._tracks import LABEL_UNKNOWN, Tracks, _as_sequences

try:  # sklearn's base and error where it is installed; the same conventions without it
    from sklearn.base import BaseEstimator as _Base
    from sklearn.exceptions import NotFittedError
except ImportError:  # pragma: no cover - exercised where sklearn is absent

    class NotFittedError(ValueError, AttributeError):
        """The estimator is used before `fit`."""

    class _Base:
        @classmethod
        def _get_param_names(cls):
            sig = inspect.signature(cls.__init__)
            return sorted(p for p in sig.parameters if p != "self")

        def get_params(self, deep=True):
            return {name: getattr(self, name) for name in self._get_param_names()}

        def set_params(self, **params):
            valid = self._get_param_names()
            for name, value in params.items():
                if name not in valid:
                    raise ValueError(f"invalid parameter {name!r} for {type(self).__name__}: expected one of {valid}")
                setattr(self, name, value)
            return self


_PENALTIES = ("l1", "l2", "group-l1", "none")
_OBJECTIVES = ("joint", "filter")


def _penalty_name(penalty: str) -> str:
    if penalty not in _PENALTIES:
        raise ValueError(f"unknown penalty {penalty!r}: expected one of {', '.join(_PENALTIES)}")
    return penalty.replace("-", "_")


class CRF(_Base):
    """A linear-chain CRF over which agent holds the role, trained as `seeker train` trains.

    Parameters
    ----------
    model : "paper" or "agent"
        The paper's parametrization (a weight vector per label: three robots), or the agent
        model (one weight vector tied across agents, so one model labels a game of any size;
        the live pipeline's default).
    penalty : "l1", "l2", "group-l1" or "none"
        ℓ1 is the paper's feature selection; group-ℓ1 keeps or drops an observation function whole.
    C : float
        The inverse of the penalty's strength, as in sklearn: λ = 1 / C on the summed
        negative log-likelihood. Ignored for "none".
    objective : "joint" or "filter"
        The CRF's joint likelihood (right for Viterbi) or the causal filter's (right for the
        live classifier).
    catalog : None, or for the paper's model "full", "state_only" or "extended", for the
        agent model "tag", "team" or "holder"
        The paper model's features: the paper's 1,173, the state-only set CRFsuite can express,
        or the paper's with the causal functions of the track history. The agent model's task:
        tag's "it", a ball game's team in possession, or its ball holder. None: "full", "tag".
    decoder : None, "viterbi", "filter" or "lag:N"
        How `predict` labels: None picks what the objective trains for (joint: Viterbi,
        filter: the filter).
    optimizer : "pcg" or "owlqn"
        The ℓ1 optimizer: the paper's projected conjugate gradient, or OWL-QN.
    sequence_length : int
        Frames per training chain: each sequence is cut into chains this long.
    tol : float
        Stop when the objective falls by less than this fraction over 10 iterations.
    max_iter : int
    """

    def __init__(
        self,
        model: str = "paper",
        penalty: str = "l1",
        C: float = 1.0,
        objective: str = "joint",
        catalog: Optional[str] = None,
        decoder: Optional[str] = None,
        optimizer: str = "pcg",
        sequence_length: int = 1000,
        tol: float = 1e-5,
        max_iter: int = 5000,
    ):
        self.model = model
        self.penalty = penalty
        self.C = C
        self.objective = objective
        self.catalog = catalog
        self.decoder = decoder
        self.optimizer = optimizer
        self.sequence_length = sequence_length
        self.tol = tol
        self.max_iter = max_iter

    # -- training ----------------------------------------------------------------------------
    def _lambda(self) -> float:
        if self.penalty == "none":
            return 0.0
        C = float(self.C)
        if not (np.isfinite(C) and C > 0):
            raise ValueError(f"C must be a positive finite number (λ = 1/C), found {self.C!r}")
        return 1.0 / C

    def fit(self, X, y=None, lengths=None):
        """Trains on X: seeker.Tracks (cut into sequences by `lengths`) or a list of Tracks,
        each its own sequence. `y` replaces the tracks' labels (one per frame, or one array per
        sequence). Returns self."""
        if self.objective not in _OBJECTIVES:
            raise ValueError(f"unknown objective {self.objective!r}: expected joint or filter")
        sequences = _as_sequences(X, y, lengths)
        raw = [s.raw for s in sequences]
        if self.model == "paper":
            model, report = _seeker.fit(
                raw,
                self.catalog or "full",
                _penalty_name(self.penalty),
                self._lambda(),
                self.objective,
                self.optimizer,
                int(self.sequence_length),
                float(self.tol),
                int(self.max_iter),
            )
        elif self.model == "agent":
            model, report = _seeker.fit_agent(
                raw,
                self.catalog or "tag",
                _penalty_name(self.penalty),
                self._lambda(),
                self.objective,
                int(self.sequence_length),
                float(self.tol),
                int(self.max_iter),
            )
        else:
            raise ValueError(f"unknown model {self.model!r}: expected paper or agent")
        self._set_model(model)
        self.fit_report_ = json.loads(report)
        return self

    def _set_model(self, model: bytes) -> None:
        self.model_ = model
        info = json.loads(_seeker.describe(model))
        self.coef_ = np.asarray(info["weights"], dtype=np.float64)
        self.feature_names_ = info.get("feature_names")
        self.n_active_ = int(info["active_features"])
        self.training_ = info["training"]
        self.lambda_ = float(info["training"]["lambda"])

    def _check_fitted(self) -> bytes:
        model = getattr(self, "model_", None)
        if model is None:
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet: call fit, or seeker.load a model file"
            )
        return model

    # -- decoding ----------------------------------------------------------------------------
    def _decoder(self, decoder: Optional[str]) -> str:
        if decoder is not None:
            return decoder
        if self.decoder is not None:
            return self.decoder
        return "filter" if self.objective == "filter" else "viterbi"

    def decode(self, X, decoder: Optional[str] = None, lengths=None):
        """Labels for each frame: "viterbi" (offline, the whole sequence), "filter" (what the
        live classifier says) or "lag:N" (the live answer N frames late). One array for a
        Tracks (each of its `lengths` decoded on its own), a list for a list."""
        model = self._check_fitted()
        decoder = self._decoder(decoder)
        sequences = _as_sequences(X, None, lengths)
        out = [np.frombuffer(_seeker.decode(model, s.raw, decoder), dtype=np.uint8) for s in sequences]
        return out if isinstance(X, (list, tuple)) else np.concatenate(out)

    def predict(self, X, lengths=None):
        """Labels by the estimator's decoder (see `decode`)."""
        return self.decode(X, None, lengths)

    def predict_marginals(self, X, decoder: Optional[str] = None, lengths=None):
        """frames × labels probabilities: forward–backward's P(yₜ | whole sequence) for
        "viterbi", the filter's P(yₜ | past) for "filter", P(yₜ | past and N ahead) for "lag:N".
        The paper model has 3 labels; the agent model one per slot (0 where a slot is absent),
        so sequences of different widths are padded with zeros to the widest."""
        model = self._check_fitted()
        decoder = self._decoder(decoder)
        sequences = _as_sequences(X, None, lengths)
        out = []
        for s in sequences:
            values, width = _seeker.marginals(model, s.raw, decoder)
            out.append(np.frombuffer(values, dtype=np.float64).reshape(len(s), width))
        if isinstance(X, (list, tuple)):
            return out
        widest = max(p.shape[1] for p in out)
        return np.concatenate([np.pad(p, ((0, 0), (0, widest - p.shape[1]))) for p in out])

    def score(self, X, y=None, lengths=None):
        """Accuracy on the labelled frames (the share `predict` gets right)."""
        truth = np.concatenate([s.labels for s in _as_sequences(X, y, lengths)])
        predicted = self.predict(X, lengths)
        if isinstance(predicted, list):
            predicted = np.concatenate(predicted)
        scored = truth != LABEL_UNKNOWN
        if not scored.any():
            raise ValueError("no frame has a label to score against")
        return float(np.mean(predicted[scored] == truth[scored]))

    # -- files -------------------------------------------------------------------------------
    def save(self, path) -> None:
        """Writes the CLI's model file: `seeker eval --model`, the live classifier and
        `seeker.load` read it."""
        _seeker.save(self._check_fitted(), os.fspath(path))


def load(path) -> CRF:
    """A model file (from `seeker train`, `seeker path` or `CRF.save`; the paper's model or
    the agent model) as a fitted CRF, its parameters as it was trained."""
    model = _seeker.load(os.fspath(path))
    info = json.loads(_seeker.describe(model))
    training = info["training"]
    penalty = {"group_l1": "group-l1", "cost_group_l1": "group-l1"}.get(training["regularizer"], training["regularizer"])
    lam = float(training["lambda"])
    crf = CRF(
        model=info["kind"],
        penalty=penalty if penalty in _PENALTIES else "l1",
        C=(1.0 / lam) if lam > 0 else 1.0,
        objective=training.get("likelihood") or "joint",
        catalog=info["catalog"],
        sequence_length=int(training.get("sequence_length") or 1000),
    )
    crf._set_model(model)
    return crf


class Path:
    """A warm-started regularization path, as glmnet gives it: one entry per λ, largest first.

    Attributes: `lambdas`, `coef` (steps × features), `active`, `holdout_error`, `nll`,
    `objective`, `seconds`, `lambda_max`, `best` (the index of λ*), `model` (a CRF at λ*),
    `steps` (every step's record)."""

    def __init__(self, raw: dict, model: CRF):
        steps = raw["steps"]
        features = len(model.coef_)
        self.steps = steps
        self.lambda_max = float(raw["lambda_max"])
        self.best = int(raw["best"])
        self.seconds = float(raw["seconds"])
        self.live_features = int(raw["live_features"])
        self.lambdas = np.array([s["lambda"] for s in steps], dtype=np.float64)
        self.active = np.array([s["active"] for s in steps], dtype=np.int64)
        self.holdout_error = np.array([s["holdout_error"] for s in steps], dtype=np.float64)
        self.nll = np.array([s["nll"] for s in steps], dtype=np.float64)
        self.objective = np.array([s["objective"] for s in steps], dtype=np.float64)
        self.coef = np.zeros((len(steps), features), dtype=np.float64)
        for k, s in enumerate(steps):
            for j, w in s["weights"]:
                self.coef[k, j] = w
        self.model = model

    def __len__(self) -> int:
        return len(self.steps)

    def __repr__(self) -> str:
        return (
            f"Path({len(self)} steps, λ_max {self.lambda_max:.4g}, λ* {self.lambdas[self.best]:.4g} "
            f"with {self.active[self.best]} features, hold-out error {self.holdout_error[self.best]:.4f})"
        )


def path(
    X,
    X_holdout,
    y=None,
    y_holdout=None,
    penalty: str = "l1",
    objective: str = "joint",
    catalog: str = "full",
    select_by: Optional[str] = None,
    max_steps: int = 150,
    ratio: float = 0.9,
    target_active: float = 0.95,
    patience: Optional[int] = None,
    optimizer: str = "pcg",
    sequence_length: int = 1000,
) -> Path:
    """The whole warm-started path on X, λ* by the hold-out error on X_holdout (`seeker path`).

    λ starts at λ_max (no feature active) and falls by `ratio` per step, each fit starting from
    the last, until `target_active` of the live features are active or `max_steps`. `select_by`
    is the decoder whose hold-out error picks λ* (default: the objective's)."""
    if penalty not in ("l1", "group-l1", "cost-group-l1"):
        raise ValueError(f"unknown path penalty {penalty!r}: expected l1, group-l1 or cost-group-l1")
    train = _as_sequences(X, y)
    holdout = _as_sequences(X_holdout, y_holdout)
    model, raw = _seeker.path(
        [s.raw for s in train],
        [s.raw for s in holdout],
        catalog,
        penalty.replace("-", "_"),
        objective,
        select_by,
        int(sequence_length),
        int(max_steps),
        float(ratio),
        float(target_active),
        None if patience is None else int(patience),
        optimizer,
    )
    best = CRF(
        penalty="l1" if penalty == "l1" else "group-l1",
        objective=objective,
        catalog=catalog,
        decoder=select_by,
        optimizer=optimizer,
        sequence_length=sequence_length,
    )
    best._set_model(model)
    best.C = 1.0 / best.lambda_ if best.lambda_ > 0 else best.C
    return Path(json.loads(raw), best)
