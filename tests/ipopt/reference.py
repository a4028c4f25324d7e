#!/usr/bin/env python3
"""IPOPT reference solutions of the seed's whole-body MPC NLP (cross-check fixtures).

Subcommands:
    solve INSTANCE.json [-o OUT.json] [--spec SPEC.yaml]
    make-fixtures [--out DIR] [--spec SPEC.yaml] [--no-uniqueness-check]
    table [--out DIR]
    verify-fk [--spec SPEC.yaml] [--fixtures DIR]          (whole-body specs)
    verify-through-dynamics INSTANCE.json... [--spec SPEC.yaml]   (whole-body specs)

A spec with `end_effector` / `collision_spheres` keys (generated/specs/tiago_wb.yaml) selects the
whole-body formulation (WbSpec / WbNlp below, forward kinematics from the URDF, 3-D obstacles, one
CBF row per obstacle and clearance body); see docs/solver.md, "End-effector tasks and collision spheres".
The seed NLP (every number read from the spec YAML, see README.md):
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
        ipopt_opts = dict(self.IPOPT_OPTS, **(opts or {}))
        res, st, log, t0, t1 = run_ipopt(self, "ipopt_ref", w0, p, ipopt_opts)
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


def run_ipopt(model, name: str, w0, p, ipopt_opts: dict):
    """Solves `model.nlp` (with its bounds) with the IPOPT options `ipopt_opts` from `w0` with
    parameters `p`. IPOPT's final statistics go to a log file at file_print_level 5 (print_level
    stays as set) and are returned as text. Returns `(result, stats, log, t_start, t_end)`."""
    fd, logpath = tempfile.mkstemp(prefix="ipopt_", suffix=".log")
    os.close(fd)
    solver = ca.nlpsol(name, "ipopt", model.nlp,
                       {"ipopt": dict(ipopt_opts, output_file=logpath, file_print_level=5),
                        "print_time": False})
    t0 = time.perf_counter()
    res = solver(x0=w0, p=p, lbx=model.lbw, ubx=model.ubw, lbg=model.lbg, ubg=model.ubg)
    t1 = time.perf_counter()
    st = solver.stats()
    with open(logpath) as fh:
        log = fh.read()
    os.unlink(logpath)
    return res, st, log, t0, t1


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


def number_instance(inst: dict, idx: int, full: dict) -> str:
    """Gives `inst` its fixture name `NN_name`, records it in `full` (short -> numbered) and
    rewrites the names of earlier instances in its description and warm-start source."""
    name = f"{idx:02d}_{inst['name']}"
    full[inst["name"]] = name
    inst["name"] = name
    for short in sorted(full, key=len, reverse=True):
        inst["description"] = re.sub(r"(?<![\w])" + re.escape(short) + r"(?![\w])", full[short],
                                     inst["description"])
    if "warm_start_source" in inst:
        inst["warm_start_source"]["instance"] = full[inst["warm_start_source"]["instance"]]
    return name


def tight_check(nlp, inst: dict, sol: dict) -> dict:
    """Accuracy of a stored reference: its distance to a much tighter IPOPT solve from the same
    guess."""
    t = nlp.solve(inst, opts=TIGHT_OPTS)
    return {
        "options": TIGHT_OPTS, "status": t["status"], "iterations": t["iterations"],
        "dX": float(np.max(np.abs(np.asarray(t["X"]) - np.asarray(sol["X"])))),
        "dU": float(np.max(np.abs(np.asarray(t["U"]) - np.asarray(sol["U"])))),
        "dJ_rel": abs(t["objective"] - sol["objective"]) / max(1e-300, abs(t["objective"])),
    }


def write_index(out: Path, spec, rows: list, failures: list) -> int:
    """Writes `index.json`; returns the exit code (1 if a fixture failed a check)."""
    with open(out / "index.json", "w") as fh:
        json.dump({"spec": spec.summary(), "instances": rows}, fh, indent=1)
        fh.write("\n")
    if failures:
        print("FAILURES:", failures, file=sys.stderr)
        return 1
    return 0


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
        name = number_instance(inst, idx, full)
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
        sol["tight_check"] = tight_check(nlp, inst, sol)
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
    return write_index(out, spec, rows, failures)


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


# ============================================================================================
# Whole-body formulation (specs with `end_effector` / `collision_spheres`, e.g. tiago_wb.yaml)
# ============================================================================================
#
# An independent implementation of what the Rust generator compiles for such specs: the forward
# kinematics are written here from the URDF XML (xml.etree), not taken from the project. See the
# docs/solver.md, "End-effector tasks and collision spheres".

DEFAULT_WB_OUT = REPO / "tests" / "fixtures" / "wholebody"


def is_wholebody_spec(path) -> bool:
    with open(path) as fh:
        y = yaml.safe_load(fh)
    return "end_effector" in y or "collision_spheres" in y


def load_spec(path):
    """The seed `Spec` or the whole-body `WbSpec`, by the keys of the YAML."""
    return WbSpec(Path(path)) if is_wholebody_spec(path) else Spec(Path(path))


def make_nlp(spec):
    return WbNlp(spec) if isinstance(spec, WbSpec) else Nlp(spec)


# --------------------------------------------------------------------------------------------
# URDF and forward kinematics
# --------------------------------------------------------------------------------------------
def _floats(s, default):
    return np.array([float(v) for v in s.split()]) if s is not None else np.array(default, float)


def rpy_matrix(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


class Urdf:
    """The joints of a URDF (direct <joint> children of <robot>), indexed by child link."""

    def __init__(self, path: Path):
        import xml.etree.ElementTree as ET

        self.file = str(path)
        root = ET.parse(path).getroot()
        self.by_child = {}
        self.by_name = {}
        for je in root.findall("joint"):
            o = je.find("origin")
            a = je.find("axis")
            lim = je.find("limit")
            axis = _floats(a.get("xyz") if a is not None else None, [1.0, 0.0, 0.0])
            j = {
                "name": je.get("name"),
                "type": je.get("type"),
                "parent": je.find("parent").get("link"),
                "child": je.find("child").get("link"),
                "xyz": _floats(o.get("xyz") if o is not None else None, [0.0, 0.0, 0.0]),
                "rpy": _floats(o.get("rpy") if o is not None else None, [0.0, 0.0, 0.0]),
                "axis": axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 0 else axis,
                "lower": float(lim.get("lower", "nan")) if lim is not None else float("nan"),
                "upper": float(lim.get("upper", "nan")) if lim is not None else float("nan"),
                "velocity": float(lim.get("velocity", "nan")) if lim is not None else float("nan"),
            }
            if je.find("mimic") is not None:
                j["mimic"] = True
            self.by_child[j["child"]] = j
            self.by_name[j["name"]] = j

    def path(self, root: str, link: str) -> list:
        """The joints from `root` down to `link`, root first."""
        out = []
        cur = link
        while cur != root:
            if cur not in self.by_child:
                raise ValueError(f"link {link!r} is not below {root!r} in {self.file}")
            j = self.by_child[cur]
            out.append(j)
            cur = j["parent"]
        return out[::-1]

    @staticmethod
    def origin(j) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rpy_matrix(j["rpy"])
        T[:3, 3] = j["xyz"]
        return T


def _sx_axis_rotation(axis, q):
    """4x4 rotation by q about the unit `axis` (c I + s [k]x + (1 - c) k k')."""
    k = [float(v) for v in axis]
    c, s = ca.cos(q), ca.sin(q)
    K = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]]
    T = ca.SX.eye(4)
    for a in range(3):
        for b in range(3):
            T[a, b] = (c if a == b else 0.0) + s * K[a][b] + (1.0 - c) * k[a] * k[b]
    return T


def _sx_translation(v):
    T = ca.SX.eye(4)
    for a in range(3):
        T[a, 3] = v[a]
    return T


class WbKinematics:
    """Map-frame transforms of URDF links as CasADi SX expressions of the state.

    base_footprint (the chain root) sits at (x, y, 0) with rotation Rz(theta); every joint on the way
    down contributes T_origin(xyz, rpy) * Motion(q) (revolute/continuous: rotation about the axis,
    prismatic: translation q * axis, fixed: identity).
    """

    def __init__(self, urdf: Urdf, root: str, joint_index: dict, x):
        self.urdf, self.root, self.joint_index, self.x = urdf, root, joint_index, x
        c, s = ca.cos(x[2]), ca.sin(x[2])
        T = ca.SX.eye(4)
        T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
        T[0, 3], T[1, 3] = x[0], x[1]
        self.cache = {root: T}

    def link(self, name: str):
        if name in self.cache:
            return self.cache[name]
        j = self.urdf.by_child[name]
        T = ca.mtimes(self.link(j["parent"]), ca.DM(Urdf.origin(j)))
        if j["type"] != "fixed":
            if j["name"] not in self.joint_index:
                raise ValueError(f"joint {j['name']} on the way to {name} is not a state")
            q = self.x[self.joint_index[j["name"]]]
            if j["type"] in ("revolute", "continuous"):
                T = ca.mtimes(T, _sx_axis_rotation(j["axis"], q))
            elif j["type"] == "prismatic":
                T = ca.mtimes(T, _sx_translation([q * float(a) for a in j["axis"]]))
            else:
                raise ValueError(f"joint type {j['type']} of {j['name']} is not supported")
        self.cache[name] = T
        return T

    def point(self, name: str, local):
        T = self.link(name)
        return ca.mtimes(T[:3, :3], ca.DM(np.asarray(local, float))) + T[:3, 3]


