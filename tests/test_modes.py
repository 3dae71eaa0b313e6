"""Natural frequencies and mode shapes (issue 19) against closed forms."""
import math

import numpy as np
import pytest

from dames_core import api
from dames_core.errors import UsageError
from dames_core.model import (Characteristic, CodeSections, Element, Joint, Model,
                              PrimaryCoordinate)
from dames_core.modes import eigenpairs, motion_spectrum, quasi_static_warning
from conftest import EXAMPLES
from models import beam_model

E, A, I, L = 2e11, 1e-3, 1e-6, 2.0
NO_CODE = dict(uscons="ntc=0\nnsc=0\nreturn\n", usload="return\n", drive="return\n")


def static(model):
    model.char.kd = 2
    model.code = CodeSections(**NO_CODE)
    return model


# -- the eigenproblem -----------------------------------------------------------------------
def test_massless_freedoms_are_condensed_not_infinite():
    """Two springs in series (k1 to ground, k2 on), the mass at the far end only: one
    frequency, 1 / (1/k1 + 1/k2) / m; the middle freedom is condensed away."""
    k1, k2, m = 3.0, 6.0, 2.0
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    w2, U = eigenpairs(K, np.array([0.0, m]), 2)
    assert w2.shape == (1,) and w2[0] == pytest.approx(1.0 / (1 / k1 + 1 / k2) / m)
    assert U[0, 0] / U[0, 1] == pytest.approx(k2 / (k1 + k2))      # u_s = -K_ss^-1 K_sm u_m
    assert m * U[0, 1] ** 2 == pytest.approx(1.0)                  # M-normalized


# -- the massless cantilever with a tip mass --------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 8])
def test_cantilever_tip_mass(n):
    """f = sqrt(3 EI / (m L^3)) / 2 pi (bending), sqrt(EA / (m L)) / 2 pi (axial), for any
    number of massless elements (the condensation is exact)."""
    m = 3.0
    model = static(beam_model(n=n))
    model.joints[-1].xma = m
    r = api.run(model, modes=3)
    f = r.extras["frequencies"][0]
    assert f[0] == pytest.approx(math.sqrt(3 * E * I / (m * L ** 3)) / (2 * math.pi), rel=1e-9)
    assert f[1] == pytest.approx(math.sqrt(E * A / (m * L)) / (2 * math.pi), rel=1e-9)
    assert np.isnan(f[2])                       # two freedoms have mass: two modes
    assert r.extras["mode_shapes"].shape == (1, 3, 3 * n)
    assert r.extra_labels["frequencies"] == ["f1", "f2", "f3"]


def test_cantilever_tip_inertia_turns_with_its_element():
    """A moment of inertia J alone at the tip (it turns with the last element of its
    path): the tip's translations are massless and condensed, and under a pure moment
    the tip turns by M L / EI, so f = sqrt(EI / (L J)) / 2 pi."""
    J = 0.2
    model = static(beam_model(n=4))
    model.joints[-1].xmoi = J
    f = api.run(model, modes=2).extras["frequencies"][0]
    assert f[0] == pytest.approx(math.sqrt(E * I / (L * J)) / (2 * math.pi), rel=1e-9)
    assert np.isnan(f[1])


# -- the simply supported beam with lumped masses ------------------------------------------------
def simply_supported(n, rho_a=7.85):
    """Pinned at joint 1, a roller at joint n + 1; rho A L / n at every interior joint,
    half of it at the ends (their translations along the beam carry it)."""
    model = static(beam_model(n=n, I=1e-7, base="pinned", tip="roller"))
    for j, joint in enumerate(model.joints):
        joint.xma = rho_a * L / n * (0.5 if j in (0, n) else 1.0)
    return model


def test_simply_supported_beam_converges_and_its_shapes_are_sines():
    rho_a, Ib = 7.85, 1e-7
    exact = math.pi / (2 * L ** 2) * math.sqrt(E * Ib / rho_a)
    errors = []
    for n in (4, 8, 16):
        r = api.run(simply_supported(n, rho_a), modes=4)
        f = r.extras["frequencies"][0]
        errors.append(abs(f[0] / exact - 1))
        if n == 16:
            assert errors[-1] < 0.01
            U = r.extras["mode_shapes"][0]
            # the y' translations of the interior joints 2..n (freedoms 3(j-2)+3)
            x = np.arange(1, n) * L / n
            y = U[:, [3 * (j - 2) + 2 for j in range(2, n + 1)]]
            for k in (1, 2, 3):
                s = np.sin(k * math.pi * x / L)
                assert abs(y[k - 1] @ s) / (np.linalg.norm(y[k - 1]) * np.linalg.norm(s)) \
                    == pytest.approx(1.0, abs=1e-3)
            assert f[1] / f[0] == pytest.approx(4.0, rel=0.03)   # (k pi / L)^2 sqrt(EI/rho A)
    assert errors[0] > errors[1] > errors[2]


