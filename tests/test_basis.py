"""Tests of the linear basis models of joint traces (optim/basis.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre

from nao_workbench.optim.basis import (
    BASIS_KINDS,
    MAX_BASIS_PARAMS,
    BasisError,
    BasisSpec,
    TraceModel,
    condition_number,
    describe_basis,
    design_matrix,
    fit_traces,
    normalised_input,
    sigmoid_centres,
    sigmoid_scale,
)
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import JOINT_NAMES, LEG_JOINTS, NUM_JOINTS, joint_indices


def smooth_traces(num_frames: int, num_traces: int, seed: int) -> np.ndarray:
    """(T, K) smooth joint-like traces, rad: a few low-frequency components per trace (<= 2.5 cycles)."""
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 1.0, num_frames)[:, None]
    out = 0.3 * rng.standard_normal(num_traces)
    for k in (1, 2, 3, 4, 5):
        amp = 0.4 * rng.standard_normal(num_traces) / k
        out = out + amp * np.sin(np.pi * k * u / 2.0 + rng.uniform(0, 2 * np.pi, num_traces))
    return out


# -- spec and design matrix ------------------------------------------------------------------


def test_spec_validation_lists_choices_and_limits() -> None:
    with pytest.raises(BasisError, match="valid kinds: polynomial, sigmoid"):
        BasisSpec("fourier", 5)  # type: ignore[arg-type]
    with pytest.raises(BasisError, match=f"1..{MAX_BASIS_PARAMS}"):
        BasisSpec("polynomial", 0)
    with pytest.raises(BasisError, match=f"1..{MAX_BASIS_PARAMS}"):
        BasisSpec("sigmoid", MAX_BASIS_PARAMS + 1)
    with pytest.raises(BasisError, match="integer"):
        BasisSpec("sigmoid", 5.0)  # type: ignore[arg-type]
    with pytest.raises(BasisError, match="integer"):
        BasisSpec("sigmoid", True)
    assert issubclass(BasisError, WorkbenchError)
    assert BASIS_KINDS == ("polynomial", "sigmoid")
    assert BasisSpec("sigmoid", np.int64(8)).num_params == 8


def test_too_few_frames_cannot_be_fitted() -> None:
    spec = BasisSpec("polynomial", 8)
    with pytest.raises(BasisError, match="7 frames cannot be fitted with 8 parameters"):
        fit_traces(spec, np.zeros((7, 3)))
    with pytest.raises(BasisError, match="at least 2 frames"):
        design_matrix(BasisSpec("sigmoid", 1), 1)
    with pytest.raises(BasisError, match="shape"):
        fit_traces(spec, np.zeros((20, 3, 2)))
    with pytest.raises(BasisError, match="non-finite value at frame 4, trace 1"):
        y = np.zeros((20, 3))
        y[4, 1] = np.nan
        fit_traces(spec, y)
    assert fit_traces(spec, np.zeros((8, 2))).shape == (2, 8)  # T == N is enough


def test_normalised_input_and_design_matrices() -> None:
    x = normalised_input(101)
    assert x[0] == -1.0 and x[-1] == 1.0 and x[50] == pytest.approx(0.0, abs=1e-15)
    poly = design_matrix(BasisSpec("polynomial", 5), 101)
    np.testing.assert_array_equal(poly, np.vander(x, 5, increasing=True))
    sig = design_matrix(BasisSpec("sigmoid", 5), 101)
    assert sig.shape == (101, 5) and np.all(sig[:, 0] == 1.0)
    assert np.all(np.diff(sig[:, 1:], axis=0) > 0)  # each sigmoid rises over the motion
    np.testing.assert_allclose(sigmoid_centres(5), [-0.75, -0.25, 0.25, 0.75])
    assert sigmoid_scale(5) == pytest.approx(0.25)  # half the spacing 0.5
    # phi_j = 1/2 at its centre: frame 12.5 of 0..100 for mu_1 = -0.75
    np.testing.assert_allclose(design_matrix(BasisSpec("sigmoid", 5), 201)[25, 1], 0.5, atol=1e-15)
    assert np.all(design_matrix(BasisSpec("sigmoid", 1), 10) == 1.0)


# -- least squares ---------------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "n"), [("polynomial", 5), ("polynomial", 8), ("sigmoid", 5), ("sigmoid", 8)])
def test_least_squares_recovers_known_coefficients(kind: str, n: int) -> None:
    spec = BasisSpec(kind, n)  # type: ignore[arg-type]
    rng = np.random.default_rng(n)
    theta = rng.uniform(-1.0, 1.0, (4, n))
    y = design_matrix(spec, 150) @ theta.T
    np.testing.assert_allclose(fit_traces(spec, y), theta, rtol=0, atol=1e-11)


def test_least_squares_is_the_projection_under_noise() -> None:
    spec = BasisSpec("sigmoid", 8)
    rng = np.random.default_rng(3)
    y = smooth_traces(200, 5, 0) + 0.01 * rng.standard_normal((200, 5))
    phi = design_matrix(spec, 200)
    residual = y - phi @ fit_traces(spec, y).T
    np.testing.assert_allclose(phi.T @ residual, 0.0, atol=1e-11)  # normal equations


def test_sigmoid_n8_fits_smooth_traces_well() -> None:
    spec = BasisSpec("sigmoid", 8)
    for frames in (100, 250, 600):
        y = smooth_traces(frames, 22, seed=frames)
        rmse = np.sqrt(np.mean((design_matrix(spec, frames) @ fit_traces(spec, y).T - y) ** 2, axis=0))
        spread = y.max(axis=0) - y.min(axis=0)
        assert rmse.max() < 0.02, rmse.max()  # rad (about 1 degree)
        assert np.all(rmse < 0.05 * spread), (rmse / spread).max()


@pytest.mark.parametrize("n", [20, 30])
def test_high_order_polynomial_stays_numerically_sound(n: int) -> None:
    frames = 250
    spec = BasisSpec("polynomial", n)
    cond = condition_number(spec, frames)
    assert describe_basis(spec, frames).condition_number == cond
    # Normalised input keeps the monomial matrix usable: ~7e6 at N = 20, ~4e10 at N = 30
    # (on the raw frame index it would be ~1e45 and worse).
    assert cond < (1e8 if n == 20 else 1e12), cond
    raw = np.vander(np.arange(frames, dtype=float), n, increasing=True)
    assert np.linalg.cond(raw) > 1e15 * cond
    y = smooth_traces(frames, 6, seed=n) + 0.005 * np.random.default_rng(0).standard_normal((frames, 6))
    theta = fit_traces(spec, y)
    assert np.all(np.isfinite(theta))
    # Oracle: the same least-squares problem in the well-conditioned Legendre basis.
    vl = legendre.legvander(normalised_input(frames), n - 1)
    oracle = vl @ np.linalg.lstsq(vl, y, rcond=None)[0]
    fitted = design_matrix(spec, frames) @ theta.T
    np.testing.assert_allclose(fitted, oracle, rtol=0, atol=1e-7 if n == 30 else 1e-10)
    # Known coefficients of moderate size are recovered to ~cond * eps.
    known = np.random.default_rng(1).uniform(-1, 1, (3, n))
    back = fit_traces(spec, design_matrix(spec, frames) @ known.T)
    np.testing.assert_allclose(back, known, rtol=0, atol=cond * 1e-13)


# -- the trace model -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def model() -> TraceModel:
    return TraceModel.fit(BasisSpec("sigmoid", 8), smooth_traces(180, NUM_JOINTS, seed=11))


def test_trace_model_fit(model: TraceModel) -> None:
    y = smooth_traces(180, NUM_JOINTS, seed=11)
    assert model.design.shape == (180, 8) and model.params.shape == (NUM_JOINTS, 8)
    assert model.joints == LEG_JOINTS and model.dim == 96 and model.num_frames == 180
    expected = np.sqrt(np.mean((model.traces() - y) ** 2, axis=0))
    np.testing.assert_allclose(model.fit_rmse, expected, rtol=1e-12)
    assert list(model.fit_rmse_by_joint()) == list(JOINT_NAMES)
    x0 = model.initial_vector()
    assert x0.shape == (96,)
    np.testing.assert_array_equal(x0[:8], model.params[joint_indices(LEG_JOINTS)[0]])  # joint-major
    np.testing.assert_allclose(model.traces(x0), model.traces(), rtol=0, atol=1e-14)
    with pytest.raises(ValueError):
        model.params[0, 0] = 1.0  # read-only


def test_population_traces_equal_per_candidate_traces_exactly(model: TraceModel) -> None:
    rng = np.random.default_rng(5)
    population = model.initial_vector() + 0.06 * rng.standard_normal((50, model.dim))
    batch = model.population_traces(population)
    assert batch.shape == (50, model.num_frames, NUM_JOINTS)
    for p in range(50):
        assert np.array_equal(batch[p], model.traces(population[p]))
    legs = joint_indices(LEG_JOINTS)
    others = np.setdiff1d(np.arange(NUM_JOINTS), legs)
    assert all(np.array_equal(batch[p][:, others], model.base_traces[:, others]) for p in range(50))
    theta = population.reshape(50, len(LEG_JOINTS), 8)
    np.testing.assert_allclose(batch[:, :, legs], np.einsum("tn,pln->ptl", model.design, theta), rtol=0, atol=1e-13)


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(BASIS_KINDS),
    n=st.integers(1, 12),
    frames=st.integers(12, 80),
    pop=st.integers(1, 9),
    joints=st.lists(st.sampled_from(JOINT_NAMES), min_size=1, max_size=5, unique=True),
)
def test_population_evaluation_property(kind: str, n: int, frames: int, pop: int, joints: list[str]) -> None:
    spec = BasisSpec(kind, n)  # type: ignore[arg-type]
    m = TraceModel.fit(spec, smooth_traces(frames, NUM_JOINTS, seed=frames), joints=joints)
    x = m.initial_vector() + np.random.default_rng(pop).normal(0.0, 0.06, (pop, m.dim))
    batch = m.population_traces(x)
    for p in range(pop):
        assert np.array_equal(batch[p], m.traces(x[p]))
        table = m.params_table(x[p])
        np.testing.assert_allclose(m.design @ table.T, batch[p], rtol=0, atol=1e-12)


def test_params_table_and_subset(model: TraceModel) -> None:
    x = model.initial_vector() + 0.1
    table = model.params_table(x)
    legs = joint_indices(LEG_JOINTS)
    np.testing.assert_array_equal(table[legs], x.reshape(12, 8))
    others = np.setdiff1d(np.arange(NUM_JOINTS), legs)
    np.testing.assert_array_equal(table[others], model.params[others])
    arms = TraceModel.fit(
        BasisSpec("polynomial", 5), smooth_traces(60, NUM_JOINTS, 1), joints=("LShoulderPitch", "RShoulderPitch")
    )
    assert arms.dim == 10


def test_trace_model_errors(model: TraceModel) -> None:
    with pytest.raises(BasisError, match="22 columns"):
        TraceModel.fit(BasisSpec("sigmoid", 8), np.zeros((50, 12)))
    with pytest.raises(BasisError, match="unknown joint 'LKnee'; valid joints: HeadYaw"):
        TraceModel.fit(BasisSpec("sigmoid", 8), np.zeros((50, 22)), joints=("LKnee",))
    with pytest.raises(BasisError, match="twice"):
        TraceModel.fit(BasisSpec("sigmoid", 8), np.zeros((50, 22)), joints=("LKneePitch", "LKneePitch"))
    with pytest.raises(BasisError, match=r"\(P, N\*L\)"):
        model.population_traces(np.zeros((3, 95)))
    with pytest.raises(BasisError, match=r"\(96,\)"):
        model.traces(np.zeros(12))
    with pytest.raises(BasisError, match="cannot be fitted"):
        TraceModel.fit(BasisSpec("polynomial", 30), np.zeros((20, 22)))


def test_description_for_export() -> None:
    sig = describe_basis(BasisSpec("sigmoid", 8), 300)
    assert sig.kind == "sigmoid" and sig.num_params == 8 and sig.num_frames == 300
    assert sig.scale == pytest.approx(1 / 7) and len(sig.centres) == 7
    np.testing.assert_allclose(sig.centres, -1 + (2 * np.arange(1, 8) - 1) / 7)
    assert "exp" in sig.formula and "2*t/(T-1) - 1" in sig.input_map
    assert 1.0 < sig.condition_number < 1e3
    poly = describe_basis(BasisSpec("polynomial", 5), 300)
    assert poly.centres == () and poly.scale is None and "x**j" in poly.formula
    assert json.loads(json.dumps(sig.as_dict()))["centres"] == list(sig.centres)
    model = TraceModel.fit(BasisSpec("polynomial", 5), smooth_traces(300, NUM_JOINTS, 2))
    assert model.description() == poly and model.condition_number == pytest.approx(poly.condition_number)
