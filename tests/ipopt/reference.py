#!/usr/bin/env python3
"""IPOPT reference solutions of the seed's whole-body MPC NLP (cross-check fixtures).

Subcommands:
    solve INSTANCE.json [-o OUT.json] [--spec SPEC.yaml]
    make-fixtures [--out DIR] [--spec SPEC.yaml]

The NLP (every number read from the spec YAML, see README.md):
    variables  X (N+1) x nx, U N x nu, slack_dyn N x nx, cbf_slack n_obs x M
    minimize   sum_{i<N} (X_i - xref_i)' Q (X_i - xref_i) + U_i' R U_i + alpha1 |slack_dyn_i|^2
               + alpha2 sum_{j, i<M} cbf_slack[j][i]^2
    s.t.       X_0 = x0
               X_{i+1} = X_i + dt f(X_i, U_i) + slack_dyn_i                  (i < N)
               |v| <= v_max, |omega| <= w_max, |qdot_j| <= max_velocity_j
               lower <= slack_dyn <= upper
               h(X_{i+1}[0:2], o_j[i+1]) - (1 - gamma) h(X_i[0:2], o_j[i]) + cbf_slack[j][i] >= 0   (i < M)
               h(p, o) = |p - o|^2 - d_safe^2
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_SPEC = REPO / "generated" / "specs" / "fetch_seed.yaml"
DEFAULT_OUT = REPO / "tests" / "fixtures" / "crosscheck"

TUCKED = [1.32, 1.40, -0.20, 1.72, 0.0, 1.66, 0.0]


# --------------------------------------------------------------------------------------------
# Spec
# --------------------------------------------------------------------------------------------
class Spec:
    """The numbers of the NLP, all taken from the spec YAML."""

    def __init__(self, path: Path):
        with open(path) as fh:
            y = yaml.safe_load(fh)
        self.path = str(path)
        joints = y["joints"]["list"]
        self.joint_names = [j["name"] for j in joints]
        self.state_names = ["x", "y", "theta"] + self.joint_names
        self.control_names = ["v", "omega"] + self.joint_names
        self.nx = len(self.state_names)
        self.nu = len(self.control_names)
        qmap, rmap = y["cost"]["Q"], y["cost"]["R"]
        self.Q = np.array([float(qmap.get(n, qmap["*"])) for n in self.state_names])
        self.R = np.array([float(rmap.get(n, rmap["*"])) for n in self.control_names])
        base = y["base"]
        if base.get("type") != "differential":
            raise ValueError("only a differential base is supported")
        self.u_max = np.array(
            [float(base["max_linear_velocity"]), float(base["max_angular_velocity"])]
            + [float(j["max_velocity"]) for j in joints]
        )
        self.N = int(y["horizon"]["steps"])
        self.dt = float(y["horizon"]["dt"])
        ds = y["dynamics_slack"]
        self.s_lo, self.s_hi, self.alpha1 = float(ds["lower"]), float(ds["upper"]), float(ds["weight"])
        ob = y["obstacles"]
        self.n_obs = int(ob["count"])
        self.d_safe = float(ob["d_safe"])
        self.gamma = float(ob["gamma"])
        self.M = int(ob["cbf_stages"])
        self.alpha2 = float(ob["slack_weight"])
        # States whose tracking error the project wraps to (-pi, pi].
        self.wrapping = [2] + [3 + k for k, j in enumerate(joints) if j["type"] == "continuous"]

    def summary(self) -> dict:
        return {
            "spec": os.path.relpath(self.path, REPO) if self.path.startswith(str(REPO)) else self.path,
            "Q": self.Q.tolist(), "R": self.R.tolist(), "u_max": self.u_max.tolist(),
            "N": self.N, "dt": self.dt, "alpha1": self.alpha1, "alpha2": self.alpha2,
            "slack_dyn_bounds": [self.s_lo, self.s_hi], "n_obs": self.n_obs, "d_safe": self.d_safe,
            "gamma": self.gamma, "M_CBF": self.M,
        }


# --------------------------------------------------------------------------------------------
# NLP
# --------------------------------------------------------------------------------------------
class Nlp:
    """The NLP built once per spec; the instance data (x0, xref, obstacles) are parameters.

    Variable vector w = [X (row-major, (N+1) x nx), U (N x nu), slack_dyn (N x nx), cbf_slack (n_obs x M)].
    Constraint vector g = [X_0 - x0 (nx),
                           for i < N: X_{i+1} - (X_i + dt f(X_i, U_i) + slack_dyn_i)   (nx each),
                           for j < n_obs, for i < M: h_next - (1-gamma) h_now + cbf_slack[j][i]].
    """

    IPOPT_OPTS = {
        "tol": 1e-10,
        "acceptable_tol": 1e-10,
        "acceptable_iter": 15,
        "max_iter": 3000,
        "mu_strategy": "monotone",
        "print_level": 0,
        "hessian_approximation": "exact",
        # Exactness of the reference: no relaxation of the simple bounds, tight unscaled tests.
        "bound_relax_factor": 0.0,
        "constr_viol_tol": 1e-10,
        "compl_inf_tol": 1e-10,
        "dual_inf_tol": 1e-8,
        "sb": "yes",
    }

    def __init__(self, spec: Spec):
        self.spec = sp = spec
        N, nx, nu, no, M = sp.N, sp.nx, sp.nu, sp.n_obs, sp.M
        self.nX, self.nU, self.nS, self.nC = (N + 1) * nx, N * nu, N * nx, no * M
        self.nw = self.nX + self.nU + self.nS + self.nC
        w = ca.SX.sym("w", self.nw)
        self.np_ = nx + (N + 1) * nx + no * (N + 1) * 2
        p = ca.SX.sym("p", self.np_)
        X = [w[i * nx:(i + 1) * nx] for i in range(N + 1)]
        o = self.nX
        U = [w[o + i * nu:o + (i + 1) * nu] for i in range(N)]
        o += self.nU
        S = [w[o + i * nx:o + (i + 1) * nx] for i in range(N)]
        o += self.nS
        C = [[w[o + j * M + i] for i in range(M)] for j in range(no)]
        x0 = p[0:nx]
        xref = [p[nx + i * nx:nx + (i + 1) * nx] for i in range(N + 1)]
        ob0 = nx + (N + 1) * nx
        obs = [[p[ob0 + (j * (N + 1) + i) * 2:ob0 + (j * (N + 1) + i) * 2 + 2] for i in range(N + 1)]
               for j in range(no)]

        J = 0
        for i in range(N):
            e = X[i] - xref[i]
            J += ca.dot(ca.DM(sp.Q) * e, e) + ca.dot(ca.DM(sp.R) * U[i], U[i]) + sp.alpha1 * ca.dot(S[i], S[i])
        for j in range(no):
            for i in range(M):
                J += sp.alpha2 * C[j][i] ** 2

        g = [X[0] - x0]
        for i in range(N):
            th = X[i][2]
            f = ca.vertcat(U[i][0] * ca.cos(th), U[i][0] * ca.sin(th), U[i][1], U[i][2:])
            g.append(X[i + 1] - (X[i] + sp.dt * f + S[i]))
        d2 = sp.d_safe ** 2

        def h(pt, oo):
            return (pt[0] - oo[0]) ** 2 + (pt[1] - oo[1]) ** 2 - d2

        for j in range(no):
            for i in range(M):
                g.append(h(X[i + 1], obs[j][i + 1]) - (1.0 - sp.gamma) * h(X[i], obs[j][i]) + C[j][i])
        g = ca.vertcat(*g)
        self.ng = g.shape[0]
        self.n_eq = nx + N * nx
        self.J_fn = ca.Function("J", [w, p], [J])
        self.g_fn = ca.Function("g", [w, p], [g])
        lam_g = ca.SX.sym("lam_g", self.ng)
        lam_x = ca.SX.sym("lam_x", self.nw)
        lag = J + ca.dot(lam_g, g) + ca.dot(lam_x, w)
        self.grad_lag_fn = ca.Function("grad_lag", [w, p, lam_g, lam_x], [ca.gradient(lag, w)])
        self.nlp = {"x": w, "p": p, "f": J, "g": g}

        lbw = -np.inf * np.ones(self.nw)
        ubw = np.inf * np.ones(self.nw)
        lbw[self.nX:self.nX + self.nU] = np.tile(-sp.u_max, N)
        ubw[self.nX:self.nX + self.nU] = np.tile(sp.u_max, N)
        o = self.nX + self.nU
        lbw[o:o + self.nS] = sp.s_lo
        ubw[o:o + self.nS] = sp.s_hi
        self.lbw, self.ubw = lbw, ubw
        self.lbg = np.concatenate([np.zeros(self.n_eq), np.zeros(self.nC)])
        self.ubg = np.concatenate([np.zeros(self.n_eq), np.inf * np.ones(self.nC)])

    # -- packing ---------------------------------------------------------------------------
    def params(self, inst: dict) -> np.ndarray:
        sp = self.spec
        x0 = np.asarray(inst["x0"], float).reshape(sp.nx)
        xref = np.asarray(inst["xref"], float).reshape(sp.N + 1, sp.nx)
        obs = np.asarray(inst["obstacles"], float).reshape(sp.n_obs, sp.N + 1, 2)
        return np.concatenate([x0, xref.ravel(), obs.ravel()])

    def pack(self, X, U, S, C) -> np.ndarray:
        sp = self.spec
        return np.concatenate([
            np.asarray(X, float).reshape((sp.N + 1) * sp.nx),
            np.asarray(U, float).reshape(sp.N * sp.nu),
            np.asarray(S, float).reshape(sp.N * sp.nx),
            np.asarray(C, float).reshape(sp.n_obs * sp.M),
        ])

    def unpack(self, w):
        sp = self.spec
        w = np.asarray(w, float).ravel()
        o = 0
        X = w[o:o + self.nX].reshape(sp.N + 1, sp.nx); o += self.nX
        U = w[o:o + self.nU].reshape(sp.N, sp.nu); o += self.nU
        S = w[o:o + self.nS].reshape(sp.N, sp.nx); o += self.nS
        C = w[o:o + self.nC].reshape(sp.n_obs, sp.M)
        return X, U, S, C

    def cold_guess(self, inst: dict) -> np.ndarray:
        sp = self.spec
        x0 = np.asarray(inst["x0"], float)
        return self.pack(np.tile(x0, (sp.N + 1, 1)), np.zeros((sp.N, sp.nu)),
                         np.zeros((sp.N, sp.nx)), np.zeros((sp.n_obs, sp.M)))

    def initial_guess(self, inst: dict) -> np.ndarray:
        """The instance's warm_start where given (any subset), else the cold guess."""
        X, U, S, C = self.unpack(self.cold_guess(inst))
        ws = inst.get("warm_start") or {}
        if "X" in ws:
            X = np.asarray(ws["X"], float)
        if "U" in ws:
            U = np.asarray(ws["U"], float)
        if "slack_dyn" in ws:
            S = np.asarray(ws["slack_dyn"], float)
        if "cbf_slack" in ws:
            C = np.asarray(ws["cbf_slack"], float)
        return self.pack(X, U, S, C)

    # -- solving ---------------------------------------------------------------------------
    def solve(self, inst: dict, w0: np.ndarray | None = None, opts: dict | None = None) -> dict:
        sp = self.spec
        for key, want in (("N", sp.N), ("nx", sp.nx), ("nu", sp.nu), ("n_obs", sp.n_obs), ("M_CBF", sp.M)):
            if key in inst and int(inst[key]) != want:
                raise ValueError(f"instance {key} = {inst[key]} but the spec has {want}")
        p = self.params(inst)
        if w0 is None:
            w0 = self.initial_guess(inst)
        fd, logpath = tempfile.mkstemp(prefix="ipopt_", suffix=".log")
        os.close(fd)
        ipopt_opts = dict(self.IPOPT_OPTS, **(opts or {}))
        solver = ca.nlpsol("ipopt_ref", "ipopt", self.nlp,
                           {"ipopt": dict(ipopt_opts, output_file=logpath, file_print_level=5),
                            "print_time": False})
        t0 = time.perf_counter()
        res = solver(x0=w0, p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        t1 = time.perf_counter()
        st = solver.stats()
        with open(logpath) as fh:
            log = fh.read()
        os.unlink(logpath)
        w = np.asarray(res["x"]).ravel()
        lam_g = np.asarray(res["lam_g"]).ravel()
        lam_x = np.asarray(res["lam_x"]).ravel()
        X, U, S, C = self.unpack(w)
        N, nx, nu, no, M = sp.N, sp.nx, sp.nu, sp.n_obs, sp.M
        lam_x0 = lam_g[:nx]
        lam_dyn = lam_g[nx:self.n_eq].reshape(N, nx)
        lam_cbf = -lam_g[self.n_eq:].reshape(no, M)  # >= 0 for the ">= 0" rows
        # The same multipliers for the project's formulation, whose CBF rows are written through the
        # dynamics (h(P(phi(w_i)))): at the solution phi(w_i) = X_{i+1}, so only lam_dyn changes.
        obs = p[nx + (N + 1) * nx:].reshape(no, N + 1, 2)
        lam_dyn_td = lam_dyn.copy()
        for i in range(M):
            for j in range(no):
                lam_dyn_td[i, 0:2] -= lam_cbf[j, i] * 2.0 * (X[i + 1, 0:2] - obs[j, i + 1])
        _, lamU, lamS, _ = self.unpack(lam_x)

        kkt = parse_ipopt_final(log)
        if not kkt:
            it = st.get("iterations", {})
            kkt = {"primal": float(it["inf_pr"][-1]), "dual": float(it["inf_du"][-1]),
                   "complementarity": float("nan"), "source": "casadi iteration info (last iterate)"}
        # Independent residuals computed here from the returned point and multipliers.
        gval = np.asarray(self.g_fn(w, p)).ravel()
        viol_eq = np.max(np.abs(gval[:self.n_eq]))
        viol_cbf = max(0.0, float(-np.min(gval[self.n_eq:])))
        viol_box = max(0.0, float(np.max(np.maximum(self.lbw - w, w - self.ubw)[np.isfinite(self.lbw)])))
        grad = np.asarray(self.grad_lag_fn(w, p, lam_g, lam_x)).ravel()
        comp_cbf = float(np.max(np.abs(lam_cbf.ravel() * gval[self.n_eq:])))
        fin = np.isfinite(self.lbw)
        comp_box = float(np.max(np.abs(np.minimum(0, lam_x[fin]) * (w[fin] - self.lbw[fin]))
                                + np.abs(np.maximum(0, lam_x[fin]) * (self.ubw[fin] - w[fin]))))
        check = {
            "primal": float(max(viol_eq, viol_cbf, viol_box)),
            "stationarity": float(np.max(np.abs(grad))),
            "complementarity": float(max(comp_cbf, comp_box)),
        }
        m = re.search(r"Ipopt version ([0-9.]+)", log)
        return {
            "X": X.tolist(), "U": U.tolist(), "slack_dyn": S.tolist(), "cbf_slack": C.tolist(),
            "objective": float(np.asarray(res["f"]).ravel()[0]),
            "status": st["return_status"],
            "success": bool(st["success"]),
            "iterations": int(st["iter_count"]),
            "solve_time_s": t1 - t0,
            "kkt": kkt,
            "kkt_check": check,
            "lam_x0": lam_x0.tolist(),
            "lam_dyn": lam_dyn.tolist(),
            "lam_cbf": lam_cbf.tolist(),
            "lam_dyn_through_dynamics": lam_dyn_td.tolist(),
            "lam_U": lamU.tolist(),
            "lam_slack_dyn": lamS.tolist(),
            "cbf_value": gval[self.n_eq:].reshape(no, M).tolist(),
            "solver": {"name": "ipopt", "ipopt_version": m.group(1) if m else None,
                       "casadi_version": ca.__version__,
                       "options": {k: v for k, v in ipopt_opts.items() if k != "sb"}},
        }


# Only for the accuracy estimate of the stored references (not the stored solve itself).
TIGHT_OPTS = {"tol": 1e-13, "acceptable_tol": 1e-13, "constr_viol_tol": 1e-13, "compl_inf_tol": 1e-13,
              "dual_inf_tol": 1e-11, "mu_min": 1e-16}


def parse_ipopt_final(log: str) -> dict:
    """IPOPT's final (scaled) / (unscaled) table: take the unscaled column."""
    out = {}
    for key, label in (("dual", "Dual infeasibility"), ("primal", "Constraint violation"),
                       ("complementarity", "Complementarity"), ("nlp_error", "Overall NLP error")):
        m = re.search(re.escape(label) + r"\.*:\s*(\S+)\s+(\S+)", log)
        if m:
            out[key] = float(m.group(2))
            out[key + "_scaled"] = float(m.group(1))
    if out:
        out["source"] = "ipopt final statistics (unscaled column)"
    return out


# --------------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------------
def dump_json(obj, path: Path):
    """Compact JSON, one line per top-level key, floats round-trip exact (repr)."""
    parts = []
    for k, v in obj.items():
        parts.append(json.dumps(k) + ": " + json.dumps(v, separators=(",", ":"), allow_nan=False))
    with open(path, "w") as fh:
        fh.write("{\n" + ",\n".join(parts) + "\n}\n")


# --------------------------------------------------------------------------------------------
# Instance generation
# --------------------------------------------------------------------------------------------
def smoothstep(s):
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def planner_reference(spec: Spec, K: int, start, speed, curvature, torso, arm, reach) -> np.ndarray:
    """A planner-like reference of K stages (spacing dt).

    start = (x, y, theta); speed(t), curvature(t) callables (m/s, 1/m); torso = (z0, z1, t0, T);
    arm = (t0, T) of a smoothstep from the tucked pose to `reach`.
    """
    dt = spec.dt
    ref = np.zeros((K, spec.nx))
    x, y, th = start
    for k in range(K):
        t = k * dt
        ref[k, 0:3] = (x, y, th)
        z0, z1, tz, Tz = torso
        ref[k, 3] = z0 + (z1 - z0) * smoothstep((t - tz) / Tz)
        ta, Ta = arm
        ref[k, 4:] = np.asarray(TUCKED) + (np.asarray(reach) - np.asarray(TUCKED)) * smoothstep((t - ta) / Ta)
        v = speed(t)
        dth = dt * v * curvature(t)
        x += dt * v * math.cos(th + 0.5 * dth)
        y += dt * v * math.sin(th + 0.5 * dth)
        th += dth
    return ref


def reach_pose(rng) -> list:
    base = np.array([0.25, 0.10, -0.30, 1.00, 0.20, 0.70, 0.30])
    return (base + rng.uniform(-0.3, 0.3, 7)).tolist()


def voxel_box(cx, cy, hx, hy, vs=0.2) -> list:
    """Voxel centres on the perimeter of an axis-aligned box."""
    pts = set()
    nxv, nyv = max(1, int(round(2 * hx / vs))), max(1, int(round(2 * hy / vs)))
    for a in range(nxv + 1):
        for b in (0, nyv):
            pts.add((round(cx - hx + a * 2 * hx / nxv, 9), round(cy - hy + b * 2 * hy / nyv, 9)))
    for b in range(nyv + 1):
        for a in (0, nxv):
            pts.add((round(cx - hx + a * 2 * hx / nxv, 9), round(cy - hy + b * 2 * hy / nyv, 9)))
    return sorted(pts)


def voxel_wall(x0, y0, x1, y1, vs=0.2) -> list:
    n = max(1, int(round(math.hypot(x1 - x0, y1 - y0) / vs)))
    return [(x0 + (x1 - x0) * a / n, y0 + (y1 - y0) * a / n) for a in range(n + 1)]


class World:
    """Static obstacle points and moving points (p0 at global stage 0, constant velocity)."""

    def __init__(self, static=(), moving=()):
        self.static = [tuple(map(float, p)) for p in static]
        self.moving = [(np.asarray(p0, float), np.asarray(v, float)) for p0, v in moving]

    def obstacles(self, spec: Spec, k0: int, base_xy) -> list:
        """The n_obs nearest obstacle points to base_xy at global stage k0, each over N+1 stages,
        nearest first; padded with points 100 m away."""
        N, dt = spec.N, spec.dt
        tracks = []
        for p in self.static:
            tracks.append(np.tile(np.asarray(p), (N + 1, 1)))
        for p0, v in self.moving:
            tracks.append(np.array([p0 + v * (k0 + i) * dt for i in range(N + 1)]))
        bxy = np.asarray(base_xy, float)
        tracks.sort(key=lambda tr: float(np.linalg.norm(tr[0] - bxy)))
        tracks = tracks[:spec.n_obs]
        while len(tracks) < spec.n_obs:
            a = 2 * math.pi * len(tracks) / spec.n_obs
            tracks.append(np.tile(bxy + 100.0 * np.array([math.cos(a), math.sin(a)]), (N + 1, 1)))
        return [tr.tolist() for tr in tracks]


def shift(sol: dict, spec: Spec) -> dict:
    """The previous cycle's solution shifted by one stage, last stage duplicated."""
    X, U, S, C = (np.asarray(sol[k]) for k in ("X", "U", "slack_dyn", "cbf_slack"))
    return {
        "X": np.vstack([X[1:], X[-1:]]).tolist(),
        "U": np.vstack([U[1:], U[-1:]]).tolist(),
        "slack_dyn": np.vstack([S[1:], S[-1:]]).tolist(),
        "cbf_slack": np.hstack([C[:, 1:], C[:, -1:]]).tolist(),
    }


def make_instance(spec, name, description, x0, ref, k0, world, warm_start=None, tags=(), warm_from=None):
    N = spec.N
    xref = np.asarray(ref)[k0:k0 + N + 1]
    assert xref.shape == (N + 1, spec.nx), (name, xref.shape)
    inst = {
        "name": name,
        "description": description,
        "N": N, "nx": spec.nx, "nu": spec.nu, "n_obs": spec.n_obs, "M_CBF": spec.M,
        "state_names": spec.state_names,
        "control_names": spec.control_names,
        "tags": list(tags),
        "x0": [float(v) for v in x0],
        "xref": xref.tolist(),
        "obstacles": world.obstacles(spec, k0, x0[:2]),
    }
    if warm_start is not None:
        inst["warm_start"] = warm_start
        if warm_from is not None:
            inst["warm_start_source"] = {"instance": warm_from[0], "shifted": warm_from[1],
                                         "fields": sorted(warm_start)}
    return inst


def analyse(spec: Spec, inst: dict, sol: dict) -> dict:
    """Properties of a solved instance, for the README table and the checks."""
    X, U, S, C = (np.asarray(sol[k]) for k in ("X", "U", "slack_dyn", "cbf_slack"))
    lam_cbf = np.asarray(sol["lam_cbf"])
    xref = np.asarray(inst["xref"])
    obs = np.asarray(inst["obstacles"])
    sat = {}
    for k, nm in enumerate(spec.control_names):
        n = int(np.sum(np.abs(U[:, k]) >= spec.u_max[k] * (1 - 1e-7)))
        if n:
            sat[nm] = n
    err = np.abs(X[:, spec.wrapping] - xref[:, spec.wrapping])
    d0 = np.min(np.linalg.norm(obs[:, 0, :] - X[0, :2], axis=1))
    moving = bool(np.any(np.abs(obs - obs[:, :1, :]) > 0))
    return {
        "warm": "warm_start" in inst,
        "cbf_active": int(np.sum(lam_cbf > 1e-6)),
        "max_lam_cbf": float(lam_cbf.max()),
        "max_cbf_slack": float(C.max()),
        "min_cbf_slack": float(C.min()),
        "saturated": sat,
        "max_slack_dyn": float(S.max()),
        "slack_dyn_used": bool(S.max() > 1e-6),
        "max_angle_err": float(err.max()),
        "start_clearance": float(d0),
        "starts_inside": bool(d0 < spec.d_safe),
        "moving_obstacles": moving,
        "all_far": bool(np.min(np.linalg.norm(obs - X[0, :2], axis=2)) > 50.0),
    }


def scenarios(spec: Spec, rng: np.random.Generator):
    """Yield (instance, depends) in order; `depends` are callables needing previous solutions.

    Implemented as a generator that receives solutions through .send(): each yielded instance is
    solved by the caller, whose solution dict is sent back.
    """
    N, dt = spec.N, spec.dt
    K = N + 1 + 12
    const = lambda c: (lambda t: c)  # noqa: E731

    def ramp(v1, t1):
        return lambda t: v1 * smoothstep(t / t1) if t1 > 0 else v1

    def x0_from(ref, k0, dxy=(0, 0), dth=0.0, dq=None):
        x = np.array(ref[k0], float)
        x[0] += dxy[0]
        x[1] += dxy[1]
        x[2] += dth
        if dq is not None:
            x[3:] += dq
        x[3] = max(x[3], 0.0)
        return x

    def jnoise(scale=0.05):
        d = rng.uniform(-scale, scale, spec.nx - 3)
        d[0] *= 0.2
        return d

    # 00: everything far away (padding only)
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), ramp(0.5, 1.0), const(0.0),
                            (0.0, 0.3, 0.5, 4.0), (0.5, 4.0), reach)
    world = World()
    sol00 = yield make_instance(spec, "free_straight_cold",
                                "Straight path accelerating to 0.5 m/s, small offsets, every obstacle 100 m away "
                                "(padding only). Cold start.",
                                x0_from(ref, 0, (0.0, 0.05), 0.05, jnoise()), ref, 0, world, tags=["far"])

    # 01: arc, box 3 m away
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (1.0, -0.5, 0.3), const(0.6), const(0.5),
                            (0.05, 0.3, 0.0, 3.0), (0.0, 3.5), reach)
    world = World(static=voxel_box(2.0, 2.5, 0.3, 0.3))
    sol01 = yield make_instance(spec, "free_arc_cold",
                                "Arc of radius 2 m at 0.6 m/s, heading offset 0.2 rad, a box about 2.5 m away "
                                "(inactive CBFs). Cold start.",
                                x0_from(ref, 0, (0.1, -0.05), 0.2, jnoise()), ref, 0, world)

    # 02: S-curve, wall 1.5 m to the side
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (-2.0, 1.0, -0.4), ramp(0.7, 0.5),
                            lambda t: 0.8 * math.sin(2 * math.pi * t / 2.5),
                            (0.0, 0.3, 0.2, 3.0), (0.2, 3.0), reach)
    world = World(static=voxel_wall(-3.0, -0.6, 1.0, -0.6))
    sol02 = yield make_instance(spec, "s_curve_wall_cold",
                                "S-curve at up to 0.7 m/s beside a wall (about 1.2 m away). Cold start.",
                                x0_from(ref, 0, (-0.05, 0.08), -0.15, jnoise()), ref, 0, world)

    # 03: catch up: reference far ahead -> v saturated
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), const(0.8), const(0.0),
                            (0.1, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_box(3.0, -2.0, 0.4, 0.2))
    sol03 = yield make_instance(spec, "catchup_v_saturated_cold",
                                "Reference at 0.8 m/s starting 1.6 m ahead of the robot: v saturates at 1.0. "
                                "Cold start.",
                                x0_from(ref, 0, (-1.6, 0.04), 0.03, jnoise()), ref, 0, world, tags=["saturated"])

    # 04: heading far off -> omega saturated
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.5, 0.5, 1.0), ramp(0.6, 1.0), const(0.2),
                            (0.0, 0.3, 0.0, 3.0), (0.5, 3.0), reach)
    world = World(static=voxel_box(-1.5, 0.0, 0.3, 0.5))
    sol04 = yield make_instance(spec, "turn_omega_saturated_cold",
                                "Robot heading 1.9 rad away from the reference heading: omega saturates at "
                                "-1.5 rad/s. Cold start.",
                                x0_from(ref, 0, (0.0, 0.0), 1.9, jnoise()), ref, 0, world, tags=["saturated"])

    # 05: joints far behind -> torso/arm saturated
    reach = [-0.3, 0.5, -0.9, 0.4, 0.6, 0.2, 0.9]
    ref = planner_reference(spec, K, (0.0, 0.0, 0.5), const(0.3), const(0.0),
                            (0.3, 0.35, 0.0, 1.0), (-2.0, 2.0), reach)
    world = World(static=voxel_wall(-1.0, 1.5, 2.0, 1.5))
    x0 = x0_from(ref, 0, (0.0, 0.0), 0.0, None)
    x0[3] = 0.0
    x0[4:] = TUCKED
    sol05 = yield make_instance(spec, "joints_saturated_cold",
                                "Arm still tucked and torso down while the reference is already at the reaching "
                                "pose with torso 0.3 m: torso and arm velocities saturate. Cold start.",
                                x0, ref, 0, world, tags=["saturated"])

    # 06: everything at once, large tracking errors
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (1.0, 1.0, -0.5), const(0.8), const(-0.3),
                            (0.25, 0.3, 0.0, 1.0), (-2.0, 2.0), reach)
    world = World(static=voxel_box(3.5, 0.5, 0.3, 0.3))
    x0 = x0_from(ref, 0, (-1.0, 0.8), 1.4, None)
    x0[3] = 0.0
    x0[4:] = TUCKED
    sol06 = yield make_instance(spec, "large_errors_all_saturated_cold",
                                "Large base, heading, torso and arm errors at once: v, omega and joint velocities "
                                "saturate, large dynamics slacks. Cold start.",
                                x0, ref, 0, world, tags=["saturated"])

    # 07/08: box ahead, path skims it -> CBF active; then the next cycle warm
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), const(0.7), const(0.0),
                            (0.0, 0.3, 0.0, 4.0), (0.0, 4.0), reach)
    world = World(static=voxel_box(1.1, 0.55, 0.3, 0.3))
    x0 = x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise())
    sol07 = yield make_instance(spec, "box_ahead_cbf_cold",
                                "Straight path at 0.7 m/s skimming the corner of a box 0.8 m ahead: CBFs active. "
                                "Cold start.", x0, ref, 0, world, tags=["cbf"])
    x1 = np.asarray(sol07["X"][1])
    sol08 = yield make_instance(spec, "box_ahead_cbf_warm",
                                "Next cycle of box_ahead_cbf_cold (x0 = its X[1], reference advanced one stage). "
                                "Warm start = its solution shifted.",
                                x1, ref, 1, world, warm_start=shift(sol07, spec), tags=["cbf"],
                                warm_from=("box_ahead_cbf_cold", True))

    # 09: narrow passage
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.1), const(0.6), const(0.0),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    pts = voxel_wall(0.3, 0.5, 2.5, 0.62) + voxel_wall(0.3, -0.45, 2.5, -0.38)
    world = World(static=pts)
    sol09 = yield make_instance(spec, "narrow_passage_cbf_cold",
                                "Path into a 0.95 m wide passage between two walls, heading towards the left "
                                "one: CBFs active on the left wall points. Cold start.",
                                x0_from(ref, 0, (0.0, 0.1), 0.15, jnoise()), ref, 0, world, tags=["cbf"])

    # 10/11: start inside d_safe of a pillar; next cycle warm
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), ramp(0.6, 0.8), const(0.0),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_box(0.35, 0.42, 0.1, 0.1, vs=0.2))
    x0 = x0_from(ref, 0, (0.0, 0.05), 0.1, jnoise())
    sol10 = yield make_instance(spec, "inside_dsafe_pillar_cold",
                                "Robot starts about 0.37 m from a pillar point (inside d_safe = 0.45): CBF slacks "
                                "nonzero. Cold start.", x0, ref, 0, world, tags=["cbf", "inside"])
    x1 = np.asarray(sol10["X"][1]) + np.concatenate([[0.01, -0.005, 0.01], np.zeros(spec.nx - 3)])
    sol11 = yield make_instance(spec, "inside_dsafe_pillar_warm",
                                "Next cycle of inside_dsafe_pillar_cold with a small state disturbance (x0 = "
                                "X[1] + noise). Warm start = shifted previous solution.",
                                x1, ref, 1, world, warm_start=shift(sol10, spec), tags=["cbf", "inside"],
                                warm_from=("inside_dsafe_pillar_cold", True))

    # 12: start inside d_safe of a wall, reference along the wall
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.05), const(0.5), const(0.0),
                            (0.1, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_wall(-1.0, 0.3, 3.0, 0.3))
    sol12 = yield make_instance(spec, "inside_dsafe_wall_cold",
                                "Robot and reference run 0.3 m from a wall (inside d_safe): CBF slacks nonzero on "
                                "several wall points. Cold start.",
                                x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise()), ref, 0, world, tags=["cbf", "inside"])

    # 13: moving obstacle close and approaching
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), const(0.5), const(0.0),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_box(-2.0, 2.0, 0.2, 0.2), moving=[((-0.15, 0.36), (0.4, -0.1))])
    sol13 = yield make_instance(spec, "inside_dsafe_moving_cold",
                                "A moving obstacle (person) 0.39 m away, behind-left and closing in: robot starts "
                                "inside d_safe, CBF slacks nonzero. Cold start.",
                                x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise()), ref, 0, world,
                                tags=["cbf", "inside", "moving"])

    # 14/15: person crossing the path ahead; next cycle warm
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), const(0.7), const(0.1),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_box(2.5, -1.2, 0.3, 0.2), moving=[((0.9, -0.7), (0.0, 1.0))])
    sol14 = yield make_instance(spec, "moving_crossing_cold",
                                "A person crossing the path 0.9 m ahead at 1 m/s: moving obstacle, CBFs active. "
                                "Cold start.", x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise()), ref, 0, world,
                                tags=["cbf", "moving"])
    sol15 = yield make_instance(spec, "moving_crossing_warm",
                                "Next cycle of moving_crossing_cold. Warm start = shifted previous solution.",
                                np.asarray(sol14["X"][1]), ref, 1, world, warm_start=shift(sol14, spec),
                                tags=["cbf", "moving"], warm_from=("moving_crossing_cold", True))

    # 16: head-on person
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), const(0.6), const(0.0),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(moving=[((1.3, 0.25), (-0.6, 0.0)), ((3.0, -1.5), (0.0, 0.5))])
    sol16 = yield make_instance(spec, "moving_headon_cold",
                                "A person walking towards the robot, 0.25 m to the side of its path, and a second "
                                "one far away: moving obstacles, CBFs active. Cold start.",
                                x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise()), ref, 0, world,
                                tags=["cbf", "moving"])

    # 17..22: closed loop, 6 cycles passing a box
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, 0.0), ramp(0.7, 0.6), const(0.0),
                            (0.0, 0.3, 0.0, 4.0), (0.0, 4.0), reach)
    world = World(static=voxel_box(1.0, 0.62, 0.3, 0.2), moving=[((4.0, -3.0), (0.0, 0.3))])
    x0 = x0_from(ref, 0, (0.0, 0.03), 0.0, jnoise())
    prev = None
    loop_sols = []
    for c in range(6):
        if prev is None:
            inst = make_instance(spec, f"loop_c{c}", "Closed loop past a box, cycle 0. Cold start.",
                                 x0, ref, 0, world, tags=["loop", "cbf"])
        else:
            inst = make_instance(spec, f"loop_c{c}",
                                 f"Closed loop past a box, cycle {c}: x0 = X[1] of loop_c{c - 1}, reference "
                                 f"advanced one stage, warm start = loop_c{c - 1}'s solution shifted.",
                                 np.asarray(prev["X"][1]), ref, c, world, warm_start=shift(prev, spec),
                                 tags=["loop", "cbf"], warm_from=(f"loop_c{c - 1}", True))
        prev = yield inst
        loop_sols.append(prev)

    # 23: warm start from an unrelated instance (catch-up's solution) on a CBF instance
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.0, 0.0, -0.2), const(0.65), const(0.15),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_box(0.95, -0.55, 0.25, 0.25))
    ws = {k: sol03[k] for k in ("X", "U", "slack_dyn", "cbf_slack")}
    yield make_instance(spec, "warm_unrelated_box",
                        "Box beside the path (CBFs active), warm-started from the unrelated solution of "
                        "catchup_v_saturated_cold.", x0_from(ref, 0, (0.0, 0.0), 0.0, jnoise()), ref, 0, world,
                        warm_start=ws, tags=["cbf", "unrelated"],
                        warm_from=("catchup_v_saturated_cold", False))

    # 24: warm start (X and U only) from an unrelated instance on a moving-obstacle instance
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (2.0, -1.0, 2.0), const(0.5), const(-0.3),
                            (0.0, 0.3, 0.0, 3.0), (0.0, 3.0), reach)
    world = World(static=voxel_wall(0.5, 0.5, 0.5, 2.5), moving=[((1.2, 0.0), (0.3, 0.4))])
    ws = {k: sol12[k] for k in ("X", "U")}
    yield make_instance(spec, "warm_unrelated_moving",
                        "Turning path with a wall and a moving obstacle, warm-started (X, U only) from the unrelated "
                        "solution of inside_dsafe_wall_cold.", x0_from(ref, 0, (0.05, 0.0), -0.1, jnoise()),
                        ref, 0, world, warm_start=ws, tags=["unrelated", "moving"],
                        warm_from=("inside_dsafe_wall_cold", False))

    # 25: near rest: tiny errors, slow reference
    reach = reach_pose(rng)
    ref = planner_reference(spec, K, (0.3, 0.2, 0.0), const(0.05), const(0.0),
                            (0.1, 0.12, 0.0, 3.0), (-10.0, 1.0), TUCKED)
    world = World(static=voxel_box(3.0, 3.0, 0.2, 0.2))
    yield make_instance(spec, "near_rest_cold",
                        "Slow reference (0.05 m/s) with small offsets, nearest obstacle a box 3.6 m away: small solution, small "
                        "slacks. Cold start.", x0_from(ref, 0, (0.01, -0.01), 0.01, jnoise(0.01)), ref, 0, world)

    # 26..29: random mixes (seeded)
    for r in range(4):
        reach = reach_pose(rng)
        th0 = rng.uniform(-math.pi, math.pi)
        v = rng.uniform(0.4, 0.8)
        kap = rng.uniform(-0.6, 0.6)
        ref = planner_reference(spec, K, (rng.uniform(-3, 3), rng.uniform(-3, 3), th0), ramp(v, rng.uniform(0, 1)),
                                const(kap), (rng.uniform(0, 0.1), 0.3, 0.0, rng.uniform(2, 4)),
                                (rng.uniform(-1, 0.5), rng.uniform(2, 4)), reach)
        # an obstacle near the path at 0.6-0.9 s, offset 0.35-0.6 m to a random side
        k = int(rng.integers(6, 10))
        side = rng.choice([-1.0, 1.0])
        off = rng.uniform(0.35, 0.6)
        th = ref[k, 2]
        c = ref[k, :2] + off * side * np.array([-math.sin(th), math.cos(th)])
        static = voxel_box(c[0], c[1], 0.15, 0.15) if r % 2 == 0 else [tuple(c)]
        moving = []
        if r >= 2:
            p0 = ref[12, :2] + 1.5 * np.array([math.cos(th + 1.2 * side), math.sin(th + 1.2 * side)])
            vel = -0.8 * np.array([math.cos(th + 1.2 * side), math.sin(th + 1.2 * side)])
            moving = [(p0 - vel * 12 * dt, vel)]
        world = World(static=static, moving=moving)
        x0 = x0_from(ref, 0, rng.uniform(-0.15, 0.15, 2), rng.uniform(-0.3, 0.3), jnoise(0.15))
        ws = None
        if r % 2 == 1:
            ws = shift(loop_sols[r], spec)
        yield make_instance(spec, f"random_{r}",
                            f"Random (seeded) path, speed {v:.2f} m/s, curvature {kap:.2f} 1/m, obstacle near the "
                            f"path" + (", moving obstacle" if moving else "") +
                            (f". Warm start from the unrelated loop_c{r} shifted." if ws else ". Cold start."),
                            x0, ref, 0, world, warm_start=ws, tags=["random"] + (["unrelated"] if ws else []),
                            warm_from=(f"loop_c{r}", True) if ws else None)


