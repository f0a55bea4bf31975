"""The architectures: eq. (5), numpy reference vs PyTorch, hand-written gradients vs autograd."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from frabs.msnn.config import ARCHITECTURES, Hyper, ModelConfig, VehicleNominal
from frabs.msnn.reference import model_based_acceleration, predict_numpy, smooth_limit
from frabs.msnn.specs import initial_theta, param_specs, weight_from_theta
from frabs.msnn.torch_models import JOINT, make_arch, predict_torch, to_tensors
from frabs.msnn.training import Adam, FlatParams
from frabs.msnn.windows import Windows


def make_config(arch: str, *, r_f=0.31, r_r=0.34, road=("wet", 0.75), **hyper) -> ModelConfig:
    return ModelConfig(
        arch=arch,
        hyper=Hyper(**hyper),
        brake_scale=1.0,
        torque_scale=300.0,
        speed_scale=35.0,
        r_f=r_f,
        r_r=r_r,
        g=9.81,
        nominal=VehicleNominal(),
        road_name=road[0],
        road_mu=road[1],
    )


def random_weights(cfg: ModelConfig, seed: int = 0, spread: float = 0.3) -> dict:
    """Initial weights of every spec, randomly perturbed (exp kinds keep their sign)."""
    rng = np.random.default_rng(seed)
    out = {}
    for spec in param_specs(cfg.arch, cfg.hyper, nominal=cfg.nominal, road_mu=0.3):
        theta = initial_theta(spec, rng)
        theta = theta + spread * rng.normal(size=spec.shape) * (1 if spec.kind == "exp" else 0.5)
        out[spec.name] = weight_from_theta(spec, theta)
    return out


def random_windows(S: int = 64, n: int = 10, seed: int = 1) -> Windows:
    rng = np.random.default_rng(seed)
    pb = np.clip(rng.uniform(-0.2, 1.1, (S, n)), 0.0, 1.0)
    te = rng.uniform(0.0, 320.0, (S, n)) * (rng.uniform(size=(S, 1)) < 0.6)
    return Windows(
        pb=pb,
        te=te,
        v=rng.uniform(0.0, 36.0, S),
        theta=rng.uniform(-0.1, 0.1, S),
        acc=rng.normal(size=S),
        time=0.05 * np.arange(S),
        file=np.zeros(S, dtype=np.int64),
        full=np.ones(S, dtype=bool),
    )


def test_model_based_part_reproduces_eq5_on_known_inputs():
    # Known inputs: a constant pedal window 0.5 and torque window 100 N m. With every tap and
    # local-model weight equal, eqs. (6)-(8) give T = n * x * weight (partition of unity).
    n = 10
    cfg = make_config("msnn", r_f=0.3, r_r=0.32)
    w = {
        name: np.zeros(shape)
        for name, shape in ((s.name, s.shape) for s in param_specs("msnn", cfg.hyper))
    }
    w.update(m=1500.0, c_v=10.0, k_d=0.4, c_r=0.012, I_wf=1.1, I_wr=2.5)
    w["F_f"] = np.full((n, 4), -200.0)  # T_f = 10 * 0.5 * -200 = -1000 N m
    w["F_r"] = np.full((n, 4), -100.0)  # T_br = -500 N m
    w["F_e"] = np.full((n, 3), 1.0)  # T_er = 10 * 100 * 1 = 1000 N m, so T_r = 500 N m
    pb = np.full((1, n), 0.5)
    te = np.full((1, n), 100.0)
    v = np.array([20.0])
    theta = np.array([0.05])
    parts = predict_numpy(cfg, w, pb, te, v, theta, parts=True)
    assert parts["T_f"][0] == pytest.approx(-1000.0)
    assert parts["T_r"][0] == pytest.approx(500.0)
    # eq. (5) evaluated by hand for these numbers:
    # ((-1000/0.3 + 500/0.32 - 0.4*20^2 - 10*20)/1500 - 9.81*0.012*cos(0.05) - 9.81*sin(0.05))
    # / (1 + 2/1500*(1.1/0.3^2 + 2.5/0.32^2)) = -2.0284240867546 / 1.0488483796296
    golden = -1.933953587715781
    assert parts["a_model"][0] == pytest.approx(golden, rel=1e-12)
    assert parts["a_model_brake"][0] + parts["a_model_rest"][0] == pytest.approx(golden, 1e-12)
    # with the data-driven part switched off the network output is the model-based part
    assert parts["acc"][0] == pytest.approx(golden, rel=1e-12)
    assert parts["a_dd_brake"][0] == 0.0 and parts["a_dd_torque"][0] == 0.0
    win = Windows(pb, te, v, theta, np.zeros(1), np.zeros(1), np.zeros(1, int), np.ones(1, bool))
    assert predict_torch(cfg, w, win)[0] == pytest.approx(golden, rel=1e-12)
    car = dict(m=1500.0, c_v=10.0, k_d=0.4, c_r=0.012, I_wf=1.1, I_wr=2.5, r_f=0.3, r_r=0.32)
    direct = model_based_acceleration(-1000.0, 500.0, 20.0, 0.05, car)
    assert direct == pytest.approx(golden, rel=1e-12)


def test_eq5_limits():
    kw = dict(m=1800.0, c_v=0.0, k_d=0.0, c_r=0.0, I_wf=0.0, I_wr=0.0, r_f=0.3, r_r=0.3)
    # no inertia, no resistance: Newton's law F / m
    assert model_based_acceleration(900.0, 0.0, 10.0, 0.0, kw) == pytest.approx(3000 / 1800)
    # coasting up a slope: -g sin(theta)
    assert model_based_acceleration(0.0, 0.0, 0.0, 0.1, kw) == pytest.approx(-9.81 * math.sin(0.1))
    # wheel inertia always reduces the acceleration magnitude
    heavy = dict(kw, I_wf=2.0, I_wr=2.0)
    assert 0 < model_based_acceleration(900.0, 0.0, 0.0, 0.0, heavy) < 3000 / 1800


@pytest.mark.parametrize("arch", ARCHITECTURES)
@pytest.mark.parametrize("dtype, tol", [(torch.float64, 1e-10), (torch.float32, 1e-3)])
def test_torch_forward_matches_numpy_reference(arch, dtype, tol):
    cfg = make_config(arch)
    w = random_weights(cfg)
    win = random_windows()
    ref = predict_numpy(cfg, w, win.pb, win.te, win.v, win.theta)
    got = predict_torch(cfg, w, win, dtype=dtype)
    assert np.isfinite(ref).all()
    np.testing.assert_allclose(got, ref, rtol=0, atol=tol)


def random_flat_params(arch: str, seed: int, prior: float = 0.0):
    """(config, specs, FlatParams of perturbed initial raw parameters, the generator)."""
    cfg = make_config(arch)
    specs = param_specs(arch, cfg.hyper, nominal=cfg.nominal, road_mu=0.3)
    rng = np.random.default_rng(seed)
    theta0 = {s.name: initial_theta(s, rng) + 0.3 * rng.normal(size=s.shape) for s in specs}
    return cfg, specs, FlatParams(specs, theta0, torch, JOINT[arch], prior=prior), rng


@pytest.mark.parametrize("arch", ARCHITECTURES)
def test_hand_written_gradients_match_autograd(arch):
    cfg, specs, params, rng = random_flat_params(arch, seed=2)
    impl = make_arch(cfg)
    win = random_windows(S=48, seed=5)
    X = to_tensors(impl.features(win))
    dout = torch.as_tensor(rng.normal(size=win.samples))
    with torch.no_grad():
        w = params.fast_weights()
        out, cache = impl.forward(w, X)
        params.set_scalar_grads(impl.backward(w, X, cache, dout, params.g_views))
    leaves = {}
    for spec in specs:
        a, b = params.slices[spec.name]
        leaves[spec.name] = params.w[a:b].clone().reshape(spec.shape).requires_grad_(True)
    out_auto, _ = impl.forward(leaves, X)
    (out_auto * dout).sum().backward()
    np.testing.assert_allclose(out.numpy(), out_auto.detach().numpy(), rtol=0, atol=1e-12)
    for spec in specs:
        a, b = params.slices[spec.name]
        expected = leaves[spec.name].grad.reshape(-1).numpy()
        scale = max(np.abs(expected).max(), 1e-12)
        np.testing.assert_allclose(
            params.g[a:b].numpy(),
            expected,
            rtol=0,
            atol=1e-9 * scale,
            err_msg=f"{arch}: gradient of {spec.name}",
        )


def test_fl_gradient_check_covers_the_saturated_regime():
    cfg = make_config("msnn-fl")
    w = random_weights(cfg)
    win = random_windows()
    parts = predict_numpy(cfg, w, win.pb, win.te, win.v, win.theta, parts=True)
    demand = -(parts["a_model_brake"] + parts["a_dd_brake"])
    limit = w["mu_lim"] * 9.81 * np.cos(win.theta)
    assert (demand > 2 * limit).any() and ((demand > 0) & (demand < 0.5 * limit)).any()


def test_adam_matches_torch_optim_adam():
    rng = np.random.default_rng(0)
    start = torch.as_tensor(rng.normal(size=20))
    mine = start.clone()
    ours = Adam(mine, lr=5e-3)
    ref = start.clone().requires_grad_(True)
    opt = torch.optim.Adam([ref], lr=5e-3)
    for _ in range(50):
        grad = torch.as_tensor(rng.normal(size=20))
        ours.step(grad)
        ref.grad = grad.clone()
        opt.step()
    np.testing.assert_allclose(mine.numpy(), ref.detach().numpy(), rtol=0, atol=1e-14)


def test_adam_gives_the_bits_of_its_torch_formulation():
    """Adam's exact steps run through numpy views: the same bits as torch's operations."""
    rng = np.random.default_rng(3)
    start = torch.as_tensor(rng.normal(size=257))
    ours = Adam(start.clone(), lr=5e-3)
    theta, m, v = (
        start.clone(),
        torch.zeros(257, dtype=torch.float64),
        torch.zeros(257, dtype=torch.float64),
    )
    for t in range(1, 41):
        grad = torch.as_tensor(rng.normal(size=257) * 10.0 ** rng.uniform(-8, 3, size=257))
        ours.step(grad)
        m.lerp_(grad, 1.0 - 0.9)
        v.mul_(0.999).addcmul_(grad, grad, value=1.0 - 0.999)
        denom = (v.sqrt() / math.sqrt(1.0 - 0.999**t)).add_(1e-8)
        theta.addcdiv_(m, denom, value=-5e-3 / (1.0 - 0.9**t))
    assert torch.equal(ours.theta, theta)


@pytest.mark.parametrize("arch", ARCHITECTURES)
def test_flat_parameters_give_the_bits_of_torch_operations(arch):
    """The weights' refresh and the raw gradient (numpy views) against torch's operations."""
    _, specs, params, rng = random_flat_params(arch, seed=4, prior=1e-3)
    params.g.copy_(torch.as_tensor(rng.normal(size=params.g.shape[0])))
    weights = params.export()
    raw_grad = params.theta_grad()
    for s in specs:
        a, b = params.slices[s.name]
        raw, base = params.theta[a:b], torch.as_tensor(s.base.ravel(), dtype=torch.float64)
        w = torch.exp(raw) * base if s.kind == "exp" else raw * base
        assert torch.equal(torch.as_tensor(weights[s.name].ravel()), w), s.name
        expected = params.g[a:b] * (w if s.kind == "exp" else base)
        if s.physical and s.kind == "exp":
            expected.addcmul_(raw, torch.full_like(raw, 2e-3))
        assert torch.equal(raw_grad[a:b], expected), s.name


@pytest.mark.parametrize("seed", range(5))
def test_fl_braking_only_decelerates_and_respects_the_friction_limit(seed):
    cfg = make_config("msnn-fl")
    w = random_weights(cfg, seed=seed, spread=1.0)
    win = random_windows(S=200, seed=seed + 10)
    parts = predict_numpy(cfg, w, win.pb, win.te, win.v, win.theta, parts=True)
    limit = w["mu_lim"] * 9.81 * np.cos(win.theta)
    assert (parts["a_brake"] <= 0).all()
    assert (parts["a_brake"] >= -limit - 1e-12).all()
    assert (w["F_f"] <= 0).all() and (w["F_r"] <= 0).all() and (w["W2"] >= 0).all()
    # zero pedal, zero braking from the model-based part
    zero = predict_numpy(
        cfg, w, np.zeros((1, 10)), win.te[:1], win.v[:1], win.theta[:1], parts=True
    )
    assert zero["a_model_brake"][0] == 0.0


def test_smooth_limit_shape():
    x = np.array([0.0, 0.1, 0.5, 1.0, 2.0, 10.0, 1e9])
    f = smooth_limit(x, 8.0)
    assert f[0] == 0.0 and f[-1] == pytest.approx(1.0)
    assert np.all(np.diff(f) > 0) or np.all(np.diff(f[:-1]) > 0)
    assert f[1] == pytest.approx(0.1, rel=1e-6)  # linear well below the limit
    assert f[3] == pytest.approx(2 ** (-1 / 8))
    assert (f <= 1.0).all()
