import math

import numpy as np
import pytest
import torch

from goalgan_core.config import EnvConfig, TRPOConfig
from goalgan_core.tasks import make_task
from goalgan_core.learner.baseline import LinearFeatureBaseline, linear_features
from goalgan_core.learner.cg import backtracking_line_search, conjugate_gradient
from goalgan_core.learner.gae import gae_advantages
from goalgan_core.learner.policy import GaussianMLPPolicy, NumpyPolicy, gaussian_kl, gaussian_log_prob
from goalgan_core.learner.trpo import gaussian_fisher_product, trpo_update


@pytest.mark.parametrize("gamma", [0.9, 0.99, 1.0])
@pytest.mark.parametrize("lam", [0.0, 0.5, 0.95, 1.0])
def test_gae_closed_form(gamma, lam):
    # one slot, an episode of 4 steps with reward only at the end, then a 2-step episode
    rewards = np.array([0, 0, 0, 1, 0, 1.0])[:, None]
    dones = np.array([0, 0, 0, 1, 0, 1], dtype=bool)[:, None]
    values = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])[:, None]
    adv, ret = gae_advantages(rewards, values, dones, gamma, lam)
    # returns are discounted within each episode only
    np.testing.assert_allclose(ret[:, 0], [gamma**3, gamma**2, gamma, 1, gamma, 1])
    # reference: explicit sums over each episode
    expected = []
    for start, end in ((0, 4), (4, 6)):
        r, v = rewards[start:end, 0], np.append(values[start:end, 0], 0.0)
        delta = r + gamma * v[1:] - v[:-1]
        for t in range(end - start):
            expected.append(sum((gamma * lam) ** k * delta[t + k] for k in range(end - start - t)))
    np.testing.assert_allclose(adv[:, 0], expected, atol=1e-12)


def test_gae_lambda_one_is_return_minus_value():
    rng = np.random.default_rng(0)
    rewards = rng.random((7, 3))
    dones = np.zeros((7, 3), dtype=bool); dones[-1] = True; dones[2, 1] = True
    values = rng.random((7, 3))
    adv, ret = gae_advantages(rewards, values, dones, 0.97, 1.0)
    np.testing.assert_allclose(adv, ret - values, atol=1e-12)


def test_conjugate_gradient_solves_3x3():
    A = torch.tensor([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]], dtype=torch.float64)
    b = torch.tensor([1.0, 2.0, 3.0], dtype=torch.float64)
    x = conjugate_gradient(lambda v: A @ v, b, iters=10)
    torch.testing.assert_close(x, torch.linalg.solve(A, b))
    # with exact arithmetic CG needs at most n = 3 iterations
    x3 = conjugate_gradient(lambda v: A @ v, b, iters=3)
    torch.testing.assert_close(x3, torch.linalg.solve(A, b))


def test_line_search_accepts_first_improving_step_and_rolls_back():
    x0 = torch.tensor([1.0])
    # loss (x-0.5)^2, kl = (x - x0)^2; full step of 1 would overshoot to x=0 (kl 1 > 0.3)
    evaluate = lambda x: (float((x - 0.5) ** 2), float((x - x0) ** 2))
    x, ok, n = backtracking_line_search(evaluate, x0, torch.tensor([1.0]), 0.25, max_kl=0.3, ratio=0.5)
    assert ok and n == 2 and float(x) == pytest.approx(0.5)
    x, ok, n = backtracking_line_search(evaluate, x0, torch.tensor([-1.0]), 0.25, max_kl=0.3, max_backtracks=4)
    assert not ok and n == 4 and float(x) == 1.0  # every step makes the loss worse: rollback


def test_gaussian_log_prob_and_kl_known_values():
    mean, log_std = torch.zeros(1, 2), torch.zeros(1, 2)
    assert float(gaussian_log_prob(torch.zeros(1, 2), mean, log_std)) == pytest.approx(-math.log(2 * math.pi))
    kl = gaussian_kl(torch.zeros(1, 1), torch.zeros(1, 1), torch.ones(1, 1), torch.tensor([[math.log(2.0)]]))
    assert float(kl) == pytest.approx(math.log(2) + (1 + 1) / 8 - 0.5)


def _mean_kl_hessian(policy, obs):
    """The Hessian of the mean KL(pi_old || pi_theta) at theta_old, entry by entry (torch's dense
    Hessian of the KL as a function of the flat trainable parameters): what a Fisher product is."""
    params = policy.trainable_parameters()
    flat = torch.cat([p.detach().reshape(-1) for p in params])
    sizes = [p.numel() for p in params]
    with torch.no_grad():
        old_mean, old_log_std = policy(obs)
    name_of = {id(p): n for n, p in policy.named_parameters()}
    names = [name_of[id(p)] for p in params]

    def mean_kl(theta):
        values = {n: t.reshape(p.shape) for n, t, p in zip(names, torch.split(theta, sizes), params)}
        mean, log_std = torch.func.functional_call(policy, values, (obs,))
        return gaussian_kl(old_mean, old_log_std, mean, log_std).mean()

    return torch.autograd.functional.hessian(mean_kl, flat)


