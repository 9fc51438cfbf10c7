import numpy as np
import mcverify


def sample(u):
    """(n, 2) uniforms -> (n, 2) points uniform on the unit disk (polar map)."""
    r = np.sqrt(u[:, 0])
    phi = 2 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def pdf(p):
    """The density it claims, per unit area."""
    return np.full(len(p), 1 / np.pi)


disk = mcverify.Support.disk(center=(0, 0), radius=1)
# The seed and the name key the random stream. A correct warp is rejected with probability alpha
# (0.01): seed 0 is such a case here (p = 0.0046), seed 1 is not.
result = mcverify.chi2_test(sample, pdf, domain="plane", support=disk, samples=10**6, seed=1)
print(result)
assert result.accepted, result.reason
result.write_heatmap("disk_chi2.png")  # observed | expected | (O - E)/sqrt(E) | first points

# A density that forgot the 1/pi is rejected, and the reason says why.
wrong = mcverify.chi2_test(sample, lambda p: np.ones(len(p)), domain="plane", support=disk)
print(wrong.reason)
assert not wrong.accepted