def numpy_fk(urdf: Urdf, root: str, joint_index: dict, x, link: str) -> np.ndarray:
    """Plain-numpy map-frame transform of `link` (the check of the CasADi FK): Rodrigues via the
    matrix exponential series of [k]x written out, 4x4 products in a loop."""
    x = np.asarray(x, float)
    th = x[2]
    T = np.array([[math.cos(th), -math.sin(th), 0, x[0]], [math.sin(th), math.cos(th), 0, x[1]],
                  [0, 0, 1, 0], [0, 0, 0, 1.0]])
    for j in urdf.path(root, link):
        T = T @ Urdf.origin(j)
        if j["type"] == "fixed":
            continue
        q = x[joint_index[j["name"]]]
        M = np.eye(4)
        if j["type"] == "prismatic":
            M[:3, 3] = q * j["axis"]
        else:
            kx, ky, kz = j["axis"]
            K = np.array([[0, -kz, ky], [kz, 0, -kx], [-ky, kx, 0]])
            M[:3, :3] = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * (K @ K)
        T = T @ M
    return T


def quat_matrix(q):
    """Rotation matrix of the unit quaternion (w, x, y, z) (works on floats and SX)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def matrix_quat(R) -> list:
    """A unit quaternion (w, x, y, z), w >= 0, of the rotation matrix R (Shepperd)."""
    R = np.asarray(R, float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q = q / np.linalg.norm(q)
    return (q if q[0] >= 0 else -q).tolist()


# --------------------------------------------------------------------------------------------
# Whole-body spec
# --------------------------------------------------------------------------------------------
class WbSpec:
    """The numbers of the whole-body NLP, from the spec YAML and its URDF."""

    formulation = "wholebody"

    def __init__(self, path: Path):
        with open(path) as fh:
            y = yaml.safe_load(fh)
        self.path = str(path)
        self.name = y.get("robot", Path(path).stem)
        if "dynamics_slack" in y:
            raise NotImplementedError("whole-body specs with dynamics slacks are not implemented here")
        self.urdf_path = (Path(path).resolve().parent / y["urdf"]).resolve()
        self.urdf = Urdf(self.urdf_path)
        jy = y["joints"]
        self.root, self.tip = jy["chain"]["root"], jy["chain"]["tip"]
        chain = self.urdf.path(self.root, self.tip)
        self.joints = [j for j in chain if j["type"] != "fixed"]
        self.joint_names = [j["name"] for j in self.joints]
        self.state_names = ["x", "y", "theta"] + self.joint_names
        self.control_names = ["v", "omega"] + self.joint_names
        self.nx, self.nu = len(self.state_names), len(self.control_names)
        self.joint_index = {n: 3 + k for k, n in enumerate(self.joint_names)}

        def weights(m, names):
            return np.array([float(m.get(n, m["*"])) for n in names])

        cy = y["cost"]
        self.Q = weights(cy["Q"], self.state_names)
        self.R = weights(cy["R"], self.control_names)
        self.Qterm = weights(cy["terminal"], self.state_names) if "terminal" in cy else np.zeros(self.nx)
        base = y["base"]
        if base.get("type") != "differential":
            raise ValueError("only a differential base is supported")
        ov = jy.get("overrides") or {}
        vel = []
        for j in self.joints:
            v = (ov.get(j["name"]) or {}).get("max_velocity", j["velocity"])
            if not np.isfinite(float(v)):
                raise ValueError(f"joint {j['name']} has no velocity limit")
            vel.append(float(v))
        self.u_max = np.array([float(base["max_linear_velocity"]), float(base["max_angular_velocity"])] + vel)
        self.position_bounds = bool(jy.get("position_bounds", False))
        self.x_lo = -np.inf * np.ones(self.nx)
        self.x_hi = np.inf * np.ones(self.nx)
        if self.position_bounds:
            for k, j in enumerate(self.joints):
                if j["type"] in ("revolute", "prismatic"):
                    lo = (ov.get(j["name"]) or {}).get("lower", j["lower"])
                    hi = (ov.get(j["name"]) or {}).get("upper", j["upper"])
                    self.x_lo[3 + k], self.x_hi[3 + k] = float(lo), float(hi)
        self.N = int(y["horizon"]["steps"])
        self.dt = float(y["horizon"]["dt"])
        ee = y["end_effector"]
        self.ee_link = ee["link"]
        self.ee_offset = np.asarray(ee.get("offset", [0.0, 0.0, 0.0]), float)
        self.w_p = float(ee.get("position_weight", 0.0))
        self.w_o = float(ee.get("orientation_weight", 0.0))
        self.w_pN = float(ee.get("terminal_position_weight", 0.0))
        self.w_oN = float(ee.get("terminal_orientation_weight", 0.0))
        ob = y["obstacles"]
        self.obs_dim = int(ob.get("dimension", 2))
        if self.obs_dim != 3:
            raise ValueError("the whole-body path expects obstacles.dimension: 3")
        self.n_obs = int(ob["count"])
        self.d_safe = float(ob["d_safe"])
        self.sphere_margin = float(ob.get("sphere_margin", 0.0))
        self.gamma = float(ob["gamma"])
        self.M = int(ob["cbf_stages"])
        self.alpha2 = float(ob["slack_weight"])
        self.voxel_size = float(ob.get("voxel_size", 0.2))
        # Clearance bodies: the base centre (planar), then the collision spheres (3-D), spec order.
        self.bodies = [{"name": "base", "link": self.root, "center": [0.0, 0.0, 0.0], "radius": self.d_safe,
                        "planar": True}]
        for k, s in enumerate(y.get("collision_spheres") or []):
            self.bodies.append({"name": f"sphere{k}_{s['link']}", "link": s["link"],
                                "center": [float(v) for v in s["center"]],
                                "radius": float(s["radius"]) + self.sphere_margin, "planar": False})
        self.NB = len(self.bodies)
        self.NG = self.n_obs * self.NB
        self.wrapping = [2] + [3 + k for k, j in enumerate(self.joints) if j["type"] == "continuous"]

    def summary(self) -> dict:
        rel = (lambda p: os.path.relpath(p, REPO) if str(p).startswith(str(REPO)) else str(p))
        return {
            "formulation": self.formulation, "spec": rel(self.path), "urdf": rel(self.urdf_path),
            "chain": [self.root, self.tip], "state_names": self.state_names, "control_names": self.control_names,
            "Q": self.Q.tolist(), "R": self.R.tolist(), "Q_terminal": self.Qterm.tolist(),
            "u_max": self.u_max.tolist(),
            "x_lower": [v if np.isfinite(v) else None for v in self.x_lo],
            "x_upper": [v if np.isfinite(v) else None for v in self.x_hi],
            "N": self.N, "dt": self.dt,
            "end_effector": {"link": self.ee_link, "offset": self.ee_offset.tolist(), "position_weight": self.w_p,
                             "orientation_weight": self.w_o, "terminal_position_weight": self.w_pN,
                             "terminal_orientation_weight": self.w_oN},
            "bodies": self.bodies, "n_obs": self.n_obs, "NB": self.NB, "NG": self.NG,
            "d_safe": self.d_safe, "sphere_margin": self.sphere_margin, "gamma": self.gamma, "M_CBF": self.M,
            "alpha2": self.alpha2,
        }


# --------------------------------------------------------------------------------------------
# Whole-body NLP
# --------------------------------------------------------------------------------------------
class WbNlp:
    """The whole-body NLP; instance data (x0, xref, obstacles, targets) are parameters.

    Variables w = [X ((N+1) x nx, row-major), U (N x nu), cbf_slack (NG x M, row j*NB + b)].
    Constraints g = [X_0 - x0 (nx),
                     for i < N: X_{i+1} - (X_i + dt f(X_i, U_i))   (nx each),
                     for j < n_obs, b < NB, i < M: h_b(X_{i+1}, o_j[i+1]) - (1-gamma) h_b(X_i, o_j[i])
                                                    + cbf_slack[j*NB+b][i]   (>= 0)].
    Bounds: |U| <= u_max, joint position bounds on X_1..X_N (not on X_0, which g fixes).
    With through_dynamics=True the CBF rows use phi(X_i, U_i) = X_i + dt f in place of X_{i+1}, as
    the project writes them (same primal solution; only lam_dyn changes).
    """

    IPOPT_OPTS = Nlp.IPOPT_OPTS

    def __init__(self, spec: WbSpec, through_dynamics: bool = False):
        self.spec = sp = spec
        self.through_dynamics = through_dynamics
        N, nx, nu, no, M, NB = sp.N, sp.nx, sp.nu, sp.n_obs, sp.M, sp.NB
        self.nX, self.nU, self.nC = (N + 1) * nx, N * nu, sp.NG * M
        self.nw = self.nX + self.nU + self.nC

        # Kinematic functions of one state.
        xs = ca.SX.sym("x", nx)
        kin = WbKinematics(sp.urdf, sp.root, sp.joint_index, xs)
        T_ee = kin.link(sp.ee_link)
        p_ee = kin.point(sp.ee_link, sp.ee_offset)
        R_ee = T_ee[:3, :3]
        pts = []
        for b in sp.bodies:
            if b["planar"]:
                pts.append(ca.vertcat(xs[0], xs[1], 0.0))
            else:
                pts.append(kin.point(b["link"], b["center"]))
        P = ca.horzcat(*pts)  # 3 x NB
        self.fk_fn = ca.Function("fk", [xs], [p_ee, R_ee, P], ["x"], ["p_ee", "R_ee", "bodies"])
        self.tip_fn = ca.Function("tip", [xs], [kin.link(sp.tip)])
        os_ = ca.SX.sym("o", 3)
        hs = []
        for k, b in enumerate(sp.bodies):
            d = pts[k] - os_
            if b["planar"]:
                hs.append(d[0] ** 2 + d[1] ** 2 - b["radius"] ** 2)
            else:
                hs.append(ca.dot(d, d) - b["radius"] ** 2)
        hv = ca.vertcat(*hs)
        self.h_fn = ca.Function("h", [xs, os_], [hv])  # NB values
        self.dh_fn = ca.Function("dh", [xs, os_], [ca.jacobian(hv, xs)])  # NB x nx

        w = ca.SX.sym("w", self.nw)
        self.np_ = nx + (N + 1) * nx + no * (N + 1) * 3 + (N + 1) * 7
        p = ca.SX.sym("p", self.np_)
        X = [w[i * nx:(i + 1) * nx] for i in range(N + 1)]
        o = self.nX
        U = [w[o + i * nu:o + (i + 1) * nu] for i in range(N)]
        o += self.nU
        C = [[w[o + r * M + i] for i in range(M)] for r in range(sp.NG)]
        x0 = p[0:nx]
        xref = [p[nx + i * nx:nx + (i + 1) * nx] for i in range(N + 1)]
        ob0 = nx + (N + 1) * nx
        obs = [[p[ob0 + (j * (N + 1) + i) * 3:ob0 + (j * (N + 1) + i) * 3 + 3] for i in range(N + 1)]
               for j in range(no)]
        t0 = ob0 + no * (N + 1) * 3
        tg = [p[t0 + i * 7:t0 + (i + 1) * 7] for i in range(N + 1)]

        fk = [self.fk_fn(X[i]) for i in range(N + 1)]
        terms = {k: 0 for k in ("state", "control", "ee_position", "ee_orientation", "terminal_state",
                                "terminal_ee_position", "terminal_ee_orientation", "cbf_slack")}

        def ee_terms(i):
            pe, Re, _ = fk[i]
            dp = pe - tg[i][0:3]
            Rt = quat_matrix([tg[i][3], tg[i][4], tg[i][5], tg[i][6]])
            tr = sum(Rt[a][b] * Re[a, b] for a in range(3) for b in range(3))
            return ca.dot(dp, dp), 2.0 * (3.0 - tr)

        for i in range(N):
            e = X[i] - xref[i]
            terms["state"] += ca.dot(ca.DM(sp.Q) * e, e)
            terms["control"] += ca.dot(ca.DM(sp.R) * U[i], U[i])
            ep, eo = ee_terms(i)
            terms["ee_position"] += sp.w_p * ep
            terms["ee_orientation"] += sp.w_o * eo
        e = X[N] - xref[N]
        terms["terminal_state"] = ca.dot(ca.DM(sp.Qterm) * e, e)
        ep, eo = ee_terms(N)
        terms["terminal_ee_position"] = sp.w_pN * ep
        terms["terminal_ee_orientation"] = sp.w_oN * eo
        for r in range(sp.NG):
            for i in range(M):
                terms["cbf_slack"] += sp.alpha2 * C[r][i] ** 2
        J = sum(terms.values())
        self.term_names = list(terms)
        self.terms_fn = ca.Function("terms", [w, p], [ca.vertcat(*terms.values())])

        def f(xk, uk):
            th = xk[2]
            return ca.vertcat(uk[0] * ca.cos(th), uk[0] * ca.sin(th), uk[1], uk[2:])

        g = [X[0] - x0]
        phi = []
        for i in range(N):
            phi.append(X[i] + sp.dt * f(X[i], U[i]))
            g.append(X[i + 1] - phi[i])
        hcache = {}
        for j in range(no):
            for b in range(NB):
                for i in range(M):
                    if (j, i) not in hcache:
                        hcache[(j, i)] = self.h_fn(X[i], obs[j][i])
                    if self.through_dynamics:
                        hn = self.h_fn(phi[i], obs[j][i + 1])
                    else:
                        if (j, i + 1) not in hcache:
                            hcache[(j, i + 1)] = self.h_fn(X[i + 1], obs[j][i + 1])
                        hn = hcache[(j, i + 1)]
                    g.append(hn[b] - (1.0 - sp.gamma) * hcache[(j, i)][b] + C[j * NB + b][i])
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
        for i in range(1, N + 1):
            lbw[i * nx:(i + 1) * nx] = sp.x_lo
            ubw[i * nx:(i + 1) * nx] = sp.x_hi
        lbw[self.nX:self.nX + self.nU] = np.tile(-sp.u_max, N)
        ubw[self.nX:self.nX + self.nU] = np.tile(sp.u_max, N)
        self.lbw, self.ubw = lbw, ubw
        self.lbg = np.zeros(self.ng)
        self.ubg = np.concatenate([np.zeros(self.n_eq), np.inf * np.ones(self.nC)])

    # -- packing ---------------------------------------------------------------------------
    def params(self, inst: dict) -> np.ndarray:
        sp = self.spec
        x0 = np.asarray(inst["x0"], float).reshape(sp.nx)
        xref = np.asarray(inst["xref"], float).reshape(sp.N + 1, sp.nx)
        obs = np.asarray(inst["obstacles"], float).reshape(sp.n_obs, sp.N + 1, 3)
        tg = np.asarray(inst["targets"], float).reshape(sp.N + 1, 7)
        qn = np.linalg.norm(tg[:, 3:], axis=1)
        if np.max(np.abs(qn - 1.0)) > 1e-9:
            raise ValueError(f"target quaternions must be unit (norms {qn.min()}..{qn.max()})")
        return np.concatenate([x0, xref.ravel(), obs.ravel(), tg.ravel()])

    def pack(self, X, U, C) -> np.ndarray:
        sp = self.spec
        return np.concatenate([
            np.asarray(X, float).reshape((sp.N + 1) * sp.nx),
            np.asarray(U, float).reshape(sp.N * sp.nu),
            np.asarray(C, float).reshape(self.nC),
        ])

    def unpack(self, w):
        sp = self.spec
        w = np.asarray(w, float).ravel()
        X = w[:self.nX].reshape(sp.N + 1, sp.nx)
        U = w[self.nX:self.nX + self.nU].reshape(sp.N, sp.nu)
        C = w[self.nX + self.nU:].reshape(sp.NG, sp.M)
        return X, U, C

    def cold_guess(self, inst: dict) -> np.ndarray:
        sp = self.spec
        x0 = np.asarray(inst["x0"], float)
        return self.pack(np.tile(x0, (sp.N + 1, 1)), np.zeros((sp.N, sp.nu)), np.zeros((sp.NG, sp.M)))

    def initial_guess(self, inst: dict) -> np.ndarray:
        """The instance's warm_start where given (X, U, cbf_slack, any subset), else the cold guess."""
        X, U, C = self.unpack(self.cold_guess(inst))
        ws = inst.get("warm_start") or {}
        if "X" in ws:
            X = np.asarray(ws["X"], float)
        if "U" in ws:
            U = np.asarray(ws["U"], float)
        if "cbf_slack" in ws:
            C = np.asarray(ws["cbf_slack"], float)
        return self.pack(X, U, C)

    def fk(self, x):
        pe, Re, P = self.fk_fn(np.asarray(x, float))
        return np.asarray(pe).ravel(), np.asarray(Re), np.asarray(P).T  # (3,), (3,3), (NB,3)

    # -- solving ---------------------------------------------------------------------------
    def solve(self, inst: dict, w0: np.ndarray | None = None, opts: dict | None = None) -> dict:
        sp = self.spec
        for key, want in (("N", sp.N), ("nx", sp.nx), ("nu", sp.nu), ("n_obs", sp.n_obs), ("M_CBF", sp.M)):
            if key in inst and int(inst[key]) != want:
                raise ValueError(f"instance {key} = {inst[key]} but the spec has {want}")
        if "state_names" in inst and list(inst["state_names"]) != sp.state_names:
            raise ValueError("instance state_names differ from the spec's")
        p = self.params(inst)
        if w0 is None:
            w0 = self.initial_guess(inst)
        ipopt_opts = dict(self.IPOPT_OPTS, **(opts or {}))
        res, st, log, t0, t1 = run_ipopt(self, "ipopt_ref_wb", w0, p, ipopt_opts)
        w = np.asarray(res["x"]).ravel()
        lam_g = np.asarray(res["lam_g"]).ravel()
        lam_x = np.asarray(res["lam_x"]).ravel()
        X, U, C = self.unpack(w)
        N, nx, no, M, NB = sp.N, sp.nx, sp.n_obs, sp.M, sp.NB
        lam_x0 = lam_g[:nx]
        lam_dyn = lam_g[nx:self.n_eq].reshape(N, nx)
        lam_cbf = -lam_g[self.n_eq:].reshape(sp.NG, M)  # >= 0 for the ">= 0" rows
        obs = p[nx + (N + 1) * nx:nx + (N + 1) * nx + no * (N + 1) * 3].reshape(no, N + 1, 3)
        # Convert lam_dyn between the two CBF formulations (X_{i+1} <-> phi(w_i)): at the solution
        # phi(w_i) = X_{i+1}; the gradient of h_b(X_{i+1}) moves from the X_{i+1} column to lam_dyn.
        lam_dyn_other = lam_dyn.copy()
        sign = 1.0 if self.through_dynamics else -1.0
        for i in range(M):
            for j in range(no):
                dh = np.asarray(self.dh_fn(X[i + 1], obs[j, i + 1]))  # NB x nx
                for b in range(NB):
                    lam_dyn_other[i] += sign * lam_cbf[j * NB + b, i] * dh[b]
        lamX, lamU, _ = self.unpack(lam_x)

        kkt = parse_ipopt_final(log)
        if not kkt:
            it = st.get("iterations", {})
            kkt = {"primal": float(it["inf_pr"][-1]), "dual": float(it["inf_du"][-1]),
                   "complementarity": float("nan"), "source": "casadi iteration info (last iterate)"}
        gval = np.asarray(self.g_fn(w, p)).ravel()
        viol_eq = np.max(np.abs(gval[:self.n_eq]))
        viol_cbf = max(0.0, float(-np.min(gval[self.n_eq:])))
        fin_lo, fin_hi = np.isfinite(self.lbw), np.isfinite(self.ubw)
        viol_box = max(0.0, float(np.max((self.lbw - w)[fin_lo])), float(np.max((w - self.ubw)[fin_hi])))
        grad = np.asarray(self.grad_lag_fn(w, p, lam_g, lam_x)).ravel()
        comp_cbf = float(np.max(np.abs(lam_cbf.ravel() * gval[self.n_eq:])))
        comp_box = max(float(np.max(np.abs(np.minimum(0, lam_x[fin_lo]) * (w[fin_lo] - self.lbw[fin_lo])))),
                       float(np.max(np.abs(np.maximum(0, lam_x[fin_hi]) * (self.ubw[fin_hi] - w[fin_hi])))))
        check = {
            "primal": float(max(viol_eq, viol_cbf, viol_box)),
            "stationarity": float(np.max(np.abs(grad))),
            "complementarity": float(max(comp_cbf, comp_box)),
        }
        terms = np.asarray(self.terms_fn(w, p)).ravel()
        fkX = [self.fk(X[i]) for i in range(N + 1)]
        m = re.search(r"Ipopt version ([0-9.]+)", log)
        out = {
            "X": X.tolist(), "U": U.tolist(), "slack_dyn": [[] for _ in range(N)], "cbf_slack": C.tolist(),
            "objective": float(np.asarray(res["f"]).ravel()[0]),
            "objective_terms": {k: float(v) for k, v in zip(self.term_names, terms)},
            "status": st["return_status"],
            "success": bool(st["success"]),
            "iterations": int(st["iter_count"]),
            "solve_time_s": t1 - t0,
            "kkt": kkt,
            "kkt_check": check,
            "lam_x0": lam_x0.tolist(),
            "lam_dyn": lam_dyn.tolist(),
            "lam_cbf": lam_cbf.tolist(),
            ("lam_dyn_next_state" if self.through_dynamics else "lam_dyn_through_dynamics"): lam_dyn_other.tolist(),
            "lam_U": lamU.tolist(),
            "lam_X": lamX.tolist(),
            "cbf_value": gval[self.n_eq:].reshape(sp.NG, M).tolist(),
            "ee_position": [f[0].tolist() for f in fkX],
            "ee_rotation": [f[1].ravel().tolist() for f in fkX],
            "body_points": [f[2].tolist() for f in fkX],
            "solver": {"name": "ipopt", "ipopt_version": m.group(1) if m else None,
                       "casadi_version": ca.__version__,
                       "options": {k: v for k, v in ipopt_opts.items() if k != "sb"},
                       "cbf_rows": "through_dynamics" if self.through_dynamics else "next_state"},
        }
        return out


