#!/usr/bin/env python3
"""Independent BEM oracle for the DTMB 5415: Capytaine at zero speed, deep water.

Computes, from the hull mesh (an STL file given on the command line; the mesh is never copied
into the project), the added mass A(w), radiation damping B(w), infinite-frequency added mass,
the excitation force X(w, heading) (Froude-Krylov + diffraction) and the zero-speed linear RAOs
of the 6-DoF rigid body about its centre of gravity, with the mass properties of
config/vessels/dtmb5415.toml.

Conventions of the output (see docs/simulator/bem/README.md):
  * axes: x forward, y to port, z up; origin on the calm waterplane, vertically above/below
    the centre of gravity (so wave phases are referred to the wave elevation at the CG);
    rotations right-handed: roll + starboard down, pitch + bow down, yaw + bow to port
    (the project's convention).
  * heading: the project's, the direction the waves come FROM relative to the bow, positive
    toward starboard: 0 head, 90 beam from starboard, 180 following.  Capytaine's
    wave_direction (direction of propagation, 0 = toward +x) is beta = pi - heading.
  * complex amplitudes: Capytaine's, x(t) = Re(X exp(-i w t)), incident wave
    eta(t) = a cos(k (x cos beta + y sin beta) - w t).  The phases written to the JSON are the
    LEADS of the response over the wave elevation at the CG, i.e.
    x(t) = |X| cos(w t + phase) when eta_CG(t) = a cos(w t); phase = -arg(X_capytaine).
  * per unit wave amplitude: forces N/m, moments N m/m, RAOs m/m and rad/m (deg/m in the CSV).

Usage (from the repository root; scripts/bem/run_all.sh makes every file of docs/simulator/bem/):
  python scripts/bem/capytaine_5415.py ../shared/data/hulls/dtmb5415.stl --out docs/simulator/bem/capytaine-5415.json
  python scripts/bem/capytaine_5415.py ../shared/data/hulls/dtmb5415.stl --equilibrium --out docs/simulator/bem/capytaine-5415-equilibrium.json
"""

from __future__ import annotations

import argparse
import csv
import datetime
import hashlib
import json
import os
import platform
import re
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

# --------------------------------------------------------------------------------------------
# Mesh: reading, placing, clipping, refining (pure numpy; the result is handed to Capytaine)
# --------------------------------------------------------------------------------------------


