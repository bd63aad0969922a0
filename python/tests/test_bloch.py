"""The crystal's Bloch dispersion through the module against the closed form
of the layer chain (docs/theory.md section 9): along q = (0, 0, q) the P
branch is w0 |sin(q h / 2)| exactly, for the frictionless crystal and with
tangential springs and rotations; q_path's points and bloch_branches' shape."""

from common import Checks, require

gw, np = require("grainwave", "numpy")


def main():
    t = Checks()
    spec = gw.FccSpec(overlap=1e-6)
    for tangential in (False, True):
        law = gw.ContactLaw()
        law.tangential = tangential
        crystal = gw.BlochCrystal(spec, law)
        closed = gw.p_wave_closed_form(spec, law)
        t.check(crystal.dofs == (6 if tangential else 3), "dofs per particle")
        h = crystal.layer_spacing
        q = gw.q_path(np.array([[0, 0, 0], [0, 0, np.pi / h]]), 16)
        t.check(q.shape == (17, 3), "q_path: 16 points per segment plus the last corner")
        branches = gw.bloch_branches(crystal, q)
        t.check(branches.shape == (17, crystal.dofs), "branches shape (n, dofs)")
        f_closed = closed.omega(q[:, 2]) / (2 * np.pi)
        # The P branch is one of the branches at each q: the nearest one.
        worst = 0.0
        for i in range(1, len(q)):
            worst = max(worst, np.min(np.abs(branches[i] - f_closed[i])) / f_closed[i])
        print("tangential=%s: P branch vs closed form, largest relative difference %.2e" % (tangential, worst))
        t.check(worst <= 1e-10, "P branch equals w0 |sin(q h / 2)| (tangential=%s)" % tangential)
        t.check(abs(closed.speed - closed.omega0 * h / 2) <= 1e-12 * closed.speed, "V = w0 h / 2")
        D = crystal.dynamical_matrix(q[5])
        t.check(D.shape == (crystal.dofs,) * 2 and np.allclose(D, D.conj().T, rtol=0, atol=1e-9 * abs(D).max()),
                "D(q) is Hermitian")
        t.check(np.allclose(np.sort(np.linalg.eigvalsh(D)), crystal.omega2(q[5]), rtol=0,
                            atol=1e-10 * abs(D).max()),
                "omega2(q) are the eigenvalues of D(q)")
    t.finish()


if __name__ == "__main__":
    main()