# --------------------------------------------------------------------------------------------
# Whole-body instance generation
# --------------------------------------------------------------------------------------------
# TIAGo's posture reference: torso 0.15 m, a relaxed arm pose in front of the body (inside the limits).
NEUTRAL_WB = [0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0]


def wb_reference(spec: WbSpec, K: int, start, speed, curvature, joints=NEUTRAL_WB) -> np.ndarray:
    """Planner-like base path of K stages (as planner_reference) with a constant joint reference."""
    dt = spec.dt
    ref = np.zeros((K, spec.nx))
    x, y, th = start
    for k in range(K):
        t = k * dt
        ref[k, 0:3] = (x, y, th)
        ref[k, 3:] = joints
        v = speed(t)
        dth = dt * v * curvature(t)
        x += dt * v * math.cos(th + 0.5 * dth)
        y += dt * v * math.sin(th + 0.5 * dth)
        th += dth
    return ref


def grasp_quat(approach, up=(0.0, 0.0, 1.0)) -> list:
    """Quaternion of the grasp frame whose x axis (the approach direction of TIAGo's
    gripper_grasping_frame) is `approach` and whose y axis is `up` made orthogonal to it."""
    a = np.asarray(approach, float)
    a = a / np.linalg.norm(a)
    u = np.asarray(up, float)
    u = u - np.dot(u, a) * a
    u = u / np.linalg.norm(u)
    return matrix_quat(np.column_stack([a, u, np.cross(a, u)]))


