"""Independent numpy reference of pkdgrav's soft-sphere DEM contact (DoDEM), integrated for two bodies.

Written from pkdgrav's source (src/pkdgrav/smoothfcn.c, DoDEM, particle-particle part; linalg.c vectorRotate2;
dem.c demAssignParticleInertia), read with DEM_ROTATION_DASHPOT and DEM_COHESION defined, bUseContactRadius = 0,
dTangentialSpringDrag = 0 (DoDEM overrides it), cohesion model 0 with one constant coefficient.  Each block below
quotes the pkdgrav statement it re-implements so a reader can find the line.  Shares no code with ringlmp.

Conventions (pkdgrav's): body 0 is pkdgrav's ``p``, body 1 its neighbour ``pn``; ``n`` points from body 0 to body 1;
``u`` is the velocity of body 1's contact point relative to body 0's.  Forces and torques below are those on body 0
(body 1 gets -F and its own torque).  The time stepping is LAMMPS's ``fix nve/sphere`` velocity Verlet, not
pkdgrav's, so that the reference can be compared with LAMMPS to round-off.  SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class DoDEMLaw:
    """pkdgrav's DEM parameters (SI): springs k_n, k_t in N/m; eps_n, eps_t restitution coefficients; mu_s static,
    mu_r rolling, mu_t twisting friction coefficients; beta the shape parameter beta_s; cohesion c in Pa."""

    k_n: float
    k_t: float
    eps_n: float
    eps_t: float
    mu_s: float
    mu_r: float
    mu_t: float
    beta: float
    cohesion: float = 0.0

    def damping_prefactors(self) -> tuple[float, float]:
        """(CnPreFac, CtPreFac) in kg^(1/2)/s: ``CnPreFac = -sign(dLnEpsN)*sqrt(dLnEpsNsq*kn/a)`` then
        ``CnPreFac += CnPreFac`` with ``a = pi_sq + dLnEpsNsq`` (same for Ct with eps_t, k_t).
        The dashpots are Cn = CnPreFac sqrt(m_red), Ct = CtPreFac sqrt(m_red)."""

        def prefac(eps: float, k: float) -> float:
            if not eps > 0.0:
                raise ValueError("pkdgrav asserts dEpsN, dEpsT > 0")
            ln = math.log(eps)
            c = -float(np.sign(ln)) * math.sqrt(ln * ln * k / (math.pi**2 + ln * ln))
            return c + c

        return prefac(self.eps_n, self.k_n), prefac(self.eps_t, self.k_t)


@dataclass
class _History:
    """pkdgrav's overlap element: vShear (m), vRoll (rad), dTwist (rad), vnOld (unit vector, zero = new contact)."""

    shear: np.ndarray = field(default_factory=lambda: np.zeros(3))
    roll: np.ndarray = field(default_factory=lambda: np.zeros(3))
    twist: float = 0.0
    n_old: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def wipe(self) -> None:
        """``demWipeOverlapElement(pe)``: a pair out of contact loses its springs and vnOld."""
        self.shear = np.zeros(3)
        self.roll = np.zeros(3)
        self.twist = 0.0
        self.n_old = np.zeros(3)


