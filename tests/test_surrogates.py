"""The residual surrogate: inputs and shapes, deterministic seeded training, save/load,
extrapolation warning, bad files; run-folder channels, the distance measure, the
leave-one-run-out conformal band, fallback to calibrated UBET, zero-mean corrections."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("torch")

from conftest import make_case  # noqa: E402

import ubet  # noqa: E402
from surrogates.features import (  # noqa: E402
    CHANNELS,
    FEATURE_NAMES,
    HOVER_OUTPUTS,
    LAGS,
    Preceding,
    SurrogateError,
    features,
    from_hover,
    reversal_windows,
)
from surrogates.model import (  # noqa: E402
    ExtrapolationWarning,
    ResidualSurrogate,
    read_payload,
    write_payload,
)

FAST = dict(hidden=(32, 32), n_members=2, max_epochs=600, patience=100)


@pytest.fixture(scope="module")
def data():
    case = make_case(n_time=120, n_span=20)
    rc = from_hover(case)
    X = features(rc)
    win = reversal_windows(rc)
    # a synthetic "wake capture" residual: a bump right after each reversal
    since = X[:, FEATURE_NAMES.index("since_reversal")]
    y = np.column_stack([np.exp(-(((since - 0.08) / 0.06) ** 2)), 0.5 * np.sin(2 * np.pi * since)])
    return rc, X, y, win


def test_inputs_shapes_and_windows(data):
    rc, X, y, win = data
    assert X.shape == (rc.t_over_T.size, len(FEATURE_NAMES))
    assert rc.channels == CHANNELS and set(rc.ubet["total"]) == set(CHANNELS) | set(HOVER_OUTPUTS)
    # two reversals per wingbeat, 0.1 T window each
    assert win.mean() == pytest.approx(0.2, abs=0.03)
    with pytest.raises(SurrogateError, match="no reference"):
        _ = rc.residual


def _periodic_reference(rc):
    """The history inputs of a periodic wingbeat as the release before the rest-aware ones
    made them (its own end wrapped around, np.roll): since reversal, phase and the lags."""
    t, stroke, n = rc.t_over_T, rc.stroke, rc.t_over_T.size
    change = np.flatnonzero(stroke != np.roll(stroke, 1))
    dt = (t[-1] - t[0]) / (n - 1)
    since, phase = np.empty(n), np.empty(n)
    for k, s in enumerate(change):
        length = ((change[(k + 1) % change.size] - s) % n) or n
        idx = (s + np.arange(length)) % n
        since[idx], phase[idx] = np.arange(length) * dt, np.arange(length) / length
    series = (rc.ubet["total"]["L_plus"], rc.ubet["total"]["D_plus"], rc.kin["aoa"])
    lags = [np.roll(x, int(round(lag * n))) for x in series for lag in LAGS]
    return since, phase, np.column_stack(lags)


def _lag_columns(X):
    return X[
        :, [FEATURE_NAMES.index(f"{k}_lag{lag:.2f}") for k in ("L", "D", "aoa") for lag in LAGS]
    ]


def test_a_periodic_wingbeat_keeps_its_history_inputs(data):
    """A hover case is periodic: its history is its own end (the np.roll form), unchanged to
    1e-12, whether ``preceding`` is None or the wingbeat itself spelt out; ``since_start`` is
    the history's span throughout."""
    rc, X, _, _ = data
    since, phase, lags = _periodic_reference(rc)
    np.testing.assert_allclose(X[:, FEATURE_NAMES.index("since_reversal")], since, atol=1e-12)
    np.testing.assert_allclose(X[:, FEATURE_NAMES.index("phase")], phase, atol=1e-12)
    np.testing.assert_allclose(_lag_columns(X), lags, atol=1e-12)
    assert np.all(X[:, FEATURE_NAMES.index("since_start")] == LAGS[-1])
    tot = rc.ubet["total"]
    itself = Preceding(tot["L_plus"], tot["D_plus"], rc.kin["aoa"], rc.stroke)
    np.testing.assert_allclose(
        features(dataclasses.replace(rc, preceding=itself)), X, rtol=0, atol=1e-12
    )


def test_a_wingbeat_from_rest_has_rest_for_history(data):
    """A wingbeat whose wing starts from rest at t/T = 0: the lags that reach before the start
    are rest (0), not the wrapped end of the series; the time since reversal counts from the
    start until the first reversal; since_start is the time since the start, capped."""
    rc, X_periodic, _, _ = data
    n = rc.t_over_T.size
    X = features(dataclasses.replace(rc, preceding=Preceding.rest(n, 0.0)))
    t = rc.t_over_T
    series = {
        "L": rc.ubet["total"]["L_plus"],
        "D": rc.ubet["total"]["D_plus"],
        "aoa": rc.kin["aoa"],
    }
    for k, x in series.items():
        for lag in LAGS:
            m = int(round(lag * n))
            col = X[:, FEATURE_NAMES.index(f"{k}_lag{lag:.2f}")]
            assert np.all(col[:m] == 0.0)
            np.testing.assert_array_equal(col[m:], x[: n - m])
            assert not np.allclose(col[:m], x[n - m :])  # not the wrapped end
    first = int(np.flatnonzero(rc.stroke != rc.stroke[0])[0])  # the first reversal
    since = X[:, FEATURE_NAMES.index("since_reversal")]
    np.testing.assert_allclose(since[:first], t[:first] - 0.0, atol=1e-12)
    np.testing.assert_allclose(X[:first, FEATURE_NAMES.index("phase")], t[:first] / t[first])
    assert since[first] == 0.0
    np.testing.assert_allclose(X[:, FEATURE_NAMES.index("since_start")], np.minimum(t, 0.5))
    # after the first reversal the wingbeat's own inputs are those of the periodic wingbeat
    later = np.arange(n) >= first
    np.testing.assert_allclose(
        since[later], X_periodic[later, FEATURE_NAMES.index("since_reversal")]
    )
    with pytest.raises(SurrogateError, match="starts from rest at t/T = 0.5, after"):
        features(dataclasses.replace(rc, preceding=Preceding.rest(n, 0.5)))
    with pytest.raises(SurrogateError, match="preceding wingbeat's aoa has shape"):
        features(
            dataclasses.replace(
                rc, preceding=Preceding(*(np.zeros(n),) * 2, np.zeros(3), np.zeros(n))
            )
        )