def side_quat(psi, down=0.0) -> list:
    """Approach horizontally towards the map heading psi, tilted down by `down` rad, fingers level."""
    a = [math.cos(psi) * math.cos(down), math.sin(psi) * math.cos(down), -math.sin(down)]
    return grasp_quat(a, (0.0, 0.0, 1.0))


def top_quat(psi) -> list:
    """Approach straight down, the y axis of the grasp frame towards the map heading psi."""
    return grasp_quat((0.0, 0.0, -1.0), (math.cos(psi), math.sin(psi), 0.0))


def row(p0, p1, spacing) -> list:
    """Points every `spacing` m on the 3-D segment p0-p1 (both ends included)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(1, int(round(np.linalg.norm(p1 - p0) / spacing)))
    return [tuple(np.round(p0 + (p1 - p0) * a / n, 9)) for a in range(n + 1)]


def floor_box(cx, cy, hx, hy, zs, vs=0.2) -> list:
    """Voxel centres on the vertical faces of a box on the floor (one ring per height in zs)."""
    return [(px, py, z) for z in zs for (px, py) in voxel_box(cx, cy, hx, hy, vs)]


class World3:
    """3-D obstacle points: static ones and moving ones (p0 at global stage 0, constant velocity)."""

    def __init__(self, static=(), moving=()):
        self.static = [tuple(map(float, p)) for p in static]
        self.moving = [(np.asarray(p0, float), np.asarray(v, float)) for p0, v in moving]

    def obstacles(self, nlp: WbNlp, k0: int, x0, targets) -> list:
        """The n_obs points nearest to the robot at x0 (clearance of any body) or to the gripper at the
        CBF stages' targets, each over N+1 stages, nearest first; padded with (100 + slot, 100, 0)."""
        sp = nlp.spec
        N, dt = sp.N, sp.dt
        tracks = [np.tile(np.asarray(p), (N + 1, 1)) for p in self.static]
        tracks += [np.array([p0 + v * (k0 + i) * dt for i in range(N + 1)]) for p0, v in self.moving]
        _, _, P = nlp.fk(x0)
        tg = np.asarray(targets)[:sp.M + 1, :3]
        r_grip = sp.bodies[-1]["radius"]

        def score(tr):
            o = tr[0]
            s = [np.linalg.norm(P[0, :2] - o[:2]) - sp.bodies[0]["radius"]]
            s += [np.linalg.norm(P[b] - o) - sp.bodies[b]["radius"] for b in range(1, sp.NB)]
            s += [float(np.min(np.linalg.norm(tg - tr[:sp.M + 1], axis=1))) - r_grip]
            return min(s)

        tracks.sort(key=score)
        tracks = tracks[:sp.n_obs]
        while len(tracks) < sp.n_obs:
            tracks.append(np.tile(np.array([100.0 + len(tracks), 100.0, 0.0]), (N + 1, 1)))
        return [tr.tolist() for tr in tracks]


def wb_shift(sol: dict) -> dict:
    """The previous cycle's solution shifted by one stage, last stage duplicated (X, U, cbf_slack)."""
    X, U, C = (np.asarray(sol[k]) for k in ("X", "U", "cbf_slack"))
    return {"X": np.vstack([X[1:], X[-1:]]).tolist(), "U": np.vstack([U[1:], U[-1:]]).tolist(),
            "cbf_slack": np.hstack([C[:, 1:], C[:, -1:]]).tolist()}


def wb_make_instance(nlp: WbNlp, name, description, x0, ref, targets, k0, world, warm_start=None, tags=(),
                     warm_from=None):
    sp = nlp.spec
    N = sp.N
    x0 = np.asarray(x0, float)
    xref = np.asarray(ref)[k0:k0 + N + 1]
    tg = np.asarray(targets)[k0:k0 + N + 1]
    assert xref.shape == (N + 1, sp.nx) and tg.shape == (N + 1, 7), (name, xref.shape, tg.shape)
    lo, hi = sp.x_lo[3:], sp.x_hi[3:]
    assert np.all(x0[3:] >= lo) and np.all(x0[3:] <= hi), (name, "x0 outside the joint limits")
    inst = {
        "name": name,
        "description": description,
        "N": N, "nx": sp.nx, "nu": sp.nu, "n_obs": sp.n_obs, "M_CBF": sp.M,
        "state_names": sp.state_names,
        "control_names": sp.control_names,
        "tags": list(tags),
        "x0": [float(v) for v in x0],
        "xref": xref.tolist(),
        "obstacles": world.obstacles(nlp, k0, x0, tg),
        "targets": tg.tolist(),
    }
    if warm_start is not None:
        inst["warm_start"] = warm_start
        if warm_from is not None:
            inst["warm_start_source"] = {"instance": warm_from[0], "shifted": warm_from[1],
                                         "fields": sorted(warm_start)}
            if len(warm_from) > 2:
                inst["warm_start_source"]["perturbation"] = warm_from[2]
    return inst