@dataclass
class Trajectory:
    """Frames 0..steps (frame 0 = start, after the setup force call).  x (m), v (m/s), w (rad/s): (steps+1, 2, 3);
    t (s), overlap (m, r1 + r2 - d, negative when apart): (steps+1,); flags (bool) say whether the slide, rolling or
    twisting cap was hit in that frame's force evaluation; shear = vShear (m), roll = vRoll (rad), twist = dTwist (rad)
    are the history after that evaluation (zero when out of contact)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    overlap: np.ndarray
    sliding: np.ndarray
    rolling_at_limit: np.ndarray
    twisting_at_limit: np.ndarray
    shear: np.ndarray
    roll: np.ndarray
    twist: np.ndarray


def _rotate(vec: np.ndarray, axis: np.ndarray, sa: float, ca: float) -> np.ndarray:
    """linalg.c ``vectorRotate2(vPoint,vAxis,sa,ca)``: Rodrigues rotation of vec about the unit axis, by the angle
    whose sine is sa and cosine ca: k(k.v) + (v - k(k.v)) ca + (k x v) sa."""
    along = axis * float(axis @ vec)
    return along + (vec - along) * ca + np.cross(axis, vec) * sa


def _contact(law: DoDEMLaw, masses, radii, x, v, w, w_carry, hist: _History, dt: float, update: bool):
    """One DoDEM evaluation for the pair.  v, w: the velocities the law sees (pkdgrav's vPred, wPred); w_carry: the
    spins that rotate the springs (pkdgrav's p->w, pn->w).  update=False is LAMMPS's setup call: forces from the
    stored history, which is neither carried, incremented nor reset.  Returns (F (2,3) N, T (2,3) N m, flags)."""
    force = np.zeros((2, 3))
    torque = np.zeros((2, 3))
    flags = (False, False, False)
    m1, m2 = float(masses[0]), float(masses[1])
    r1, r2 = float(radii[0]), float(radii[1])
    dx = x[1] - x[0]
    dist2 = float(dx @ dx)
    # ``if ((r1 + r2)*(r1 + r2) > nnList[j].fDist2) bApplyForce = 1;`` else the element is wiped.
    if not (r1 + r2) * (r1 + r2) > dist2:
        if update:
            hist.wipe()
        return force, torque, flags

    # ``dReducedMass = 0.5*m1`` if m1 == m2, else ``m1*m2/(m1 + m2)``.
    m_red = 0.5 * m1 if m1 == m2 else m1 * m2 / (m1 + m2)
    d = math.sqrt(dist2)
    # ``l1 = l2 = 0.5*d`` for equal radii, else ``l1 = (r1sq - r2sq + nnList[j].fDist2)/(d + d); l2 = d - l1``.
    if r1 == r2:
        l1 = l2 = 0.5 * d
    else:
        l1 = (r1 * r1 - r2 * r2 + dist2) / (d + d)
        l2 = d - l1
    overlap = r1 + r2 - d  # ``x = r1 + r2 - d``
    n = dx * (1.0 / d)  # ``a = 1./d; vectorSet(n,-nnList[j].dx*a,...)``: from body 0 towards body 1

    # ``vectorCross(p->wPred,n,s1)``, ``vectorScale(s1,l1,s1)``, ``vectorScale(s2,-l2,s2)``,
    # ``v[i] = pn->vPred[i] - p->vPred[i]``, ``u[i] = v[i] + s[i]`` with ``s[i] = s2[i] - s1[i]``.
    s1 = l1 * np.cross(w[0], n)
    s2 = -l2 * np.cross(w[1], n)
    u = (v[1] - v[0]) + (s2 - s1)
    un = float(u @ n) * n  # ``un[i] = Un*n[i]``
    ut = u - un  # ``ut[i] = u[i] - un[i]``
    Ut = math.sqrt(float(ut @ ut))
    t_hat = ut * (1.0 / Ut) if Ut != 0.0 else np.zeros(3)  # ``vectorScale(ut,1./Ut,t)`` or ``vectorZero(t)``

    # ``Cn = CnPreFac*dSqrtReducedMass; Ct = CtPreFac*dSqrtReducedMass``.
    cn_pre, ct_pre = law.damping_prefactors()
    Cn = cn_pre * math.sqrt(m_red)
    Ct = ct_pre * math.sqrt(m_red)
    kn, kt = law.k_n, law.k_t

    # ``dReducedRadius= r1*r2/(r1+r2); dtemp1 = beta_s * dReducedRadius; dtemp1 *= dtemp1;``
    # ``kr = kn * dtemp1; Cr = Cn * dtemp1; dtemp2 = 2.0 * dtemp1; kq = kt * dtemp2; Cq = Ct * dtemp2;``
    R_red = r1 * r2 / (r1 + r2)
    g = (law.beta * R_red) ** 2
    kr, Cr = kn * g, Cn * g
    kq, Cq = kt * (2.0 * g), Ct * (2.0 * g)
    # ``vRelW[i] = pn->wPred[i] - p->wPred[i]; dRelTwi = vectorDot(n,vRelW); dtemp2 = 0.5*(l2-l1)/(l1*l2);``
    # ``vRelRol[i] = vRelW[i] - vRelTwi[i] + dtemp2*vtemp1[i]`` with ``vectorCross(n,u,vtemp1)``.
    rel_w = w[1] - w[0]
    twist_rate = float(n @ rel_w)
    rel_twist = twist_rate * n
    rel_roll = rel_w - rel_twist + (0.5 * (l2 - l1) / (l1 * l2)) * np.cross(n, u)

    shear, roll, twist = hist.shear.copy(), hist.roll.copy(), hist.twist
    if update:
        if float(hist.n_old @ hist.n_old) != 0.0:  # ``if (vectorMagSq(pe->vnOld) != 0.0)``
            # ``vectorAdd(p->w,pn->w,vDum); vectorAdd(pe->vnOld,n,vDum2); vectorNorm(vDum2);``
            # ``vectorRotate(pe->vShear,vDum2,0.5*dDelta*vectorDot(vDum,vDum2))`` (and pe->vRoll): twist about the
            # mid-step normal by the mean spin of the (unpredicted) bodies.
            w_sum = w_carry[0] + w_carry[1]
            mid = hist.n_old + n
            mid = mid * (1.0 / math.sqrt(float(mid @ mid)))
            angle = 0.5 * dt * float(w_sum @ mid)
            sa, ca = math.sin(angle), math.cos(angle)
            shear = _rotate(shear, mid, sa, ca)
            roll = _rotate(roll, mid, sa, ca)
            # ``vectorCross(pe->vnOld,n,vDum)``; if |vDum|^2 != 0: ``vectorRotate2(pe->vShear,vDum,a,
            # vectorDot(n,pe->vnOld))`` with vDum normalised, a = |vnOld x n|: the rotation taking vnOld to n.
            axis = np.cross(hist.n_old, n)
            a2 = float(axis @ axis)
            if a2 != 0.0:
                a = math.sqrt(a2)
                axis = axis * (1.0 / a)
                cos_t = float(n @ hist.n_old)
                shear = _rotate(shear, axis, a, cos_t)
                roll = _rotate(roll, axis, a, cos_t)
        hist.n_old = n.copy()  # ``vectorCopy(n,pe->vnOld)``
        shear = shear + ut * dt  # ``pe->vShear[i] += ut[i]*dDelta``
        roll = roll + rel_roll * dt  # ``pe->vRoll[i] += vRelRol[i]*dDelta``
        twist = twist + twist_rate * dt  # ``pe->dTwist += dRelTwi*dDelta``

    # ``Fn[i] = -(kn*x + F_outershell)*n[i] + Cn*un[i]`` (F_outershell = 0); ``Ft[i] = kt*pe->vShear[i] + Ct*ut[i]``.
    Fn = -(kn * overlap) * n + Cn * un
    Ft = kt * shear + Ct * ut
    N2 = float(Fn @ Fn)
    T2 = float(Ft @ Ft)
    F2 = N2 * law.mu_s * law.mu_s  # ``F2 = N*mu_s*mu_s``
    N = math.sqrt(N2)  # ``N = sqrt(N)``: |Fn| before cohesion, damping included
    # ``MrCrit = mu_r * beta_s * dReducedRadius * N``, ``MtCrit = mu_t * beta_s * dReducedRadius * mu_s * N``.
    MrCrit = law.mu_r * law.beta * R_red * N
    MtCrit = law.mu_t * law.beta * R_red * law.mu_s * N

    # ``if (F2 < T)``: ``vectorZero(pe->vShear); vectorScale(t,min(F,Ct*Ut),Ft)`` with ``F = N*mu_s``.
    sliding = F2 < T2
    if sliding:
        if update:
            shear = np.zeros(3)
        Ft = t_hat * min(N * law.mu_s, Ct * Ut)
    Ftn = np.cross(Ft, n)  # ``vectorCross(Ft,n,Ftn)``

    # Rolling: ``vRft[i] = kr*pe->vRoll[i]``; if ``dtemp1 > MrCrit`` (dtemp1 = |vRft|):
    # ``vRft[i] = MrCrit * vtemp1[i]; pe->vRoll[i] -= vRelRol[i] * dDelta``, else ``vRft[i] += Cr * vRelRol[i]``.
    vRft = kr * roll
    mag = math.sqrt(float(vRft @ vRft))
    rolling = mag > MrCrit
    if rolling:
        vRft = MrCrit * (vRft * (1.0 / mag))
        if update:
            roll = roll - rel_roll * dt
    else:
        vRft = vRft + Cr * rel_roll
    # Twisting: ``dtemp1 = kq * pe->dTwist``; if ``fabs(dtemp1) > MtCrit``: ``vTfn[i] = +-MtCrit * n[i]`` and
    # ``pe->dTwist -= dRelTwi * dDelta``, else ``vTfn[i] = dtemp1 * n[i] + Cq * vRelTwi[i]``.
    tq = kq * twist
    twisting = abs(tq) > MtCrit
    if twisting:
        vTfn = (MtCrit if tq > 0.0 else -MtCrit) * n
        if update:
            twist = twist - twist_rate * dt
    else:
        vTfn = tq * n + Cq * rel_twist

    # Cohesion: ``dtemp_cohe = cohe_coeff * 4.0 * beta_s * beta_s * dReducedRadius * dReducedRadius``,
    # ``Fn[i] += dtemp_cohe*n[i]`` (after the caps, so it does not raise N).
    Fn = Fn + (law.cohesion * 4.0 * law.beta * law.beta * R_red * R_red) * n

    # ``p->dDeltaAccel[i] += (Fn[i] + Ft[i])*a1; pn->dDeltaAccel[i] -= (Fn[i] + Ft[i])*a2;``
    # ``p->wDot[i] -= b1*(l1*Ftn[i] - vRft[i] - vTfn[i]); pn->wDot[i] -= b2*(l2*Ftn[i] + vRft[i] + vTfn[i]);``
    # with a = 1/m, b = 1/I, I = 0.4 m R^2 (dem.c ``*mom1 = 0.4*mass1*rad1sq``): written here as forces/torques.
    force[0] = Fn + Ft
    force[1] = -(Fn + Ft)
    torque[0] = -(l1 * Ftn - vRft - vTfn)
    torque[1] = -(l2 * Ftn + vRft + vTfn)
    if update:
        hist.shear, hist.roll, hist.twist = shear, roll, twist
    return force, torque, (sliding, rolling, twisting)


def integrate(law: DoDEMLaw, masses, radii, x0, v0, w0, dt: float, steps: int, external_force=None,
              velocities: str = "half_step") -> Trajectory:
    """Two spheres under the DoDEM law, stepped like LAMMPS ``fix nve/sphere`` (setup force call, then per step:
    half kick of v and w, drift of x, one contact evaluation with history update, half kick).

    masses (kg), radii (m): length 2; x0 (m), v0 (m/s), w0 (rad/s): (2, 3); dt (s); external_force: constant (2, 3) N
    added to the contact forces.  velocities: "half_step" makes the law see the current (half-kicked) v, w, as a LAMMPS
    pair style does; "predicted" uses pkdgrav's vPred = v + 0.5 dt a_last, wPred = w + 0.5 dt alpha_last from the
    previous evaluation's total accelerations (at setup, v0 and w0 themselves).  The springs are always carried with
    the current (unpredicted) spins."""
    if velocities not in ("half_step", "predicted"):
        raise ValueError(f"velocities must be 'half_step' or 'predicted', not {velocities!r}")
    masses = np.asarray(masses, dtype=float)
    radii = np.asarray(radii, dtype=float)
    x = np.array(x0, dtype=float).reshape(2, 3)
    v = np.array(v0, dtype=float).reshape(2, 3)
    w = np.array(w0, dtype=float).reshape(2, 3)
    f_ext = np.zeros((2, 3)) if external_force is None else np.array(external_force, dtype=float).reshape(2, 3)
    # LAMMPS: dtf = 0.5 dt; dtfm = dtf / m; dtirotate = (dtf / 0.4) / (R^2 m).
    dtf = 0.5 * dt
    dtfm = (dtf / masses)[:, None]
    dtirot = ((dtf / 0.4) / (radii * radii * masses))[:, None]
    hist = _History()

    out = {k: [] for k in ("x", "v", "w", "overlap", "sliding", "rolling", "twisting", "shear", "roll", "twist")}

    def record(flags):
        dx = x[1] - x[0]
        out["x"].append(x.copy())
        out["v"].append(v.copy())
        out["w"].append(w.copy())
        out["overlap"].append(radii[0] + radii[1] - math.sqrt(float(dx @ dx)))
        for key, flag in zip(("sliding", "rolling", "twisting"), flags):
            out[key].append(flag)
        out["shear"].append(hist.shear.copy())
        out["roll"].append(hist.roll.copy())
        out["twist"].append(hist.twist)

    f, tq, flags = _contact(law, masses, radii, x, v, w, w, hist, dt, update=False)  # LAMMPS setup()
    f = f + f_ext
    record(flags)
    for _ in range(steps):
        v += dtfm * f
        w += dtirot * tq
        x += dt * v
        if velocities == "predicted":  # vPred = v + 0.5 dt a_last, i.e. the next half kick of the last forces
            v_law, w_law = v + dtfm * f, w + dtirot * tq
        else:
            v_law, w_law = v, w
        f, tq, flags = _contact(law, masses, radii, x, v_law, w_law, w, hist, dt, update=True)
        f = f + f_ext
        v += dtfm * f
        w += dtirot * tq
        record(flags)

    return Trajectory(
        t=dt * np.arange(steps + 1), x=np.array(out["x"]), v=np.array(out["v"]), w=np.array(out["w"]),
        overlap=np.array(out["overlap"]), sliding=np.array(out["sliding"], dtype=bool),
        rolling_at_limit=np.array(out["rolling"], dtype=bool), twisting_at_limit=np.array(out["twisting"], dtype=bool),
        shear=np.array(out["shear"]), roll=np.array(out["roll"]), twist=np.array(out["twist"], dtype=float))


def head_on_restitution(law: DoDEMLaw, mass: float, radius: float, speed: float, dt: float,
                        velocities: str = "half_step") -> float:
    """-v_out/v_in of the relative normal velocity for two equal spheres (kg, m) meeting head-on along x at relative
    speed `speed` (m/s), started a quarter step's travel out of contact, integrated (dt, s) until they separate."""
    gap = 0.25 * speed * dt
    x0 = [[-(radius + 0.5 * gap), 0.0, 0.0], [radius + 0.5 * gap, 0.0, 0.0]]
    v0 = [[0.5 * speed, 0.0, 0.0], [-0.5 * speed, 0.0, 0.0]]
    cn_pre, _ = law.damping_prefactors()
    m_red = 0.5 * mass
    omega2 = law.k_n / m_red - (cn_pre * math.sqrt(m_red) / (2.0 * m_red)) ** 2
    t_contact = math.pi / math.sqrt(omega2) if omega2 > 0.0 else math.pi * math.sqrt(m_red / law.k_n)
    steps = int(3.0 * t_contact / dt) + 10
    for _ in range(6):
        traj = integrate(law, [mass, mass], [radius, radius], x0, v0, np.zeros((2, 3)), dt, steps,
                         velocities=velocities)
        touched = np.nonzero(traj.overlap > 0.0)[0]
        if touched.size:
            apart = np.nonzero(traj.overlap[touched[0]:] <= 0.0)[0]
            if apart.size:
                k = touched[0] + apart[0]
                v_out = traj.v[k, 1, 0] - traj.v[k, 0, 0]
                return v_out / speed
        steps *= 2
    raise RuntimeError("spheres did not separate")


if __name__ == "__main__":
    m = 4.0 / 3.0 * math.pi * 1000.0
    kn = 4189.0
    law = DoDEMLaw(k_n=kn, k_t=2.0 / 7.0 * kn, eps_n=0.8, eps_t=0.8, mu_s=1.0, mu_r=1.05, mu_t=1.3, beta=0.5)
    step = math.pi * math.sqrt(0.5 * m / kn) / 30.0
    for mode in ("half_step", "predicted"):
        for s in (1e-3, 1e-2):
            print(f"{mode:9s} speed {s:g} m/s: restitution {head_on_restitution(law, m, 1.0, s, step, mode):.6f}")


def integrate_many(laws, types, masses, radii, x0, v0, w0, dt: float, steps: int):
    """N spheres in open space under the DoDEM law, every touching pair with its own history, stepped as
    `integrate` steps two. laws: {(type_a, type_b): DoDEMLaw} with type_a <= type_b; types (int), masses (kg),
    radii (m): (N,); x0 (m), v0 (m/s), w0 (rad/s): (N, 3). Pair (a, b) is evaluated with a < b as pkdgrav's p = a.
    Returns (x, v, w) after `steps` steps and the number of contact evaluations at each limit
    {"contacts", "sliding", "rolling", "twisting"} over the run."""
    types = np.asarray(types)
    masses = np.asarray(masses, dtype=float)
    radii = np.asarray(radii, dtype=float)
    x = np.array(x0, dtype=float)
    v = np.array(v0, dtype=float)
    w = np.array(w0, dtype=float)
    n = len(masses)
    dtf = 0.5 * dt
    dtfm = (dtf / masses)[:, None]
    dtirot = ((dtf / 0.4) / (radii * radii * masses))[:, None]
    histories: dict[tuple[int, int], _History] = {}
    counts = {"contacts": 0, "sliding": 0, "rolling": 0, "twisting": 0}

    def forces(update: bool):
        f = np.zeros((n, 3))
        tq = np.zeros((n, 3))
        gap = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2) - (radii[:, None] + radii[None, :])
        near = set(zip(*np.nonzero(np.triu(gap < 0.0, 1)))) | set(histories)
        for a, b in sorted(near):
            pair = [a, b]
            hist = histories.setdefault((a, b), _History())
            law = laws[tuple(sorted((int(types[a]), int(types[b]))))]
            fp, tp, flags = _contact(law, masses[pair], radii[pair], x[pair], v[pair], w[pair], w[pair], hist, dt,
                                     update)
            f[pair] += fp
            tq[pair] += tp
            if not np.any(hist.n_old) and not np.any(fp):
                histories.pop((a, b))
            elif update:
                counts["contacts"] += 1
                for key, flag in zip(("sliding", "rolling", "twisting"), flags):
                    counts[key] += int(flag)
        return f, tq

    f, tq = forces(update=False)
    for _ in range(steps):
        v += dtfm * f
        w += dtirot * tq
        x += dt * v
        f, tq = forces(update=True)
        v += dtfm * f
        w += dtirot * tq
    return x, v, w, counts
