"""The elastic core: section stiffnesses of a solid circular rod, validation."""

import math

import numpy as np
import pytest

from tailload.actuated.material import Material


def test_section_stiffnesses_of_a_solid_circle():
    # A = pi r^2, I = pi r^4 / 4, J = 2 I (any strength-of-materials text, e.g. Gere,
    # Mechanics of Materials, App. E, case 9); G = E / (2 (1 + nu)).
    e, nu, r = 200e9, 0.3, 0.002
    mat = Material(youngs_modulus=e, poisson_ratio=nu, core_radius=r)
    g = e / (2 * (1 + nu))
    area, inertia = math.pi * r**2, math.pi * r**4 / 4
    assert mat.shear == pytest.approx(g, rel=1e-15)
    np.testing.assert_allclose(
        mat.stiffness_shear_extension(), [g * area, g * area, e * area], rtol=1e-15
    )
    np.testing.assert_allclose(
        mat.stiffness_bending_torsion(), [e * inertia, e * inertia, g * 2 * inertia], rtol=1e-15
    )
    assert mat.bending_stiffness == pytest.approx(e * inertia, rel=1e-15)


def test_shear_modulus_given_directly_and_default_poisson():
    mat = Material(youngs_modulus=70e9, shear_modulus=26e9, core_radius=0.003)
    assert mat.shear == 26e9
    default = Material(youngs_modulus=100.0, core_radius=1.0)
    assert default.shear == pytest.approx(100.0 / 2.6)


def test_damping_is_stiffness_proportional():
    mat = Material(youngs_modulus=200e9, core_radius=0.002, damping=0.01)
    np.testing.assert_allclose(
        mat.damping_bending_torsion(), 0.01 * mat.stiffness_bending_torsion()
    )
    np.testing.assert_allclose(
        mat.damping_shear_extension(), 0.01 * mat.stiffness_shear_extension()
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"youngs_modulus": 0.0, "core_radius": 0.002}, "youngs_modulus: must be > 0"),
        ({"youngs_modulus": 1e9, "core_radius": -1.0}, "core_radius: must be > 0"),
        ({"youngs_modulus": 1e9, "core_radius": 0.002, "damping": -1.0}, "damping: must be >= 0"),
        ({"youngs_modulus": 1e9, "core_radius": 0.002, "poisson_ratio": 0.6}, "poisson_ratio"),
        (
            {
                "youngs_modulus": 1e9,
                "core_radius": 0.002,
                "poisson_ratio": 0.3,
                "shear_modulus": 1e9,
            },
            "not both",
        ),
        ({"youngs_modulus": float("nan"), "core_radius": 0.002}, "youngs_modulus"),
    ],
)
def test_invalid_material_is_rejected_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Material(**kwargs)
