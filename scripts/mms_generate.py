#!/usr/bin/env python3
"""Generates src/mms/generated.rs: exact solutions and their source terms for the method of
manufactured solutions (issue 4).

    python3 scripts/mms_generate.py            # writes src/mms/generated.rs (needs sympy)
    python3 scripts/mms_generate.py --check    # exits 1 if the committed file is stale

Each exact family gives φ*, v*, ξ* (and ρ*) as closed forms in (x, y, t). The source of each
equation is its STRONG residual at the exact fields, derived here by sympy (no derivative is
typed by hand), with the formulation's equations exactly as src/model/solid/ and src/model/transport.rs
discretize them (docs/formulation.md):

  S_φ = φ_t + v·∇φ + L (W'(φ) − ε² Δφ)                          (§3, §5 R_φ)
  S_ξ = ξ_t + (∇ξ) v                                            (§5 R_ξ)
  S_v = ρ (v_t + c H (∇v) v) − ∇·σ − H ρ_s det(∇ξ) b            (§4.1, §4.4, §5 R_v)
  S_ρ = ρ − H ρ_s det(∇ξ) − (1 − H) ρ_b                         (§5 R_ρ)

with W'(φ) = 2φ(1 − φ)(1 − 2φ); H the smooth Heaviside ½[tanh((φ − a)/h) + 1], rescaled as
(H − H₀)/s (H₀ = H(0), s = H(1) − H(0)) or raw (H₀ = 0, s = 1);
σ = H σ_s + (1 − H) μ_b (∇v + ∇vᵀ); the plane-strain neo-Hookean
σ_s = G J^{-5/3} dev B + κ (J − 1) I, F = (∇ξ)⁻¹, J = 1/det ∇ξ, B = F Fᵀ,
dev B = B − (tr B + 1)/3 I (3D trace, B₃₃ = 1); ρ = H ρ_s det ∇ξ + (1 − H) ρ_b (the pointwise
mixture density; as a field, ρ* is defined to equal it, so S_ρ = 0); c = 1 with the convective
term, 0 without. The solid stress weight H c(H) of src/model/solid/ equals H where H ≥ 2 H_tol;
the Rust side rejects parameters for which the exact φ reaches below that (the ramp is then
never active at the exact solution).

The Rust term adds −S to f0 (test function coefficients only): the exact fields then solve the
discrete weak form up to the discretization error. Integration by parts of ∫σ:∇w and
Lε²∫∇w·∇φ leaves boundary terms that vanish: w_v = 0 on ∂Ω (v is Dirichlet), and ∇φ*·n = 0
on ∂Ω for every family (the `affine` family constrains φ on ∂Ω as well).

Families (X = (x − x₀)/l_x, Y = (y − y₀)/l_y ∈ [0, 1]; X̃ = X − ½, Ỹ = Y − ½):

  bump    φ = ½ + A_φ cos πX cos πY (2 + sin ωt)/3    (a bump whose amplitude pulses: H varies
          in space everywhere);
          u = x − ξ = A_u (l_x sin πX cos πY, l_y sin πX sin πY) (2 + cos ωt)/3;
          v = A_v (sin πX sin πY cos ωt, sin 2πX sin πY (1 + sin ωt)/2)  (zero on ∂Ω).
  affine  every field affine in x (Q1 represents it exactly: no spatial error), nonlinear in t:
          φ = ½ + A_φ sin ωt;
          u = A_u (l_x [X̃ sin ωt + Ỹ (1 − cos ωt)/2], l_y [−X̃ (sin ωt)/2 + Ỹ (sin 2ωt)/2]);
          v = A_v (cos ωt + Ỹ sin ωt, (sin ωt)/2 − X̃ cos ωt + Ỹ (sin ωt)/2).

Both keep det ∇ξ ≥ 1 − 2π A_u > 0 (every entry of ∇u is bounded by π A_u, resp. A_u).
"""
import argparse
import os
import sys

import sympy as sp
from sympy.printing.rust import RustCodePrinter

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "src", "mms", "generated.rs")

# Parameters, in the order of the generated Rust struct: (name, doc).
PARAMS = [
    ("a_phi", "Amplitude A_φ of φ about ½ (dimensionless)."),
    ("a_u", "Amplitude A_u of the displacement u = x − ξ, as a fraction of the box size."),
    ("a_v", "Amplitude A_v of the velocity, in m/s."),
    ("omega", "Angular frequency ω of the time dependence, in rad/s."),
    ("x0", "Lower-left corner of the box, x (m)."),
    ("y0", "Lower-left corner of the box, y (m)."),
    ("lx", "Box size in x (m)."),
    ("ly", "Box size in y (m)."),
    ("shear", "Shear modulus G (Pa)."),
    ("bulk", "Bulk modulus κ (Pa)."),
    ("rho_s", "Solid reference density ρ_s (kg/m³)."),
    ("rho_b", "Background density ρ_b (kg/m³)."),
    ("mu_b", "Background viscosity μ_b (Pa s)."),
    ("mobility", "Allen–Cahn mobility L (1/s); 0 when the relaxation is off."),
    ("epsilon", "Allen–Cahn ε (m)."),
    ("h_center", "Heaviside centre a."),
    ("h_width", "Heaviside slope width h."),
    ("h_offset", "H₀: H(0) of the raw form for the rescaled Heaviside, 0 for the raw one."),
    ("h_scale", "s: H(1) − H(0) of the raw form for the rescaled Heaviside, 1 for the raw one."),
    ("convection", "1 with the convective term H (∇v) v, 0 without."),
    ("gx", "Gravity b, x (m/s²)."),
    ("gy", "Gravity b, y (m/s²)."),
]
P = {name: sp.Symbol(name) for name, _ in PARAMS}  # (real=True trips sympy 1.14's Rust printer: c*(x - z) printed as c*x - z)
x, y, t = sp.symbols("x y t")
pi = sp.pi


