"""The residual surrogate: an ensemble of small torch MLPs, scikit-learn style.

``ResidualSurrogate(...)`` stores hyper-parameters only; ``fit(X, y)`` trains ``n_members``
networks (seeded, early stopping on a held-out block of the training samples) and returns self;
``predict(X)`` returns the ensemble mean; ``predict_dist(X)`` the mean and a standard deviation
that adds the ensemble spread (epistemic) to the validation residual scatter (aleatoric).
``save``/``load`` keep weights, scalers, hyper-parameters and the package version.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np

from .features import SurrogateError

__all__ = ["ResidualSurrogate", "ExtrapolationWarning", "FORMAT"]

#: the file format: a torch file of tensors and plain Python values only, read with
#: ``weights_only=True`` (no pickled objects, so loading a file cannot run code); files of the same
#: format load across ubet releases
FORMAT = "ubet-residual-surrogate/2"


class ExtrapolationWarning(UserWarning):
    """The surrogate is asked to predict outside the inputs it was trained on."""


def _torch():
    import torch

    return torch


class ResidualSurrogate:
    def __init__(self, hidden=(64, 64), n_members=5, learning_rate=3e-3, weight_decay=1e-4,
                 max_epochs=3000, patience=150, validation_fraction=0.2, random_state=0,
                 progress=False):
        self.hidden = tuple(hidden)
        self.n_members = n_members
        self.learning_rate = learning_rate
        self.weight_decay = weight_decay
        self.max_epochs = max_epochs
        self.patience = patience
        self.validation_fraction = validation_fraction
        self.random_state = random_state
        self.progress = progress

    # -- scikit-learn protocol
    def get_params(self, deep=True):
        return {k: getattr(self, k) for k in ("hidden", "n_members", "learning_rate",
                                               "weight_decay", "max_epochs", "patience",
                                               "validation_fraction", "random_state",
                                               "progress")}

    def _net(self, n_in, n_out):
        torch = _torch()
        layers, width = [], n_in
        for h in self.hidden:
            layers += [torch.nn.Linear(width, h), torch.nn.SiLU()]
            width = h
        layers.append(torch.nn.Linear(width, n_out))
        return torch.nn.Sequential(*layers).double()

    def fit(self, X, y, groups=None):
        """Train on inputs X (n, p) and residuals y (n, k). ``groups`` (n,) labels the case of
        each sample: each member validates on a random time-contiguous block of every group."""
        torch = _torch()
        X, y = self._check(X, y)
        if self.n_members < 1:
            raise SurrogateError(f"n_members must be >= 1, got {self.n_members}")
        groups = np.zeros(len(X), int) if groups is None else np.asarray(groups)
        self.x_mean_, self.x_std_ = X.mean(0), X.std(0) + 1e-12
        self.y_mean_, self.y_std_ = y.mean(0), y.std(0) + 1e-12
        self.x_min_, self.x_max_ = X.min(0), X.max(0)
        Xs = (X - self.x_mean_) / self.x_std_
        ys = (y - self.y_mean_) / self.y_std_
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # small networks: threads cost more than they give
        try:
            self._fit_members(X, y, Xs, ys, groups)
        finally:
            torch.set_num_threads(threads)
        return self

    def _fit_members(self, X, y, Xs, ys, groups):
        torch = _torch()
        from tqdm.auto import tqdm

        self.members_, self.history_ = [], []
        val_resid = []

        for m in tqdm(range(self.n_members), disable=not self.progress, desc="ensemble"):
            seed = self.random_state * 1000 + m
            torch.manual_seed(seed)
            rng = np.random.default_rng(seed)
            val = np.zeros(len(X), bool)
            for g in np.unique(groups):
                idx = np.flatnonzero(groups == g)
                k = max(1, int(round(self.validation_fraction * idx.size)))
                start = rng.integers(0, idx.size)  # a random contiguous block per case
                val[idx[(start + np.arange(k)) % idx.size]] = True
            xt, yt = torch.from_numpy(Xs[~val]), torch.from_numpy(ys[~val])
            xv, yv = torch.from_numpy(Xs[val]), torch.from_numpy(ys[val])
            net = self._net(X.shape[1], y.shape[1])
            opt = torch.optim.Adam(net.parameters(), lr=self.learning_rate,
                                   weight_decay=self.weight_decay)
            best, best_state, wait, hist = np.inf, None, 0, []
            for epoch in range(self.max_epochs):
                opt.zero_grad()
                loss = torch.mean((net(xt) - yt) ** 2)
                loss.backward()
                opt.step()
                with torch.no_grad():
                    v = float(torch.mean((net(xv) - yv) ** 2))
                hist.append((loss.item(), v))
                if v < best - 1e-7:
                    best, wait = v, 0
                    best_state = {k: t.clone() for k, t in net.state_dict().items()}
                else:
                    wait += 1
                    if wait >= self.patience:
                        break
            net.load_state_dict(best_state)
            with torch.no_grad():
                val_resid.append((net(xv).numpy() - ys[val]) * self.y_std_)
            self.members_.append(net)
            self.history_.append(np.array(hist))
        r = np.concatenate(val_resid)
        self.sigma_aleatoric_ = np.sqrt(np.mean(r**2, axis=0))
        self.n_features_in_ = X.shape[1]

    def _check(self, X, y=None):
        X = np.asarray(X, float)
        if X.ndim != 2:
            raise SurrogateError(f"X must be 2-D (samples, features), got shape {X.shape}")
        if hasattr(self, "n_features_in_") and X.shape[1] != self.n_features_in_:
            raise SurrogateError(f"X has {X.shape[1]} features, the surrogate was trained on "
                                 f"{self.n_features_in_}")
        if not np.all(np.isfinite(X)):
            raise SurrogateError("X holds NaN or inf")
        if y is None:
            return X
        y = np.asarray(y, float)
        if y.ndim == 1:
            y = y[:, None]
        if y.shape[0] != X.shape[0]:
            raise SurrogateError(f"X has {X.shape[0]} samples but y has {y.shape[0]}")
        if not np.all(np.isfinite(y)):
            raise SurrogateError("y holds NaN or inf")
        return X, y

    def _members_out(self, X):
        torch = _torch()
        if not hasattr(self, "members_"):
            raise SurrogateError("the surrogate is not fitted; call fit(X, y) or load a file")
        X = self._check(X)
        span = self.x_max_ - self.x_min_
        out = (X < self.x_min_ - 0.1 * span) | (X > self.x_max_ + 0.1 * span)
        if np.any(out):
            j = np.flatnonzero(out.any(0))
            names = getattr(self, "feature_names_", None)
            which = ", ".join(names[k] if names else str(k) for k in j[:5])
            warnings.warn(f"surrogate asked to predict outside its training inputs "
                          f"({out.any(1).mean():.0%} of the samples; features {which}): "
                          "its correction and band there are extrapolations",
                          ExtrapolationWarning, stacklevel=3)
        Xs = torch.from_numpy((X - self.x_mean_) / self.x_std_)
        with torch.no_grad():
            return np.stack([m(Xs).numpy() * self.y_std_ + self.y_mean_ for m in self.members_])

    def predict(self, X):
        return self._members_out(X).mean(0)

    def predict_dist(self, X):
        outs = self._members_out(X)
        return outs.mean(0), np.sqrt(outs.var(0) + self.sigma_aleatoric_**2)

    # -- persistence
    def save(self, path, overwrite=False):
        torch = _torch()
        import ubet

        path = Path(path)
        if path.exists() and not overwrite:
            raise SurrogateError(f"{path} exists; pass overwrite=True (--overwrite)")
        payload = {
            "format": FORMAT, "ubet_version": ubet.__version__, "params": self.get_params(),
            "state": [m.state_dict() for m in self.members_],
            "arrays": {k: torch.from_numpy(np.array(getattr(self, k), dtype=float))
                       for k in ("x_mean_", "x_std_", "y_mean_", "y_std_", "x_min_", "x_max_",
                                 "sigma_aleatoric_")},
            "n_features_in": self.n_features_in_, "n_outputs": int(self.y_mean_.size),
            "feature_names": _plain(getattr(self, "feature_names_", None)),
            "channels": _plain(getattr(self, "channels_", None)),
        }
        buf = io.BytesIO()
        torch.save(payload, buf)
        from ubet.io import atomic_path

        with atomic_path(path) as tmp:
            tmp.write_bytes(buf.getvalue())
        return path

    @classmethod
    def load(cls, path):
        torch = _torch()

        path = Path(path)
        if not path.is_file():
            raise SurrogateError(f"surrogate file {path} does not exist")
        try:
            payload = torch.load(io.BytesIO(path.read_bytes()), weights_only=True)
        except Exception as err:  # noqa: BLE001 - any unpickling failure means a bad file
            raise SurrogateError(f"{path} is not a readable surrogate file (torch.load: "
                                 f"{type(err).__name__}); give a .pt that `ubet surrogate "
                                 "train` wrote") from None
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise SurrogateError(f"{path} is not a {FORMAT} file")
        try:
            return cls._from_payload(payload)
        except SurrogateError as err:
            raise SurrogateError(f"{path}: a {FORMAT} file with broken content: {err}") from None
        except (KeyError, IndexError, TypeError, ValueError, AttributeError,
                RuntimeError) as err:
            # a missing entry, a wrong type, a size mismatch in load_state_dict
            what = f"no entry {err}" if isinstance(err, KeyError) else " ".join(
                str(err).split())[:200]
            raise SurrogateError(f"{path}: a {FORMAT} file with broken content ({what})"
                                 ) from None

    @classmethod
    def _from_payload(cls, payload):
        params = payload["params"]
        if not isinstance(params, dict):
            raise SurrogateError("params is not a table")
        self = cls(**params)
        n_in, n_out = payload["n_features_in"], payload["n_outputs"]
        for name, v in (("n_features_in", n_in), ("n_outputs", n_out)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise SurrogateError(f"{name} must be a whole number >= 1, got {v!r}")
        arrays = payload["arrays"]
        if not isinstance(arrays, dict):
            raise SurrogateError("arrays is not a table")
        for k in ("x_mean_", "x_std_", "x_min_", "x_max_", "y_mean_", "y_std_",
                  "sigma_aleatoric_"):
            v = arrays[k]
            v = np.asarray(v.numpy() if hasattr(v, "numpy") else v, dtype=float)
            n = n_in if k.startswith("x") else n_out
            if v.shape != (n,):
                raise SurrogateError(f"the scalers have {v.size} {'inputs' if n == n_in else 'outputs'}"
                                     f" ({k}), the networks {n}")
            if not np.all(np.isfinite(v)):
                raise SurrogateError(f"{k} holds NaN or inf")
            if k in ("x_std_", "y_std_") and np.any(v <= 0) or np.any(v < 0):
                raise SurrogateError(f"{k} must be > 0" if k != "sigma_aleatoric_"
                                     else f"{k} must be >= 0")
            setattr(self, k, v)
        self.written_by_ = payload.get("ubet_version")
        self.n_features_in_ = n_in
        self.feature_names_ = payload["feature_names"]
        self.channels_ = payload["channels"]
        states = payload["state"]
        if not isinstance(states, list) or not states:
            raise SurrogateError("it holds no networks (an ensemble needs at least one)")
        self.members_ = []
        for state in states:
            net = self._net(self.n_features_in_, n_out)
            net.load_state_dict(state)
            net.eval()
            self.members_.append(net)
        return self


def _plain(v):
    """Names as a plain list of str (or None), storable without pickling."""
    return None if v is None else [str(x) for x in v]
