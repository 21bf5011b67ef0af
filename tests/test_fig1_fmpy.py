"""Issue #4: Fig. 1 with the exported FMUs coupled by fmpy's FMU2Slave (tests/cosim.py, the same
Gauss-Seidel order as `tsfmu simulate`): x(0) = [1, 0.5], x_hat(0) = 0, alpha = 16, 0..10 s.

Against the independent scipy reference (tests/reference/closed_loop_ref.py): it samples as a
master that hands the controller y(t_k) over [t_k, t_k + h]; Gauss-Seidel hands it y(t_{k+1}),
an input perturbation of |y'| h, so the two differ by c h (c ~ 2-3 for x and x_hat, measured),
first order in h. With the Jacobi order the sampling is the reference's and the only difference is
the observer's own sub-step dt (first order in dt, c ~ 0.3 for x, 1.2 for x_hat).

Cost: the reference takes ~1 ms per communication step, so h = 1e-4 is compared over the first
second only (10^4 steps, ~10 s); the FMUs themselves run h = 1e-4 over the full 10 s (~2 s).
"""
import numpy as np
import pytest

import cosim

H = 1e-3
STOP = 10.0
CONVERGENCE_STOP = 1.0
STEPS = (1e-2, 1e-3, 1e-4)
# (label, export fixture, c of xi = c x2)
CASES = [("published", "exported", 0.5), ("designed", "exported_designed", 0.5),
         ("xi=-0.5x2", "exported", -0.5), ("xi=0", "exported", 0.0)]


def reference_jobs(case, export):
    label, _, c = case
    g = export.gains()
    return [(label, g, 1e-2, STOP, c), (label, g, 1e-3, STOP, c), (label, g, 1e-4, CONVERGENCE_STOP, c)]


@pytest.fixture(scope="module", autouse=True)
def prefetch(request, references):
    """All reference runs start now, in the background, while the FMU runs go on."""
    for case in CASES:
        for job in reference_jobs(case, request.getfixturevalue(case[1])):
            references.submit(*job)


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def case(request):
    label, fixture, c = request.param
    return label, request.getfixturevalue(fixture), c


def reference(references, case, h, stop):
    label, export, c = case
    t_end = STOP if h > 1e-4 else CONVERGENCE_STOP
    rows = references.get(label, export.gains(), h, t_end, c)
    n = int(round(stop / h)) + 1
    assert len(rows) >= n
    return rows[:n]


def states(r):
    return np.c_[r["x[1]"], r["x[2]"]], np.c_[r["x_hat[1]"], r["x_hat[2]"]]


def deviations(r, ref):
    """max |.| of x, x_hat, u against reference rows t, x1, x2, x1_hat, x2_hat, u."""
    assert np.abs(r["t"] - ref[:, 0]).max() < 1e-12, "same grid"
    x, xh = states(r)
    return (np.abs(x - ref[:, 1:3]).max(), np.abs(xh - ref[:, 3:5]).max(),
            np.abs(r["u[1]"] - ref[:, 5]).max())


@pytest.fixture(scope="module")
def fig1_runs():
    return {}


def fig1(case, runs):
    label, export, c = case
    if label not in runs:
        runs[label] = cosim.run(export.controller, export.plant, H, STOP, set_plant={"c": c})
    return runs[label]


def test_fig1_behaviour(case, fig1_runs):
    r = fig1(case, fig1_runs)
    t = r["t"]
    x, xh = states(r)
    assert np.allclose(x[0], [1.0, 0.5]) and np.allclose(xh[0], 0.0)
    # The closed loop converges (the figure's four curves go to 0).
    assert np.linalg.norm(x[-1]) < 1e-3, x[-1]
    assert np.linalg.norm(xh[-1]) < 1e-3, xh[-1]
    # x_hat2 reaches y = x2 within 0.1 s (|e(0)| / alpha = 0.03 s) and slides on e = 0 after.
    on = np.abs(r["e_y[1]"]) <= 1e-12
    reach = int(np.argmax(on))
    assert on[reach] and t[reach] < 0.1, f"e_y = {r['e_y[1]'][:5]}..."
    assert on[reach:].all(), f"left the surface at t = {t[reach + int(np.argmin(on[reach:]))]}"
    assert np.abs(xh[reach:, 1] - x[reach:, 1]).max() < 1e-12
    # On the surface the estimation error obeys e1' = A11 e1 with A11 = -1 in both rules (21).
    err = np.linalg.norm(x - xh, axis=1)
    late = (t >= 1.0)
    rate = np.polyfit(t[late], np.log(err[late]), 1)[0]
    assert abs(rate + 1.0) < 0.02, f"decay rate {rate}"
    assert err[-1] < 1e-4 * err[0]
    # u stays bounded, inside the model's region [-20, 20].
    assert np.isfinite(r["u[1]"]).all() and np.abs(r["u[1]"]).max() < 20.0
    assert abs(r["u[1]"][-1]) < 1e-3