def families():
    """The exact fields (φ, v_x, v_y, ξ_x, ξ_y) of each family."""
    X = (x - P["x0"]) / P["lx"]
    Y = (y - P["y0"]) / P["ly"]
    w = P["omega"] * t
    a_phi, a_u, a_v, lx, ly = P["a_phi"], P["a_u"], P["a_v"], P["lx"], P["ly"]

    phi = sp.Rational(1, 2) + a_phi * sp.cos(pi * X) * sp.cos(pi * Y) * (2 + sp.sin(w)) / 3
    q = (2 + sp.cos(w)) / 3
    u = (a_u * lx * sp.sin(pi * X) * sp.cos(pi * Y) * q, a_u * ly * sp.sin(pi * X) * sp.sin(pi * Y) * q)
    v = (a_v * sp.sin(pi * X) * sp.sin(pi * Y) * sp.cos(w),
         a_v * sp.sin(2 * pi * X) * sp.sin(pi * Y) * (1 + sp.sin(w)) / 2)
    bump = (phi, v[0], v[1], x - u[0], y - u[1])

    Xt, Yt = X - sp.Rational(1, 2), Y - sp.Rational(1, 2)
    phi = sp.Rational(1, 2) + a_phi * sp.sin(w)
    u = (a_u * lx * (Xt * sp.sin(w) + Yt * (1 - sp.cos(w)) / 2),
         a_u * ly * (-Xt * sp.sin(w) / 2 + Yt * sp.sin(2 * w) / 2))
    v = (a_v * (sp.cos(w) + Yt * sp.sin(w)),
         a_v * (sp.sin(w) / 2 - Xt * sp.cos(w) + Yt * sp.sin(w) / 2))
    affine = (phi, v[0], v[1], x - u[0], y - u[1])
    return [("bump", bump), ("affine", affine)]


def grad(f):
    return [sp.diff(f, x), sp.diff(f, y)]


def heaviside(phi):
    raw = 1 / (1 + sp.exp(-2 * (phi - P["h_center"]) / P["h_width"]))
    return (raw - P["h_offset"]) / P["h_scale"]


def strong_forms(fields):
    """Exact values (φ, v, ξ, ρ), their rates and gradients, and the sources S."""
    phi, vx, vy, xix, xiy = fields
    v = [vx, vy]
    xi = [xix, xiy]
    h = heaviside(phi)
    gxi = sp.Matrix([grad(xi[0]), grad(xi[1])])  # (∇ξ)_kd = ∂ξ_k/∂x_d
    det = gxi.det()
    jac = 1 / det
    f = gxi.inv()
    b = f * f.T
    tr3 = b.trace() + 1  # plane strain: B₃₃ = 1
    dev = b - tr3 / 3 * sp.eye(2)
    # G J^{-5/3} dev B + κ (J − 1) I, with J^{-5/3} = (det ∇ξ)^{5/3}
    sigma_s = P["shear"] * det ** sp.Rational(5, 3) * dev + P["bulk"] * (jac - 1) * sp.eye(2)
    gv = sp.Matrix([grad(v[0]), grad(v[1])])  # (∇v)_id = ∂v_i/∂x_d
    sigma = h * sigma_s + (1 - h) * P["mu_b"] * (gv + gv.T)
    rho = h * P["rho_s"] * det + (1 - h) * P["rho_b"]
    w1 = 2 * phi * (1 - phi) * (1 - 2 * phi)
    lap = sp.diff(phi, x, 2) + sp.diff(phi, y, 2)
    s_phi = sp.diff(phi, t) + v[0] * sp.diff(phi, x) + v[1] * sp.diff(phi, y) \
        + P["mobility"] * (w1 - P["epsilon"] ** 2 * lap)
    g = [P["gx"], P["gy"]]
    s_v = []
    for i in range(2):
        conv = gv[i, 0] * v[0] + gv[i, 1] * v[1]
        div = sp.diff(sigma[i, 0], x) + sp.diff(sigma[i, 1], y)
        s_v.append(rho * (sp.diff(v[i], t) + P["convection"] * h * conv) - div - h * P["rho_s"] * det * g[i])
    s_xi = [sp.diff(xi[k], t) + gxi[k, 0] * v[0] + gxi[k, 1] * v[1] for k in range(2)]
    rho_field = rho  # ρ* is the mixture density of the exact fields
    s_rho = rho_field - (h * P["rho_s"] * det + (1 - h) * P["rho_b"])
    values = [phi, v[0], v[1], xi[0], xi[1], rho_field]
    assert sp.simplify(s_rho) == 0
    return values, [s_phi, s_v[0], s_v[1], s_xi[0], s_xi[1], sp.S.Zero]