def wb_analyse(nlp: WbNlp, inst: dict, sol: dict) -> dict:
    """Properties of a solved whole-body instance, for the README table and the checks."""
    sp = nlp.spec
    X, U, C = (np.asarray(sol[k]) for k in ("X", "U", "cbf_slack"))
    lam_cbf = np.asarray(sol["lam_cbf"])
    cval = np.asarray(sol["cbf_value"])
    xref = np.asarray(inst["xref"])
    obs = np.asarray(inst["obstacles"])
    tg = np.asarray(inst["targets"])
    sat = {}
    for k, nm in enumerate(sp.control_names):
        n = int(np.sum(np.abs(U[:, k]) >= sp.u_max[k] * (1 - 1e-7)))
        if n:
            sat[nm] = n
    at_bound = {}
    for k in range(3, sp.nx):
        if np.isfinite(sp.x_lo[k]):
            tol = 1e-7 * max(1.0, sp.x_hi[k] - sp.x_lo[k])
            n = int(np.sum((X[1:, k] <= sp.x_lo[k] + tol) | (X[1:, k] >= sp.x_hi[k] - tol)))
            if n:
                at_bound[sp.state_names[k]] = n
    active = lam_cbf > 1e-6
    by_body = {}
    for b, body in enumerate(sp.bodies):
        n = int(np.sum(active[b::sp.NB]))
        if n:
            by_body[body["name"]] = n
    # clearance at the start: distance minus radius per body (base in the plane)
    _, _, P0 = nlp.fk(X[0])
    real = np.min(np.abs(obs[:, 0, :2] - 100.0), axis=1) > 50.0  # not padding
    clear = {}
    for b, body in enumerate(sp.bodies):
        if not np.any(real):
            break
        o = obs[real, 0, :]
        d = (np.linalg.norm(o[:, :2] - P0[b, :2], axis=1) if body["planar"]
             else np.linalg.norm(o - P0[b], axis=1))
        clear[body["name"]] = float(np.min(d) - body["radius"])
    pe = np.asarray(sol["ee_position"])
    Re = np.asarray(sol["ee_rotation"]).reshape(-1, 3, 3)
    pos_err = np.linalg.norm(pe - tg[:, :3], axis=1)
    ori_err = np.array([np.linalg.norm(Re[i] - np.asarray(quat_matrix(tg[i, 3:]))) for i in range(sp.N + 1)])
    err = np.abs(X[:, sp.wrapping] - xref[:, sp.wrapping])
    return {
        "warm": "warm_start" in inst,
        "cbf_active": int(np.sum(active)),
        "cbf_active_by_body": by_body,
        "max_lam_cbf": float(lam_cbf.max()),
        "max_cbf_slack": float(C.max()),
        "min_cbf_slack": float(C.min()),
        "min_cbf_value": float(cval.min()),
        "cbf_value_near_zero": int(np.sum(np.abs(cval) < 1e-6)),
        "saturated": sat,
        "position_bounds_active": at_bound,
        "max_angle_err": float(err.max()),
        "start_clearance": clear,
        "starts_inside": bool(clear) and min(clear.values()) < 0.0,
        "moving_obstacles": bool(np.any(np.abs(obs - obs[:, :1, :]) > 0)),
        "moving_target": bool(np.any(np.abs(tg - tg[:1]) > 0)),
        "all_far": not bool(np.any(real)),
        "ee_pos_err_start": float(pos_err[0]),
        "ee_pos_err_min": float(pos_err.min()),
        "ee_pos_err_terminal": float(pos_err[-1]),
        "ee_ori_err_terminal": float(ori_err[-1]),
        "target_lateral_offset": float(abs(-math.sin(xref[-1, 2]) * (tg[-1, 0] - xref[-1, 0])
                                           + math.cos(xref[-1, 2]) * (tg[-1, 1] - xref[-1, 1]))),
        "max_base_dev": float(np.max(np.linalg.norm(X[:, :2] - xref[:, :2], axis=1))),
        "max_heading_dev": float(np.max(np.abs(X[:, 2] - xref[:, 2]))),
        "max_joint_dev": float(np.max(np.abs(X[:, 3:] - xref[:, 3:]))),
    }