def other_guesses(nlp: Nlp, inst: dict, sol: dict, rng) -> list:
    """Initial guesses for the uniqueness check."""
    sp = nlp.spec
    guesses = [("cold", nlp.cold_guess(inst))]
    xref = np.asarray(inst["xref"])
    X = xref.copy()
    X[0] = inst["x0"]
    guesses.append(("reference", nlp.pack(X, np.zeros((sp.N, sp.nu)), np.zeros((sp.N, sp.nx)),
                                          np.zeros((sp.n_obs, sp.M)))))
    w = nlp.pack(sol["X"], sol["U"], sol["slack_dyn"], sol["cbf_slack"])
    guesses.append(("perturbed", w + rng.normal(0, 0.05, w.shape)))
    return guesses


def make_fixtures(args):
    spec = Spec(Path(args.spec))
    nlp = Nlp(spec)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20240611)
    check_rng = np.random.default_rng(7)
    gen = scenarios(spec, rng)
    rows = []
    failures = []
    idx = 0
    sol = None
    full = {}
    while True:
        try:
            inst = gen.send(sol) if idx else next(gen)
        except StopIteration:
            break
        name = f"{idx:02d}_{inst['name']}"
        full[inst["name"]] = name
        inst["name"] = name
        for short in sorted(full, key=len, reverse=True):
            inst["description"] = re.sub(r"(?<![\w])" + re.escape(short) + r"(?![\w])", full[short],
                                         inst["description"])
        if "warm_start_source" in inst:
            inst["warm_start_source"]["instance"] = full[inst["warm_start_source"]["instance"]]
        sol = nlp.solve(inst)
        sol = {"name": name, **sol}
        a = analyse(spec, inst, sol)
        sol["properties"] = a
        problems = []
        if sol["status"] != "Solve_Succeeded":
            problems.append(f"status {sol['status']}")
        if a["max_angle_err"] >= 3.0:
            problems.append(f"angle error {a['max_angle_err']}")
        uniq = {}
        if not args.no_uniqueness_check:
            for gname, w0 in other_guesses(nlp, inst, sol, check_rng):
                s2 = nlp.solve(inst, w0)
                dX = float(np.max(np.abs(np.asarray(s2["X"]) - np.asarray(sol["X"]))))
                dU = float(np.max(np.abs(np.asarray(s2["U"]) - np.asarray(sol["U"]))))
                dJ = abs(s2["objective"] - sol["objective"]) / max(1.0, abs(sol["objective"]))
                uniq[gname] = {"status": s2["status"], "dX": dX, "dU": dU, "dJ_rel": dJ}
                if s2["status"] == "Solve_Succeeded" and max(dX, dU) > 1e-5:
                    problems.append(f"other local solution from the {gname} guess (dX {dX:.2e}, dU {dU:.2e}, "
                                    f"dJ {dJ:.2e})")
            sol["uniqueness_check"] = uniq
        # Accuracy of the stored reference: distance to a much tighter IPOPT solve from the same guess.
        t = nlp.solve(inst, opts=TIGHT_OPTS)
        sol["tight_check"] = {
            "options": TIGHT_OPTS, "status": t["status"], "iterations": t["iterations"],
            "dX": float(np.max(np.abs(np.asarray(t["X"]) - np.asarray(sol["X"])))),
            "dU": float(np.max(np.abs(np.asarray(t["U"]) - np.asarray(sol["U"])))),
            "dJ_rel": abs(t["objective"] - sol["objective"]) / max(1e-300, abs(t["objective"])),
        }
        a["ref_err_XU"] = max(sol["tight_check"]["dX"], sol["tight_check"]["dU"])
        dump_json(inst, out / f"{name}.instance.json")
        dump_json(sol, out / f"{name}.ipopt.json")
        row = {"name": name, "iterations": sol["iterations"], "objective": sol["objective"],
               "kkt": sol["kkt"], **a, "problems": problems}
        rows.append(row)
        print(f"{name:40s} {sol['status']:16s} it={sol['iterations']:3d} J={sol['objective']:.6e} "
              f"warm={a['warm']!s:5s} cbf={a['cbf_active']:2d} maxσ={a['max_cbf_slack']:.2e} "
              f"sat={a['saturated']} maxs={a['max_slack_dyn']:.2e} ang={a['max_angle_err']:.2f} "
              f"d0={a['start_clearance']:.2f} err={a['ref_err_XU']:.1e} {'; '.join(problems)}", flush=True)
        if problems:
            failures.append((name, problems))
        idx += 1
    with open(out / "index.json", "w") as fh:
        json.dump({"spec": spec.summary(), "instances": rows}, fh, indent=1)
        fh.write("\n")
    if failures:
        print("FAILURES:", failures, file=sys.stderr)
        return 1
    return 0


