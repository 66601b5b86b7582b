"""The residual surrogate: inputs and shapes, deterministic seeded training, save/load,
extrapolation warning, bad files."""

import numpy as np
import pytest

pytest.importorskip("torch")

from surrogates.features import (CHANNELS, FEATURE_NAMES, SurrogateError, features,  # noqa: E402
                                 from_hover, reversal_windows)
from surrogates.model import ExtrapolationWarning, ResidualSurrogate  # noqa: E402

from conftest import make_case  # noqa: E402

FAST = dict(hidden=(32, 32), n_members=2, max_epochs=600, patience=100)


@pytest.fixture(scope="module")
def data():
    case = make_case(n_time=120, n_span=20)
    rc = from_hover(case)
    X = features(rc)
    win = reversal_windows(rc)
    # a synthetic "wake capture" residual: a bump right after each reversal
    since = X[:, FEATURE_NAMES.index("since_reversal")]
    y = np.column_stack([np.exp(-((since - 0.08) / 0.06) ** 2), 0.5 * np.sin(2 * np.pi * since)])
    return rc, X, y, win


def test_inputs_shapes_and_windows(data):
    rc, X, y, win = data
    assert X.shape == (rc.t_over_T.size, len(FEATURE_NAMES))
    assert set(rc.ubet["total"]) == set(CHANNELS)
    # two reversals per wingbeat, 0.1 T window each
    assert win.mean() == pytest.approx(0.2, abs=0.03)
    with pytest.raises(SurrogateError, match="no reference"):
        rc.residual


def test_seeded_training_is_deterministic_and_learns(data):
    _, X, y, _ = data
    a = ResidualSurrogate(random_state=3, **FAST).fit(X, y)
    b = ResidualSurrogate(random_state=3, **FAST).fit(X, y)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    err = np.sqrt(np.mean((a.predict(X) - y) ** 2, axis=0))
    assert np.all(err < 0.5 * np.std(y, axis=0)), err
    mean, sd = a.predict_dist(X)
    assert mean.shape == y.shape and np.all(sd > 0)


def test_save_load_round_trip_and_bad_files(data, tmp_path):
    _, X, y, _ = data
    s = ResidualSurrogate(random_state=1, **FAST).fit(X, y)
    path = s.save(tmp_path / "s.pt")
    back = ResidualSurrogate.load(path)
    np.testing.assert_array_equal(back.predict(X), s.predict(X))
    assert back.get_params() == s.get_params()
    with pytest.raises(SurrogateError, match="exists"):
        s.save(path)
    (tmp_path / "bad.pt").write_bytes(b"not a model")
    with pytest.raises(SurrogateError, match="not a readable surrogate"):
        ResidualSurrogate.load(tmp_path / "bad.pt")
    import torch

    payload = torch.load(path, weights_only=True)
    payload["ubet_version"] = "0.0.1"           # another release, the same format: loads
    torch.save(payload, tmp_path / "old.pt")
    np.testing.assert_array_equal(ResidualSurrogate.load(tmp_path / "old.pt").predict(X),
                                  s.predict(X))
    payload["format"] = "ubet-residual-surrogate/1"
    torch.save(payload, tmp_path / "v1.pt")
    with pytest.raises(SurrogateError, match="is not a ubet-residual-surrogate/2 file"):
        ResidualSurrogate.load(tmp_path / "v1.pt")


class _Exploit:
    def __reduce__(self):
        import pathlib

        return (pathlib.Path.touch, (pathlib.Path(_Exploit.target),))


def test_loading_a_surrogate_file_cannot_run_code(tmp_path):
    """A pickle that would create a file when unpickled is refused, and nothing runs."""
    import torch

    _Exploit.target = str(tmp_path / "pwned")
    torch.save({"format": "ubet-residual-surrogate/2", "payload": _Exploit()},
               tmp_path / "evil.pt")
    with pytest.raises(SurrogateError, match="not a readable surrogate"):
        ResidualSurrogate.load(tmp_path / "evil.pt")
    assert not (tmp_path / "pwned").exists()


def test_bad_inputs_and_extrapolation_warning(data):
    _, X, y, _ = data
    s = ResidualSurrogate(random_state=0, **FAST).fit(X, y)
    with pytest.raises(SurrogateError, match="features"):
        s.predict(X[:, :5])
    Xn = X.copy()
    Xn[0, 0] = np.nan
    with pytest.raises(SurrogateError, match="NaN"):
        s.predict(Xn)
    with pytest.raises(SurrogateError, match="not fitted"):
        ResidualSurrogate().predict(X)
    far = X.copy()
    far[:, FEATURE_NAMES.index("speed")] *= 10
    with pytest.warns(ExtrapolationWarning, match="outside its training inputs"):
        s.predict(far)


@pytest.mark.slow
def test_train_from_config_and_corrected_predict(tmp_path):
    from conftest import PAPER_DATA, REFDATA

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from ubet.io import load_case

    from surrogates.train import corrected, train_from_config

    cfg = tmp_path / "s.toml"
    cfg.write_text(f"""
[surrogate]
n_time = 100
n_members = 2
seed = 4
[[case]]
reference = "bumblebee"
cycle = 2
refdata = "{REFDATA}"
[[case]]
reference = "housefly"
cycle = 1
refdata = "{REFDATA}"
""")
    sur, summary = train_from_config(cfg, tmp_path / "s.pt", progress=False)
    assert summary["samples"] == 200 and (tmp_path / "s.pt.json").is_file()
    case = load_case(PAPER_DATA / "chi_0.toml")
    with pytest.warns(ExtrapolationWarning):  # a KUBeetle is far from the WABBIT insects
        out = corrected(case, sur)
    base, value, sd = out["L_plus"]
    assert base.shape == value.shape == sd.shape and np.all(sd > 0)
    with pytest.raises(SurrogateError, match="exists"):
        train_from_config(cfg, tmp_path / "s.pt", progress=False)