def wb_scenarios(nlp: WbNlp, rng: np.random.Generator):
    """Whole-body instances, in order (a generator receiving each solution through .send())."""
    sp = nlp.spec
    N, dt = sp.N, sp.dt
    K = N + 1 + 8
    const = lambda c: (lambda t: c)  # noqa: E731

    def x0_from(ref, dxy=(0.0, 0.0), dth=0.0, joints=None, noise=0.03):
        x = np.array(ref[0], float)
        x[0] += dxy[0]
        x[1] += dxy[1]
        x[2] += dth
        if joints is not None:
            x[3:] = joints
        if noise:
            d = rng.uniform(-noise, noise, sp.nx - 3)
            d[0] *= 0.2
            x[3:] += d
        x[3:] = np.clip(x[3:], sp.x_lo[3:] + 1e-3, sp.x_hi[3:] - 1e-3)
        return x

    def static_target(p, q):
        return np.tile(np.concatenate([p, q]), (K, 1))

    def moving_target(p0, v, q):
        return np.array([np.concatenate([np.asarray(p0) + np.asarray(v) * k * dt, q]) for k in range(K)])

    def approach_target(x0, p1, q1, T):
        """From the gripper's pose at x0 to (p1, q1) in T seconds (smoothstep position, slerp
        orientation), then constant."""
        pe, Re, _ = nlp.fk(x0)
        q0 = np.asarray(matrix_quat(Re))
        q1 = np.asarray(q1)
        if np.dot(q0, q1) < 0:
            q1 = -q1
        out = []
        for k in range(K):
            s = float(smoothstep(k * dt / T))
            om = math.acos(min(1.0, float(np.dot(q0, q1))))
            q = q1 if om < 1e-9 else (math.sin((1 - s) * om) * q0 + math.sin(s * om) * q1) / math.sin(om)
            out.append(np.concatenate([pe + s * (np.asarray(p1) - pe), q / np.linalg.norm(q)]))
        return np.array(out)

    # free: no obstacles (padding only): FK, end-effector cost, bounds
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.3), const(0.2))
    tg = static_target((1.0, -0.85, 0.8), side_quat(-math.pi / 2 + 0.3, 0.2))
    yield wb_make_instance(
        nlp, "free_reach_cold",
        "No obstacles (every slot padding, 100 m away): a gentle arc at 0.3 m/s, target 0.85 m to the right "
        "at 0.8 m, side grasp tilted 0.2 rad down. Tests the kinematics and the end-effector cost alone. "
        "Cold start.", x0_from(ref), ref, tg, 0, World3(), tags=["free", "reach"])

    # table on the right, target 1.0 m to the side over the table; next cycle warm
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.25), const(0.0))
    table = row((0.0, -0.6, 0.75), (1.8, -0.6, 0.75), 0.2)
    world = World3(static=table)
    tg = static_target((0.9, -1.0, 0.85), side_quat(-math.pi / 2))
    x0 = x0_from(ref)
    sol00 = yield wb_make_instance(
        nlp, "table_side_reach_cold",
        "Base path along +x at 0.25 m/s; a table edge (z 0.75) 0.6 m to the right; the target 1.0 m to the "
        "right over the table, 0.1 m above it, side grasp. Base and arm share the reach. Cold start.",
        x0, ref, tg, 0, world, tags=["table", "reach"])
    sol01 = yield wb_make_instance(
        nlp, "table_side_reach_warm",
        "Next cycle of table_side_reach_cold (x0 = its X[1], reference advanced one stage). Warm start = "
        "its solution shifted.", np.asarray(sol00["X"][1]), ref, tg, 1, world, warm_start=wb_shift(sol00),
        tags=["table", "reach"], warm_from=("table_side_reach_cold", True))

    # low target just beyond a dense table edge, top-down grasp
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.15), const(0.0))
    table = row((0.3, -0.55, 0.75), (1.2, -0.55, 0.75), 0.1)
    world = World3(static=table)
    tg = static_target((0.75, -0.85, 0.83), top_quat(0.0))
    sol02 = yield wb_make_instance(
        nlp, "table_edge_top_grasp_cold",
        "Dense table edge (points every 0.1 m at z 0.75, 0.55 m to the right); target 0.3 m beyond the "
        "edge, 8 cm above the table, top-down grasp: forearm and gripper spheres pass the edge. Cold start.",
        x0_from(ref), ref, tg, 0, world, tags=["table", "reach", "cbf"])

    # shelf compartment on the left (lower and upper board edges), target inside
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.2), const(0.0))
    shelf = row((0.5, 0.55, 0.70), (1.3, 0.55, 0.70), 0.2) + row((0.5, 0.55, 1.02), (1.3, 0.55, 1.02), 0.2)
    world = World3(static=shelf)
    tg = static_target((0.9, 0.95, 0.86), side_quat(math.pi / 2))
    sol03 = yield wb_make_instance(
        nlp, "shelf_left_reach_cold",
        "Shelf on the left: board edges at z 0.70 and 1.02, 0.55 m from the path; target inside the "
        "compartment 0.95 m to the left, side grasp. Cold start.",
        x0_from(ref), ref, tg, 0, world, tags=["shelf", "reach"])

    # boxes on the floor pushing the base away from the target
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.35), const(0.0))
    boxes = floor_box(0.7, 0.45, 0.15, 0.15, (0.2, 0.4)) + floor_box(1.5, 0.5, 0.1, 0.1, (0.3,))
    world = World3(static=boxes)
    tg = static_target((1.0, 1.0, 0.75), side_quat(math.pi / 2, 0.3))
    sol04 = yield wb_make_instance(
        nlp, "floor_boxes_reach_left_cold",
        "Boxes on the floor (z 0.2-0.4) 0.3 m left of the path, between the base and a target 1.0 m to the "
        "left at 0.75 m: the base column CBFs hold the base back while the arm reaches. Cold start.",
        x0_from(ref), ref, tg, 0, world, tags=["boxes", "reach", "cbf"])

    # moving target (conveyor) beside a table; next cycle warm from a perturbed shifted solution
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.3), const(0.0))
    table = row((-0.2, -0.6, 0.72), (1.6, -0.6, 0.72), 0.2)
    world = World3(static=table)
    tg = moving_target((0.3, -0.95, 0.8), (0.3, 0.0, 0.0), side_quat(-math.pi / 2, 0.4))
    sol05 = yield wb_make_instance(
        nlp, "conveyor_moving_target_cold",
        "Target moving along +x at 0.3 m/s, 0.95 m to the right at 0.8 m (a conveyor beyond a table edge at "
        "z 0.72), grasp tilted 0.4 rad down. Cold start.",
        x0_from(ref), ref, tg, 0, world, tags=["table", "moving_target"])
    ws = wb_shift(sol05)
    ws["X"] = (np.asarray(ws["X"]) + rng.normal(0, 0.02, (N + 1, sp.nx))).tolist()
    ws["U"] = (np.asarray(ws["U"]) + rng.normal(0, 0.02, (N, sp.nu))).tolist()
    del ws["cbf_slack"]
    x1 = np.asarray(sol05["X"][1]) + np.concatenate([[0.01, -0.01, 0.02], rng.uniform(-0.02, 0.02, sp.nx - 3)])
    x1[3:] = np.clip(x1[3:], sp.x_lo[3:], sp.x_hi[3:])
    sol06 = yield wb_make_instance(
        nlp, "conveyor_moving_target_warm_perturbed",
        "Next cycle of conveyor_moving_target_cold with a state disturbance (x0 = X[1] + noise); warm start "
        "(X, U only) = its solution shifted plus N(0, 0.02) noise.",
        x1, ref, tg, 1, world, warm_start=ws, tags=["table", "moving_target"],
        warm_from=("conveyor_moving_target_cold", True, "N(0, 0.02) on X and U"))

    # gripper starts inside the clearance of a table edge point and has to retract past it
    ref = wb_reference(sp, K, (0.0, 0.0, -0.1), const(0.1), const(0.0))
    x0 = x0_from(ref, joints=np.asarray(sol00["X"][8])[3:], noise=0.0)
    pe0, Re0, P = nlp.fk(x0)
    g = P[-1]
    table = row((g[0] - 0.45, g[1], g[2] - 0.07), (g[0] + 0.45, g[1], g[2] - 0.07), 0.1)
    world = World3(static=table)
    lat = np.array([math.sin(x0[2]), -math.cos(x0[2])])  # towards the robot's right
    p1 = np.concatenate([pe0[:2] - 0.4 * lat, [pe0[2] - 0.2]])
    tg = static_target(p1, matrix_quat(Re0))
    sol07 = yield wb_make_instance(
        nlp, "gripper_inside_edge_cold",
        "The arm extended to the right over a dense table edge (points every 0.1 m), the gripper sphere 7 cm "
        "above an edge point (inside its 0.09 m clearance radius); the target is 0.4 m back towards the "
        "robot and 0.2 m lower, on the other side of the edge, same orientation. Cold start.",
        x0, ref, tg, 0, world, tags=["table", "inside", "cbf"])

    # turn and reach behind-left, base standing
    ref = wb_reference(sp, K, (0.0, 0.0, 0.0), const(0.0), const(0.0))
    shelf = row((-0.9, 0.65, 0.68), (0.3, 0.65, 0.68), 0.2) + row((-0.9, 0.65, 1.08), (-0.3, 0.65, 1.08), 0.2)
    world = World3(static=shelf)
    tg = static_target((-0.35, 1.0, 0.8), side_quat(math.pi / 2 + 0.6))
    sol08 = yield wb_make_instance(
        nlp, "turn_reach_behind_left_cold",
        "Base reference standing still; target 1.0 m to the left and 0.35 m behind, in a shelf (board edges "
        "at z 0.68 and 1.08, 0.65 m to the left): base turns and shifts, arm swings left. Cold start.",
        x0_from(ref), ref, tg, 0, world, tags=["shelf", "reach", "turn"])

    # closed loop of 4 cycles reaching into a table while driving
    ref = wb_reference(sp, K, (0.0, 0.0, 0.1), const(0.3), const(0.1))
    table = row((0.2, -0.55, 0.76), (1.8, -0.4667, 0.76), 0.2)
    world = World3(static=table, moving=[((1.4, 1.3, 1.0), (-0.1, -0.5, 0.0))])
    x0 = x0_from(ref, (0.0, 0.02), 0.0)
    tg = approach_target(x0, (1.2, -0.95, 0.84), side_quat(-math.pi / 2 + 0.2, 0.25), 1.2)
    prev = None
    loop = []
    for c in range(4):
        if prev is None:
            inst = wb_make_instance(
                nlp, f"loop_c{c}",
                "Closed loop: reaching into a table (edge z 0.76, 0.45-0.55 m to the right) while driving an "
                "arc at 0.3 m/s; the target moves from the gripper's start pose to 0.95 m to the right over "
                "1.2 s; a person walks in from ahead-left. Cycle 0, cold start.",
                x0, ref, tg, 0, world, tags=["loop", "table", "moving_target"])
        else:
            inst = wb_make_instance(
                nlp, f"loop_c{c}",
                f"Closed loop, cycle {c}: x0 = X[1] of loop_c{c - 1}, reference and targets advanced one "
                f"stage, warm start = loop_c{c - 1}'s solution shifted.",
                np.asarray(prev["X"][1]), ref, tg, c, world, warm_start=wb_shift(prev),
                tags=["loop", "table", "moving_target"], warm_from=(f"loop_c{c - 1}", True))
        prev = yield inst
        loop.append(prev)

    # seeded random mixes
    for r in range(4):
        side = 1.0 if r % 2 else -1.0
        th0 = rng.uniform(-math.pi, math.pi)
        v = rng.uniform(0.0, 0.35)
        kap = rng.uniform(-0.3, 0.3)
        ref = wb_reference(sp, K, (rng.uniform(-2, 2), rng.uniform(-2, 2), th0), const(v), const(kap))
        kT = int(rng.integers(8, 15))
        lat = rng.uniform(0.6, 1.2)
        z = rng.uniform(0.7, 0.9)
        thT = ref[kT, 2]
        nrm = side * np.array([-math.sin(thT), math.cos(thT)])
        tan = np.array([math.cos(thT), math.sin(thT)])
        pT = np.concatenate([ref[kT, :2] + lat * nrm, [z]])
        psi = math.atan2(nrm[1], nrm[0])
        q = top_quat(thT) if r >= 2 else side_quat(psi + rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.5))
        edge = rng.uniform(0.5, 0.65)
        e0 = ref[kT, :2] + edge * nrm - 0.9 * tan
        e1 = ref[kT, :2] + edge * nrm + 0.9 * tan
        zt = z - rng.uniform(0.06, 0.12)
        static = row((e0[0], e0[1], zt), (e1[0], e1[1], zt), 0.2)
        if r % 2 == 0:
            c = ref[4, :2] - 0.45 * nrm
            static += floor_box(c[0], c[1], 0.1, 0.1, (0.25,))
        world = World3(static=static)
        x0 = x0_from(ref, rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.2, 0.2), noise=0.1)
        ws = None
        if r % 2 == 1:
            ws = {k: v_ for k, v_ in wb_shift(loop[r]).items() if k in ("X", "U")}
            # an unrelated solution: move its base onto this instance's start, keep its arm motion
            X = np.asarray(ws["X"])
            X[:, :3] += x0[:3] - X[0, :3]
            ws["X"] = X.tolist()
        tgs = static_target(pT, q) if r < 2 else approach_target(x0, pT, q, kT * dt)
        yield wb_make_instance(
            nlp, f"random_{r}",
            f"Random (seeded) path, {v:.2f} m/s, curvature {kap:.2f} 1/m; target {lat:.2f} m to the "
            f"{'left' if side > 0 else 'right'} at z {z:.2f} ({'top-down' if r >= 2 else 'side'} grasp"
            f"{', approached over ' + format(kT * dt, '.1f') + ' s' if r >= 2 else ''}) behind a table edge "
            f"{edge:.2f} m from the path at z {zt:.2f}" + (", a box on the floor on the other side" if r % 2 == 0
                                                         else "") +
            (f". Warm start (X, U) from the unrelated loop_c{r} shifted, its base moved onto x0." if ws
             else ". Cold start."),
            x0, ref, tgs, 0, world, warm_start=ws, tags=["random"] + (["unrelated"] if ws else []),
            warm_from=(f"loop_c{r}", True, "base translated/rotated to x0") if ws else None)


