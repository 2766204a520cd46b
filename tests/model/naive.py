"""Slow, obviously correct twins of the model's pieces (scipy, no numba kernels)."""

from __future__ import annotations

from scipy.integrate import solve_ivp


def averaged_flow_with_hazard(laws, c, r, y0, v0, t_eval):
    """Averaged equation of component ``c`` plus the integrated hazard of rule ``r``.

    ``E_p = E - v**2/2 - U``; ``y'' = -U' + (2/d) E_p g``; ``Lambda' = max(0, rho v)``.
    Integrated by scipy's DOP853 at tight tolerance.
    """
    E, d = laws.E, laws.d

    def rhs(t, s):
        y, v, _ = s
        Ep = E - 0.5 * v * v - laws.U(y)
        return [v, -laws.dU(y) + 2.0 / d * Ep * laws.dlogG(c, y),
                max(0.0, laws.capture_density(r, y) * v)]

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), [y0, v0, 0.0], method="DOP853", rtol=1e-11,
                    atol=1e-13, t_eval=t_eval, max_step=0.01)
    return sol.y
