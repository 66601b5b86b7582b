"""``ubet sweep``: points equal direct simulations (hover and rigid wing), posterior bands equal
draws of the direct physics, a stopped or killed sweep resumes to the same store, and bad sweep
files are one-line errors."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zarr")

from ubet import simulate  # noqa: E402
from ubet.io import load_case  # noqa: E402
from ubet.paper import DEFAULT_DATA  # noqa: E402
from ubet.rigid import simulate_case  # noqa: E402
from ubet.sweep import SweepError, apply, load_sweep, open_sweep, run_sweep, sample_points  # noqa: E402
from ubetcli.main import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHI0 = DEFAULT_DATA / "chi_0.toml"

SWEEP = """
[sweep]
case = "{case}"
sampling = "{sampling}"
chunk_size = 2
n_time = 24
n_span = 6
channels = ["L", "D", "M_f", "L_plus"]
{extra}
[parameters.stroke_amplitude_deg]
{stroke}
[parameters.rotation_amplitude_deg]
range = [70.0, 110.0]
{rot_n}
[parameters.span_scale]
{span}
"""


def sweep_file(tmp_path, sampling="grid", extra="", name="s.toml", case=CHI0):
    grid = sampling == "grid"
    text = SWEEP.format(
        case=case,
        sampling=sampling,
        extra=extra,
        stroke="range = [80.0, 120.0]\nn = 2" if grid else "range = [80.0, 120.0]",
        rot_n="n = 2" if grid else "",
        span="values = [0.8, 1.0]" if grid else "range = [0.8, 1.2]",
    )
    p = tmp_path / name
    p.write_text(text)
    return p


def arrays(path):
    ds = open_sweep(path).load()
    return {k: ds[k].values for k in ds.data_vars}


def same_store(a, b):
    A, B = arrays(a), arrays(b)
    assert sorted(A) == sorted(B)
    for k in A:
        np.testing.assert_array_equal(A[k], B[k], err_msg=k)


# ---------------------------------------------------------------- the points are the physics
def test_grid_sweep_equals_direct_simulate(tmp_path):
    spec = load_sweep(sweep_file(tmp_path))
    out = run_sweep(spec, tmp_path / "s.zarr", scheduler="synchronous", progress=False)
    ds = open_sweep(out).load()
    assert ds.sizes["point"] == 8 and bool(ds.attrs["complete"]) and ds.done.values.all()
    base = load_case(CHI0)
    for i in range(8):
        values = {k: float(ds[k][i]) for k in spec.names}
        case = apply(base, values, 24, 6)
        # the mapping onto the case: amplitudes (peak to peak) and span as asked
        assert np.degrees(case.kinematics.flapping_amplitude(1.0)) == pytest.approx(
            values["stroke_amplitude_deg"], rel=1e-9
        )
        tip = case.kinematics.rotation[-1].evaluate(np.arange(4096) / 4096, 1.0)[0]
        assert np.degrees(np.ptp(tip)) == pytest.approx(values["rotation_amplitude_deg"], rel=1e-9)
        assert case.wing.span == pytest.approx(values["span_scale"] * base.wing.span)
        direct = simulate(case, engine="numpy").sel(component="total")
        for ch in ("L", "D", "M_f", "L_plus"):
            assert float(ds[ch][i]) == pytest.approx(
                float(direct[ch].mean()), rel=1e-12, abs=1e-300
            )
    # grid order: first parameter slowest
    assert list(ds.stroke_amplitude_deg.values) == [80.0] * 4 + [120.0] * 4


def test_sobol_and_lhs_are_seeded_and_in_range(tmp_path):
    for sampling in ("sobol", "lhs"):
        spec = load_sweep(sweep_file(tmp_path, sampling, "n_points = 8\nseed = 3"))
        a, b = sample_points(spec), sample_points(spec)
        np.testing.assert_array_equal(a, b)
        assert a.shape == (8, 3)
        assert np.all(a[:, 0] >= 80) and np.all(a[:, 0] <= 120)
        assert np.all(a[:, 2] >= 0.8) and np.all(a[:, 2] <= 1.2)


RIGID = """
[case]
name = "rigid_demo"
[conditions]
frequency = 25.0
density = 1.2
[wing]
span = 0.05
r_over_R = [0.0, 1.0]
chord = [0.015, 0.01]
[motion]
side = "right"
stroke_plane_deg = -30.0
[motion.phi_deg]
a0 = 5.0
a = [3.0]
b = [50.0]
[motion.alpha_deg]
a = [40.0]
b = [0.0]
[motion.theta_deg]
a = [0.0, 4.0]
b = [0.0, 0.0]
[numerics]
n_time = 64
n_span = 12
"""


def test_rigid_sweep_equals_direct_simulate_case(tmp_path):
    case_path = tmp_path / "rigid.toml"
    case_path.write_text(RIGID)
    p = tmp_path / "r.toml"
    p.write_text(
        textwrap.dedent(f"""
        [sweep]
        case = "{case_path}"
        chunk_size = 3
        n_time = 32
        n_span = 6
        [parameters.stroke_plane_deg]
        values = [-30.0, 0.0]
        [parameters.stroke_amplitude_deg]
        values = [90.0, 120.0]
        [parameters.chord_scale]
        values = [1.0, 1.5]
        """)
    )
    spec = load_sweep(p)
    ds = open_sweep(
        run_sweep(spec, tmp_path / "r.zarr", scheduler="synchronous", progress=False)
    ).load()
    base = load_case(case_path)
    channels = ds.attrs["channels"]
    assert channels[-1] == "P"
    for i in range(ds.sizes["point"]):
        case = apply(base, {k: float(ds[k][i]) for k in spec.names}, 32, 6)
        assert case.motion.stroke_plane == pytest.approx(np.radians(float(ds.stroke_plane_deg[i])))
        d = simulate_case(case).sel(component="total")
        assert float(ds.P[i]) == pytest.approx(float(d.P_aero.mean()), rel=1e-12)
        assert float(ds.Fz[i]) == pytest.approx(float(d.F_global.sel(axis="z").mean()), rel=1e-12)
        assert float(ds.Mx[i]) == pytest.approx(float(d.M_global.sel(axis="x").mean()), rel=1e-12)


def test_local_cluster_gives_the_synchronous_store(tmp_path):
    pytest.importorskip("distributed")
    spec = load_sweep(sweep_file(tmp_path))
    a = run_sweep(spec, tmp_path / "a.zarr", scheduler="synchronous", progress=False)
    b = run_sweep(spec, tmp_path / "b.zarr", workers=1, progress=False)
    same_store(a, b)


# ------------------------------------------------------------------------------ resuming
def test_stopped_sweep_resumes_to_the_same_store(tmp_path):
    spec = load_sweep(sweep_file(tmp_path))
    full = run_sweep(spec, tmp_path / "full.zarr", scheduler="synchronous", progress=False)

    def stop_after_two(k):
        if k == 1:
            raise KeyboardInterrupt

    part = tmp_path / "part.zarr"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, part, scheduler="synchronous", progress=False, _after_chunk=stop_after_two)
    ds = open_sweep(part).load()
    assert ds.done.values.tolist() == [1, 1, 0, 0] and not ds.attrs["complete"]
    assert np.isnan(ds.L.values[4:]).all()
    # a chunk half written when the sweep died (data there, no done flag) is recomputed
    import zarr

    g = zarr.open_group(str(part), mode="r+")
    g["L"][4:6] = [1e9, -1e9]
    computed = []
    run_sweep(spec, part, scheduler="synchronous", progress=False, _after_chunk=computed.append)
    assert computed == [2, 3]  # finished chunks are not recomputed
    same_store(full, part)
    assert open_sweep(part).attrs["complete"]


def test_killed_sweep_resumes_to_the_same_store(tmp_path):
    """A sweep process killed (SIGKILL) between chunks resumes to the uninterrupted store."""
    spec_path = sweep_file(tmp_path)
    full = run_sweep(
        load_sweep(spec_path), tmp_path / "full.zarr", scheduler="synchronous", progress=False
    )
    part = tmp_path / "part.zarr"
    code = textwrap.dedent(f"""
        import time
        from ubet.sweep import run_sweep
        run_sweep({str(spec_path)!r}, {str(part)!r}, scheduler="synchronous", progress=False,
                  _after_chunk=lambda k: time.sleep(30 if k >= 1 else 0))
        """)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, cwd=str(ROOT))
    try:
        t0 = time.time()
        while time.time() - t0 < 120:
            if (part / "done" / "c" / "1").exists():
                break
            assert proc.poll() is None, "the sweep process ended early"
            time.sleep(0.2)
        else:
            pytest.fail("the sweep process wrote no chunks in 120 s")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    ds = open_sweep(part).load()
    assert ds.done.values.tolist() == [1, 1, 0, 0]
    run_sweep(load_sweep(spec_path), part, scheduler="synchronous", progress=False)
    same_store(full, part)


def test_a_store_of_another_sweep_is_refused_unless_overwrite(tmp_path, capsys):
    a = sweep_file(tmp_path)
    out = tmp_path / "s.zarr"
    assert (
        main(["sweep", str(a), "--out", str(out), "--scheduler", "synchronous", "--no-progress"])
        == 0
    )
    b = sweep_file(tmp_path, extra="seed = 1", name="b.toml")
    assert main(["sweep", str(b), "--out", str(out), "--scheduler", "synchronous"]) == 2
    assert "holds a different sweep" in capsys.readouterr().err
    assert (
        main(
            [
                "sweep",
                str(b),
                "--out",
                str(out),
                "--scheduler",
                "synchronous",
                "--overwrite",
                "--no-progress",
            ]
        )
        == 0
    )
    (tmp_path / "plain").mkdir()
    assert (
        main(["sweep", str(a), "--out", str(tmp_path / "plain"), "--scheduler", "synchronous"]) == 2
    )
    assert "not a ubet sweep store" in capsys.readouterr().err


# ---------------------------------------------------------------------------- bad input
BAD = {
    "no_case": ("[sweep]\nsampling = 'grid'\n", "missing key 'case' in [sweep]"),
    "unknown_key": (
        "[sweep]\ncase = '{case}'\nchunks = 3\n[parameters.frequency]\nvalues = [30.0]\n",
        "chunk_size",
    ),
    "unknown_parameter": (
        "[sweep]\ncase = '{case}'\n[parameters.stroke_amplitude]\nvalues = [30.0]\n",
        "stroke_amplitude_deg",
    ),
    "no_parameters": ("[sweep]\ncase = '{case}'\n", "nothing to sweep"),
    "bad_sampling": (
        "[sweep]\ncase = '{case}'\nsampling = 'random'\n"
        "[parameters.frequency]\nrange = [30.0, 40.0]\n",
        "sampling must be",
    ),
    "sobol_no_n": (
        "[sweep]\ncase = '{case}'\nsampling = 'sobol'\n"
        "[parameters.frequency]\nrange = [30.0, 40.0]\n",
        "needs n_points",
    ),
    "grid_no_n": (
        "[sweep]\ncase = '{case}'\n[parameters.frequency]\nrange = [30.0, 40.0]\n",
        "needs n",
    ),
    "reversed_range": (
        "[sweep]\ncase = '{case}'\n[parameters.frequency]\nrange = [40.0, 30.0]\nn = 2\n",
        "low < high",
    ),
    "missing_case_file": (
        "[sweep]\ncase = 'nowhere.toml'\n[parameters.frequency]\nvalues = [30.0]\n",
        "does not exist",
    ),
    "rigid_only_parameter": (
        "[sweep]\ncase = '{case}'\n[parameters.stroke_plane_deg]\nvalues = [10.0]\n",
        "do not apply to a hover case",
    ),
    "bad_channel": (
        "[sweep]\ncase = '{case}'\nchannels = ['Fz']\n[parameters.frequency]\nvalues = [30.0]\n",
        "not cycle means of a hover case",
    ),
    "negative_amplitude": (
        "[sweep]\ncase = '{case}'\n[parameters.stroke_amplitude_deg]\nvalues = [-10.0]\n",
        "must be > 0",
    ),
    "not_toml": ("[sweep\ncase = 1\n", "not valid TOML"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_sweep_files_are_one_line_errors(tmp_path, capsys, name):
    text, expect = BAD[name]
    p = tmp_path / "bad.toml"
    p.write_text(text.format(case=CHI0))
    assert (
        main(
            [
                "sweep",
                str(p),
                "--out",
                str(tmp_path / "o.zarr"),
                "--scheduler",
                "synchronous",
                "--no-progress",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expect in err, err
    assert not (tmp_path / "o.zarr").exists()


def test_unreachable_scheduler_is_an_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(SweepError, match="cannot reach the dask scheduler"):
        run_sweep(
            sweep_file(tmp_path), tmp_path / "o.zarr", scheduler="tcp://127.0.0.1:1", progress=False
        )


# ------------------------------------------------------------------------ posterior bands
def synthetic_posterior(path, n_draws=6, seed=0):
    """A posterior file in the form ``ubet calibrate`` writes (fourier family, the paper's
    terms), with draws near the prior centres."""
    az = pytest.importorskip("arviz")
    from calib.priors import Prior, default_priors

    priors = default_priors("fourier", ())
    rng = np.random.default_rng(seed)
    post = {}
    for name, p in priors.items():
        if not isinstance(p, Prior):
            continue
        q = p.params
        centre = {
            "normal": lambda: q["mu"],
            "lognormal": lambda: np.exp(q["mu"]),
            "truncated_normal": lambda: np.clip(q["mu"], q["lower"], q["upper"]),
            "halfnormal": lambda: 0.5 * q["sigma"],
            "beta": lambda: q["alpha"] / (q["alpha"] + q["beta"]),
            "uniform": lambda: 0.5 * (q["lower"] + q["upper"]),
        }[p.dist]()
        post[name] = centre * (
            1 + 0.05 * rng.standard_normal((1, n_draws))
        ) + 0.01 * rng.standard_normal((1, n_draws))
    idata = az.from_dict(posterior=post)
    idata.attrs.update(
        {
            "family": "fourier",
            "likelihood": "iid",
            "terms": json.dumps([]),
            "induced_velocity": 0,
            "priors": json.dumps(
                {
                    k: (dataclasses.asdict(v) if isinstance(v, Prior) else v)
                    for k, v in priors.items()
                }
            ),
        }
    )
    idata.to_netcdf(str(path))
    return post, priors


def test_posterior_bands_are_quantiles_of_direct_draws(tmp_path):
    pytest.importorskip("pymc")
    from calib.model import to_coefficients

    post, priors = synthetic_posterior(tmp_path / "posterior.nc")
    spec_path = sweep_file(
        tmp_path, extra=f"posterior = '{tmp_path / 'posterior.nc'}'\nquantiles = [0.0, 0.5, 1.0]"
    )
    spec = load_sweep(spec_path)
    with pytest.raises(SweepError, match="posterior_bands"):  # ubet does not import calib
        run_sweep(spec, tmp_path / "p.zarr", scheduler="synchronous", progress=False)
    assert not (tmp_path / "p.zarr").exists()
    from calib.sweep import Bands

    ds = open_sweep(
        run_sweep(
            spec,
            tmp_path / "p.zarr",
            scheduler="synchronous",
            progress=False,
            posterior_bands=Bands.from_posterior,
        )
    ).load()
    assert ds["L_q"].shape == (8, 3)
    np.testing.assert_array_equal(ds["quantile"].values, [0.0, 0.5, 1.0])
    base = load_case(CHI0)
    for i in (0, 5):
        case = apply(base, {k: float(ds[k][i]) for k in spec.names}, 24, 6)
        case = dataclasses.replace(case, induced_velocity=False)
        draws = []
        for d in range(6):
            params = {
                k: (float(post[k][0, d]) if k in post else float(v)) for k, v in priors.items()
            }
            s = simulate(
                dataclasses.replace(case, coefficients=to_coefficients(params, "fourier")),
                engine="numpy",
            ).sel(component="total")
            draws.append([float(s[ch].mean()) for ch in ("L", "D")])
        q = np.quantile(np.array(draws), [0.0, 0.5, 1.0], axis=0)
        np.testing.assert_allclose(ds.L_q.values[i], q[:, 0], rtol=1e-9)
        np.testing.assert_allclose(ds.D_q.values[i], q[:, 1], rtol=1e-9)


# ----------------------------------------------------------- a chunk in one call = per point
def _chunk_and_points(base, names, points, channels, n_time, n_span, bands=None):
    """compute_chunk of ``points`` against cycle_means (and Bands.draws_of) of each point:
    equal to 1e-12 relative to the largest cycle mean of the chunk in the channel's unit (a
    cycle mean that is zero to rounding, such as M_xi of the rigid wing here, is compared on
    the scale of the other moments)."""
    from ubet.sweep import UNITS, compute_chunk, cycle_means

    res = compute_chunk(base, names, points, channels, n_time, n_span, "numpy", bands)
    largest = np.max(np.abs(res["means"]), axis=0)
    scale = np.array(
        [max(m for m, c in zip(largest, channels) if UNITS[c] == UNITS[ch]) for ch in channels]
    )
    for i, row in enumerate(points):
        case = apply(base, dict(zip(names, (float(v) for v in row))), n_time, n_span)
        ref = cycle_means(case, channels, "numpy")
        assert np.all(np.abs(res["means"][i] - ref) <= 1e-12 * scale + 1e-300), (
            res["means"][i] - ref
        )
        if bands is not None:
            q = np.quantile(bands.draws_of(case, channels), bands.quantiles, axis=0).T
            assert np.all(np.abs(res["quantiles"][i] - q) <= 1e-12 * scale[:, None] + 1e-300)
    return res


def test_a_batched_chunk_equals_one_simulation_per_point(tmp_path):
    """compute_chunk runs a chunk's points in one vectorised call; each point's cycle means
    (induced velocity on, as the base cases have it) equal its own ubet.simulate /
    simulate_case to 1e-12, for a hover and a rigid-wing case, points that change the
    kinematics, the frequency, the density and the planform."""
    from ubet.sweep import HOVER_CHANNELS, RIGID_CHANNELS

    hover = load_case(CHI0)
    assert hover.induced_velocity
    names = ("stroke_amplitude_deg", "rotation_amplitude_deg", "frequency", "span_scale")
    points = np.array(
        [[80.0, 70.0, 30.0, 1.0], [130.0, 110.0, 45.0, 0.8], [100.0, 90.0, 38.5, 1.2]]
    )
    res = _chunk_and_points(hover, names, points, HOVER_CHANNELS, 200, 20)
    assert res["means"].shape == (3, len(HOVER_CHANNELS)) and res["quantiles"] is None
    # the points differ: a batch that mixed them up could not pass the comparison above
    assert len({round(v, 12) for v in res["means"][:, 0]}) == 3

    case_path = tmp_path / "rigid.toml"
    case_path.write_text(RIGID)
    rigid = load_case(case_path)
    names = ("stroke_plane_deg", "stroke_amplitude_deg", "chord_scale", "density")
    points = np.array([[-30.0, 90.0, 1.0, 1.2], [0.0, 120.0, 1.5, 1.0], [10.0, 100.0, 0.7, 1.3]])
    _chunk_and_points(rigid, names, points, RIGID_CHANNELS, 64, 12)


def test_batched_bands_equal_the_bands_of_each_point(tmp_path):
    """With a posterior, the quantiles of a batched chunk (one forward run per unit response
    for the whole chunk) equal those from each point's own forward runs to 1e-12."""
    pytest.importorskip("pymc")
    from calib.sweep import Bands

    synthetic_posterior(tmp_path / "posterior.nc", n_draws=40)
    bands = Bands.from_posterior(tmp_path / "posterior.nc", quantiles=(0.05, 0.5, 0.95))
    names = ("stroke_amplitude_deg", "frequency")
    points = np.array([[90.0, 30.0], [120.0, 42.0]])
    res = _chunk_and_points(load_case(CHI0), names, points, ("L", "D", "M_f", "Z"), 200, 20, bands)
    assert res["quantiles"].shape == (2, 4, 3)
    case_path = tmp_path / "rigid.toml"
    case_path.write_text(RIGID)
    _chunk_and_points(load_case(case_path), names, points, ("Fx", "Fz", "Mx", "P"), 64, 12, bands)