def wb_other_guesses(nlp: WbNlp, inst: dict, sol: dict, rng) -> list:
    """Initial guesses for the local-optimum search (besides the instance's own start): the cold start
    (warm instances only), X = xref, the solution + N(0, 0.05), two random postures."""
    sp = nlp.spec
    x0 = np.asarray(inst["x0"], float)
    zeroC = np.zeros((sp.NG, sp.M))
    guesses = []
    if "warm_start" in inst:
        guesses.append(("cold", nlp.cold_guess(inst)))
    X = np.asarray(inst["xref"], float).copy()
    X[0] = x0
    guesses.append(("reference", nlp.pack(X, np.zeros((sp.N, sp.nu)), zeroC)))
    w = nlp.pack(sol["X"], sol["U"], sol["cbf_slack"])
    guesses.append(("perturbed", w + rng.normal(0, 0.05, w.shape)))
    # a posture drawn uniformly over the joint ranges, held constant (base at x0) ...
    q = rng.uniform(sp.x_lo[3:], sp.x_hi[3:])
    X = np.tile(np.concatenate([x0[:3], q]), (sp.N + 1, 1))
    X[0] = x0
    guesses.append(("random_posture", nlp.pack(X, np.zeros((sp.N, sp.nu)), zeroC)))
    # ... and a ramp from x0 to another such posture, the base on its reference path
    q = rng.uniform(sp.x_lo[3:], sp.x_hi[3:])
    s = np.linspace(0.0, 1.0, sp.N + 1)[:, None]
    X = (1 - s) * x0 + s * np.concatenate([x0[:3], q])
    X[:, :3] = np.asarray(inst["xref"], float)[:, :3]
    X[0] = x0
    guesses.append(("ramp_to_random_posture", nlp.pack(X, np.zeros((sp.N, sp.nu)), zeroC)))
    return guesses


def make_fixtures_wb(args, spec: WbSpec):
    nlp = WbNlp(spec)
    out = Path(args.out) if args.out else DEFAULT_WB_OUT
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20250301)
    check_rng = np.random.default_rng(11)
    gen = wb_scenarios(nlp, rng)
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
        name = number_instance(inst, idx, full)
        sol = nlp.solve(inst)
        sol = {"name": name, **sol}
        a = wb_analyse(nlp, inst, sol)
        sol["properties"] = a
        for tag, on in (("cbf", a["cbf_active"] > 0), ("inside", a["starts_inside"]),
                        ("moving_obstacle", a["moving_obstacles"]), ("moving_target", a["moving_target"])):
            if on and tag not in inst["tags"]:
                inst["tags"].append(tag)
        problems = []
        if sol["status"] != "Solve_Succeeded":
            problems.append(f"status {sol['status']}")
        if a["max_angle_err"] >= 3.0:
            problems.append(f"angle error {a['max_angle_err']}")
        # Local optima: re-solve from other initial guesses and keep every distinct solution.
        uniq = {}
        optima = [{"objective": sol["objective"], "found_from": ["own start"], "dX": 0.0, "dU": 0.0,
                   "X": np.asarray(sol["X"]), "U": np.asarray(sol["U"])}]
        if not args.no_uniqueness_check:
            for gname, w0 in wb_other_guesses(nlp, inst, sol, check_rng):
                s2 = nlp.solve(inst, w0)
                X2, U2 = np.asarray(s2["X"]), np.asarray(s2["U"])
                dX = float(np.max(np.abs(X2 - np.asarray(sol["X"]))))
                dU = float(np.max(np.abs(U2 - np.asarray(sol["U"]))))
                dJ = (s2["objective"] - sol["objective"]) / max(1.0, abs(sol["objective"]))
                uniq[gname] = {"status": s2["status"], "iterations": s2["iterations"],
                               "objective": s2["objective"], "dX": dX, "dU": dU, "dJ_rel": dJ,
                               "same_solution": max(dX, dU) <= 1e-5}
                if s2["status"] != "Solve_Succeeded":
                    continue
                for o in optima:
                    if max(float(np.max(np.abs(X2 - o["X"]))), float(np.max(np.abs(U2 - o["U"])))) <= 1e-5:
                        o["found_from"].append(gname)
                        break
                else:
                    optima.append({"objective": s2["objective"], "found_from": [gname], "dX": dX, "dU": dU,
                                   "X": X2, "U": U2})
            sol["uniqueness_check"] = uniq
        sol["other_optima"] = [{"objective": o["objective"],
                                "dJ_rel": (o["objective"] - sol["objective"]) / max(1.0, abs(sol["objective"])),
                                "dX": o["dX"], "dU": o["dU"], "found_from": o["found_from"]} for o in optima[1:]]
        a["n_other_optima"] = len(optima) - 1
        a["other_optima"] = [{k: o[k] for k in ("objective", "dX", "dU", "found_from")} for o in optima[1:]]
        a["reference_is_best"] = all(o["objective"] >= sol["objective"] - 1e-9 * max(1.0, abs(sol["objective"]))
                                     for o in optima[1:])
        sol["tight_check"] = tight_check(nlp, inst, sol)
        a["ref_err_XU"] = max(sol["tight_check"]["dX"], sol["tight_check"]["dU"])
        dump_json(inst, out / f"{name}.instance.json")
        dump_json(sol, out / f"{name}.ipopt.json")
        row_ = {"name": name, "tags": inst["tags"], "iterations": sol["iterations"],
                "objective": sol["objective"], "kkt": sol["kkt"], **a, "problems": problems}
        rows.append(row_)
        print(f"{name:44s} {sol['status']:16s} it={sol['iterations']:3d} J={sol['objective']:.6e} "
              f"warm={a['warm']!s:5s} cbf={a['cbf_active']:2d} {a['cbf_active_by_body']} "
              f"maxσ={a['max_cbf_slack']:.1e} sat={a['saturated']} bnd={a['position_bounds_active']} "
              f"eeN={a['ee_pos_err_terminal']:.3f} base={a['max_base_dev']:.2f} "
              f"optima={[(round(o['objective'], 6), round(max(o['dX'], o['dU']), 3)) for o in a['other_optima']]} "
              f"err={a['ref_err_XU']:.1e} {'; '.join(problems)}",
              flush=True)
        if problems:
            failures.append((name, problems))
        idx += 1
    return write_index(out, spec, rows, failures)


def markdown_table_wb(rows) -> str:
    def short(b):  # sphere3_arm_6_link -> s3
        return "s" + b.split("_", 1)[0][len("sphere"):] if b.startswith("sphere") else b

    lines = ["| # | name | tags | start | objective | IPOPT iter | active CBF rows (by body; max slack) | "
             "start clearance min (m) | saturated inputs (stages) | joints at bounds (stages) | "
             "EE pos. err. terminal (m) | max base dev. (m) | other optima (objective, max dX, U) | "
             "ref. error X,U |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        num, nm = r["name"].split("_", 1)
        if r["cbf_active"]:
            body = ", ".join(f"{short(b)} {n}" for b, n in r["cbf_active_by_body"].items())
            cbf = f"{r['cbf_active']} ({body}; {r['max_cbf_slack']:.2g})"
        else:
            cbf = "0"
        sat = ", ".join(f"{k} ({v})" for k, v in r["saturated"].items()) or "none"
        bnd = ", ".join(f"{k} ({v})" for k, v in r["position_bounds_active"].items()) or "none"
        if r["all_far"]:
            clear = "all far"
        else:
            b = min(r["start_clearance"], key=r["start_clearance"].get)
            clear = f"{r['start_clearance'][b]:.3f} ({short(b)})"
        opt = "; ".join(f"{o['objective']:.6g} ({o['dX']:.2g}, {o['dU']:.2g})" for o in r["other_optima"]) or "none"
        lines.append(
            f"| {num} | {nm} | {', '.join(r['tags'])} | {'warm' if r['warm'] else 'cold'} | {r['objective']!r} | "
            f"{r['iterations']} | {cbf} | {clear} | {sat} | {bnd} | {r['ee_pos_err_terminal']:.3f} | "
            f"{r['max_base_dev']:.2f} | {opt} | {r.get('ref_err_XU', float('nan')):.1e} |")
    return "\n".join(lines) + "\n"


def cmd_verify_fk(args):
    """The CasADi FK against the plain-numpy one at random configurations (the tip link, the end
    effector and every collision-sphere link)."""
    spec = WbSpec(Path(args.spec))
    nlp = WbNlp(spec)
    rng = np.random.default_rng(args.seed)
    worst = 0.0
    for k in range(args.n):
        x = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi, 1),
                            rng.uniform(spec.x_lo[3:], spec.x_hi[3:])])
        Tc = np.asarray(nlp.tip_fn(x))
        Tn = numpy_fk(spec.urdf, spec.root, spec.joint_index, x, spec.tip)
        pe, Re, P = nlp.fk(x)
        Te = numpy_fk(spec.urdf, spec.root, spec.joint_index, x, spec.ee_link)
        pe_n = Te[:3, :3] @ spec.ee_offset + Te[:3, 3]
        errs = [np.max(np.abs(Tc - Tn)), np.max(np.abs(pe - pe_n)), np.max(np.abs(Re - Te[:3, :3]))]
        for b, body in enumerate(spec.bodies[1:], start=1):
            Tb = numpy_fk(spec.urdf, spec.root, spec.joint_index, x, body["link"])
            errs.append(np.max(np.abs(P[b] - (Tb[:3, :3] @ np.asarray(body["center"]) + Tb[:3, 3]))))
        worst = max(worst, max(errs))
        print(f"config {k}: x = {np.array2string(x, precision=4, max_line_width=200)}")
        print(f"  {spec.tip} position: casadi {Tc[:3, 3].tolist()}\n  {' ' * len(spec.tip)}           numpy  "
              f"{Tn[:3, 3].tolist()}\n  max |diff| tip T {errs[0]:.2e}, ee p {errs[1]:.2e}, ee R {errs[2]:.2e}, "
              f"spheres {max(errs[3:]) if errs[3:] else 0:.2e}")
    print(f"worst difference {worst:.2e}")
    ok = worst < 1e-12
    if args.fixtures:
        ok = verify_fixtures_numpy(spec, Path(args.fixtures)) and ok
    return 0 if ok else 1