# -- the portal frame -------------------------------------------------------------------------------
def test_portal_frame_sway_frequency():
    """Pinned bases, rigid corners, mass m at each top corner.  Slope-deflection (the
    columns' axial and the beam's axial stretch neglected): the corners turn theta under
    a sway delta, M_col = 3 EI/h (theta - delta/h), M_beam = 6 EI/b theta, M_col + M_beam
    = 0 at a corner; the shear 2 * 3 EI/h^2 (delta/h - theta) gives the lateral
    stiffness k = (6 EI / h^3) * 2h / (b + 2h), f = sqrt(k / 2m) / 2 pi."""
    model = api.load(EXAMPLES / "portal-frame.dat")
    model.code = CodeSections(**NO_CODE)
    m, h, b = 500.0, 3.0, 4.0
    for e in model.elements:
        e.ar *= 1e4                 # axially stiff: the closed form's assumption
    model.joints[1].xma = model.joints[2].xma = m
    EI = model.char.el * model.elements[0].ami
    k = 6 * EI / h ** 3 * 2 * h / (b + 2 * h)
    f = api.run(model, modes=2).extras["frequencies"][0]
    assert f[0] == pytest.approx(math.sqrt(k / (2 * m)) / (2 * math.pi), rel=1e-4)


# -- the pendulum held by a torsion spring, at its equilibrium (kd = 3) -------------------------------
def test_pendulum_on_a_torsion_spring_small_oscillations():
    """V = k (phi - phi0)^2 / 2 + m g L sin(phi) (phi from +x, y = L sin phi): the
    equilibrium has V' = k (phi - phi0) + m g L cos(phi) = 0 and the kinetic energy
    m L^2 phidot^2 / 2, so w^2 = V''(phi_eq) / (m L^2), V'' = k - m g L sin(phi_eq)."""
    k, phi0, m, g, Lp = 40.0, 0.3, 2.0, 9.81, 1.5
    char = Characteristic(nel=1, nco=1, nj=2, kd=3, gr=g, el=1.0, npc=1)
    model = Model(char=char,
                  elements=[Element(ne=1, cl=Lp, ialv=1, nii=1, nti=2, N=(1, 5, 5, 2, 3, 4),
                                    ar=1.0, ami=1.0)],
                  joints=[Joint(jn=1), Joint(jn=2, xma=m, path=[1])],
                  primaries=[PrimaryCoordinate(k=1, ti=0.0, npf=1, elements=[1])],
                  code=CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload="return\n",
                                    drive=f"fpc(1)={k}*({phi0}-ti(1))\nreturn\n"))
    r = api.run(model, modes=1)
    phi = r.q[-1, 0]
    assert k * (phi - phi0) + m * g * Lp * math.cos(phi) == pytest.approx(0.0, abs=1e-8)
    w2 = (k - m * g * Lp * math.sin(phi)) / (m * Lp ** 2)
    f = math.sqrt(w2) / (2 * math.pi)
    assert r.info["small_oscillation_frequencies"] == [pytest.approx(f, rel=1e-9)]
    assert r.extras["frequencies"][-1, 0] == pytest.approx(f, rel=1e-9)
    assert np.isnan(r.extras["frequencies"][0, 0]) or r.n == 1


# -- the symmetric four-bar with an elastic coupler ---------------------------------------------------
def parallelogram(steps=40):
    """The example four-bar made a parallelogram (crank and rocker 0.1 m, coupler and
    ground 0.4 m), the same section everywhere, 0.5 kg at B and at C, both ground
    rotations held: mirror-symmetric about the ground's bisector, so the configuration at
    crank angle theta and at pi - theta are mirror images.  The crank turns from 0.5 to
    pi - 0.5 rad in ``steps`` steps."""
    model = api.load(EXAMPLES / "fourbar.dames")
    w = math.pi - 1.0
    model.code.uscons = model.code.uscons.replace("2*pi*tm+0.5", f"{w!r}*tm+0.5") \
        .replace("pttc(1)=2*pi", f"pttc(1)={w!r}")
    model.char.dt, model.char.tt, model.char.ntf = 1.0 / steps, 1.0, 8
    crank, coupler, rocker = model.elements[:3]
    crank.N, coupler.N, rocker.N = (9, 9, 9, 3, 1, 2), (4, 1, 2, 7, 5, 6), (9, 9, 9, 8, 5, 6)
    crank.cl, coupler.cl, rocker.cl, model.elements[3].cl = 0.1, 0.4, 0.1, 0.4
    model.estimates = [0.5, 0.0, 0.5]
    model.joints[1].xma = model.joints[2].xma = 0.5
    return model