def test_a_batched_chunk_on_torch_equals_numpy():
    """engine = "torch" runs the same batched path on torch tensors."""
    pytest.importorskip("torch")
    from ubet.sweep import HOVER_CHANNELS, compute_chunk

    names = ("stroke_amplitude_deg", "frequency")
    points = np.array([[90.0, 30.0], [120.0, 42.0]])
    base = load_case(CHI0)
    a = compute_chunk(base, names, points, HOVER_CHANNELS, 200, 20, "numpy")["means"]
    b = compute_chunk(base, names, points, HOVER_CHANNELS, 200, 20, "torch")["means"]
    assert np.all(np.abs(b - a) <= 1e-12 * np.abs(a).max(axis=0)), b - a


def test_a_batched_chunk_carries_each_case_viscosity(tmp_path):
    """The skin friction in a batch: each point's viscosity reaches its loads (the batch equals
    one simulation per point to 1e-12, hover and rigid wing); a base case without a viscosity
    refuses the skin friction in one line."""
    import dataclasses

    from ubet import Coefficients
    from ubet.errors import CoefficientError
    from ubet.sweep import HOVER_CHANNELS, RIGID_CHANNELS, compute_chunk

    co = Coefficients(skin_friction=2.0)
    hover = load_case(CHI0)
    hover = dataclasses.replace(
        hover,
        coefficients=co,
        conditions=dataclasses.replace(hover.conditions, viscosity=1.5e-5),
    )
    names, points = ("stroke_amplitude_deg", "frequency"), np.array([[90.0, 30.0], [120.0, 42.0]])
    _chunk_and_points(hover, names, points, HOVER_CHANNELS, 200, 20)
    case_path = tmp_path / "rigid.toml"
    case_path.write_text(
        RIGID.replace("density = 1.2", "density = 1.2\nviscosity = 1.5e-5")
        + "[coefficients]\nskin_friction = 2.0\n"
    )
    rigid = load_case(case_path)
    assert rigid.viscosity == 1.5e-5 and rigid.coefficients.skin_friction == 2.0
    _chunk_and_points(rigid, names, points, RIGID_CHANNELS, 64, 12)
    bare = dataclasses.replace(rigid, viscosity=None)
    with pytest.raises(CoefficientError, match="viscosity"):
        compute_chunk(bare, names, points, RIGID_CHANNELS, 64, 12, "numpy")


def test_a_model_error_stops_the_sweep_before_its_store(tmp_path):
    """A base case whose model cannot run (here the skin friction without the fluid's
    viscosity) is a one-line error from its first point, and no store is written."""
    case = tmp_path / "c.toml"
    case.write_text(CHI0.read_text() + "\n[coefficients]\nskin_friction = 1.0\n")
    spec = load_sweep(sweep_file(tmp_path, case=case))
    with pytest.raises(SweepError, match="first point: .*viscosity"):
        run_sweep(spec, tmp_path / "s.zarr", scheduler="synchronous", progress=False)
    assert not (tmp_path / "s.zarr").exists()