class Printer(RustCodePrinter):
    """Rust with f64 literals everywhere (sympy's printer writes `1 + x`, an i32 + f64), and
    every sum and product in parentheses: sympy 1.14's Rust printer drops the parentheses of
    a sum inside some products ((a b − c)/(2d) came out as a b/2 − c/d)."""

    def _print_Add(self, expr, order=None):
        return "(%s)" % " + ".join(self._print(a) for a in expr.args)

    def _print_Mul(self, expr):
        return "(%s)" % "*".join(self._print(a) for a in expr.args)

    def _print_Integer(self, expr, _type=False):
        return "%d_f64" % int(expr)

    def _print_Rational(self, expr):
        return "(%d_f64 / %d_f64)" % (expr.p, expr.q)

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        bs = self._print(b) if b.is_Symbol else "(%s)" % self._print(b)
        if e == -1:
            return "%s.recip()" % bs
        if e == sp.S.Half:
            return "%s.sqrt()" % bs
        if e.is_Integer:
            return "%s.powi(%d)" % (bs, int(e))
        return "%s.powf(%s)" % (bs, self._print(e))


def function(name, doc, outputs, ret_type, ret_expr):
    """A Rust function of (p, x, y, t) evaluating `outputs` (flat list) with common
    subexpressions hoisted, returning `ret_expr` built from o[0..n]."""
    pr = Printer()
    subs, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("c"), optimizations="basic")
    lines = ["/// %s" % d for d in doc]
    lines.append("pub fn %s(p: &Params, x: f64, y: f64, t: f64) -> %s {" % (name, ret_type))
    used = set().union(*[e.free_symbols for e in outputs]) | set().union(*[e.free_symbols for _, e in subs] or [set()])
    for pname, _ in PARAMS:
        if P[pname] in used:
            lines.append("    let %s = p.%s;" % (pname, pname))
    for s, e in subs:
        lines.append("    let %s = %s;" % (s, pr.doprint(e)))
    lines.append("    let o: [f64; %d] = [" % len(reduced))
    for e in reduced:
        lines.append("        %s," % pr.doprint(e))
    lines.append("    ];")
    lines.append("    %s" % ret_expr)
    lines.append("}")
    return "\n".join(lines)


def generate():
    out = []
    out.append("""//! GENERATED by `scripts/mms_generate.py` (sympy) — do not edit by hand.
//!
//! Regenerate with `python3 scripts/mms_generate.py` (check with `--check`). Exact fields of the
//! manufactured solutions and the strong residuals of formulation §5 at them (the sources); the
//! generator's docstring states the equations and the families.
#![allow(clippy::all, clippy::pedantic, unused_variables, unused_parens, non_snake_case)]
#![allow(clippy::excessive_precision, clippy::approx_constant)]
use std::f64::consts::PI;

/// Parameters of the exact solutions and of the physics their sources are built for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Params {""")
    for name, doc in PARAMS:
        out.append("    /// %s\n    pub %s: f64," % (doc, name))
    out.append("""}

/// Exact fields at a point, components in node order (φ, v_x, v_y, ξ_x, ξ_y, ρ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact {
    /// Values.
    pub u: [f64; 6],
    /// Time derivatives.
    pub u_t: [f64; 6],
    /// Gradients, `grad[i] = ∇u_i`.
    pub grad: [[f64; 2]; 6],
}
""")
    for fam, fields in families():
        values, sources = strong_forms(fields)
        flat = []
        for v in values:
            flat += [v, sp.diff(v, t)] + grad(v)
        ret = ("Exact { u: [o[0], o[4], o[8], o[12], o[16], o[20]], "
               "u_t: [o[1], o[5], o[9], o[13], o[17], o[21]], "
               "grad: [[o[2], o[3]], [o[6], o[7]], [o[10], o[11]], [o[14], o[15]], [o[18], o[19]], [o[22], o[23]]] }")
        out.append(function("%s_exact" % fam, ["Exact fields of the `%s` family at (x, y, t)." % fam], flat, "Exact", ret))
        out.append("")
        out.append(function("%s_source" % fam,
                            ["Strong residuals (S_φ, S_v, S_ξ, S_ρ) of formulation §5 at the `%s` exact fields." % fam],
                            sources, "[f64; 6]", "o"))
        out.append("")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="fail if the committed file differs")
    args = ap.parse_args()
    text = generate()
    if args.check:
        old = open(OUT).read() if os.path.exists(OUT) else ""
        if old != text:
            print("%s is stale; run python3 scripts/mms_generate.py" % OUT, file=sys.stderr)
            sys.exit(1)
        print("%s is up to date" % OUT)
        return
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        f.write(text)
    print("wrote %s (%d lines)" % (OUT, text.count("\n")))


if __name__ == "__main__":
    main()