@pytest.mark.parametrize("learn_std", [True, False])
def test_both_fisher_products_are_the_hessian_of_the_mean_kl(learn_std):
    """The whole-batch closed form (``trpo.gaussian_fisher_product``) and the chunked one
    (``ChunkedBatch.fisher_product``), the two the profiles use, against the dense Hessian and
    each other."""
    from goalgan_core.learner.chunked import ChunkedBatch

    torch.manual_seed(0)
    policy = GaussianMLPPolicy(7, 3, (8, 8), init_std=0.7, learn_std=learn_std)
    obs, actions, adv = _trpo_batch(n=600)
    v = torch.as_tensor(np.random.default_rng(1).normal(size=sum(p.numel() for p in policy.trainable_parameters())),
                        dtype=torch.float32)
    expected = _mean_kl_hessian(policy, obs) @ v + 0.1 * v
    whole = gaussian_fisher_product(policy, obs, 0.1)(v)
    torch.testing.assert_close(whole, expected, rtol=1e-4, atol=1e-5)
    for products, forward in [("torch", "torch"), ("numpy", "torch"), ("torch", "numpy"), ("numpy", "numpy")]:
        # the same passes on torch's BLAS and on numpy's, on activations from either
        chunked = ChunkedBatch(policy, obs, actions, adv, chunk_rows=256, threads=2,
                               products=products, forward=forward).fisher_product(0.1)(v)
        assert chunked.dtype == torch.float32 and chunked.shape == v.shape
        torch.testing.assert_close(chunked, expected, rtol=1e-4, atol=1e-5)
        torch.testing.assert_close(chunked, whole, rtol=1e-5, atol=1e-6)


def test_trpo_step_improves_surrogate_within_kl_bound():
    torch.manual_seed(0)
    policy = GaussianMLPPolicy(3, 2, (32, 32))
    obs = torch.randn(2000, 3)
    with torch.no_grad():
        mean, log_std = policy(obs)
        actions = mean + log_std.exp() * torch.randn_like(mean)
    advantages = actions[:, 0] - obs[:, 0]  # reward acting like the first input
    for max_kl in (0.01, 0.05):
        p = GaussianMLPPolicy(3, 2, (32, 32)); p.load_state_dict(policy.state_dict())
        with torch.no_grad():
            old_mean, old_log_std = p(obs)
        stats = trpo_update(p, obs, actions, advantages, TRPOConfig(max_kl=max_kl))
        with torch.no_grad():
            new_mean, new_log_std = p(obs)
            kl = float(gaussian_kl(old_mean, old_log_std, new_mean, new_log_std).mean())
        assert stats.linesearch_success
        assert kl <= max_kl + 1e-6 and kl == pytest.approx(stats.mean_kl, rel=1e-4)
        assert kl > 0.3 * max_kl  # the step uses the trust region, not a timid fraction of it
        assert stats.loss_after < stats.loss_before


def test_numpy_actor_matches_torch_mean():
    torch.manual_seed(1)
    task = make_task(EnvConfig(name="point-maze"))  # observation: position and velocity (4), goal 2
    policy = GaussianMLPPolicy(6, 2, (8, 8))
    x = np.random.default_rng(0).normal(size=(10, 6))
    with torch.no_grad():
        expected = policy(torch.as_tensor(x, dtype=torch.float32))[0].numpy()
    np.testing.assert_allclose(policy.numpy_actor()(x, None), expected, rtol=1e-5, atol=1e-6)
    wrapped = NumpyPolicy(policy, task)
    np.testing.assert_allclose(wrapped.act(x[0, :4], x[0, 4:]), expected[0], rtol=1e-5, atol=1e-6)
    assert wrapped.act(x[:, :4], x[:, 4:]).shape == (10, 2)
    with pytest.raises(ValueError, match="this policy takes 6"):
        wrapped.act(x[0, :3], x[0, 4:])


def test_linear_baseline_fits_linear_targets_exactly():
    rng = np.random.default_rng(0)
    obs = rng.uniform(-2, 2, size=(500, 3))
    t = rng.integers(0, 300, size=500)
    coeffs = rng.normal(size=linear_features(obs, t).shape[1])
    target = linear_features(obs, t) @ coeffs
    baseline = LinearFeatureBaseline()
    np.testing.assert_array_equal(baseline.predict(obs, t), 0)  # unfitted: zero
    baseline.fit(obs, t, target)
    np.testing.assert_allclose(baseline.predict(obs, t), target, atol=1e-5)


