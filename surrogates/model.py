"""The residual surrogate: an ensemble of small torch MLPs, scikit-learn style.

``ResidualSurrogate(...)`` stores hyper-parameters only; ``fit(X, y)`` trains ``n_members``
networks (seeded, early stopping on a held-out block of the training samples) and returns self;
``predict(X)`` returns the ensemble mean; ``predict_dist(X)`` the mean and a standard deviation
that adds the ensemble spread (epistemic) to the validation residual scatter (aleatoric).
``save``/``load`` keep weights, scalers, hyper-parameters and the package version in one
``.npz`` file (:data:`FORMAT`): NumPy arrays and a JSON header, no pickle anywhere.

Out of range: :meth:`ResidualSurrogate.ood_distance` is the distance of an input to the nearest
training input (standardised features), in units of the typical distance between one training
run and the others (1 = as far as one known run is from the rest). It widens the band
(``sd * (1 + d)``); :meth:`ResidualSurrogate.set_band` stores a split-conformal scale of that
band measured on held-out runs (``surrogates.train.fit_across_runs``) and the distances
beyond which the correction is tapered off (``d_ok`` .. ``d_max``) and the prediction falls
back to calibrated UBET with its own conformal band. :meth:`ResidualSurrogate.predict_band`
returns all of it.
"""

from __future__ import annotations

import io
import json
import warnings
import zipfile
from pathlib import Path

import numpy as np

from .features import SurrogateError

__all__ = [
    "ResidualSurrogate",
    "ExtrapolationWarning",
    "FORMAT",
    "LEVEL",
    "read_payload",
    "write_payload",
]

#: the file format: an ``.npz`` archive of plain numeric arrays (every network weight, scaler,
#: distance reference and band array) and one JSON header (entry ``header``, UTF-8 bytes: the
#: format, hyper-parameters, names, numbers, and where each array sits), read with
#: ``numpy.load(allow_pickle=False)`` and ``json.loads``: no pickle is ever read, so loading a
#: file cannot run code. The release that wrote a file is recorded, not checked: files of the
#: same format load across ubet releases. Formats /3 and older were torch (pickle) files and
#: are refused
FORMAT = "ubet-residual-surrogate/4"
#: the header's entry in the archive, and the marker of an array in the header
_HEADER, _ARRAY = "header", "$npz"
#: the band's level (two-sided): the 3% and 97% quantiles
LEVEL = 0.94
#: at most this many standardised training inputs are kept for the distance measure
N_REFERENCE = 1500


class ExtrapolationWarning(UserWarning):
    """The surrogate is asked to predict outside the inputs it was trained on."""


def _torch():
    import torch

    return torch