def markdown_table(out: Path) -> str:
    with open(out / "index.json") as fh:
        rows = json.load(fh)["instances"]
    lines = ["| # | name | start | active CBFs (rows, max lam) | max cbf_slack | start clearance (m) | "
             "moving obs | saturated inputs (stages) | max slack_dyn | max angle err | IPOPT iter | objective | "
             "ref. error X,U |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        nm = r["name"]
        num, short = nm.split("_", 1)
        sat = ", ".join(f"{k} ({v})" for k, v in r["saturated"].items()) or "none"
        cbf = f"yes ({r['cbf_active']}, {r['max_lam_cbf']:.3g})" if r["cbf_active"] else "no"
        start = "warm" if r["warm"] else "cold"
        if r["all_far"]:
            clearance = "100 (all far)"
        else:
            clearance = f"{r['start_clearance']:.3f}" + (" (inside)" if r["starts_inside"] else "")
        lines.append(
            f"| {num} | {short} | {start} | {cbf} | {r['max_cbf_slack']:.3g} | {clearance} | "
            f"{'yes' if r['moving_obstacles'] else 'no'} | {sat} | {r['max_slack_dyn']:.3g} | "
            f"{r['max_angle_err']:.2f} | {r['iterations']} | {r['objective']!r} | {r.get('ref_err_XU', float('nan')):.1e} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# CLI: solve
# --------------------------------------------------------------------------------------------
def cmd_solve(args):
    spec = Spec(Path(args.spec))
    nlp = Nlp(spec)
    with open(args.instance) as fh:
        inst = json.load(fh)
    sol = nlp.solve(inst)
    sol = {"name": inst.get("name"), **sol}
    if args.o:
        dump_json(sol, Path(args.o))
    else:
        json.dump(sol, sys.stdout)
        sys.stdout.write("\n")
    print(f"{inst.get('name')}: {sol['status']} iter={sol['iterations']} J={sol['objective']!r} "
          f"kkt={sol['kkt']}", file=sys.stderr)
    return 0 if sol["status"] == "Solve_Succeeded" else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("solve", help="solve one instance file")
    a.add_argument("instance")
    a.add_argument("-o", help="write the solution JSON here (default: stdout)")
    a.add_argument("--spec", default=str(DEFAULT_SPEC))
    b = sub.add_parser("make-fixtures", help="regenerate the whole fixture set deterministically")
    b.add_argument("--out", default=str(DEFAULT_OUT))
    b.add_argument("--spec", default=str(DEFAULT_SPEC))
    b.add_argument("--no-uniqueness-check", action="store_true",
                   help="skip the re-solves from other initial guesses")
    c = sub.add_parser("table", help="print the README's markdown table of a fixture directory")
    c.add_argument("--out", default=str(DEFAULT_OUT))
    args = ap.parse_args(argv)
    if args.cmd == "table":
        sys.stdout.write(markdown_table(Path(args.out)))
        return 0
    if args.cmd == "solve":
        return cmd_solve(args)
    return make_fixtures(args)


if __name__ == "__main__":
    sys.exit(main())