def verify_fixtures_numpy(spec: WbSpec, folder: Path) -> bool:
    """Recompute J, the dynamics residual and the CBF rows of every stored solution in plain numpy
    (numpy_fk, the quaternion formula, the trace form), independently of the CasADi expressions."""
    sp = spec
    worst_J = worst_c = worst_d = 0.0
    for ipath in sorted(folder.glob("*.instance.json")):
        with open(ipath) as fh:
            inst = json.load(fh)
        with open(str(ipath).replace(".instance.json", ".ipopt.json")) as fh:
            sol = json.load(fh)
        X, U, C = np.asarray(sol["X"]), np.asarray(sol["U"]), np.asarray(sol["cbf_slack"])
        xref, tg, obs = np.asarray(inst["xref"]), np.asarray(inst["targets"]), np.asarray(inst["obstacles"])

        def pose(x):
            T = numpy_fk(sp.urdf, sp.root, sp.joint_index, x, sp.ee_link)
            pts = []
            for b in sp.bodies:
                Tb = numpy_fk(sp.urdf, sp.root, sp.joint_index, x, b["link"])
                pts.append(Tb[:3, :3] @ np.asarray(b["center"]) + Tb[:3, 3])
            return T[:3, :3] @ sp.ee_offset + T[:3, 3], T[:3, :3], pts

        def ee_cost(i, wp, wo):
            pe, Re, _ = pose(X[i])
            Rt = np.asarray(quat_matrix(tg[i, 3:]))
            return wp * np.sum((pe - tg[i, :3]) ** 2) + 2.0 * wo * (3.0 - np.sum(Rt * Re))

        e = X - xref
        e[:, 2] = (e[:, 2] + math.pi) % (2 * math.pi) - math.pi  # wrapped heading error
        J = sum(np.sum(sp.Q * e[i] ** 2) + np.sum(sp.R * U[i] ** 2) + ee_cost(i, sp.w_p, sp.w_o)
                for i in range(sp.N))
        J += np.sum(sp.Qterm * e[sp.N] ** 2) + ee_cost(sp.N, sp.w_pN, sp.w_oN) + sp.alpha2 * np.sum(C ** 2)
        dyn = max(np.max(np.abs(X[i + 1] - X[i] - sp.dt * np.concatenate(
            [[U[i, 0] * math.cos(X[i, 2]), U[i, 0] * math.sin(X[i, 2]), U[i, 1]], U[i, 2:]])))
            for i in range(sp.N))

        def h(x, o):
            _, _, pts = pose(x)
            out = []
            for b, body in enumerate(sp.bodies):
                d = (np.asarray([x[0], x[1]]) - o[:2]) if body["planar"] else (pts[b] - o)
                out.append(float(d @ d) - body["radius"] ** 2)
            return out

        cv = np.zeros((sp.NG, sp.M))
        for j in range(sp.n_obs):
            for i in range(sp.M):
                hn, hc = h(X[i + 1], obs[j, i + 1]), h(X[i], obs[j, i])
                for b in range(sp.NB):
                    cv[j * sp.NB + b, i] = hn[b] - (1 - sp.gamma) * hc[b] + C[j * sp.NB + b, i]
        dJ = abs(J - sol["objective"]) / max(1.0, abs(sol["objective"]))
        dc = float(np.max(np.abs(cv - np.asarray(sol["cbf_value"]))))
        print(f"{inst['name']:44s} J numpy {float(J)!r}  |dJ|/J {dJ:.1e}  |dyn| {dyn:.1e}  "
              f"|cbf rows - stored| {dc:.1e}  "
              f"min cbf row {cv.min():.1e}")
        worst_J, worst_c, worst_d = max(worst_J, dJ), max(worst_c, dc), max(worst_d, dyn)
    print(f"fixtures: worst |dJ|/J {worst_J:.1e}, dynamics residual {worst_d:.1e}, cbf rows {worst_c:.1e}")
    return worst_J < 1e-12 and worst_c < 1e-10 and worst_d < 1e-10


def cmd_verify_through_dynamics(args):
    """Solve fixture instances with the CBF rows written through the dynamics (the project's form) and
    compare with the stored solution (next-state form)."""
    spec = WbSpec(Path(args.spec))
    nlp_td = WbNlp(spec, through_dynamics=True)
    worst = {"dXU": 0.0, "dJ_rel": 0.0, "dlam_dyn": 0.0}
    for path in args.instances:
        with open(path) as fh:
            inst = json.load(fh)
        with open(str(path).replace(".instance.json", ".ipopt.json")) as fh:
            ref = json.load(fh)
        s = nlp_td.solve(inst)
        dXU = max(float(np.max(np.abs(np.asarray(s["X"]) - np.asarray(ref["X"])))),
                  float(np.max(np.abs(np.asarray(s["U"]) - np.asarray(ref["U"])))))
        dJ = abs(s["objective"] - ref["objective"]) / max(1.0, abs(ref["objective"]))
        dl = float(np.max(np.abs(np.asarray(s["lam_dyn"]) - np.asarray(ref["lam_dyn_through_dynamics"]))))
        dl2 = float(np.max(np.abs(np.asarray(s["lam_dyn_next_state"]) - np.asarray(ref["lam_dyn"]))))
        print(f"{inst['name']}: {s['status']} it={s['iterations']} max|dX,dU| {dXU:.2e} dJ_rel {dJ:.2e} "
              f"|lam_dyn(td) - lam_dyn_through_dynamics| {dl:.2e}  |converted back - lam_dyn| {dl2:.2e}")
        worst = {"dXU": max(worst["dXU"], dXU), "dJ_rel": max(worst["dJ_rel"], dJ),
                 "dlam_dyn": max(worst["dlam_dyn"], dl, dl2)}
    print("worst", worst)
    return 0


# --------------------------------------------------------------------------------------------
# CLI: solve
# --------------------------------------------------------------------------------------------
def cmd_solve(args):
    spec = load_spec(args.spec)
    nlp = make_nlp(spec)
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
    b.add_argument("--out", default=None,
                   help=f"default {os.path.relpath(DEFAULT_OUT, REPO)} (seed specs), "
                        f"{os.path.relpath(DEFAULT_WB_OUT, REPO)} (whole-body specs)")
    b.add_argument("--spec", default=str(DEFAULT_SPEC))
    b.add_argument("--no-uniqueness-check", action="store_true",
                   help="skip the re-solves from other initial guesses")
    c = sub.add_parser("table", help="print the README's markdown table of a fixture directory")
    c.add_argument("--out", default=str(DEFAULT_OUT))
    d = sub.add_parser("verify-fk", help="whole-body specs: CasADi FK against a plain-numpy FK")
    d.add_argument("--spec", default=str(REPO / "generated" / "specs" / "tiago_wb.yaml"))
    d.add_argument("--n", type=int, default=3, help="number of random configurations")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--fixtures", default=None,
                   help="also recompute J, dynamics and CBF rows of every fixture in this folder in numpy")
    e = sub.add_parser("verify-through-dynamics",
                       help="whole-body specs: re-solve instances with the CBF rows through the dynamics")
    e.add_argument("instances", nargs="+")
    e.add_argument("--spec", default=str(REPO / "generated" / "specs" / "tiago_wb.yaml"))
    args = ap.parse_args(argv)
    if args.cmd == "table":
        with open(Path(args.out) / "index.json") as fh:
            idx = json.load(fh)
        if idx["spec"].get("formulation") == WbSpec.formulation:
            sys.stdout.write(markdown_table_wb(idx["instances"]))
        else:
            sys.stdout.write(markdown_table(Path(args.out)))
        return 0
    if args.cmd == "solve":
        return cmd_solve(args)
    if args.cmd == "verify-fk":
        return cmd_verify_fk(args)
    if args.cmd == "verify-through-dynamics":
        return cmd_verify_through_dynamics(args)
    if is_wholebody_spec(args.spec):
        return make_fixtures_wb(args, WbSpec(Path(args.spec)))
    if args.out is None:
        args.out = str(DEFAULT_OUT)
    return make_fixtures(args)


if __name__ == "__main__":
    sys.exit(main())