def read_stl(path: Path) -> np.ndarray:
    """Triangles of an ASCII or binary STL file, shape (n, 3, 3)."""
    data = path.read_bytes()
    if data[:5].lower() == b"solid" and b"facet" in data[:1000]:
        nums = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)
        return np.array(nums, dtype=float).reshape(-1, 3, 3)
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    rec = np.frombuffer(data[84:84 + 50 * n], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    return rec["v"].astype(float)


def merge_vertices(tris: np.ndarray, tol: float = 1e-6):
    """Indexed mesh (vertices, faces) from a triangle soup, merging points closer than ~tol."""
    pts = tris.reshape(-1, 3)
    key = np.round(pts / tol).astype(np.int64)
    uniq, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    verts = np.zeros((len(uniq), 3))
    np.add.at(verts, inverse, pts)
    verts /= np.bincount(inverse, minlength=len(uniq))[:, None]
    faces = inverse.reshape(-1, 3)
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    return verts, faces[ok]


def place(tris: np.ndarray, draft_ref: float, x_ref: float, trim_rad: float) -> np.ndarray:
    """Hull frame (x from AP, z from keel) -> frame with the calm waterplane at z = 0.

    The ship is pitched by trim_rad (positive bow down, the project's pitch sign) about the
    point (x_ref, 0, draft_ref), which lands on the waterplane at the origin.
    """
    x = tris[..., 0] - x_ref
    z = tris[..., 2] - draft_ref
    c, s = np.cos(trim_rad), np.sin(trim_rad)
    out = tris.copy()
    out[..., 0] = c * x + s * z
    out[..., 2] = -s * x + c * z
    return out


def hull_point_to_placed(p, draft_ref, x_ref, trim_rad):
    return place(np.asarray(p, float).reshape(1, 1, 3), draft_ref, x_ref, trim_rad).reshape(3)


def clip_below(tris: np.ndarray, snap: float = 1e-3) -> np.ndarray:
    """Keep the part of every triangle at z <= 0 (triangles only; quads are split)."""
    tris = tris.copy()
    zz = tris[..., 2]
    zz[np.abs(zz) < snap] = 0.0  # vertices within a millimetre of the waterline go onto it
    below = zz <= 0.0
    nb = below.sum(axis=1)
    out = [tris[nb == 3]]

    def cut(p, q):  # point on segment p-q at z = 0 (p, q on opposite sides)
        t = p[:, 2] / (p[:, 2] - q[:, 2])
        r = p + t[:, None] * (q - p)
        r[:, 2] = 0.0
        return r

    for count in (1, 2):
        sel = np.where(nb == count)[0]
        if len(sel) == 0:
            continue
        t = tris[sel]
        b = below[sel]
        # rotate the vertex order (keeps orientation) so that the odd vertex is first
        odd = np.argmax(b if count == 1 else ~b, axis=1)
        idx = (odd[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(t, idx[:, :, None], axis=1)
        a, p, q = t[:, 0], t[:, 1], t[:, 2]
        if count == 1:  # a below: triangle (a, ab, ac)
            out.append(np.stack([a, cut(a, p), cut(a, q)], axis=1))
        else:  # a above, p and q below: quad (ab, p, q, ac) -> two triangles
            ab, ac = cut(a, p), cut(a, q)
            out.append(np.stack([ab, p, q], axis=1))
            out.append(np.stack([ab, q, ac], axis=1))
    res = np.concatenate(out, axis=0)
    area = 0.5 * np.linalg.norm(np.cross(res[:, 1] - res[:, 0], res[:, 2] - res[:, 0]), axis=1)
    return res[area > 1e-8]


def refine(verts: np.ndarray, faces: np.ndarray, hmax: float):
    """Conforming longest-edge bisection until no edge is longer than hmax.

    Each pass marks the longest edge of every triangle whose longest edge exceeds hmax, closes
    the marking (a triangle with any marked edge gets its longest edge marked), then splits
    each triangle into 2, 3 or 4 along its marked edges.  Exact on the faceted geometry: new
    vertices are edge midpoints.
    """
    verts = [v for v in verts]
    faces = np.asarray(faces)
    while True:
        V = np.asarray(verts)
        # edges (a, b) opposite... edge k of face f joins f[k] and f[(k+1)%3]
        e = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2)  # (nf, 3, 2)
        ekey = np.sort(e, axis=2)
        flat = ekey.reshape(-1, 2)
        uniq, inv = np.unique(flat, axis=0, return_inverse=True)
        inv = inv.reshape(-1, 3)
        elen = np.linalg.norm(V[uniq[:, 0]] - V[uniq[:, 1]], axis=1)
        flen = elen[inv]
        longest = np.argmax(flen, axis=1)  # local index of each face's longest edge
        long_id = inv[np.arange(len(faces)), longest]
        marked = np.zeros(len(uniq), bool)
        need = flen.max(axis=1) > hmax
        if not need.any():
            break
        marked[long_id[need]] = True
        while True:
            has = marked[inv].any(axis=1)
            add = has & ~marked[long_id]
            if not add.any():
                break
            marked[long_id[add]] = True
        mid = -np.ones(len(uniq), np.int64)
        mids = np.where(marked)[0]
        mid[mids] = np.arange(len(verts), len(verts) + len(mids))
        newpts = 0.5 * (V[uniq[mids, 0]] + V[uniq[mids, 1]])
        verts.extend(list(newpts))
        new_faces = []
        for f in range(len(faces)):
            k = longest[f]
            if not marked[long_id[f]]:
                new_faces.append(faces[f])
                continue
            # reorder so that the longest edge is (a, b), c opposite
            a, b, c = faces[f][k], faces[f][(k + 1) % 3], faces[f][(k + 2) % 3]
            e_ab = inv[f, k]
            e_bc = inv[f, (k + 1) % 3]
            e_ca = inv[f, (k + 2) % 3]
            m = mid[e_ab]
            # child (a, m, c): its edge c-a
            if marked[e_ca]:
                n = mid[e_ca]
                new_faces += [(a, m, n), (m, c, n)]
            else:
                new_faces.append((a, m, c))
            # child (m, b, c): its edge b-c
            if marked[e_bc]:
                p = mid[e_bc]
                new_faces += [(m, b, p), (m, p, c)]
            else:
                new_faces.append((m, b, c))
        faces = np.asarray(new_faces, dtype=np.int64)
    return np.asarray(verts), faces


def tri_volume_centroid(tris: np.ndarray):
    """Displaced volume and centre of buoyancy of a hull clipped at z = 0 (open at the waterplane).

    Tetrahedra from the origin (on the waterplane): the waterplane's own tetrahedra have zero
    volume, so the hull triangles alone give the closed volume.
    """
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    vol = det.sum() / 6.0
    cen = (det[:, None] * (a + b + c)).sum(axis=0) / 24.0 / vol
    return vol, cen


# --------------------------------------------------------------------------------------------
# Loading condition
# --------------------------------------------------------------------------------------------


def waterplane_props(tris: np.ndarray):
    """Waterplane area, centroid x, and second moments about the centroid (from Green's theorem
    on the waterline edges of the clipped hull: edges with both ends on z = 0 that are not
    shared by two hull triangles)."""
    verts, faces = merge_vertices(tris)
    e = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    key = np.sort(e, axis=1)
    uniq, cnt = np.unique(key, axis=0, return_counts=True)
    boundary = set(map(tuple, uniq[cnt == 1]))
    wl = [ed for ed in e if tuple(sorted(ed)) in boundary
          and abs(verts[ed[0], 2]) < 1e-9 and abs(verts[ed[1], 2]) < 1e-9]
    wl = np.asarray(wl)
    # The hull's outward normal points out of the body; the waterplane (lid) boundary runs the
    # other way round from the hull's boundary edges.  Green: A = 1/2 sum (x dy - y dx).
    p, q = verts[wl[:, 0]], verts[wl[:, 1]]
    x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    cr = x0 * y1 - x1 * y0
    A = 0.5 * cr.sum()
    sgn = np.sign(A)
    A *= sgn
    cr = cr * sgn
    Sx = ((x0 + x1) * cr).sum() / 6.0  # integral of x dA
    Sy = ((y0 + y1) * cr).sum() / 6.0
    Ixx_y = ((y0**2 + y0 * y1 + y1**2) * cr).sum() / 12.0  # integral of y^2 dA
    Iyy_x = ((x0**2 + x0 * x1 + x1**2) * cr).sum() / 12.0  # integral of x^2 dA
    xf, yf = Sx / A, Sy / A
    return {
        "area": A,
        "xf": xf,
        "yf": yf,
        "IT": Ixx_y - A * yf**2,
        "IL": Iyy_x - A * xf**2,
        "length": wl.shape[0],
    }


def condition(tris_hull, draft_ref, x_ref, trim_rad):
    """Place and clip the hull; volume, centre of buoyancy, waterplane and KM (placed frame)."""
    placed = place(tris_hull, draft_ref, x_ref, trim_rad)
    wet = clip_below(placed)
    vol, cb = tri_volume_centroid(wet)
    wp = waterplane_props(wet)
    km = cb[2] + wp["IT"] / vol  # height of M above the waterplane (placed frame, z up)
    return placed, wet, vol, cb, wp, km


def solve_equilibrium(tris_hull, mass, lcg, rho, gmt, x_ref, draft0=6.15):
    """Draft at x_ref and trim such that rho V = m and the CB is vertically below the CG, whose
    height follows from GMt (KG = KMt - GMt at each trial placement)."""
    T, th = draft0, 0.0
    for _ in range(30):
        def resid(T, th):
            _, _, vol, cb, wp, km = condition(tris_hull, T, x_ref, th)
            zg = km - gmt  # placed frame
            # the CG in the placed frame: hull point (lcg, 0, KG) with KG from zg
            # placed z of hull point (lcg, 0, kg) is -s (lcg - x_ref) + c (kg - T) = zg
            c, s = np.cos(th), np.sin(th)
            kg = T + (zg + s * (lcg - x_ref)) / c
            g_pl = hull_point_to_placed((lcg, 0.0, kg), T, x_ref, th)
            return np.array([rho * vol / mass - 1.0, (cb[0] - g_pl[0]) / 142.0]), kg
        r, kg = resid(T, th)
        if np.max(np.abs(r)) < 1e-10:
            break
        J = np.zeros((2, 2))
        dT, dth = 1e-4, 1e-6
        J[:, 0] = (resid(T + dT, th)[0] - r) / dT
        J[:, 1] = (resid(T, th + dth)[0] - r) / dth
        step = np.linalg.solve(J, -r)
        T += step[0]
        th += step[1]
    return T, th, kg


# --------------------------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------------------------


def _round(obj, digits=7):
    """Floats to `digits` significant digits (the BEM is not more accurate than that)."""
    if isinstance(obj, float):
        return float(f"{obj:.{digits}g}") if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _round(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_round(v, digits) for v in obj]
    if isinstance(obj, np.generic):
        return _round(obj.item(), digits)
    return obj


def write_json(obj, path: Path):
    """JSON with one line per innermost array, so that it diffs and reads well."""
    def enc(o, ind):
        pad = " " * ind
        if isinstance(o, dict):
            items = [f'{pad} {json.dumps(k)}: {enc(v, ind + 1).lstrip()}' for k, v in o.items()]
            return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(o, list) and o and all(isinstance(v, list) for v in o):
            return pad + "[\n" + ",\n".join(enc(v, ind + 1) for v in o) + "\n" + pad + "]"
        return pad + json.dumps(o, ensure_ascii=False)
    path.write_text(enc(_round(obj), 0) + "\n")


def parse_list(text, cast=float):
    return [cast(t) for t in text.split(",") if t.strip()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stl", type=Path, help="the hull mesh (ASCII or binary STL, metres, x from AP, z from keel)")
    ap.add_argument("--config", type=Path, default=Path("config/vessels/dtmb5415.toml"))
    ap.add_argument("--out", type=Path, required=True, help="JSON output; a CSV summary is written beside it")
    ap.add_argument("--draft", type=float, default=6.15, help="draft at --x-ref (m); default 6.15 (design)")
    ap.add_argument("--trim-deg", type=float, default=0.0, help="pitch, + bow down (deg); default 0")
    ap.add_argument("--x-ref", type=float, default=71.0, help="station of --draft, m from AP (midship of Lpp 142 m)")
    ap.add_argument("--equilibrium", action="store_true",
                    help="float the hull at the config's mass and LCG (the simulator's loading: draft and "
                         "trim solved so that rho V = m and LCB = LCG) instead of --draft/--trim-deg")
    ap.add_argument("--max-edge", type=float, default=4.0,
                    help="refine the clipped triangulation until no panel edge exceeds this (m); "
                         "0 = use the STL's triangles as they are (coarsest)")
    ap.add_argument("--panels", type=int, default=None,
                    help="instead of --max-edge: the largest max edge giving at least this many hull panels (full hull)")
    ap.add_argument("--omegas", type=str, default=None, help="comma list of rad/s; default 0.20:0.05:1.60 and 0.46:0.01:0.64 (45 values)")
    ap.add_argument("--headings", type=str, default=None, help="comma list, project's convention (deg); default 0:15:180")
    ap.add_argument("--no-lid", action="store_true", help="no interior lid (irregular frequencies not removed)")
    ap.add_argument("--lid-z", type=float, default=None, help="height of the lid (m, <= 0); default from Capytaine's estimate")
    ap.add_argument("--lid-max-depth", type=float, default=1.0, help="deepest lid when estimated (m); default 1")
    ap.add_argument("--no-infinite", action="store_true", help="skip the infinite- and zero-frequency added mass")
    ap.add_argument("--roll-wave-amplitude", type=float, default=1.0,
                    help="wave amplitude (m) for the equivalent-linearised quadratic roll damping variant")
    ap.add_argument("--threads", type=int, default=None, help="threads per problem (OpenMP/BLAS)")
    args = ap.parse_args(argv)

    t_start = time.time()
    import capytaine as cpt
    import xarray as xr
    import scipy

    cfg = tomllib.loads(args.config.read_text())
    rho = float(cfg["water"]["rho"])
    g = float(cfg["water"]["g"])
    mass = float(cfg["mass"]["displacement_t"]) * 1e3
    lcg = float(cfg["mass"]["lcg"])
    gmt = float(cfg["mass"]["gmt"])
    kxx, kyy, kzz = (float(cfg["mass"][k]) for k in ("kxx", "kyy", "kzz"))
    b44_lin = float(cfg["roll_damping"]["linear"])
    b44_quad = float(cfg["roll_damping"]["quadratic"])

    raw = read_stl(args.stl)
    stl_sha = hashlib.sha256(args.stl.read_bytes()).hexdigest()
    # the STL is symmetric to 1e-4 m: put centreline points exactly on y = 0
    raw[..., 1][np.abs(raw[..., 1]) < 1e-5] = 0.0

    if args.equilibrium:
        draft, trim, kg = solve_equilibrium(raw, mass, lcg, rho, gmt, args.x_ref, args.draft)
    else:
        draft, trim = args.draft, np.radians(args.trim_deg)
        kg = None
    placed, wet_full, vol, cb, wp, km = condition(raw, draft, args.x_ref, trim)
    zg_pl = km - gmt  # CG height in the placed frame, from GMt (geometric GMt = KMt - KG)
    c, s = np.cos(trim), np.sin(trim)
    if kg is None:
        kg = draft + (zg_pl + s * (lcg - args.x_ref)) / c
    g_pl = hull_point_to_placed((lcg, 0.0, kg), draft, args.x_ref, trim)
    # final frame: origin on the waterplane above the CG
    shift = np.array([g_pl[0], 0.0, 0.0])
    cog = g_pl - shift

    # half hull (y <= 0, starboard); the other half by Capytaine's reflection symmetry
    cen_y = wet_full[:, :, 1].mean(axis=1)
    half = wet_full[cen_y < 0.0] - shift
    hv, hf = merge_vertices(half)
    if args.panels:
        lo, hi = 0.3, 20.0  # bisection on the max edge for the requested panel count
        for _ in range(25):
            h = np.sqrt(lo * hi)
            n = 2 * len(refine(hv, hf, h)[1])
            lo, hi = (h, hi) if n >= args.panels else (lo, h)
        max_edge = lo
    else:
        max_edge = args.max_edge
    if max_edge > 0:
        hv, hf = refine(hv, hf, max_edge)
    half_tris = hv[hf]
    edges = np.linalg.norm(half_tris - np.roll(half_tris, 1, axis=1), axis=2)

    half_mesh = cpt.Mesh(vertices=hv, faces=hf, name="dtmb5415_half")
    mesh = cpt.ReflectionSymmetricMesh(half=half_mesh, plane="xOz", name="dtmb5415_wetted")

    if args.omegas:
        omegas = parse_list(args.omegas)
    else:  # 0.20:0.05:1.60, plus 0.01 steps through the roll resonance (about 0.53 rad/s)
        grid = np.concatenate([np.arange(0.20, 1.6001, 0.05), np.arange(0.46, 0.6401, 0.01)])
        omegas = sorted(set(np.round(grid, 4).tolist()))
    headings = parse_list(args.headings) if args.headings else list(np.arange(0.0, 180.01, 15.0))
    betas = [float(np.radians(180.0 - h)) for h in headings]

    lid = None
    z_lid = None
    if not args.no_lid:
        if args.lid_z is not None:
            z_lid = args.lid_z
        else:
            # Capytaine's estimate of the lowest lid that keeps the irregular frequencies above
            # the largest omega, on the full (merged) waterline; no deeper than --lid-max-depth
            with np.errstate(invalid="ignore"):
                z_est = float(mesh.merged().lowest_lid_position(omega_max=max(omegas), g=g))
            # (NaN: no lid depth puts an irregular frequency below omega_max)
            z_lid = max(z_est, -args.lid_max_depth) if np.isfinite(z_est) else -args.lid_max_depth
        # lid panels: half the hull's max edge, between 1 and 2 m (coarser lids miss the waterplane)
        lid = mesh.generate_lid(z=z_lid, faces_max_radius=min(2.0, max(1.0, 0.5 * (max_edge or 4.0))))
        if lid.nb_faces == 0:
            print("warning: the lid came out empty; irregular frequencies are not removed", file=sys.stderr)
            lid = None

    dofs = cpt.rigid_body_dofs(rotation_center=cog)
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid, dofs=dofs, center_of_mass=cog, mass=mass, name="DTMB5415")
    dof_names = list(body.dofs.keys())

    # Hydrostatics as Capytaine computes them for the clipped mesh.  Capytaine's default
    # one-point (face centre) quadrature makes the waterplane inertia about 0.4 % low on this
    # triangulation; the same mesh with its 2x2 Gauss-Legendre quadrature is exact for these
    # polynomial integrands, so the stiffness is taken from that copy (the BEM keeps the default).
    hs_mesh = cpt.ReflectionSymmetricMesh(half=half_mesh.with_quadrature("Gauss-Legendre 2"), plane="xOz")
    hs_body = cpt.FloatingBody(mesh=hs_mesh, dofs=cpt.rigid_body_dofs(rotation_center=cog),
                               center_of_mass=cog, mass=mass, name="DTMB5415_hydrostatics")
    C = hs_body.compute_hydrostatic_stiffness(rho=rho, g=g).values
    C_one_point = body.compute_hydrostatic_stiffness(rho=rho, g=g).values
    body_1pt = body
    body = hs_body  # for the hydrostatic figures below
    cap_hs = {
        "volume_m3": float(body.volume),
        "disp_mass_t": float(body.disp_mass(rho=rho)) / 1e3,
        "center_of_buoyancy_m": [float(v) for v in body.center_of_buoyancy],
        "waterplane_area_m2": float(body.waterplane_area),
        "waterplane_center_m": [float(v) for v in body.waterplane_center],
        "wetted_surface_m2": float(body.wet_surface_area),
        "BMt_m": float(body.transversal_metacentric_radius),
        "BMl_m": float(body.longitudinal_metacentric_radius),
        "GMt_m": float(body.transversal_metacentric_height),
        "GMl_m": float(body.longitudinal_metacentric_height),
    }
    cap_hs["GMt_one_point_quadrature_m"] = float(body_1pt.transversal_metacentric_height)
    body = body_1pt
    Mmat = np.diag([mass, mass, mass, mass * kxx**2, mass * kyy**2, mass * kzz**2])

    solver = cpt.BEMSolver()
    t_solve = time.time()
    test_matrix = xr.Dataset(coords={
        "omega": omegas,
        "wave_direction": betas,
        "radiating_dof": dof_names,
        "water_depth": [np.inf],
        "rho": [rho],
        "g": [g],
    })
    ds = solver.fill_dataset(test_matrix, body, n_threads=args.threads, progress_bar=False)
    t_main = time.time() - t_solve

    def arr(name, wanted, **sel):
        da = ds[name].sel(**sel).sel(omega=omegas)  # xarray sorts the coordinates: select in our order
        if "wave_direction" in da.dims:
            da = da.sel(wave_direction=betas)
        da = da.isel({d: 0 for d in da.dims if d not in wanted})
        return da.transpose(*wanted).values

    # matrices as [omega][influenced i][radiating j]
    mat_dims = ("omega", "influenced_dof", "radiating_dof")
    A = arr("added_mass", mat_dims, radiating_dof=dof_names, influenced_dof=dof_names)
    B = arr("radiation_damping", mat_dims, radiating_dof=dof_names, influenced_dof=dof_names)
    dims = ("omega", "wave_direction", "influenced_dof")
    FK = arr("Froude_Krylov_force", dims, influenced_dof=dof_names)
    DF = arr("diffraction_force", dims, influenced_dof=dof_names)
    X = FK + DF

    A_inf = A_zero = None
    t_inf = 0.0
    if not args.no_infinite:
        t0 = time.time()
        res = {}
        for w in (np.inf, 0.0):
            pbs = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=w, rho=rho, g=g) for d in dof_names]
            rs = solver.solve_all(pbs, n_threads=args.threads, progress_bar=False)
            Mx = np.zeros((6, 6))
            for r in rs:
                j = dof_names.index(r.radiating_dof)
                for i, d in enumerate(dof_names):
                    Mx[i, j] = r.added_mass[d]
            res[w] = Mx
        A_inf, A_zero = res[np.inf], res[0.0]
        t_inf = time.time() - t0

    # RAOs: [-w^2 (M + A) - i w (B + B_extra) + C] xi = X
    W = np.asarray(omegas)

    def raos(extra_b44):
        out = np.zeros((len(omegas), len(betas), 6), complex)
        for iw, w in enumerate(W):
            for ib in range(len(betas)):
                Bx = B[iw].copy()
                Bx[3, 3] += extra_b44 if np.isscalar(extra_b44) else extra_b44[iw, ib]
                H = -w**2 * (Mmat + A[iw]) - 1j * w * Bx + C
                out[iw, ib] = np.linalg.solve(H, X[iw, ib])
        return out

    rao_pot = raos(0.0)
    rao_lin = raos(b44_lin)
    # equivalent linearisation of B44q p|p|: B_eq = B_lin + 8/(3 pi) w phi_a B_q, at wave amplitude a
    a_w = args.roll_wave_amplitude
    beq = np.full((len(omegas), len(betas)), b44_lin)
    for _ in range(60):
        r = raos(beq)
        phi_a = np.abs(r[:, :, 3]) * a_w
        new = b44_lin + 8.0 / (3.0 * np.pi) * W[:, None] * phi_a * b44_quad
        if np.max(np.abs(new - beq)) < 1e-6 * b44_lin:
            beq = new
            break
        beq = 0.5 * beq + 0.5 * new
    rao_eq = raos(beq)

    # check our RAO against Capytaine's own post-processing (potential damping only)
    dof_coords = {"influenced_dof": dof_names, "radiating_dof": dof_names}
    ds2 = ds.copy()
    ds2["inertia_matrix"] = xr.DataArray(Mmat, dims=("influenced_dof", "radiating_dof"), coords=dof_coords)
    ds2["hydrostatic_stiffness"] = xr.DataArray(C, dims=("influenced_dof", "radiating_dof"), coords=dof_coords)
    cr = cpt.post_pro.rao(ds2).sel(radiating_dof=dof_names).sel(omega=omegas, wave_direction=betas)
    cr = cr.isel({d: 0 for d in cr.dims if d not in ("omega", "wave_direction", "radiating_dof")})
    cap_rao = cr.transpose("omega", "wave_direction", "radiating_dof").values
    rao_check = float(np.max(np.abs(cap_rao - rao_pot)) / np.max(np.abs(rao_pot)))

    # natural frequencies from the computed A(w) and the stiffness: w^2 (M + A(w)) = C, iterated
    def natural(i):
        w = 0.7
        for _ in range(100):
            Aw = np.interp(w, W, A[:, i, i])
            wn = np.sqrt(C[i, i] / (Mmat[i, i] + Aw))
            if abs(wn - w) < 1e-8:
                break
            w = wn
        return float(w)

    wn = {n: natural(i) for n, i in (("heave", 2), ("roll", 3), ("pitch", 4))}

    def coupled(idx):
        """Undamped modes of the dofs idx with the others fixed: det(C - w^2 (M + A(w))) = 0,
        each root iterated on A(w).  Dofs without stiffness (sway, yaw) give no mode."""
        idx = list(idx)
        roots = []
        nmodes = int(np.sum(np.abs(np.diag(C)[idx]) > 1e-6 * np.max(np.abs(np.diag(C)))))
        for m in range(nmodes):
            w = 0.7
            for _ in range(200):
                Aw = np.array([[np.interp(w, W, A[:, i, j]) for j in idx] for i in idx])
                ev = np.linalg.eigvals(np.linalg.solve(Mmat[np.ix_(idx, idx)] + Aw, C[np.ix_(idx, idx)]))
                ev = np.sort(np.real(ev[np.abs(ev) > 1e-9]))
                wnew = float(np.sqrt(ev[m]))
                if abs(wnew - w) < 1e-9:
                    break
                w = 0.5 * (w + wnew)
            roots.append(w)
        return roots

    hp = coupled([0, 2, 4])  # surge free (no stiffness), heave and pitch
    wn["heave_pitch_coupled_modes"] = hp
    wn["roll_with_sway_yaw_free"] = coupled([1, 3, 5])[0]

    def peak(ib, dof, r):
        amp = np.abs(r[:, ib, dof])
        i = int(np.argmax(amp))
        if 0 < i < len(W) - 1:  # parabola through the three points around the maximum
            x, y = W[i - 1:i + 2], amp[i - 1:i + 2]
            cpar = np.polyfit(x, y, 2)
            return float(-cpar[1] / (2 * cpar[0])), float(np.polyval(cpar, -cpar[1] / (2 * cpar[0])))
        return float(W[i]), float(amp[i])

    elapsed = time.time() - t_start
    k = W**2 / g
    i0 = {h: headings.index(h) for h in headings}

    def wrap(deg):  # to (-180, 180]
        return -((-np.asarray(deg) + 180.0) % 360.0 - 180.0)

    def cplx(arr):
        return {"re": np.real(arr).tolist(), "im": np.imag(arr).tolist()}

    def amp_phase(arr):
        return {"amplitude": np.abs(arr).tolist(), "phase_deg": wrap(-np.degrees(np.angle(arr))).tolist()}

    units_rao = ["m/m", "m/m", "m/m", "rad/m", "rad/m", "rad/m"]
    units_x = ["N/m", "N/m", "N/m", "N·m/m", "N·m/m", "N·m/m"]
    out = {
        "description": "Capytaine BEM oracle for the DTMB 5415, zero speed, deep water; see README.md beside this file",
        "capytaine_version": cpt.__version__,
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "python": platform.python_version(),
        "command": " ".join(["python"] + [Path(sys.argv[0]).as_posix()] + sys.argv[1:]),
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "runtime_s": {"total": round(elapsed, 1), "frequency_sweep": round(t_main, 1), "zero_infinite": round(t_inf, 1)},
        "threads": os.environ.get("OMP_NUM_THREADS", "default"),
        "mesh": {
            "source_sha256": stl_sha,
            "source_triangles": int(len(raw)),
            "max_edge_m": max_edge,
            "panels_hull_full": int(body.mesh.nb_faces),
            "panels_hull_half": int(half_mesh.nb_faces),
            "panels_lid_full": int(lid.nb_faces) if lid is not None else 0,
            "lid_z_m": z_lid,
            "symmetry": "reflection about y = 0 (xOz)",
            "edge_length_m": {"median": float(np.median(edges)), "max": float(edges.max())},
            "wavelength_at_max_omega_m": float(2 * np.pi * g / max(omegas) ** 2),
        },
        "condition": {
            "mode": "equilibrium (config mass and LCG)" if args.equilibrium else "fixed draft and trim",
            "draft_at_x_ref_m": draft,
            "x_ref_from_AP_m": args.x_ref,
            "trim_deg_bow_down": float(np.degrees(trim)),
            "rho": rho,
            "g": g,
            "mass_kg": mass,
            "rho_V_over_mass": rho * vol / mass,
            "LCG_from_AP_m": lcg,
            "KG_m": kg,
            "GMt_m_target": gmt,
            "radii_of_gyration_m": [kxx, kyy, kzz],
            "cog_in_frame_m": cog.tolist(),
            "frame_origin_hull_coords_note": "origin on the calm waterplane above the CG; x forward, y port, z up",
            "roll_damping_linear_Nms": b44_lin,
            "roll_damping_quadratic_Nms2": b44_quad,
        },
        "hydrostatics_own": {
            "volume_m3": vol,
            "LCB_from_AP_m": float(cb[0]) * c + args.x_ref,  # approximate for small trims
            "KB_m_above_placed_keel": float(cb[2] + draft),
            "waterplane_area_m2": wp["area"],
            "LCF_from_AP_m": wp["xf"] + args.x_ref,
            "IT_m4": wp["IT"],
            "IL_m4": wp["IL"],
            "BMt_m": wp["IT"] / vol,
            "KMt_m": float(km + draft),
        },
        "hydrostatics_capytaine": cap_hs,
        "hydrostatic_stiffness": C.tolist(),
        "hydrostatic_stiffness_note": "about the CG, [influenced][radiating], N/m, N, N·m per unit motion; Capytaine's formula with 2x2 Gauss-Legendre quadrature on the clipped mesh",
        "hydrostatic_stiffness_one_point_quadrature": C_one_point.tolist(),
        "mass_matrix": Mmat.tolist(),
        "dofs": dof_names,
        "dof_units_rao": units_rao,
        "omega_rad_s": W.tolist(),
        "wavenumber_rad_m": k.tolist(),
        "headings_deg": [float(h) for h in headings],
        "heading_convention": "project: direction waves come FROM, relative to the bow, + toward starboard; 0 head, 90 beam (from starboard), 180 following",
        "wave_direction_capytaine_rad": betas,
        "phase_convention": "lead over the wave elevation at the CG: response(t) = amplitude cos(omega t + phase) when eta_CG(t) = a cos(omega t); phase = -arg of Capytaine's exp(-i omega t) amplitude",
        "added_mass": A.tolist(),
        "radiation_damping": B.tolist(),
        "matrix_index_convention": "[omega][influenced i (force)][radiating j (motion)], dofs in 'dofs' order, about the CG",
        "added_mass_infinite": A_inf.tolist() if A_inf is not None else None,
        "added_mass_zero": A_zero.tolist() if A_zero is not None else None,
        "excitation": {"units": units_x, "index": "[omega][heading][dof]", **amp_phase(X), "complex_capytaine": cplx(X)},
        "froude_krylov": {"units": units_x, **amp_phase(FK)},
        "natural_frequencies_rad_s": wn,
        "natural_frequencies_note": "heave, roll, pitch: uncoupled, w^2 (M_ii + A_ii(w)) = C_ii; heave_pitch_coupled_modes: heave-pitch (surge free) modes; roll_with_sway_yaw_free: the roll mode of the sway-roll-yaw system",
        "natural_periods_s": {n: (2 * np.pi / np.asarray(w)).tolist() for n, w in wn.items()},
        "roll_rao_peak_beam_seas": {
            key: dict(zip(("omega_rad_s", "amplitude_rad_m"), peak(headings.index(90.0), 3, r)))
            for key, r in (("potential_damping_only", rao_pot), ("with_linear_roll_damping", rao_lin),
                           ("with_equivalent_roll_damping", rao_eq))
        } if 90.0 in headings else None,
        "rao": {
            "units": units_rao,
            "index": "[omega][heading][dof]",
            "potential_damping_only": amp_phase(rao_pot),
            "with_linear_roll_damping": {"B44_added_Nms": b44_lin, **amp_phase(rao_lin)},
            "with_equivalent_roll_damping": {
                "wave_amplitude_m": a_w,
                "B44_equivalent_Nms": beq.tolist(),
                **amp_phase(rao_eq),
            },
            "recommended_for_comparison": "with_linear_roll_damping (potential damping + the config's linear B44) for roll at small wave amplitude; surge, heave and pitch are the same in all three variants (a port-starboard symmetric hull decouples them from sway, roll and yaw)",
            "check_against_capytaine_post_pro_rao_max_rel_diff": rao_check,
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, args.out)

    # CSV summary: one row per (omega, heading), amplitudes in m/m and deg/m, phases in deg
    csv_path = args.out.with_suffix(".csv")
    with csv_path.open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["omega_rad_s", "heading_deg",
                     "surge_m_m", "sway_m_m", "heave_m_m", "roll_deg_m", "pitch_deg_m", "yaw_deg_m",
                     "surge_ph", "sway_ph", "heave_ph", "roll_ph", "pitch_ph", "yaw_ph",
                     "roll_potential_only_deg_m", "roll_potential_only_ph", "roll_eq_damping_deg_m",
                     "A33_kg", "B33_Ns_m", "A44_kgm2", "B44_Nms", "A55_kgm2", "B55_Nms"])
        for iw, w in enumerate(W):
            for ib, h in enumerate(headings):
                r = rao_lin[iw, ib]
                amp = np.abs(r) * np.array([1, 1, 1, 180 / np.pi, 180 / np.pi, 180 / np.pi])
                ph = wrap(-np.degrees(np.angle(r)))
                wr.writerow([f"{w:.3f}", f"{h:.0f}"] + [f"{v:.5g}" for v in amp] + [f"{v:.2f}" for v in ph]
                            + [f"{np.degrees(abs(rao_pot[iw, ib, 3])):.5g}", f"{float(wrap(-np.degrees(np.angle(rao_pot[iw, ib, 3])))):.2f}",
                               f"{np.degrees(abs(rao_eq[iw, ib, 3])):.5g}"]
                            + [f"{A[iw, 2, 2]:.5g}", f"{B[iw, 2, 2]:.5g}", f"{A[iw, 3, 3]:.5g}", f"{B[iw, 3, 3]:.5g}",
                               f"{A[iw, 4, 4]:.5g}", f"{B[iw, 4, 4]:.5g}"])

    print(json.dumps({
        "panels_hull_full": out["mesh"]["panels_hull_full"], "panels_lid_full": out["mesh"]["panels_lid_full"],
        "max_edge_m": max_edge, "runtime_s": out["runtime_s"], "hydrostatics_capytaine": cap_hs,
        "hydrostatics_own": out["hydrostatics_own"], "condition": {k: out["condition"][k] for k in ("draft_at_x_ref_m", "trim_deg_bow_down", "KG_m", "rho_V_over_mass")},
        "natural_periods_s": out["natural_periods_s"], "roll_peak": out["roll_rao_peak_beam_seas"], "rao_check": rao_check,
    }, indent=1, default=float))


if __name__ == "__main__":
    main()
