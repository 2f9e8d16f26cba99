"""The kick-drift-kick integrator (psph.physics.integrate) against the
exact motion under constant rates: velocity Verlet integrates a constant
acceleration exactly, x = x0 + v0 t + a t^2/2, v = v0 + a t, and the
density likewise, rho = rho0 + Drho t; walls (and bodies, moved rigidly
elsewhere) keep their state."""
import numpy as np

from psph.physics.fluid import BODY, FLUID, WALL
from psph.physics.integrate import half_kick, kick_drift, max_speed2, predict


def test_kick_drift_kick_is_exact_for_constant_rates():
    """A step is kick_drift (v^{n+1/2}, x^{n+1}), the rates' evaluation at the
    predictions (here the same constant rates) and half_kick (v^{n+1}).
    Summing the steps, x_N = x0 + N dt v0 + a dt^2 (N(N-1)/2 + N/2) =
    x0 + v0 t + a t^2/2 exactly; the prediction v* = v^{n+1/2} + dt/2 a is
    v^{n+1}.  A drift with v^n, or a kick that skips the density, is first
    order and misses these by O(dt t)."""
    rng = np.random.default_rng(1)
    n = 60
    kind = rng.choice(np.array([FLUID, FLUID, FLUID, WALL, BODY], np.int8), n)
    fluid = kind == FLUID
    x0, y0, vx0, vy0 = rng.normal(size=(4, n))
    rho0 = 1000.0 + rng.normal(size=n)
    ax, ay, drho = rng.normal(size=(3, n))
    x, y, vx, vy, rho = x0.copy(), y0.copy(), vx0.copy(), vy0.copy(), rho0.copy()
    dt, steps = 1e-3, 200
    for _ in range(steps):
        state = (x, y, vx, vy, rho)
        kept = [a.copy() for a in state]
        x, y, vx, vy, rho = kick_drift(x, y, vx, vy, rho, ax, ay, drho, kind, dt)
        # its inputs are the previous state, kept for a blow-up dump: untouched
        assert all(np.array_equal(a, b) for a, b in zip(state, kept))
        pvx, pvy, prho = predict(vx, vy, rho, ax, ay, drho, kind, dt)
        vmax2 = half_kick(vx, vy, rho, ax, ay, drho, kind, dt)
        np.testing.assert_allclose(pvx[fluid], vx[fluid], rtol=0, atol=1e-13)
        np.testing.assert_allclose(pvy[fluid], vy[fluid], rtol=0, atol=1e-13)
        np.testing.assert_allclose(prho[fluid], rho[fluid], rtol=0, atol=1e-10)
        assert vmax2 == max_speed2(vx, vy, kind)
    t = steps * dt
    np.testing.assert_allclose(x[fluid], (x0 + vx0 * t + 0.5 * ax * t * t)[fluid], rtol=0, atol=1e-12)
    np.testing.assert_allclose(y[fluid], (y0 + vy0 * t + 0.5 * ay * t * t)[fluid], rtol=0, atol=1e-12)
    np.testing.assert_allclose(vx[fluid], (vx0 + ax * t)[fluid], rtol=0, atol=1e-12)
    np.testing.assert_allclose(vy[fluid], (vy0 + ay * t)[fluid], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rho[fluid], (rho0 + drho * t)[fluid], rtol=0, atol=1e-10)
    for now, start in ((x, x0), (y, y0), (vx, vx0), (vy, vy0), (rho, rho0)):
        assert np.array_equal(now[~fluid], start[~fluid])


def test_max_speed_is_the_fluid_maximum():
    """The time step's |v|max: fluid particles only (a fast wall or body
    particle does not count)."""
    rng = np.random.default_rng(2)
    vx, vy = rng.normal(size=(2, 100))
    kind = np.where(rng.random(100) < 0.3, WALL, FLUID).astype(np.int8)
    vx[np.flatnonzero(kind == WALL)[0]] = 50.0
    fluid = kind == FLUID
    assert max_speed2(vx, vy, kind) == np.max(vx[fluid] ** 2 + vy[fluid] ** 2)
    assert max_speed2(vx, vy, np.full(100, WALL, np.int8)) == 0.0