def test_a_run_folders_history_is_rest_in_wingbeat_0_and_the_wingbeat_before_later():
    """The WABBIT runs start the wing from rest at t = 0: the housefly's wingbeat 0 has rest for
    history; the bumblebee's wingbeat 2 has its wingbeat 1 (the same rigid-wing simulation,
    read with its own history), not its own end."""
    from conftest import REFDATA

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from surrogates.features import from_run
    from ubet import Coefficients
    from ubet.io.refcases import bumblebee, housefly
    from ubet.io.runs import run_start

    assert run_start([0.0, 0.01, 0.02]) == 0.0
    assert run_start([5e-4, 1e-3, 1.5e-3]) == 0.0  # the first step logged
    assert run_start([1.9, 1.91, 1.92]) is None  # resumed: what came before is not known
    co = Coefficients()
    wb0 = from_run(housefly(REFDATA, cycle=0, n_time=40), co)
    assert wb0.preceding is not None and wb0.preceding.start == 0.0
    assert np.all(wb0.preceding.stroke == 0)
    X = features(wb0)
    np.testing.assert_allclose(
        X[:, FEATURE_NAMES.index("since_start")], np.minimum(wb0.t_over_T, 0.5)
    )
    assert np.all(X[:2, FEATURE_NAMES.index("L_lag0.05")] == 0.0)  # round(0.05 * 40) = 2
    wb1, wb2 = (from_run(bumblebee(REFDATA, cycle=c, n_time=40), co) for c in (1, 2))
    pre = wb2.preceding
    assert pre.start == -2.0  # the run's start on wingbeat 2's clock
    np.testing.assert_allclose(pre.L_plus, wb1.ubet["total"]["L_plus"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(pre.aoa, wb1.kin["aoa"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(pre.stroke, wb1.stroke)


def test_a_surrogate_file_from_before_an_input_was_added_still_corrects(data, tmp_path):
    """A file of the same format trained on the inputs less ``since_start`` (the release
    before it) loads and gets its own columns by name; one that lists an input this release
    does not make fails in one line saying to retrain."""
    from surrogates.train import correct, surrogate_inputs

    rc, X, y, _ = data
    names = [n for n in FEATURE_NAMES if n != "since_start"]
    keep = [FEATURE_NAMES.index(n) for n in names]
    old = ResidualSurrogate(random_state=0, hidden=(8,), n_members=1, max_epochs=30, patience=10)
    old.fit(X[:, keep], y)
    old.feature_names_, old.channels_ = names, list(CHANNELS)
    back = ResidualSurrogate.load(old.save(tmp_path / "old.npz"))
    np.testing.assert_array_equal(surrogate_inputs(rc, back), X[:, keep])
    out, _ = correct(rc, back)
    c = back.predict_band(X[:, keep])["correction"][:, 0]
    np.testing.assert_allclose(out["L_plus"]["corrected"] - out["L_plus"]["ubet"], c - c.mean())
    back.feature_names_ = [*names[:-1], "vorticity_lag0.50"]
    with pytest.raises(SurrogateError, match=r"\(vorticity_lag0.50\): retrain it with `ubet"):
        correct(rc, back)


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
    path = s.save(tmp_path / "s.npz")
    back = ResidualSurrogate.load(path)
    np.testing.assert_array_equal(back.predict(X), s.predict(X))
    assert back.get_params() == s.get_params()
    with pytest.raises(SurrogateError, match="exists"):
        s.save(path)
    (tmp_path / "bad.npz").write_bytes(b"not a model")
    with pytest.raises(SurrogateError, match="not a readable surrogate"):
        ResidualSurrogate.load(tmp_path / "bad.npz")
    payload = read_payload(path)
    assert payload["ubet_version"] == ubet.__version__
    payload["ubet_version"] = "0.0.1"  # another release, the same format: loads
    write_payload(payload, tmp_path / "old.npz")
    old = ResidualSurrogate.load(tmp_path / "old.npz")
    np.testing.assert_array_equal(old.predict(X), s.predict(X))
    assert old.written_by_ == "0.0.1"
    payload["format"] = "ubet-residual-surrogate/3"
    write_payload(payload, tmp_path / "v3.npz")
    with pytest.raises(SurrogateError, match="is not a ubet-residual-surrogate/4 file"):
        ResidualSurrogate.load(tmp_path / "v3.npz")


def test_surrogate_files_are_arrays_and_json_only(data, tmp_path):
    """The file is an .npz archive of numeric arrays plus one JSON header (no pickle: every
    entry reads with allow_pickle=False); an older torch (pickle) file is refused by name."""
    import json
    import zipfile

    import torch

    _, X, y, _ = data
    path = ResidualSurrogate(random_state=1, **FAST).fit(X, y).save(tmp_path / "s.npz")
    with np.load(path, allow_pickle=False) as z:
        entries = {k: z[k] for k in z.files}
    with zipfile.ZipFile(path) as zf:
        assert all(n.endswith(".npy") for n in zf.namelist())
    header = json.loads(entries.pop("header").tobytes().decode())
    assert header["format"] == "ubet-residual-surrogate/4"
    assert entries and all(v.dtype.kind == "f" for v in entries.values())
    torch.save({"format": "ubet-residual-surrogate/3"}, tmp_path / "old.pt")
    with pytest.raises(SurrogateError, match="torch .pickle. file.*retrain"):
        ResidualSurrogate.load(tmp_path / "old.pt")


class _Exploit:
    def __reduce__(self):
        import pathlib

        return (pathlib.Path.touch, (pathlib.Path(_Exploit.target),))


@pytest.mark.parametrize(
    "how", ["torch file", "bare pickle", "object array in the npz", "pickle as the header"]
)
def test_loading_a_surrogate_file_cannot_run_code(data, tmp_path, how):
    """Pickles that would create a file when unpickled, in every place a file could hide one,
    are refused in one line, and nothing runs."""
    import pickle

    import torch

    _Exploit.target = str(tmp_path / "pwned")
    evil = tmp_path / "evil.npz"
    if how == "torch file":
        torch.save({"format": "ubet-residual-surrogate/3", "payload": _Exploit()}, evil)
    elif how == "bare pickle":
        evil.write_bytes(pickle.dumps(_Exploit()))
    else:
        _, X, y, _ = data
        good = read_payload(
            ResidualSurrogate(random_state=1, **FAST).fit(X, y).save(tmp_path / "s.npz")
        )
        with np.load(tmp_path / "s.npz", allow_pickle=False) as z:
            entries = {k: z[k] for k in z.files}
        bomb = np.array([_Exploit()], dtype=object)
        if how == "object array in the npz":
            entries["a0"] = bomb  # np.savez pickles object arrays
        else:
            entries["header"] = bomb
        np.savez(evil, **entries)
        assert good["format"] == "ubet-residual-surrogate/4"
    with pytest.raises(SurrogateError) as info:
        ResidualSurrogate.load(evil)
    assert "\n" not in str(info.value)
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


def test_finite_member_outputs_whose_spread_overflows_fail_in_one_line(data):
    # the fuzz test's case: a file with a scaler of 1e200 gives finite member outputs whose
    # variance overflows; predict_dist must say so, not return an infinite sd
    _, X, y, _ = data
    s = ResidualSurrogate(random_state=0, **FAST).fit(X, y)
    s.y_std_ = np.full_like(s.y_std_, 1e200)
    assert np.all(np.isfinite(s.predict(X)))
    with pytest.raises(SurrogateError, match="not finite"):
        s.predict_dist(X)
    with pytest.raises(SurrogateError, match="not finite"):
        s.predict_band(X)


def test_distance_widens_the_band_and_far_inputs_fall_back(data):
    _, X, y, _ = data
    s = ResidualSurrogate(random_state=0, **FAST).fit(X, y)
    d_in = s.ood_distance(X)
    far = X.copy()
    far[:, FEATURE_NAMES.index("speed")] = 10 * far[:, FEATURE_NAMES.index("speed")] + 5
    d_far = s.ood_distance(far)
    assert np.median(d_in) < 1.0 and np.all(d_far > 5 * np.median(d_in))
    b = s.predict_band(X)  # not calibrated: 1.88 sd, no fallback
    assert not b["conformal"] and np.all(b["weight"] == 1)
    np.testing.assert_allclose(b["half"], 1.88 * b["sd"])
    s.set_band([1.5, 1.5], [2.0, 2.0], [0.3, 0.2], d_ok=1.0, d_max=2.0, n_calibration=100)
    with pytest.warns(ExtrapolationWarning):
        bf = s.predict_band(far)
    assert np.all(bf["weight"] == 0) and np.all(bf["correction"] == 0)
    np.testing.assert_allclose(bf["half"], np.broadcast_to([0.6, 0.4], bf["half"].shape))
    bi = s.predict_band(X)
    assert np.all(bi["weight"] == 1)
    np.testing.assert_allclose(bi["half"], 1.5 * bi["sd"])
    mean, sd = s.predict_dist(X)  # the band grows with the distance
    np.testing.assert_allclose(bi["sd"], sd * (1 + d_in)[:, None])
    with pytest.raises(SurrogateError, match="d_ok < d_max"):
        s.set_band([1, 1], [1, 1], [1, 1], 2.0, 1.0, 10)
    huge = X.copy()
    huge[:, 0] = 1e300  # never a non-finite value: finite or an error
    with pytest.warns(ExtrapolationWarning):
        try:
            out = s.predict_band(huge)
        except SurrogateError:
            pass
        else:
            assert all(np.all(np.isfinite(out[k])) for k in ("correction", "half", "sd"))


def _synthetic_runs(n_time=60):
    """Three 'runs' (hover cases under other coefficients) with a reference = UBET + a bump
    after each reversal + an offset (which the zero-mean correction must leave alone)."""
    runs = []
    for k, scale in enumerate((0.8, 1.0, 1.25)):
        case = make_case(n_time=n_time, n_span=16, cl1=1.7 * scale, cd1=1.6 * scale)
        rc = from_hover(case)
        since = features(rc)[:, FEATURE_NAMES.index("since_reversal")]
        bump = np.exp(-(((since - 0.06) / 0.04) ** 2))
        ref = {
            "L": (rc.ubet["total"]["L_plus"] + 0.5 * bump + 0.1 * k),
            "D": (rc.ubet["total"]["D_plus"] - 0.3 * bump),
        }
        ds_q = _q(case)
        runs.append([from_hover(case, {"L": ref["L"] * ds_q, "D": ref["D"] * ds_q}, f"run{k}")])
    return runs


def _q(case):
    from ubet import simulate

    ds = simulate(case, engine="numpy")
    return 0.5 * case.conditions.density * ds.attrs["U_m_s"] ** 2 * case.wing.area


def test_leave_one_run_out_band_zero_mean_correction_and_file(tmp_path):
    from surrogates.train import correct, fit_across_runs

    runs = _synthetic_runs()
    sur, summary = fit_across_runs(
        runs, CHANNELS, random_state=0, n_members=2, hidden=(16, 16), max_epochs=400, patience=50
    )
    assert sur.band_["n_calibration"] == 3 * 60 and summary["band"]["d_max"] > 0
    assert np.all(sur.band_["q"] > 0) and np.all(sur.band_["q_fallback"] > 0)
    out, info = correct(runs[1][0], sur)
    for ch in CHANNELS:
        v = out[ch]
        assert abs(np.mean(v["corrected"] - v["ubet"])) < 1e-12  # zero mean over a wingbeat
        assert np.all(v["lo"] <= v["corrected"]) and np.all(v["corrected"] <= v["hi"])
        assert all(np.all(np.isfinite(v[k])) for k in v)
    # the bump is learnt: the corrected L+ is closer to the reference than UBET alone
    ref = runs[1][0].reference["L_plus"]
    err0 = np.std(ref - out["L_plus"]["ubet"])
    err1 = np.std(ref - out["L_plus"]["corrected"])
    assert err1 < 0.7 * err0, (err0, err1)
    sur.coefficients_ = {"cl1": 1.7, "c_rot": None}
    back = ResidualSurrogate.load(sur.save(tmp_path / "s.npz"))
    assert back.band_["d_ok"] == sur.band_["d_ok"] and back.coefficients_ == sur.coefficients_
    X = features(runs[0][0])
    for k in ("correction", "half", "weight"):
        np.testing.assert_array_equal(back.predict_band(X)[k], sur.predict_band(X)[k])


def test_run_folder_channels_are_the_reference_normalised():
    from conftest import REFDATA

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from surrogates.features import RUN_CHANNELS, from_run
    from ubet import Coefficients
    from ubet.io.refcases import housefly

    ref = housefly(REFDATA, cycle=1, n_time=40)
    rc = from_run(ref, Coefficients())
    assert rc.channels == RUN_CHANNELS
    model = ref.model(Coefficients(), induced_velocity=False)
    q = model["Fz"] / rc.ubet["total"]["Fz_plus"]
    np.testing.assert_allclose(q, q[0])  # one q for every sample
    np.testing.assert_allclose(rc.reference["L_plus"] * q[0], ref.reference["L"])
    # the stroke-plane L of the inputs is the model's L (one definition)
    np.testing.assert_allclose(
        rc.ubet["total"]["L_plus"] * q[0],
        model["L"],
        rtol=1e-9,
        atol=1e-12 * np.max(np.abs(model["L"])),
    )
    X = features(rc)
    assert X.shape == (40, len(FEATURE_NAMES)) and np.all(np.isfinite(X))
    assert X[0, FEATURE_NAMES.index("advance_ratio")] > 0
    with pytest.raises(SurrogateError, match="unknown run channel"):
        from_run(ref, Coefficients(), channels=("Fq_plus",))


def test_a_posterior_in_the_configuration_is_read_by_the_reader_handed_in(tmp_path):
    """surrogates never import calib: a configuration's posterior is read by the
    ``read_posterior`` the caller hands in (``ubet surrogate train``: calib's), and without one
    the configuration is refused before any case is read."""
    from conftest import REFDATA

    from surrogates.train import training_runs_from_config
    from ubet import Coefficients

    cfg = tmp_path / "s.toml"
    cfg.write_text(
        f'[surrogate]\nposterior = "cal/posterior.nc"\ndraws = 2\nseed = 5\n'
        f'n_time = 16\n[[case]]\nreference = "housefly"\ncycle = 1\n'
        f'refdata = "{REFDATA}"\n'
    )
    with pytest.raises(SurrogateError, match="read_posterior=calib.predict.posterior_coeff"):
        training_runs_from_config(cfg)
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    calls = []
    mean, draws = Coefficients(), [Coefficients(cl1=1.2), Coefficients(cl1=2.0)]

    def reader(path, n, seed):
        calls.append((path, n, seed))
        return mean, draws

    runs, opts = training_runs_from_config(cfg, read_posterior=reader)
    assert calls == [(tmp_path / "cal" / "posterior.nc", 2, 5)]
    assert len(runs) == 1 and len(runs[0]) == 3 and opts["coefficients"] is mean
    lift = [float(np.ptp(rc.ubet["total"]["L_plus"])) for rc in runs[0]]
    assert lift[0] != lift[1] != lift[2]  # each case on its own coefficients


def test_a_case_takes_its_residuals_under_its_own_posterior(tmp_path):
    """``[[case]] posterior`` replaces [surrogate]'s for that case's training residuals (each
    file read once); the prediction keeps [surrogate]'s mean, so a case's own posterior without
    one in [surrogate] is refused in one line before any case is read."""
    from conftest import REFDATA

    from surrogates.train import training_runs_from_config
    from ubet import Coefficients

    head = "draws = 1\nseed = 3\nn_time = 16\n"
    hf = f'[[case]]\nreference = "housefly"\ncycle = 1\nrefdata = "{REFDATA}"\n'
    cfg = tmp_path / "bare.toml"
    cfg.write_text(f'[surrogate]\n{head}{hf}posterior = "own.nc"\n{hf}')
    with pytest.raises(SurrogateError, match=r"#1 has a posterior of its own: \[surrogate\] n"):
        training_runs_from_config(cfg, read_posterior=lambda *a: None)
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    table = {"all.nc": Coefficients(cl1=1.2), "own.nc": Coefficients(cl1=2.0)}
    calls = []

    def reader(path, n, seed):
        calls.append(path.name)
        return table[path.name], [table[path.name]]

    cfg = tmp_path / "s.toml"
    cfg.write_text(
        f'[surrogate]\nposterior = "all.nc"\n{head}{hf}posterior = "own.nc"\n'
        f'{hf}name = "b"\n{hf}name = "c"\nposterior = "own.nc"\n'
    )
    runs, opts = training_runs_from_config(cfg, read_posterior=reader)
    assert sorted(calls) == ["all.nc", "own.nc"]  # each file once
    assert opts["coefficients"] is table["all.nc"]
    lift = [float(np.ptp(r[0].ubet["total"]["L_plus"])) for r in runs]
    assert lift[0] == lift[2] != lift[1]
    assert set(opts["case_posteriors"].values()) == {str(tmp_path / "own.nc")}


def test_the_command_line_reads_a_training_posterior_with_calib(tmp_path):
    pytest.importorskip("pymc")
    from ubetcli.compose import posterior_reader

    with pytest.raises(SurrogateError, match="does not exist"):
        posterior_reader(tmp_path / "none.nc", 2, 0)


@pytest.mark.slow
def test_train_from_config_and_corrected_predict(tmp_path):
    from conftest import PAPER_DATA, REFDATA

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from surrogates.train import corrected, train_from_config
    from ubet.io import load_case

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
    import time

    t0 = time.perf_counter()
    sur, summary = train_from_config(cfg, tmp_path / "s.npz", progress=False)
    assert time.perf_counter() - t0 < 60  # the issue: <= 1 minute
    assert summary["samples"] == 200 and (tmp_path / "s.npz.json").is_file()
    assert sur.channels_ == ["Fx_plus", "Fy_plus", "Fz_plus", "L_plus", "D_plus", "P_plus"]
    assert isinstance(summary["band"], dict)  # two runs: a conformal band
    case = load_case(PAPER_DATA / "chi_0.toml")
    with pytest.warns(ExtrapolationWarning):  # a KUBeetle is far from the WABBIT insects
        out = corrected(case, sur)
    assert set(out) == {"L_plus", "D_plus", "Z_plus"}  # Z+ = L+: the vertical force
    base, value, sd = out["L_plus"]
    assert base.shape == value.shape == sd.shape and np.all(sd > 0)
    assert abs(np.mean(value - base)) < 1e-9 * np.max(np.abs(base))  # zero-mean correction
    from ubet.errors import UBETError

    with pytest.raises(UBETError, match="exists"):
        train_from_config(cfg, tmp_path / "s.npz", progress=False)
    # the command line on a run folder: every channel, with band and weight
    from ubet.io.runs import REFERENCE_RUNS
    from ubetcli.main import main

    folder = REFDATA / REFERENCE_RUNS["housefly"]["run"]
    assert (
        main(
            [
                "predict",
                "--run",
                str(folder),
                "--cycle",
                "1",
                "--out",
                str(tmp_path / "o"),
                "--surrogate",
                str(tmp_path / "s.npz"),
                "--no-figures",
            ]
        )
        == 0
    )
    import pandas as pd

    df = pd.read_csv(tmp_path / "o" / "corrected.csv")
    for ch in ("Fx+", "Fz+", "P+"):
        assert {f"{ch} corrected [-]", f"{ch} corrected q0.97 [-]"} <= set(df.columns)
    assert np.all(np.isfinite(df.values)) and df["surrogate weight [-]"].max() == 1.0
    import json

    status = json.loads((tmp_path / "o" / "corrected.json").read_text())["status"]
    assert set(status) == {"Fx+", "Fy+", "Fz+", "L+", "D+", "P+"}
    assert all(s.startswith(("corrected", "not corrected (")) for s in status.values())


def test_missing_targets_are_left_out_not_read_as_zero(data):
    """A NaN target is a channel a run does not measure: out of the loss and the scalers
    (the fit of the observed values is not pulled towards 0); a column with no target at all,
    or an inf, is refused in one line."""
    _, X, y, _ = data
    y = np.column_stack([y[:, 0], 5.0 + 0.5 * y[:, 1]])
    gone = (np.arange(len(y)) // 10) % 2 == 1  # every other block of 10 samples
    y[gone, 1] = np.nan
    s = ResidualSurrogate(random_state=0, **FAST).fit(X, y)
    assert s.y_mean_[1] == pytest.approx(np.nanmean(y[:, 1]))
    assert np.all(np.isfinite(s.sigma_aleatoric_))
    p = s.predict(X)
    assert np.all(np.isfinite(p))
    assert abs(np.mean(p[gone, 1]) - 5.0) < 0.5  # zeros would pull it towards 0
    bad = y.copy()
    bad[:, 1] = np.nan
    with pytest.raises(SurrogateError, match="no finite target"):
        ResidualSurrogate(**FAST).fit(X, bad)
    bad[:, 1] = np.inf
    with pytest.raises(SurrogateError, match="inf"):
        ResidualSurrogate(**FAST).fit(X, bad)


def test_conformal_quantile_weighs_each_held_out_run_the_same():
    from surrogates.train import _conformal_quantile

    many = np.ones((1000, 2))  # a run with many samples (or near-copy wingbeats) ...
    few = np.full((10, 2), 10.0)  # ... does not outvote one with few
    few[:, 1] = np.nan  # a channel this run does not measure: left out, not zero
    q = _conformal_quantile([many, few])
    assert q[0] == 10.0 and q[1] == 1.0
    pooled = np.sort(np.concatenate([many[:, 0], few[:, 0]]))  # per-sample pooling: 1
    assert pooled[int(np.ceil(0.94 * pooled.size))] == 1.0


def test_a_channel_the_held_out_runs_do_not_gain_on_is_switched_off(tmp_path):
    """L+: the same bump after each reversal in every run (learnt, gate on); D+: a bump of
    the opposite sign in the middle run, so that the others' correction makes the held-out
    middle run worse: gate off, the prediction of D+ is calibrated UBET with the fallback
    band (and the gate survives save/load)."""
    from surrogates.train import correct, fit_across_runs

    runs = []
    for k, scale in enumerate((0.8, 1.0, 1.25)):
        case = make_case(n_time=60, n_span=16, cl1=1.7 * scale, cd1=1.6 * scale)
        rc = from_hover(case)
        since = features(rc)[:, FEATURE_NAMES.index("since_reversal")]
        bump = np.exp(-(((since - 0.06) / 0.04) ** 2))
        sign = -1.0 if k == 1 else 1.0
        q = _q(case)
        ref = {
            "L": (rc.ubet["total"]["L_plus"] + 0.5 * bump) * q,
            "D": (rc.ubet["total"]["D_plus"] + sign * 0.5 * bump) * q,
        }
        runs.append([from_hover(case, ref, f"run{k}")])
    sur, summary = fit_across_runs(
        runs, CHANNELS, random_state=0, n_members=2, hidden=(16, 16), max_epochs=400, patience=50
    )
    assert summary["band"]["gate"] == {"L_plus": True, "D_plus": False}
    assert summary["band"]["held_out_rms_ratio"]["1"]["D_plus"] > 1.0
    out, info = correct(runs[1][0], sur)
    assert info["gate"] == {"L_plus": True, "D_plus": False}
    assert any("no correction of D+" in n for n in info["notes"])
    d = out["D_plus"]
    np.testing.assert_array_equal(d["corrected"], d["ubet"])
    half = sur.band_["q_fallback"][1] * sur.band_["fallback_scale"][1]
    np.testing.assert_allclose(d["hi"] - d["corrected"], half)
    assert np.std(out["L_plus"]["corrected"] - out["L_plus"]["ubet"]) > 0
    for v in out.values():  # zero mean over the wingbeat, finite, gated or not
        assert abs(np.mean(v["corrected"] - v["ubet"])) < 1e-12
        assert all(np.all(np.isfinite(v[k])) for k in v)
    back = ResidualSurrogate.load(sur.save(tmp_path / "g.npz"))
    np.testing.assert_array_equal(back.band_["gate"], [1.0, 0.0])


def test_runs_of_one_group_are_held_out_together():
    from surrogates.train import fit_across_runs

    runs = _synthetic_runs(n_time=40)
    sur, summary = fit_across_runs(
        runs,
        CHANNELS,
        groups=["a", "a", "b"],
        n_members=1,
        hidden=(8,),
        max_epochs=100,
        patience=20,
    )
    assert set(summary["band"]["held_out_rms_ratio"]) == {"a", "b"}
    assert summary["groups"] == ["a", "a", "b"]
    # D+ measured by group a only (run 2 does not measure it): gated off, its band from
    # runs 0 and 1 held out one at a time
    r2 = runs[2][0]
    runs[2] = [
        dataclasses.replace(r2, channels=("L_plus",), reference={"L_plus": r2.reference["L_plus"]})
    ]
    sur, summary = fit_across_runs(
        runs,
        CHANNELS,
        groups=["a", "a", "b"],
        n_members=1,
        hidden=(8,),
        max_epochs=100,
        patience=20,
    )
    assert summary["band"]["gate"]["D_plus"] is False
    assert summary["band"]["held_out_rms_ratio"]["b"]["D_plus"] is None
    assert "D_plus measured by one group only" in summary["band"]["calibration"]
    assert np.all(np.isfinite(sur.band_["q"])) and np.all(sur.band_["q"] > 0)
    with pytest.raises(SurrogateError, match="3 labels for 2 runs"):
        fit_across_runs(runs[:2], CHANNELS, groups=["a", "b", "c"])


def test_the_robofly_is_a_run_with_its_vertical_force_only():
    """The measured robofly wingbeat (both wings, over the body weight): Fz+ and L+ (its
    stroke plane is horizontal: the model's lift is its vertical force), per wing over q, the
    other channels missing for it, not zero; a channel only one run measures cannot have a
    calibrated band."""
    from conftest import REFDATA

    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    from surrogates.features import DEFAULT_RUN_CHANNELS, from_hover_run
    from surrogates.train import fit_across_runs
    from ubet import Coefficients
    from ubet.io.refcases import robofly

    ref = robofly(REFDATA, n_time=50)
    rc = from_hover_run(ref, Coefficients(), channels=DEFAULT_RUN_CHANNELS)
    assert rc.channels == ("Fz_plus", "L_plus")
    assert rc.scalars["advance_ratio"] == 0.0  # hover
    s = ref.setup
    model = ref.model(Coefficients(), induced_velocity=False)["F_vertical"]
    per_q = model * s["weight"] / s["wings"] / rc.ubet["total"]["Fz_plus"]
    np.testing.assert_allclose(per_q, per_q[0])  # one q, the model's own vertical force
    np.testing.assert_allclose(
        rc.reference["Fz_plus"] * per_q[0], ref.reference["F_vertical"] * s["weight"] / 2
    )
    # U = 2 Phi r2 f (Phi the peak-to-peak stroke): reduced frequency pi c / (2 Phi r2)
    case = s["case"]
    psi = ubet.simulate(case, engine="numpy").psi.values
    k = np.pi * case.wing.mean_chord / (2 * np.ptp(psi) * case.wing.r2)
    assert rc.scalars["reduced_frequency"] == pytest.approx(k, rel=1e-3)
    with pytest.raises(SurrogateError, match="D_plus is measured by one run"):
        fit_across_runs([[rc], _synthetic_runs(n_time=40)[0]], ("L_plus", "D_plus"))
    with pytest.raises(SurrogateError, match="measures Fz\\+, L\\+ only"):
        from_hover_run(ref, Coefficients(), channels=("Fx_plus",))
    assert case.induced_velocity  # the case as the reader built it, not modified


def test_a_configuration_reads_the_robofly_and_groups(tmp_path):
    """``reference = "robofly"`` in a [[case]]: its Fz and L (the others missing for it),
    no cycle; ``group`` labels the cases held out together; the channels trained are those
    every case or two or more cases measure, the rest dropped by name."""
    from conftest import REFDATA

    from surrogates.train import (
        _train_channels,
        load_surrogate_config,
        training_runs_from_config,
    )

    assert _train_channels(
        [("Fx_plus", "Fz_plus"), ("Fz_plus",), ("Fx_plus", "Fz_plus", "P_plus")],
        ("Fx_plus", "Fz_plus", "P_plus", "D_plus"),
    ) == (["Fx_plus", "Fz_plus"], ["P_plus"])
    assert _train_channels([("Fx_plus",)], ("Fx_plus",)) == (["Fx_plus"], [])
    bad = tmp_path / "bad.toml"
    bad.write_text('[[case]]\nreference = "robofly"\ncycle = 1\n')
    with pytest.raises(SurrogateError, match="cycle does not apply.*robofly"):
        load_surrogate_config(bad)
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}: needs ../shared/refdata")
    cfg = tmp_path / "s.toml"
    cfg.write_text(f"""
[surrogate]
n_time = 40
[[case]]
reference = "robofly"
refdata = "{REFDATA}"
[[case]]
reference = "housefly"
cycle = 1
refdata = "{REFDATA}"
group = "housefly"
""")
    runs, opts = training_runs_from_config(cfg)
    assert runs[0][0].name == "robofly" and runs[0][0].channels == ("Fz_plus", "L_plus")
    assert runs[1][0].channels == opts["channels"]
    assert [t.group for t in load_surrogate_config(cfg).case] == [None, "housefly"]


# ------------------------------------------------------------- hover case files, every channel
def _hover_case_file(folder):
    """The paper's chi = 0 case (package data) at 100 x 20 samples, as a user's case file."""
    from conftest import PAPER_DATA

    path = folder / "chi_0_small.toml"
    text = (PAPER_DATA / "chi_0.toml").read_text()
    assert "[numerics]" not in text
    path.write_text(text + "\n[numerics]\nn_time = 100\nn_span = 20\n")
    return path


def _hover_surrogate(case, channels, gate=None):
    """A small surrogate of ``channels`` fitted on the inputs of ``case`` itself (as
    ``ubet predict`` builds them: induced velocity off), with a stored band: q 1.5, fallback
    half width 2 x 0.3, a calibrated range far beyond these inputs, ``gate``."""
    from ubet.io import load_case

    case = load_case(case)
    X = features(from_hover(dataclasses.replace(case, induced_velocity=False)))
    since = X[:, FEATURE_NAMES.index("since_reversal")]
    y = np.column_stack([np.sin(2 * np.pi * (j + 1) * since) for j in range(len(channels))])
    sur = ResidualSurrogate(random_state=0, hidden=(8,), n_members=1, max_epochs=40, patience=10)
    sur.fit(X, y)
    sur.channels_, sur.feature_names_ = list(channels), list(FEATURE_NAMES)
    k = len(channels)
    sur.set_band([1.5] * k, [2.0] * k, [0.3] * k, 1e3, 2e3, 100, gate)
    return case, sur


@pytest.fixture(scope="module")
def hover_surrogate(tmp_path_factory):
    """A hover case file and a surrogate trained on run-folder channels: Fx+ (no hover
    counterpart), L+ (gate on), D+ (gate off: fallback band), P+ (a hover result has none)."""
    folder = tmp_path_factory.mktemp("hover_surrogate")
    path = _hover_case_file(folder)
    case, sur = _hover_surrogate(path, ("Fx_plus", "L_plus", "D_plus", "P_plus"), [1, 1, 0, 1])
    return path, case, sur, sur.save(folder / "s.npz")


def test_a_hover_case_gets_every_channel_corrected_or_said_not_to_be(hover_surrogate):
    """Every channel of the hover result: L+ corrected, Z+ (= L+, the one vertical force)
    with the same correction and band, D+ gated off (calibrated UBET with its fallback band),
    Y+ M_f+ M+ calibrated UBET alone and said so; Fx+ and P+ named as not applied."""
    from surrogates.train import corrected, corrected_hover

    _, case, sur, _ = hover_surrogate
    out, info = corrected_hover(case, sur)
    assert tuple(out) == HOVER_OUTPUTS
    for ch in ("L_plus", "Z_plus", "D_plus"):
        v = out[ch]
        assert all(np.all(np.isfinite(v[k])) for k in ("ubet", "corrected", "sd", "lo", "hi"))
        assert np.all(v["sd"] > 0) and np.all(v["lo"] < v["corrected"])
        assert np.all(v["corrected"] < v["hi"])
        assert abs(np.mean(v["corrected"] - v["ubet"])) < 1e-12  # zero mean over a wingbeat
    L, Z, D = out["L_plus"], out["Z_plus"], out["D_plus"]
    np.testing.assert_allclose(Z["ubet"], L["ubet"], rtol=0, atol=1e-12 * np.ptp(L["ubet"]))
    np.testing.assert_allclose(Z["corrected"] - Z["ubet"], L["corrected"] - L["ubet"])
    np.testing.assert_array_equal(Z["sd"], L["sd"])
    assert Z["source"] == L["source"] == "L_plus" and np.std(L["corrected"] - L["ubet"]) > 0
    np.testing.assert_array_equal(D["corrected"], D["ubet"])  # gate off
    np.testing.assert_allclose(D["hi"] - D["corrected"], 0.6)  # the fallback band
    st = info["status"]
    assert st["L_plus"] == "corrected" and st["Z_plus"] == "corrected (by the surrogate's L+)"
    assert st["D_plus"].startswith("not corrected (calibrated UBET with its fallback band)")
    for ch in ("Y_plus", "M_f_plus", "M_plus"):
        assert set(out[ch]) == {"ubet"} and st[ch].startswith("not corrected")
    assert set(info["unused"]) == {"Fx_plus", "P_plus"}
    notes = " | ".join(info["notes"])
    assert "not corrected: Y+, M_f+, M+" in notes and "Fx+ not applied" in notes
    assert "P+ not applied to a hover case: a hover result has no power channel" in notes
    assert set(corrected(case, sur)) == {"L_plus", "Z_plus", "D_plus"}
    assert case.induced_velocity  # the case as loaded, not modified


def test_hover_channel_map_takes_the_same_quantities_only():
    """L+ and Z+ (the one vertical force of a hover case) from the surrogate's L+, else its
    Fz+; D+ from D+; nothing else (every surrogate channel no output takes is named)."""
    from surrogates.features import RUN_CHANNELS, hover_channel_map

    src, unused = hover_channel_map(RUN_CHANNELS)
    assert src == dict.fromkeys(HOVER_OUTPUTS) | {
        "L_plus": "L_plus",
        "Z_plus": "L_plus",
        "D_plus": "D_plus",
    }
    assert set(unused) == set(RUN_CHANNELS) - {"L_plus", "D_plus"}
    assert "one source, the surrogate's L+" in unused["Fz_plus"]
    src, unused = hover_channel_map(("Fz_plus", "Mx_plus"))
    assert src["L_plus"] == src["Z_plus"] == "Fz_plus" and src["D_plus"] is None
    assert set(unused) == {"Mx_plus"} and "about the CG" in unused["Mx_plus"]
    src, unused = hover_channel_map(CHANNELS)  # a surrogate of hover case files
    assert src["Z_plus"] == "L_plus" and unused == {}
    src, unused = hover_channel_map((*CHANNELS, "M_f_plus", "M_plus"))  # ... with moments
    assert src["M_f_plus"] == "M_f_plus" and src["M_plus"] == "M_plus" and unused == {}
    assert src["Y_plus"] is None


def test_the_hover_channels_the_map_takes_are_the_run_folders_definitions(hover_surrogate):
    """What :func:`hover_channel_map` rests on, computed: a hover case's L and D are the
    stroke-plane loads of the same motion as a rigid wing (ubet.frames.stroke_plane_loads, the
    run folders' definition), and its vertical force Z is its lift L."""
    from ubet import simulate
    from ubet.frames import stroke_plane_loads
    from ubet.rigid import HoverMotion, simulate_rigid

    _, case, _, _ = hover_surrogate
    a = simulate(case, engine="numpy").sel(component="total")
    motion = HoverMotion(case.kinematics)
    f = case.conditions.frequency
    b = simulate_rigid(
        motion,
        case.wing,
        f,
        case.conditions.density,
        case.coefficients,
        n_time=case.discretisation.n_time,
        n_span=case.discretisation.n_span,
    ).sel(component="total")
    sp = stroke_plane_loads(motion, a.time.values, f, b.F_body.values, b.M_body.values)
    for ch in ("L", "D"):
        ref = a[ch].values
        np.testing.assert_allclose(sp[ch], ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    np.testing.assert_allclose(a.Z.values, a.L.values, rtol=0, atol=1e-12 * np.ptp(a.L.values))


def test_ubet_predict_writes_every_hover_channel_and_never_overwrites(hover_surrogate, tmp_path):
    """``ubet predict CASE --surrogate S``: corrected.csv with every channel of the hover
    result (corrected ones with sd and 94% band, all finite; the others said not corrected),
    corrected.json with each channel's status; a second run refuses to overwrite them
    without --overwrite (and leaves them as they were)."""
    import json

    import pandas as pd
    from test_hostile_input import one_line, run

    path, _, _, sur_path = hover_surrogate
    out = tmp_path / "o"
    argv = ("predict", path, "--out", out, "--surrogate", sur_path, "--no-figures")
    rc, stdout, err = run(*argv)
    assert rc == 0, err
    df = pd.read_csv(out / "corrected.csv")
    assert np.all(np.isfinite(df.values)) and len(df) == 100
    for ch in ("L+", "Z+", "D+"):
        cols = [f"{ch} corrected{s} [-]" for s in ("", " sd", " q0.03", " q0.97")]
        assert set(cols) <= set(df.columns) and np.all(df[f"{ch} corrected sd [-]"] > 0)
    for ch in ("Y+", "M_f+", "M+"):
        assert [c for c in df.columns if c.startswith(f"{ch} ")] == [
            f"{ch} ubet (induced velocity off) not corrected [-]"
        ]
    status = json.loads((out / "corrected.json").read_text())
    assert set(status["status"]) == {"L+", "D+", "Z+", "Y+", "M_f+", "M+"}
    assert status["status"]["Y+"].startswith("not corrected") and status["conformal"]
    assert set(status["not_applied"]) == {"Fx+", "P+"}
    assert "surrogate: not corrected: Y+, M_f+, M+" in stdout
    before = {n: (out / n).read_bytes() for n in ("corrected.csv", "corrected.json")}
    rc, _, err = run(*argv)
    assert rc == 2 and "would be overwritten" in one_line(err)
    assert {n: (out / n).read_bytes() for n in before} == before
    (out / "corrected.csv").unlink()  # the sidecar alone also stops the run
    rc, _, err = run(*argv)
    assert rc == 2 and "corrected.json" in one_line(err)
    assert not (out / "corrected.csv").exists()
    rc, _, err = run(*argv, "--overwrite")
    assert rc == 0, err
    assert (out / "corrected.csv").read_bytes() == before["corrected.csv"]


def test_a_surrogate_with_no_hover_channel_fails_in_one_line(tmp_path):
    """A surrogate of global-frame forces and pivot moments only (Fx+, Mx+) on a hover case:
    one line naming them and why, before anything is written."""
    from test_hostile_input import one_line, run

    from surrogates.train import corrected_hover

    path = _hover_case_file(tmp_path)
    case, sur = _hover_surrogate(path, ("Fx_plus", "Mx_plus"))
    with pytest.raises(SurrogateError, match="none of the surrogate's channels applies"):
        corrected_hover(case, sur)
    rc, _, err = run(
        "predict", path, "--out", tmp_path / "o", "--surrogate", sur.save(tmp_path / "s.npz")
    )
    line = one_line(err)
    assert rc == 2 and "Fx+: a run folder's global-frame force" in line and "Mx+:" in line
    assert not (tmp_path / "o").exists()


def test_hover_case_files_teach_the_moments_their_data_have(tmp_path):
    """Hover case files whose data have M_f [N m] besides L and D (two of three): the
    surrogate learns M_f+ too (normalised as ubet.simulate normalises it; missing, not zero,
    for the case without it), and a hover prediction corrects M_f+ with its sd and band; Y+
    and M+, which no data hold, are not trained and said not corrected."""
    import dataclasses as dc
    import json
    import time

    import pandas as pd
    from test_hostile_input import run

    from surrogates.train import train_from_config
    from ubet import simulate
    from ubet.io import load_case

    path = _hover_case_file(tmp_path)
    case = dc.replace(load_case(path), induced_velocity=False)
    ds = simulate(case, engine="numpy").sel(component="total")
    rc = from_hover(case, {k: ds[k].values for k in ("L", "D", "M_f")})
    assert rc.channels == ("L_plus", "D_plus", "M_f_plus")
    np.testing.assert_allclose(rc.reference["M_f_plus"], ds.M_f_plus.values)  # one normalisation
    with pytest.raises(SurrogateError, match="unknown hover reference channel Q; valid: L, D"):
        from_hover(case, {"L": ds.L.values, "D": ds.D.values, "Q": ds.L.values})
    with pytest.raises(SurrogateError, match="need channel D_plus"):
        from_hover(case, {"L": ds.L.values})
    since = features(rc)[:, FEATURE_NAMES.index("since_reversal")]
    bump = np.exp(-(((since - 0.06) / 0.04) ** 2))
    cfg = "[surrogate]\nn_time = 50\nn_members = 1\nseed = 2\n"
    # the third case's data lack M_f: missing for it (two cases measure it: it is trained)
    for k, scale in enumerate((0.9, 1.1, 1.0)):
        co = case.coefficients.replace(cl1=case.coefficients.cl1 * scale)
        d = simulate(dc.replace(case, coefficients=co), engine="numpy").sel(component="total")
        sizes = {c: np.ptp(d[c].values) for c in ("L", "D", "M_f")[: 3 if k < 2 else 2]}
        cols = {
            "t [s]": d.time.values,
            **{
                f"{c} [{'N m' if c == 'M_f' else 'N'}]": d[c].values + 0.2 * v * bump
                for c, v in sizes.items()
            },
        }
        pd.DataFrame(cols).to_csv(tmp_path / f"d{k}.csv", index=False)
        cfg += f'[[case]]\ncase_file = "{path.name}"\ndata = "d{k}.csv"\nname = "c{k}"\n'
    (tmp_path / "s.toml").write_text(cfg)
    t0 = time.perf_counter()
    sur, summary = train_from_config(tmp_path / "s.toml", tmp_path / "s.npz", progress=False)
    assert sur.channels_ == ["L_plus", "D_plus", "M_f_plus"], summary
    assert time.perf_counter() - t0 < 60
    out = tmp_path / "o"
    rc_, stdout, err = run(
        "predict", path, "--out", out, "--surrogate", tmp_path / "s.npz", "--no-figures"
    )
    assert rc_ == 0, err
    df = pd.read_csv(out / "corrected.csv")
    assert np.all(np.isfinite(df.values)) and np.all(df["M_f+ corrected sd [-]"] > 0)
    assert {"M_f+ corrected q0.03 [-]", "M_f+ corrected q0.97 [-]"} <= set(df.columns)
    status = json.loads((out / "corrected.json").read_text())["status"]
    assert not status["M_f+"].startswith("not corrected (calibrated UBET alone")
    assert status["Y+"].startswith("not corrected") and status["M+"].startswith("not corrected")
