import numpy as np
import mcverify


def sample(wi, u):
    """Cosine-weighted directions around +z (u[:, 0] picks a lobe: one lobe here)."""
    r, phi = np.sqrt(u[:, 1]), 2 * np.pi * u[:, 2]
    wo = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(1 - r * r, 0))], axis=1)
    pdf = wo[:, 2] / np.pi
    valid = (wi[:, 2] > 0) & (wo[:, 2] > 0)  # False: no direction returned
    weight = np.full(len(wo), 0.8)  # eval * cos / pdf
    return wo, pdf, weight, valid


def eval(wi, wo):
    """A grey Lambertian: f = 0.8 / pi on the upper side."""
    return np.where((wi[:, 2] > 0) & (wo[:, 2] > 0), 0.8 / np.pi, 0.0)


def pdf(wi, wo):
    return np.where((wi[:, 2] > 0) & (wo[:, 2] > 0), wo[:, 2] / np.pi, 0.0)


# Normal, oblique and grazing incidence: sample vs pdf, weight vs eval |cos| / pdf,
# reciprocity, reachability, the exact chi-square test and the white furnace.
result = mcverify.bsdf_test(sample, eval, pdf, samples=200_000, checks=20_000, seed=1)
print(result)
assert result.accepted, result.reason
for inc in result.incident:
    print(f"theta_i = {inc.theta_deg:4.1f}: p = {inc.p_value:.3f}, albedo {inc.albedo:.6f}")
result.write_heatmap("bsdf_chi2.png", incident=2)

# The classic mistake: the weight forgot the cosine. Rejected, and the reason says where.
def sample_no_cos(wi, u):
    wo, pdf_, _, valid = sample(wi, u)
    return wo, pdf_, (0.8 / np.pi) / pdf_, valid


wrong = mcverify.bsdf_test(sample_no_cos, eval, pdf, samples=200_000, checks=20_000)
print(wrong.reason)
assert not wrong.accepted and wrong.check == "weight"