def test_fig1_matches_the_scipy_reference(case, fig1_runs, references):
    ex, exh, eu = deviations(fig1(case, fig1_runs), reference(references, case, H, STOP))
    print(f"{case[0]}, h = {H}: max|x - ref| = {ex:.3e}, max|x_hat - ref| = {exh:.3e}, max|u - ref| = {eu:.3e}")
    # The Gauss-Seidel deviation c h (module doc); u = -K_z x_hat carries ||K|| ~ 10 times it.
    assert ex < 4 * H and exh < 4 * H and eu < 40 * H


def test_first_order_convergence_in_h(case, references):
    """Deviation from the reference over [0, 1 s] for h = 1e-2, 1e-3, 1e-4 (observer dt = h/10,
    so its own error stays a tenth of the coupling's): ~10 times smaller per decade."""
    label, export, c = case
    dev = {}
    for h in STEPS:
        r = cosim.run(export.controller, export.plant, h, CONVERGENCE_STOP,
                      set_controller={"dt": h / 10}, set_plant={"c": c})
        dev[h] = deviations(r, reference(references, case, h, CONVERGENCE_STOP))
        print(f"{label}, h = {h:g}: max|x - ref| = {dev[h][0]:.3e} ({dev[h][0] / h:.2f} h), "
              f"max|x_hat - ref| = {dev[h][1]:.3e} ({dev[h][1] / h:.2f} h), max|u - ref| = {dev[h][2]:.3e}")
    for coarse, fine in zip(STEPS, STEPS[1:]):
        ratios = [a / b for a, b in zip(dev[coarse], dev[fine])]
        assert all(7.0 < q < 14.0 for q in ratios), f"h {coarse:g} -> {fine:g}: ratios {ratios}"
    for h in STEPS:
        assert 0.5 * h < dev[h][0] < 4 * h and 0.5 * h < dev[h][1] < 4 * h, (h, dev[h])


def test_jacobi_coupling_matches_the_reference_to_the_observer_substep(exported, references):
    """Same sampling as the reference: what is left is the observer's first-order sub-step."""
    dt = 1e-5
    r = cosim.run(exported.controller, exported.plant, H, STOP, coupling="jacobi",
                  set_controller={"dt": dt})
    ex, exh, eu = deviations(r, reference(references, ("published", exported, 0.5), H, STOP))
    print(f"Jacobi, h = {H}, dt = {dt}: max|x - ref| = {ex:.3e}, max|x_hat - ref| = {exh:.3e}")
    assert ex < 1 * dt and exh < 3 * dt and eu < 30 * dt


def test_fig1_at_h_1e4_over_10_s(exported, fig1_runs):
    """100k FMU2Slave steps (~2 s): converges as at 1 ms, and the two runs differ by O(1 ms)."""
    r = cosim.run(exported.controller, exported.plant, 1e-4, STOP)
    x, xh = states(r)
    assert np.linalg.norm(x[-1]) < 1e-3 and np.linalg.norm(xh[-1]) < 1e-3
    coarse = fig1(("published", exported, 0.5), fig1_runs)
    xc, _ = states(coarse)
    assert np.abs(x[::10] - xc).max() < 4 * H


def test_fig1_plot(exported, fig1_runs, references, artifacts):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    case = ("published", exported, 0.5)
    r = fig1(case, fig1_runs)
    ref = reference(references, case, H, STOP)
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    for i, (name, color) in enumerate([("x[1]", "C0"), ("x[2]", "C1"), ("x_hat[1]", "C2"), ("x_hat[2]", "C3")]):
        label = name.replace("x_hat", "x\u0302").replace("[", "").replace("]", "")
        ax.plot(r["t"], r[name], color=color, lw=1.6, ls="--" if "hat" in name else "-", label=label)
        ax.plot(ref[:, 0], ref[:, 1 + i], color="k", lw=0.7, ls=":")
    ax.plot([], [], color="k", lw=0.7, ls=":", label="scipy reference")
    ax.set_xlabel("t [s]")
    ax.set_title("Fig. 1: exported FMUs coupled by fmpy FMU2Slave (Gauss-Seidel, h = 1 ms)")
    ax.grid(alpha=0.3)
    ax.legend(ncol=5, fontsize=8, loc="upper right")
    fig.tight_layout()
    out = artifacts / "fig1_fmpy.png"
    fig.savefig(out)
    plt.close(fig)
    assert out.stat().st_size > 10_000