class ResidualSurrogate:
    def __init__(
        self,
        hidden=(64, 64),
        n_members=5,
        learning_rate=3e-3,
        weight_decay=1e-4,
        max_epochs=3000,
        patience=150,
        validation_fraction=0.2,
        random_state=0,
        progress=False,
    ):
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
        return {
            k: getattr(self, k)
            for k in (
                "hidden",
                "n_members",
                "learning_rate",
                "weight_decay",
                "max_epochs",
                "patience",
                "validation_fraction",
                "random_state",
                "progress",
            )
        }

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
        each sample: each member validates on a random time-contiguous block of every group.
        A NaN in y is a missing target (a channel a run does not measure): it is left out of
        the loss, the scalers and the scatter, never read as zero; every output needs some
        finite targets."""
        torch = _torch()
        X, y = self._check(X, y, missing=True)
        if self.n_members < 1:
            raise SurrogateError(f"n_members must be >= 1, got {self.n_members}")
        groups = np.zeros(len(X), int) if groups is None else np.asarray(groups)
        # a feature (nearly) constant in training (a run constant seen at one value) is scaled
        # by a tenth of its value, and one constant at about 0 (hover's advance ratio) by
        # 0.01 (the features are non-dimensional, of order 1), so that another value reads as
        # out of range, not as 1e12 (which made the held-out distances of the band's
        # calibration, and so d_ok, meaningless)
        self.x_mean_ = X.mean(0)
        self.x_std_ = np.maximum(X.std(0), 0.1 * np.maximum(np.abs(self.x_mean_), 0.1)) + 1e-12
        self.y_mean_, self.y_std_ = np.nanmean(y, 0), np.nanstd(y, 0) + 1e-12
        self.x_min_, self.x_max_ = X.min(0), X.max(0)
        Xs = (X - self.x_mean_) / self.x_std_
        ys = (y - self.y_mean_) / self.y_std_
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # small networks: threads cost more than they give
        try:
            self._fit_members(X, y, Xs, ys, groups)
        finally:
            torch.set_num_threads(threads)
        self._fit_distance(Xs, groups)
        return self

    def _fit_distance(self, Xs, groups):
        """Keep (a subsample of) the standardised training inputs and the distance scale: the
        median distance from a training sample to the nearest one at least 0.1 of a wingbeat
        away in phase, in any run (the samples of a run are in time order, draws interleaved):
        1 is how much the inputs change over 0.1 T."""
        rng = np.random.default_rng(self.random_state)
        keep = np.arange(len(Xs))
        if keep.size > N_REFERENCE:
            keep = np.sort(rng.choice(keep, N_REFERENCE, replace=False))
        ref = Xs[keep]
        pos = np.empty(len(Xs))
        for v in np.unique(groups):
            idx = np.flatnonzero(groups == v)
            pos[idx] = np.arange(idx.size) / idx.size
        p = pos[keep]
        gap = np.abs(p[:, None] - p[None, :])
        gap = np.minimum(gap, 1.0 - gap)
        d = _pairwise(ref, ref)
        d[gap < 0.1] = np.inf  # also another run's same phase: two runs may be one motion
        nn = d.min(1)
        nn = nn[np.isfinite(nn)]
        scale = float(np.median(nn)) if nn.size else 1.0
        self.x_reference_ = ref
        self.distance_scale_ = scale if np.isfinite(scale) and scale > 0 else 1.0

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
            seen = np.isfinite(ys)  # missing targets (NaN) weigh nothing
            xt, xv = torch.from_numpy(Xs[~val]), torch.from_numpy(Xs[val])
            yt, yv = (torch.from_numpy(np.where(seen[m], ys[m], 0.0)) for m in (~val, val))
            mt, mv = (torch.from_numpy(seen[m].astype(float)) for m in (~val, val))
            nt, nv = max(float(mt.sum()), 1.0), max(float(mv.sum()), 1.0)
            net = self._net(X.shape[1], y.shape[1])
            opt = torch.optim.Adam(
                net.parameters(), lr=self.learning_rate, weight_decay=self.weight_decay
            )
            best, best_state, wait, hist = np.inf, None, 0, []
            for _ in range(self.max_epochs):
                opt.zero_grad()
                loss = torch.sum(mt * (net(xt) - yt) ** 2) / nt
                loss.backward()
                opt.step()
                with torch.no_grad():
                    v = float(torch.sum(mv * (net(xv) - yv) ** 2) / nv)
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
        r = np.concatenate(val_resid)  # NaN where the target is missing
        ok = np.isfinite(r)
        msq = np.sum(np.where(ok, r, 0.0) ** 2, 0) / np.maximum(ok.sum(0), 1)
        # an output with no validation target: the scatter of its whole training set
        self.sigma_aleatoric_ = np.where(ok.any(0), np.sqrt(msq), self.y_std_)
        self.n_features_in_ = X.shape[1]

    def _check(self, X, y=None, missing=False):
        X = np.asarray(X, float)
        if X.ndim != 2:
            raise SurrogateError(f"X must be 2-D (samples, features), got shape {X.shape}")
        if hasattr(self, "n_features_in_") and X.shape[1] != self.n_features_in_:
            raise SurrogateError(
                f"X has {X.shape[1]} features, the surrogate was trained on {self.n_features_in_}"
            )
        if not np.all(np.isfinite(X)):
            raise SurrogateError("X holds NaN or inf")
        if y is None:
            return X
        y = np.asarray(y, float)
        if y.ndim == 1:
            y = y[:, None]
        if y.shape[0] != X.shape[0]:
            raise SurrogateError(f"X has {X.shape[0]} samples but y has {y.shape[0]}")
        if not missing and not np.all(np.isfinite(y)):
            raise SurrogateError("y holds NaN or inf")
        if missing:
            if np.any(np.isinf(y)):
                raise SurrogateError("y holds inf (a missing target is NaN)")
            empty = np.flatnonzero(~np.isfinite(y).any(0))
            if empty.size:
                raise SurrogateError(
                    f"y column {int(empty[0])} has no finite target (every sample missing)"
                )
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
            warnings.warn(
                f"surrogate asked to predict outside its training inputs "
                f"({out.any(1).mean():.0%} of the samples; features {which}): "
                "its correction and band there are extrapolations",
                ExtrapolationWarning,
                stacklevel=3,
            )
        Xs = torch.from_numpy((X - self.x_mean_) / self.x_std_)
        with torch.no_grad():
            out = np.stack([m(Xs).numpy() * self.y_std_ + self.y_mean_ for m in self.members_])
        if not np.all(np.isfinite(out)):
            raise SurrogateError(
                "the surrogate's output is not finite (its weights or scalers "
                "overflow for these inputs)"
            )
        return out

    def predict(self, X):
        return self._members_out(X).mean(0)

    def predict_dist(self, X):
        outs = self._members_out(X)
        with np.errstate(over="ignore", invalid="ignore"):
            mean = outs.mean(0)
            sd = np.sqrt(outs.var(0) + self.sigma_aleatoric_**2)
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(sd))):
            # finite member outputs whose spread overflows (weights of 1e150 and more)
            raise SurrogateError(
                "the surrogate's mean or sd is not finite (its members' outputs overflow "
                "for these inputs)"
            )
        return mean, sd

    def ood_distance(self, X):
        """(n,) distance of each input to the nearest training input, standardised features,
        over the typical distance between training runs (module docstring)."""
        if not hasattr(self, "x_reference_"):
            raise SurrogateError("the surrogate is not fitted; call fit(X, y) or load a file")
        Xs = (self._check(X) - self.x_mean_) / self.x_std_
        d = _pairwise(Xs, self.x_reference_).min(1) / self.distance_scale_
        return np.where(np.isfinite(d), d, np.inf)

    def set_band(self, q, q_fallback, fallback_scale, d_ok, d_max, n_calibration, gate=None):
        """Store the conformal band (per output: ``q`` the quantile of |r - c| / (sd (1 + d))
        and ``q_fallback`` of |r| / ``fallback_scale`` on held-out runs), the distances
        ``d_ok`` < ``d_max`` between which the correction tapers to zero, and ``gate`` (per
        output 1 or 0, default 1): 0 switches that output's correction off (the prediction is
        calibrated UBET there, with the fallback band), where it did not help on held-out
        runs."""
        arr = {
            k: np.asarray(v, float).reshape(-1)
            for k, v in (("q", q), ("q_fallback", q_fallback), ("fallback_scale", fallback_scale))
        }
        k = self.y_mean_.size
        for name, v in arr.items():
            if v.shape != (k,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise SurrogateError(f"band {name} must be {k} positive finite values, got {v}")
        d_ok, d_max = float(d_ok), float(d_max)
        if not (np.isfinite(d_ok) and np.isfinite(d_max) and 0 < d_ok < d_max):
            raise SurrogateError(f"band distances need 0 < d_ok < d_max, got {d_ok}, {d_max}")
        g = np.ones(k) if gate is None else np.asarray(gate, float).reshape(-1)
        if g.shape != (k,) or not np.all((g == 0) | (g == 1)):
            raise SurrogateError(f"band gate must be {k} values of 0 or 1, got {g}")
        self.band_ = {
            **arr,
            "gate": g,
            "d_ok": d_ok,
            "d_max": d_max,
            "level": LEVEL,
            "n_calibration": int(n_calibration),
        }
        return self

    def predict_band(self, X):
        """The correction and its band with the distance measure: a dict of ``mean`` (n, k)
        the ensemble mean, ``weight`` (n,) 1 inside the calibrated range, tapering to 0 (the
        prediction falls back to calibrated UBET) from ``d_ok`` to ``d_max``, ``gate`` (k,)
        the per-output switch of :meth:`set_band` (all 1 uncalibrated), ``correction`` =
        weight * gate * mean, ``sd`` (n, k) = (ensemble spread + scatter) (1 + d) (the
        fallback scale where weight * gate is 0), ``half`` (n, k) the half width of the 94%
        band (conformal where :meth:`set_band` was called, else 1.88 sd; the fallback band
        where weight * gate is 0), ``distance`` (n,), ``conformal`` (bool). Always finite."""
        mean, sd = self.predict_dist(X)
        d = self.ood_distance(X)
        band = getattr(self, "band_", None)
        sd = sd * (1.0 + np.minimum(d, 1e6))[:, None]
        if band is None:
            w, gate = np.ones(d.size), np.ones(mean.shape[1])
            wk = w[:, None] * gate
            half = 1.88 * sd
        else:
            w = np.clip((band["d_max"] - d) / (band["d_max"] - band["d_ok"]), 0.0, 1.0)
            gate = band["gate"]
            fall = band["q_fallback"] * band["fallback_scale"]
            wk = w[:, None] * gate  # (n, k): the weight of each output's correction
            half = wk * band["q"] * sd + (1.0 - wk) * fall
        corr = wk * mean
        sd = wk * sd + (1.0 - wk) * (band["fallback_scale"] if band else 0.0)
        for name, v in (("correction", corr), ("half", half), ("sd", sd)):
            if not np.all(np.isfinite(v)):
                raise SurrogateError(
                    f"the surrogate's {name} is not finite (overflowing inputs?); nothing predicted"
                )
        return {
            "mean": mean,
            "weight": w,
            "gate": gate,
            "correction": corr,
            "sd": sd,
            "half": half,
            "distance": np.minimum(d, 1e6),
            "conformal": band is not None,
        }

    # -- persistence
    def save(self, path, overwrite=False):
        """Write the surrogate to ``path`` (format :data:`FORMAT`; any name, ``.npz`` by
        convention), atomically; an existing file only with ``overwrite``."""
        import ubet

        path = Path(path)
        if path.exists() and not overwrite:
            raise SurrogateError(f"{path} exists; pass overwrite=True (--overwrite)")
        payload = {
            "format": FORMAT,
            "ubet_version": ubet.__version__,
            "params": self.get_params(),
            "state": [
                {k: v.detach().cpu().numpy() for k, v in m.state_dict().items()}
                for m in self.members_
            ],
            "arrays": {
                k: np.array(getattr(self, k), dtype=float)
                for k in (
                    "x_mean_",
                    "x_std_",
                    "y_mean_",
                    "y_std_",
                    "x_min_",
                    "x_max_",
                    "sigma_aleatoric_",
                )
            },
            "n_features_in": self.n_features_in_,
            "n_outputs": int(self.y_mean_.size),
            "feature_names": _plain(getattr(self, "feature_names_", None)),
            "channels": _plain(getattr(self, "channels_", None)),
            "distance": {
                "reference": np.array(self.x_reference_, float),
                "scale": float(self.distance_scale_),
            },
            "band": None if getattr(self, "band_", None) is None else dict(self.band_),
            "coefficients": _plain_values(getattr(self, "coefficients_", None)),
            "provenance": _plain_values(getattr(self, "provenance_", None)),
        }
        write_payload(payload, path)
        return path

    @classmethod
    def load(cls, path):
        """A surrogate file of :data:`FORMAT` (written by any release), or SurrogateError in
        one line. Reads arrays and JSON only (no pickle): a file cannot run code."""
        path = Path(path)
        if not path.is_file():
            raise SurrogateError(f"surrogate file {path} does not exist")
        payload = read_payload(path)
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise SurrogateError(f"{path} is not a {FORMAT} file")
        try:
            return cls._from_payload(payload)
        except SurrogateError as err:
            raise SurrogateError(
                f"{path}: a {FORMAT} file with broken content: {' '.join(str(err).split())[:300]}"
            ) from None
        except (KeyError, IndexError, TypeError, ValueError, AttributeError, RuntimeError) as err:
            # a missing entry, a wrong type, a size mismatch in load_state_dict
            what = (
                f"no entry {err}" if isinstance(err, KeyError) else " ".join(str(err).split())[:200]
            )
            raise SurrogateError(f"{path}: a {FORMAT} file with broken content ({what})") from None

    @classmethod
    def _from_payload(cls, payload):
        params = payload["params"]
        if not isinstance(params, dict):
            raise SurrogateError("params is not a table")
        self = cls(**params)
        n_in, n_out = payload["n_features_in"], payload["n_outputs"]
        for name, v in (("n_features_in", n_in), ("n_outputs", n_out)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise SurrogateError(
                    f"{name} must be a whole number >= 1, got "
                    f"{v if isinstance(v, int) else type(v).__name__}"
                )
        arrays = payload["arrays"]
        if not isinstance(arrays, dict):
            raise SurrogateError("arrays is not a table")
        for k in ("x_mean_", "x_std_", "x_min_", "x_max_", "y_mean_", "y_std_", "sigma_aleatoric_"):
            v = arrays[k]
            v = np.asarray(v.numpy() if hasattr(v, "numpy") else v, dtype=float)
            n, what = (n_in, "inputs") if k.startswith("x") else (n_out, "outputs")
            if v.shape != (n,):
                raise SurrogateError(f"the scaler {k} has {v.size} {what}, the networks {n}")
            if not np.all(np.isfinite(v)):
                raise SurrogateError(f"{k} holds NaN or inf")
            if k in ("x_std_", "y_std_") and np.any(v <= 0):
                raise SurrogateError(f"{k} must be > 0")
            if k == "sigma_aleatoric_" and np.any(v < 0):
                raise SurrogateError(f"{k} must be >= 0")
            setattr(self, k, v)
        self.written_by_ = payload.get("ubet_version")
        self.n_features_in_ = n_in
        self.feature_names_ = payload["feature_names"]
        self.channels_ = payload["channels"]
        if self.channels_ is not None and (
            not isinstance(self.channels_, list)
            or len(self.channels_) != n_out
            or not all(isinstance(c, str) for c in self.channels_)
        ):
            raise SurrogateError(f"channels must be {n_out} names")
        dist = payload["distance"]
        ref = _array(dist["reference"], "distance reference")
        if ref.ndim != 2 or ref.shape[1] != n_in or ref.shape[0] < 1:
            raise SurrogateError(f"distance reference must be (m, {n_in}), got {ref.shape}")
        scale = dist["scale"]
        if (
            isinstance(scale, bool)
            or not isinstance(scale, (int, float))
            or not (np.isfinite(scale) and scale > 0)
        ):
            raise SurrogateError(f"distance scale must be a positive number, got {scale!r}")
        self.x_reference_, self.distance_scale_ = ref, float(scale)
        band = payload["band"]
        if band is not None:
            if not isinstance(band, dict):
                raise SurrogateError("band is not a table")
            self.set_band(
                _array(band["q"], "band q"),
                _array(band["q_fallback"], "band q"),
                _array(band["fallback_scale"], "band scale"),
                _number(band["d_ok"], "d_ok"),
                _number(band["d_max"], "d_max"),
                _number(band["n_calibration"], "n_calibration"),
                # files before the per-output gate: every output corrected
                None if band.get("gate") is None else _array(band["gate"], "band gate"),
            )
        co = payload.get("coefficients")
        if co is not None:
            if not isinstance(co, dict) or not all(
                isinstance(k, str)
                and (
                    v is None
                    or (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v))
                )
                for k, v in co.items()
            ):
                raise SurrogateError("coefficients must be a table of names and numbers")
            self.coefficients_ = co
        prov = payload.get("provenance")
        if prov is not None and not isinstance(prov, dict):
            raise SurrogateError("provenance must be a table")
        self.provenance_ = prov
        states = payload["state"]
        if not isinstance(states, list) or not states:
            raise SurrogateError("it holds no networks (an ensemble needs at least one)")
        torch = _torch()
        self.members_ = []
        for state in states:
            if not isinstance(state, dict) or not all(
                isinstance(v, np.ndarray) for v in state.values()
            ):
                raise SurrogateError("a network's weights are not a table of arrays")
            net = self._net(self.n_features_in_, n_out)
            net.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in state.items()})
            if not all(bool(w.isfinite().all()) for w in net.parameters()):
                raise SurrogateError("a network's weights hold NaN or inf")
            net.eval()
            self.members_.append(net)
        return self


def write_payload(payload, path):
    """Write the nested table ``payload`` (dicts, lists, str, numbers, bool, None and arrays:
    NumPy or torch) to ``path`` as :data:`FORMAT` prescribes: every array an entry of an
    ``.npz`` archive (numeric dtypes only: nothing pickled), the rest a JSON header in which
    each array is ``{"$npz": entry}``; atomically."""
    arrays: dict = {}

    def encode(v):
        if hasattr(v, "detach"):  # a torch tensor
            v = v.detach().cpu().numpy()
        if isinstance(v, np.ndarray):
            if v.dtype.kind not in "biuf":
                raise SurrogateError(f"arrays must be numeric, got dtype {v.dtype}")
            key = f"a{len(arrays)}"
            arrays[key] = v
            return {_ARRAY: key}
        if isinstance(v, dict):
            return {str(k): encode(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [encode(x) for x in v]
        if isinstance(v, np.generic):
            return v.item()
        return v

    try:
        header = json.dumps(encode(payload), allow_nan=False).encode()
    except (TypeError, ValueError) as err:
        raise SurrogateError(
            f"the surrogate cannot be written as JSON and arrays ({err})"
        ) from None
    buf = io.BytesIO()
    np.savez(buf, **{_HEADER: np.frombuffer(header, dtype=np.uint8)}, **arrays)
    from ubet.io import atomic_path

    with atomic_path(Path(path)) as tmp:
        tmp.write_bytes(buf.getvalue())


def read_payload(path):
    """The nested table of a :data:`FORMAT` file (arrays as NumPy arrays), or SurrogateError in
    one line. ``numpy.load(allow_pickle=False)`` and ``json.loads`` only: an entry holding
    pickled objects is refused, never unpickled."""
    path = Path(path)
    hint = "give a surrogate file that `ubet surrogate train` wrote"
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except (zipfile.BadZipFile, OSError):
        names = None
    if names is None or f"{_HEADER}.npy" not in names:
        if names and any(n.endswith("data.pkl") for n in names):
            raise SurrogateError(
                f"{path} is a torch (pickle) file, the surrogate format of "
                "ubet-residual-surrogate/3 and before, which is not read any "
                "more (it could run code); retrain it with `ubet surrogate "
                "train`"
            )
        raise SurrogateError(
            f"{path} is not a readable surrogate file (not an .npz archive "
            f"with a {_HEADER}); {hint}"
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files if f"{k}.npy" in names}  # .npy entries only
        header = json.loads(data.pop(_HEADER).tobytes().decode())
    except Exception as err:  # noqa: BLE001 - zip, npy, UTF-8 and JSON each have their own
        raise SurrogateError(
            f"{path} is not a readable surrogate file ({type(err).__name__}: "
            f"{' '.join(str(err).split())[:160]}); {hint}"
        ) from None

    def decode(v):
        if isinstance(v, dict):
            if set(v) == {_ARRAY}:
                if v[_ARRAY] not in data:
                    raise SurrogateError(
                        f"{path} is not a readable surrogate file (the header "
                        f"names an array {v[_ARRAY]!r} it does not hold)"
                    )
                return data[v[_ARRAY]]
            return {k: decode(x) for k, x in v.items()}
        if isinstance(v, list):
            return [decode(x) for x in v]
        return v

    return decode(header)


def _pairwise(A, B, chunk=512):
    """(n, m) Euclidean distances over sqrt(p) (so that the scale does not grow with the number
    of features)."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    out = np.empty((A.shape[0], B.shape[0]))
    bb = np.sum(B**2, 1)
    for i in range(0, A.shape[0], chunk):
        a = A[i : i + chunk]
        d2 = np.sum(a**2, 1)[:, None] + bb[None, :] - 2.0 * a @ B.T
        out[i : i + chunk] = np.sqrt(np.maximum(d2, 0.0) / max(A.shape[1], 1))
    return out


def _array(v, name):
    v = np.asarray(v.numpy() if hasattr(v, "numpy") else v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise SurrogateError(f"{name} holds NaN or inf")
    return v


def _number(v, name):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SurrogateError(f"{name} must be a number, got {type(v).__name__}")
    return v


def _plain_values(d):
    """A table of str -> float/None/str/list (storable without pickling)."""
    if d is None:
        return None
    out = {}
    for k, v in d.items():
        if v is None or isinstance(v, (str, bool)):
            out[str(k)] = v
        elif isinstance(v, (list, tuple)):
            out[str(k)] = [x if isinstance(x, str) else float(x) for x in v]
        else:
            out[str(k)] = float(v)
    return out


def _plain(v):
    """Names as a plain list of str (or None), storable without pickling."""
    return None if v is None else [str(x) for x in v]