def test_symmetric_fourbar_frequencies_are_continuous_and_mirror_symmetric():
    r = api.run(parallelogram(), modes=3)
    f = r.extras["frequencies"]
    assert f.shape == (41, 3) and np.all(np.isfinite(f))
    assert np.allclose(r.q[:, 0] + r.q[::-1, 0], math.pi)      # mirror positions
    assert np.allclose(f, f[::-1], rtol=1e-8)
    # smooth curves: small steps, and no kink (a swap of two modes would be one)
    step = np.abs(np.diff(f, axis=0))
    assert (step / f[:-1]).max() < 0.1
    assert (np.abs(np.diff(f, 2, axis=0)).max(axis=0) <= 0.5 * step.max(axis=0) + 1e-9).all()
    # the continued shapes: each next to the previous one (sign and order followed)
    U = r.extras["mode_shapes"]
    for i in range(1, r.n):
        dots = np.einsum("kj,kj->k", U[i], U[i - 1]) / (
            np.linalg.norm(U[i], axis=1) * np.linalg.norm(U[i - 1], axis=1))
        assert dots.min() > 0.9


# -- the quasi-static check --------------------------------------------------------------------------
def test_quasi_static_warning_names_time_frequency_and_ratio():
    """A crank at 8 Hz whose follower moves with its 2nd harmonic: f1 = 38 Hz at some
    step is only 2.4x the 16 Hz: the sentence of the issue."""
    t = np.linspace(0.0, 1.0, 201)
    crank = 2 * np.pi * 8 * t
    follower = 0.2 * np.sin(crank) + 0.05 * np.sin(2 * crank)
    motion = motion_spectrum(t, np.column_stack([crank, follower]), ["crank.angle", "phi2"],
                             {0})
    assert motion["highest"] == pytest.approx(16.0)
    assert list(motion["harmonics"]) == [pytest.approx(8.0), pytest.approx(16.0)]
    f = np.full((201, 2), 100.0)
    f[42] = (38.4, 90.0)
    assert quasi_static_warning(t, f, motion) == (
        "f1 = 38.4 Hz at t = 0.21 s is only 2.4x the 16 Hz the crank's 2nd harmonic excites: "
        "the quasi-static elastic results are not reliable there")
    assert quasi_static_warning(t, f, motion, ratio=2.0) is None


def test_run_warns_once_when_the_structure_is_too_soft_for_the_motion():
    model = parallelogram()
    for e in model.elements[:3]:
        e.ami *= 1e-4          # a limp linkage
        e.ar *= 1e-4
    r = api.run(model, modes=2, quasi_static_ratio=1e6)
    found = [w for w in r.warnings if w.startswith("f1 = ")]
    assert len(found) == 1 and "phi1's speed excites" in found[0]
    assert r.info["motion_frequencies"][0] == pytest.approx((math.pi - 1) / (2 * math.pi))


def test_bad_options_are_clear_errors():
    with pytest.raises(UsageError, match="modes must be a whole number >= 0"):
        api.run(static(beam_model(n=1)), modes=-1)
    with pytest.raises(UsageError, match="quasi_static_ratio must be a number > 0"):
        api.run(static(beam_model(n=1)), modes=1, quasi_static_ratio=0)


def test_frequencies_csv(tmp_path):
    from dames_core.io.results_files import write_results
    model = static(beam_model(n=2))
    model.joints[-1].xma = 3.0
    write_results(api.run(model, modes=2), tmp_path, "beam", ("csv",))
    head = (tmp_path / "beam_frequencies.csv").read_text().splitlines()[0]
    assert head == "t,f1,f2"


def test_cli_modes_option(tmp_path):
    from dames_core import cli
    model = static(beam_model(n=2))
    model.joints[-1].xma = 3.0
    api.save(model, tmp_path / "beam.dames")
    assert cli.main(["run", str(tmp_path / "beam.dames"), "--modes", "2", "--format", "csv",
                     "--quiet"]) == 0
    assert (tmp_path / "beam_frequencies.csv").exists()


def test_sparse_shift_invert_agrees_with_the_dense_condensation():
    """Above 200 freedoms K is sparse and the shift-invert Lanczos iteration (the massless
    rotations condensed implicitly) gives the dense Guyan condensation's modes."""
    from assemblies import assembly_of
    from dames_core.modes import StructureModes
    asm = assembly_of(simply_supported(80))
    st = asm.structure()
    assert st.sparse
    modes = StructureModes(st, asm.masses())
    f, U, d = modes.at(np.zeros(0), 4)
    K = st.stiffness(st.element_matrices(np.zeros(0))[0]).toarray()
    w2, V = eigenpairs(K, d, 4)
    np.testing.assert_allclose(f, np.sqrt(w2) / (2 * np.pi), rtol=1e-9)
    for u, v in zip(U, V):
        assert abs(u @ (d * v)) == pytest.approx(1.0, abs=1e-8)   # the same shape


def test_a_mechanism_gets_the_static_solves_diagnosis():
    """A beam on a pin alone turns freely: no frequencies, the structure's own message."""
    model = static(beam_model(n=2, base="pinned"))
    model.joints[-1].xma = 1.0
    from assemblies import assembly_of
    from dames_core.errors import AnalysisFailure
    from dames_core.modes import StructureModes
    asm = assembly_of(model)
    with pytest.raises(AnalysisFailure, match="not restrained: the structure is a mechanism"):
        StructureModes(asm.structure(), asm.masses()).at(np.zeros(0), 2)
