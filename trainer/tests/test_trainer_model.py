"""The analytic network Jacobian (product of layer Jacobians) against torch.func.jacrev."""

import torch
from torch.func import jacrev, vmap

from osmc_trainer.model import CoordinateMLP

#: float64 evaluation of the same products in a different order.
JAC_TOL = 1e-12


def _check(model, q):
    model = model.double()
    phi, n = model.phi_and_jacobian(q)
    ref = vmap(jacrev(lambda x: model(x.unsqueeze(0)).squeeze(0)))(q)
    assert n.shape == ref.shape == (q.shape[0], model.r, model.n)
    torch.testing.assert_close(n, ref, rtol=JAC_TOL, atol=JAC_TOL)
    torch.testing.assert_close(phi, model(q), rtol=0, atol=0)


def test_jacobian_matches_jacrev_various_depths():
    torch.manual_seed(0)
    for n, r, hidden in [(2, 1, [7]), (3, 2, [16, 8]), (4, 2, [5, 6, 7]), (3, 1, [32, 16])]:
        q = torch.randn(11, n, dtype=torch.float64) * 2
        _check(CoordinateMLP(n, r, hidden), q)


def test_jacobian_matches_jacrev_with_normalisation_and_biases():
    torch.manual_seed(1)
    model = CoordinateMLP(3, 2, [12, 9], torch.tensor([0.1, -0.2, 0.3]), torch.tensor([0.5, 1.5, 0.3]))
    with torch.no_grad():
        for layer in model.layers:  # non-zero biases so the test does not rely on the zero init
            layer.bias.normal_()
    _check(model, torch.randn(9, 3, dtype=torch.float64))


def test_init_xavier_zero_bias():
    torch.manual_seed(2)
    model = CoordinateMLP(3, 1, [256, 128])
    for layer in model.layers:
        assert torch.count_nonzero(layer.bias) == 0
        fan_out, fan_in = layer.weight.shape
        bound = (6.0 / (fan_in + fan_out)) ** 0.5  # Glorot uniform
        assert float(layer.weight.detach().abs().max()) <= bound
        assert float(layer.weight.detach().abs().max()) > 0.9 * bound
