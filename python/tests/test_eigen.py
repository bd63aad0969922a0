"""K and M from the module, as scipy.sparse matrices, give the 20 lowest
frequencies that `grainwave modes` wrote to modes.h5 (window of the lowest
modes, block shift-invert Lanczos) to 1e-10 relative: once by a dense
generalized eigensolver (scipy.linalg.eigh) and once by scipy's own
shift-invert Lanczos (scipy.sparse.linalg.eigsh)."""

import os
import tempfile

from common import SMALL_CASE, Checks, require, run_cli

gw, np, h5py, sparse, linalg, splinalg = require(
    "grainwave", "numpy", "h5py", "scipy.sparse", "scipy.linalg", "scipy.sparse.linalg")


def frequencies(omega2):
    return np.sign(omega2) * np.sqrt(np.abs(omega2)) / (2 * np.pi)


def main():
    t = Checks()
    case = gw.load_case(SMALL_CASE)
    with tempfile.TemporaryDirectory(prefix="grainwave-py-") as tmp:
        run_cli("modes", SMALL_CASE, tmp)
        with h5py.File(os.path.join(tmp, "modes.h5"), "r") as f:
            reference = f["window/frequency"][()]
    t.check(reference.shape == (20,), "modes.h5 holds the 20 lowest modes")
    system = gw.ModesSystem(case, gw.prepare_packing(case))
    K, M = system.K, system.M
    n = K.shape[0]
    t.check(sparse.isspmatrix_csr(K) and sparse.isspmatrix_csr(M), "K and M are CSR matrices")
    t.check(K.shape == (n, n) and M.shape == (n, n) and n == len(system.dofs), "shapes (ndof, ndof)")
    t.check(abs(K - K.T).max() <= 1e-12 * abs(K).max(), "K is symmetric")
    t.check(np.array_equal(M.diagonal(), system.mass) and M.nnz == n, "M is the diagonal mass")

    dense = linalg.eigh(K.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, 19])
    rel = np.max(np.abs(frequencies(dense) - reference) / np.abs(reference))
    print("dense eigh: largest relative difference %.3e" % rel)
    t.check(rel <= 1e-10, "dense eigh: 20 lowest frequencies equal modes.h5 to 1e-10 (%.2e)" % rel)

    sigma = -0.01 * dense[0] if dense[0] > 0 else -1.0
    w2 = splinalg.eigsh(K.tocsc(), k=20, M=M.tocsc(), sigma=sigma, which="LM", return_eigenvectors=False, tol=1e-14)
    rel = np.max(np.abs(frequencies(np.sort(w2)) - reference) / np.abs(reference))
    print("eigsh shift-invert: largest relative difference %.3e" % rel)
    t.check(rel <= 1e-10, "eigsh: 20 lowest frequencies equal modes.h5 to 1e-10 (%.2e)" % rel)
    t.finish()


if __name__ == "__main__":
    main()