def _trpo_batch(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    obs = torch.as_tensor(rng.normal(size=(n, 7)), dtype=torch.float32)
    actions = torch.as_tensor(rng.normal(size=(n, 3)), dtype=torch.float32)
    adv = torch.as_tensor(rng.normal(size=n), dtype=torch.float32)
    return obs, actions, adv


@pytest.mark.parametrize("products,forward", [("torch", "torch"), ("numpy", "torch"), ("numpy", "numpy")])
def test_chunked_trpo_gives_the_same_step_at_any_thread_count_and_matches_the_whole_batch(products, forward):
    obs, actions, adv = _trpo_batch(n=5000)
    results = {}
    for name, chunk_rows, threads in [("whole", 0, 1), ("one", 1024, 1), ("two", 1024, 2), ("three", 1024, 3)]:
        torch.manual_seed(0)
        policy = GaussianMLPPolicy(7, 3, (16, 16))
        cfg = TRPOConfig(chunk_rows=chunk_rows, products=products, forward=forward)
        stats = trpo_update(policy, obs, actions, adv, cfg, threads=threads)
        results[name] = (torch.nn.utils.parameters_to_vector(policy.parameters()).detach().numpy(), stats)
    for name in ("two", "three"):  # bit-identical: fixed chunks, partial sums added in chunk order
        np.testing.assert_array_equal(results[name][0], results["one"][0])
        assert results[name][1] == results["one"][1]
    np.testing.assert_allclose(results["one"][0], results["whole"][0], rtol=1e-4, atol=1e-5)
    assert results["one"][1].linesearch_success and results["one"][1].mean_kl <= TRPOConfig().max_kl


@pytest.mark.parametrize("route", [{"chunk_rows": 0}, {"chunk_rows": 1024, "products": "torch", "forward": "torch"},
                                   {"chunk_rows": 1024, "products": "numpy", "forward": "torch"},
                                   {"chunk_rows": 1024, "products": "numpy", "forward": "numpy"}])
def test_trpo_stats_are_the_loss_and_kl_at_the_parameters_it_leaves(route):
    """An accepted step reports the line search's own evaluation, a rollback the old
    parameters' (KL exactly 0): both equal a fresh evaluation at the parameters left behind."""
    obs, actions, adv = _trpo_batch(n=4000, seed=3)
    # constant advantages normalise to 0: no step lowers the surrogate, so TRPO rolls back
    for accepted, advantages in ((True, adv), (False, torch.ones_like(adv))):
        norm = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        torch.manual_seed(0)
        policy = GaussianMLPPolicy(7, 3, (16, 16))
        before = torch.nn.utils.parameters_to_vector(policy.parameters()).detach().clone()
        with torch.no_grad():
            old_mean, old_log_std = policy(obs)
            old_logp = gaussian_log_prob(actions, old_mean, old_log_std)
        stats = trpo_update(policy, obs, actions, advantages, TRPOConfig(**route))
        with torch.no_grad():
            mean, log_std = policy(obs)
            kl = float(gaussian_kl(old_mean, old_log_std, mean, log_std).mean())
            loss = float(-(torch.exp(gaussian_log_prob(actions, mean, log_std) - old_logp) * norm).mean())
        assert stats.mean_kl == pytest.approx(kl, rel=1e-4, abs=1e-9)
        assert stats.loss_after == pytest.approx(loss, rel=1e-4, abs=1e-9)
        assert stats.linesearch_success == accepted
        if accepted:
            assert 0 < stats.mean_kl <= TRPOConfig().max_kl and stats.linesearch_steps < TRPOConfig().max_backtracks
        else:
            assert stats.mean_kl == 0.0 and stats.linesearch_steps == TRPOConfig().max_backtracks
            assert torch.equal(torch.nn.utils.parameters_to_vector(policy.parameters()), before)


@pytest.mark.parametrize("learn_std", [True, False])
def test_numpy_passes_give_torchs_loss_gradient_and_kl(learn_std):
    """``trpo.forward = 'numpy'`` writes the surrogate's gradient out (J^T of d loss / d mean
    and the log-std's closed form) and runs the line search's passes in numpy: against torch's
    forward passes and autograd on the same batch, at the old parameters and at moved ones."""
    from goalgan_core.learner.chunked import ChunkedBatch

    torch.manual_seed(0)
    policy = GaussianMLPPolicy(7, 3, (16, 16), init_std=0.7, learn_std=learn_std)
    obs, actions, adv = _trpo_batch(n=3000, seed=5)
    params = policy.trainable_parameters()
    on = {forward: ChunkedBatch(policy, obs, actions, adv, chunk_rows=1024, threads=2, forward=forward)
          for forward in ("torch", "numpy")}
    (loss_t, grad_t), (loss_n, grad_n) = (on[f].loss_and_grad(params) for f in ("torch", "numpy"))
    assert grad_n.dtype == torch.float32 and grad_n.shape == grad_t.shape
    assert loss_n == pytest.approx(loss_t, rel=1e-5, abs=1e-7)
    torch.testing.assert_close(grad_n, grad_t, rtol=1e-4, atol=1e-6)
    assert on["numpy"].loss_and_kl() == pytest.approx(on["torch"].loss_and_kl(), rel=1e-5, abs=1e-7)
    moved = torch.nn.utils.parameters_to_vector(params).detach() + 0.05 * torch.randn(grad_t.shape)
    torch.nn.utils.vector_to_parameters(moved, params)
    (loss_t, kl_t), (loss_n, kl_n) = on["torch"].loss_and_kl(), on["numpy"].loss_and_kl()
    assert kl_t > 1e-4 and kl_n == pytest.approx(kl_t, rel=1e-4)
    assert loss_n == pytest.approx(loss_t, rel=1e-4, abs=1e-7)
