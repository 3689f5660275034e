import pytest

sympy = pytest.importorskip("sympy")
mpmath = pytest.importorskip("mpmath")

# Independent symbolic re-derivation of the kinematic formulas of the paper
# "A Novel Singularity-Consistent Inverse Kinematics Decomposition for S-R-S Type
# Manipulators" and of the corrections to it derived in docs/derivation.md (the table at its
# top lists them; each test below names its section).
#
# Convention (docs/derivation.md section 1):
#   R(q) = Rz(q1) Ry(q2) Rz(q3) [d3 along z] Ry(q4) [d5 along z] Rz(q5) Ry(q6) Rz(q7) [d7]
#   p_W  = Rz1 Ry2 Rz3 (d3 e_z + Ry(q4) d5 e_z),   r_s = |p_W|
#   0_W R = Rz1 Ry2 Rz3 Ry(alpha),  S_a = d5 S4 / r_s, C_a = (d3 + d5 C4) / r_s
#   beta = q4 - alpha,              S_b = d3 S4 / r_s, C_b = (d3 C4 + d5) / r_s
#
# Method.  Everything is built from sympy.sin/cos of the joint symbols and differentiated with
# sympy.diff; then sin q_i -> S_i, cos q_i -> C_i, S_alpha etc. -> the quotients above, and
# an identity "expr == 0" is *proved* by clearing the (monomial, nonzero) denominator and
# reducing the numerator modulo the ideal
#     I = < S_i^2 + C_i^2 - 1 (i = 1..7),  r_s^2 - (d3^2 + d5^2 + 2 d3 d5 C4) >.
# In lex order with r_s > S_1..S_7 > C_1..C_7 > d3 > d5 the leading monomials r_s^2, S_i^2
# are pairwise coprime, so these generators form a Groebner basis (Buchberger's first
# criterion) and "normal form == 0" is an exact membership proof.  Every expected result is
# typed in by hand from the printed paper or the corrected form of docs/derivation.md, never
# copied from the derived expression.
# Independent numerical cross-checks (mpmath, 40 digits, central differences of the
# forward kinematics, i.e. not using sympy.diff) are added where they are cheap.

import functools  # noqa: E402
import itertools  # noqa: E402
import random  # noqa: E402

sp = sympy
mp = mpmath

# --------------------------------------------------------------------------------------
# symbols and the reduction machinery
# --------------------------------------------------------------------------------------
q = sp.symbols("q1:8", real=True)
S = sp.symbols("S1:8")
C = sp.symbols("C1:8")
S1, S2, S3, S4, S5, S6, S7 = S
C1, C2, C3, C4, C5, C6, C7 = C
d3, d5, rs = sp.symbols("d3 d5 r_s", positive=True)
Sa, Ca, Sb, Cb = sp.symbols("S_alpha C_alpha S_beta C_beta")

GENS = (rs, *S, *C, d3, d5)
IDEAL = [rs**2 - (d3**2 + d5**2 + 2 * d3 * d5 * C4)] + [S[i] ** 2 + C[i] ** 2 - 1 for i in range(7)]
TO_SC = {sp.sin(q[i]): S[i] for i in range(7)} | {sp.cos(q[i]): C[i] for i in range(7)}
ALPHA_BETA = {
    Sa: d5 * S4 / rs,
    Ca: (d3 + d5 * C4) / rs,
    Sb: d3 * S4 / rs,
    Cb: (d3 * C4 + d5) / rs,
}
ALLOWED_DENOMINATOR_SYMBOLS = {rs, d3, d5}  # r_s > 0, d3 > 0, d5 > 0: never zero


def normal_form(expr):
    """Normal form of the numerator of expr modulo IDEAL (0 <=> identity proved)."""
    expr = sp.together(sp.expand(sp.sympify(expr).subs(ALPHA_BETA)))
    num, den = sp.fraction(expr)
    assert den.free_symbols <= ALLOWED_DENOMINATOR_SYMBOLS, den
    return sp.reduced(sp.expand(num), IDEAL, *GENS, order="lex")[1]


def assert_zero(expr):
    nf = normal_form(expr)
    assert nf == 0, f"not an identity; normal form of numerator = {sp.factor(nf)}"


def assert_matrix_zero(M):
    for entry in M:
        assert_zero(entry)


def Rz(t):
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def Ry(t):
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz_sc(s, c):
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def Ry_sc(s, c):
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


EX, EY, EZ = sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1])


def vee(W):
    return sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])


# --------------------------------------------------------------------------------------
# derived quantities (cached; derived from the convention only)
# --------------------------------------------------------------------------------------
@functools.cache
def derived():
    R123_q = Rz(q[0]) * Ry(q[1]) * Rz(q[2])
    pW_q = R123_q * (d3 * EZ + Ry(q[3]) * d5 * EZ)
    Jv_q = pW_q.jacobian(q[:4])  # sympy.diff
    R123 = R123_q.subs(TO_SC)
    RW = R123 * Ry_sc(Sa, Ca)  # 0_W R, eq. (6)
    return {
        "R123_q": R123_q,
        "R123": R123,
        "RW": RW,
        "pW": pW_q.subs(TO_SC),
        "Jv": Jv_q.subs(TO_SC),
        "WJv": RW.T * Jv_q.subs(TO_SC),  # eq. (9); still contains S_alpha, C_alpha
    }


# --------------------------------------------------------------------------------------
# formulas as printed in the paper, or corrected as in docs/derivation.md (typed by hand)
# --------------------------------------------------------------------------------------
c_paper = (d3 + d5 * C4) * S2 + d5 * C2 * C3 * S4
PW_EQ1 = sp.Matrix(
    [
        C1 * c_paper - d5 * S1 * S3 * S4,
        S1 * c_paper + d5 * C1 * S3 * S4,
        (d3 + d5 * C4) * C2 - d5 * S2 * C3 * S4,
    ]
)
WJV_EQ10 = sp.Matrix(
    [
        [rs * S2 * S3, rs * C3, 0, d5 * Cb],
        [rs * (Ca * S2 * C3 + Sa * C2), -rs * Ca * S3, rs * Sa, 0],
        [0, 0, 0, -d5 * Sb],
    ]
)
NSM_EQ8 = sp.Matrix([-d5 * C3 * S4, d5 * S2 * S3 * S4, c_paper, 0])
D_EQ15 = c_paper**2 + d5**2 * S4**2 * (C3**2 + S2**2 * S3**2)
NZ1 = rs**2 * Cb * S3 * (S2 + Sa * Ca * C2 * C3)
NZ2 = rs**2 * Cb * (2 * Sa**2 * C2**2 * C3 + S2**2 * C3 + Sa * Ca * S2 * C2 * (1 + C3**2))
NZ3 = rs**2 * Cb * C2 * S3 * Sa * (C2 * C3 * Ca - S2 * Sa)
NZ4_PRINTED = -d3 * S4 * D_EQ15 / d5
NZ4_CORRECTED = -rs * D_EQ15 / d5
JBAR_OMEGA_EQ21 = sp.Matrix(
    [
        [Sb, -Cb * S5, Sb * C6 + Cb * C5 * S6, 0],
        [0, C5, S5 * S6, 0],
        [Cb, Sb * S5, Cb * C6 - Sb * C5 * S6, rs * S2],
    ]
)


# --------------------------------------------------------------------------------------
# independent numerics (mpmath, no sympy.diff)
# --------------------------------------------------------------------------------------
DPS = 40
TOL = mp.mpf("1e-12")
N_POINTS = 20


def _mRz(t):
    c, s = mp.cos(t), mp.sin(t)
    return mp.matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _mRy(t):
    c, s = mp.cos(t), mp.sin(t)
    return mp.matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _mez():
    return mp.matrix([0, 0, 1])


def _mR123(qq):
    return _mRz(qq[0]) * _mRy(qq[1]) * _mRz(qq[2])


def _mpW(qq, a3, a5):
    return _mR123(qq) * (a3 * _mez() + _mRy(qq[3]) * (a5 * _mez()))


def _alpha_beta_paper(q4, a3, a5):
    """alpha, beta exactly as defined by eqs. (6) and (11) (sgn(S4) * acos(...))."""
    r = mp.sqrt(a3**2 + a5**2 + 2 * a3 * a5 * mp.cos(q4))
    sg = mp.sign(mp.sin(q4))
    alpha = sg * mp.acos((a3 + a5 * mp.cos(q4)) / r)
    beta = sg * mp.acos((a3 * mp.cos(q4) + a5) / r)
    return alpha, beta, r


def _random_points(seed, n=N_POINTS):
    rng = random.Random(seed)
    pts = []
    for k in range(n):
        qq = [mp.mpf(rng.uniform(-3.1, 3.1)) for _ in range(7)]
        if k == 0:  # the paper's experiment-A configuration and link lengths
            qq = [mp.radians(v) for v in (70, 20, 20, 50, 50, 20, 0)]
            a3, a5 = mp.mpf("0.45"), mp.mpf("0.5")
        else:
            a3, a5 = mp.mpf(rng.uniform(0.2, 1.0)), mp.mpf(rng.uniform(0.2, 1.0))
        pts.append((qq, a3, a5))
    return pts


def _maxabs(M):
    return max(abs(x) for x in M)


def _fd_jacobian_pW(qq, a3, a5):
    h = mp.mpf("1e-15")
    J = mp.matrix(3, 4)
    for i in range(4):
        qp, qm = list(qq), list(qq)
        qp[i] += h
        qm[i] -= h
        col = (_mpW(qp, a3, a5) - _mpW(qm, a3, a5)) / (2 * h)
        for k in range(3):
            J[k, i] = col[k]
    return J


def _eval_printed(expr_matrix, qq, a3, a5):
    """Evaluate a printed sympy formula with alpha, beta from eqs. (6), (11)."""
    alpha, beta, r = _alpha_beta_paper(qq[3], a3, a5)
    vals = {S[i]: mp.sin(qq[i]) for i in range(7)} | {C[i]: mp.cos(qq[i]) for i in range(7)}
    vals |= {d3: a3, d5: a5, rs: r}
    vals |= {Sa: mp.sin(alpha), Ca: mp.cos(alpha), Sb: mp.sin(beta), Cb: mp.cos(beta)}
    f = sp.lambdify(list(vals), expr_matrix, modules="mpmath")
    return mp.matrix(f(*vals.values()).tolist())


# ======================================================================================
# tests
# ======================================================================================
def test_00_wrist_frame_angles():
    """Eqs. (6), (11), derivation section 2: alpha, beta are well defined and q4 = alpha + beta.

    sgn(S4) acos((d3 + d5 C4)/r_s) has sine d5 S4 / r_s, and likewise for beta; the
    quotients satisfy S^2 + C^2 = 1, d3 S_alpha = d5 S_beta and
    sin(alpha + beta) = S4, cos(alpha + beta) = C4 (so Ry(alpha) Ry(beta) = Ry(q4)).
    """
    d = derived()
    assert_zero(d["pW"].dot(d["pW"]) - rs**2)  # r_s = |p_W|
    assert_zero(Sa**2 + Ca**2 - 1)
    assert_zero(Sb**2 + Cb**2 - 1)
    # 1 - cos(alpha)^2 = (d5 S4 / r_s)^2, so |sin(acos)| = |S_alpha| and sgn matches sgn(S4)
    assert_zero(1 - ((d3 + d5 * C4) / rs) ** 2 - (d5 * S4 / rs) ** 2)
    assert_zero(1 - ((d3 * C4 + d5) / rs) ** 2 - (d3 * S4 / rs) ** 2)
    assert_zero(d3 * Sa - d5 * Sb)
    assert_zero(Sa * Cb + Ca * Sb - S4)
    assert_zero(Ca * Cb - Sa * Sb - C4)
    assert_matrix_zero(Ry_sc(Sa, Ca) * Ry_sc(Sb, Cb) - Ry_sc(S4, C4))
    # numerically with the paper's sgn*acos definitions
    with mp.workdps(DPS):
        for qq, a3, a5 in _random_points(0):
            alpha, beta, r = _alpha_beta_paper(qq[3], a3, a5)
            assert abs(mp.sin(alpha + beta) - mp.sin(qq[3])) < TOL
            assert abs(mp.cos(alpha + beta) - mp.cos(qq[3])) < TOL
            assert abs(mp.sin(alpha) - a5 * mp.sin(qq[3]) / r) < TOL
            assert abs(mp.sin(beta) - a3 * mp.sin(qq[3]) / r) < TOL


def test_01_wrist_position_eq1():
    """Eq. (1): the wrist-centre position p_W derived from the convention equals eq. (1)."""
    d = derived()
    assert_matrix_zero(d["pW"] - PW_EQ1)
    # negative control: a sign slip in eq. (1) must be detected
    assert normal_form(d["pW"][2] - ((d3 + d5 * C4) * C2 + d5 * S2 * C3 * S4)) != 0


def test_02_wrist_frame_jacobian_eq10():
    """Eq. (10), missing from the paper, derivation section 4: ^W J_v = (0_W R)^T J_v has the
    closed form derived there."""
    d = derived()
    assert_matrix_zero(d["WJv"] - WJV_EQ10)
    # third row = d r_s / d q_p: only q4 moves the wrist along e_z
    r_of_q4 = sp.sqrt(d3**2 + d5**2 + 2 * d3 * d5 * sp.cos(q[3]))
    assert_zero(sp.diff(r_of_q4, q[3]).subs(TO_SC).subs(r_of_q4.subs(TO_SC), rs) - WJV_EQ10[2, 3])
    # independent numerical check: central differences of p_W, alpha/beta from eqs. (6), (11)
    worst = mp.mpf(0)
    with mp.workdps(DPS + 10):
        for qq, a3, a5 in _random_points(2):
            alpha, _, _ = _alpha_beta_paper(qq[3], a3, a5)
            RW = _mR123(qq) * _mRy(alpha)
            num = RW.T * _fd_jacobian_pW(qq, a3, a5)
            worst = max(worst, _maxabs(num - _eval_printed(WJV_EQ10, qq, a3, a5)))
    assert worst < TOL, worst


def test_03_self_motion_vector_eq8():
    """Eq. (8): n_sm = [-d5 C3 S4, d5 S2 S3 S4, c, 0] lies in Ker J_v (and is not trivial)."""
    d = derived()
    assert_matrix_zero(d["Jv"] * NSM_EQ8)
    # n_sm . n_sm is D of eq. (15) (not identically zero)
    assert_zero(NSM_EQ8.dot(NSM_EQ8) - D_EQ15)
    assert normal_form(D_EQ15) != 0


def test_04_singular_direction_vector_eq14():
    """Eq. (14), derivation section 5: with n_z4 = -r_s D / d5 the bracket is the W-z null
    direction.

    rows x, y of ^W J_v annihilate it, it is orthogonal to n_sm, and the z row gives
    d3 S4 D, so n_z = bracket / (d3 S4 D) produces unit speed along e_z.  The printed
    n_z4 = -d3 S4 D / d5 fails the x-row condition with residual C_beta D (r_s - d3 S4).
    """
    d = derived()
    WJv = d["WJv"]
    bracket = sp.Matrix([NZ1, NZ2, NZ3, NZ4_CORRECTED])
    assert_zero((WJv[0, :] * bracket)[0])
    assert_zero((WJv[1, :] * bracket)[0])
    assert_zero(bracket.dot(NSM_EQ8))
    assert_zero((WJv[2, :] * bracket)[0] - d3 * S4 * D_EQ15)

    printed = sp.Matrix([NZ1, NZ2, NZ3, NZ4_PRINTED])
    res_x = (WJv[0, :] * printed)[0]
    assert normal_form(res_x) != 0  # printed eq. (14) is NOT in the kernel of the x row
    assert_zero(res_x - Cb * D_EQ15 * (rs - d3 * S4))  # ... and this is the exact residual
    assert_zero((WJv[1, :] * printed)[0])  # y row and n_sm-orthogonality are unaffected
    assert_zero(printed.dot(NSM_EQ8))
    # printed z-row gain is S_beta instead of 1
    assert_zero((WJv[2, :] * printed)[0] - Sb * d3 * S4 * D_EQ15)
    # Written as n_z4 = -r_s det(^W J_v ^W J_v^T) / d5 and read with the true determinant
    # (section 3: d3^2 d5^2 S4^2 D) it fails too, so "det" in eq. (14) must be read as D
    literal = sp.Matrix([NZ1, NZ2, NZ3, -rs * d3**2 * d5**2 * S4**2 * D_EQ15 / d5])
    assert normal_form((WJv[0, :] * literal)[0]) != 0
    # at q4 = 0 (S_alpha = S_beta = 0, C_alpha = C_beta = 1, r_s = d3 + d5) the bracket is
    # finite, r_s^2 S2 [S3, S2 C3, 0, -r_s S2 / d5]: non-zero unless S2 = 0 (north pole)
    at_q4_0 = {Sa: 0, Ca: 1, Sb: 0, Cb: 1, S4: 0, C4: 1}
    b0 = bracket.subs(at_q4_0).subs(rs, d3 + d5)
    expected0 = (d3 + d5) ** 2 * S2 * sp.Matrix([S3, S2 * C3, 0, -(d3 + d5) * S2 / d5])
    assert_matrix_zero(b0 - expected0)

    # numeric: n_z equals the third column of pinv(^W J_v) (derivation section 5), and the
    # printed residual is O(1) at the paper's configuration
    worst = mp.mpf(0)
    with mp.workdps(DPS):
        for k, (qq, a3, a5) in enumerate(_random_points(4)):
            W = _eval_printed(WJV_EQ10, qq, a3, a5)
            scale = a3 * mp.sin(qq[3]) * _eval_printed(sp.Matrix([D_EQ15]), qq, a3, a5)[0]
            nz = _eval_printed(bracket, qq, a3, a5) / scale
            pinv_col = W.T * mp.inverse(W * W.T) * mp.matrix([0, 0, 1])
            worst = max(worst, _maxabs(nz - pinv_col))
            if k == 0:
                bad = _eval_printed(sp.Matrix([res_x.subs(ALPHA_BETA)]), qq, a3, a5)[0]
                assert abs(bad) > mp.mpf("1e-3")
    assert worst < TOL, worst


def test_05_gram_determinant_eq15():
    """Eq. (15), derivation section 3: det(^W J_v ^W J_v^T) = d3^2 d5^2 S4^2 D, not D = n_sm.n_sm.

    Proved by Cauchy-Binet (sum of the squared 3x3 minors) on the derived ^W J_v and on
    the derived base-frame J_v (det 0_W R = 1 is proved as well).
    """
    d = derived()
    expected = d3**2 * d5**2 * S4**2 * D_EQ15
    assert_zero(d["RW"].det() - 1)

    def gram_det(M):
        return sum(
            sp.expand(M[:, list(cols)].det(method="berkowitz") ** 2)
            for cols in itertools.combinations(range(4), 3)
        )

    # replace each entry by (normal form of its numerator) / denominator: same function on
    # the variety, but far smaller (Cauchy-Binet on the raw entries takes minutes)
    WJv = d["WJv"].subs(ALPHA_BETA).applyfunc(sp.together)
    WJv = WJv.applyfunc(lambda e: normal_form(sp.numer(e)) / sp.denom(e))
    assert_zero(gram_det(WJv) - expected)
    assert_zero(gram_det(d["Jv"]) - expected)
    assert normal_form(gram_det(d["Jv"]) - D_EQ15) != 0  # eq. (15) as printed is wrong
    # D vanishes on the two sets of derivation section 9 (north pole; internal singularity)
    assert D_EQ15.subs({S2: 0, S4: 0}) == 0
    assert D_EQ15.subs({S2: 0, C3: 0}) == 0
    # at S2 = 0: D = 2 d5^2 S4^2 C3^2, so (r_s > 0) D = 0 iff S2 = 0 and (C3 = 0 or S4 = 0)
    for c2 in (1, -1):
        assert_zero(D_EQ15.subs({S2: 0, C2: c2}) - 2 * d5**2 * S4**2 * C3**2)
    # numeric: direct 3x3 determinant, no Cauchy-Binet
    worst = mp.mpf(0)
    with mp.workdps(DPS):
        for qq, a3, a5 in _random_points(5):
            W = _eval_printed(WJV_EQ10, qq, a3, a5)
            ref = _eval_printed(sp.Matrix([expected]), qq, a3, a5)[0]
            worst = max(worst, abs(mp.det(W * W.T) - ref))
    assert worst < TOL, worst


def test_06_self_motion_angular_velocity_eq21():
    """Eq. (21) fourth column, derivation section 8: q_p-dot = n_sm turns the arm about e_z at
    r_s S2.

    omega^ = R-dot R^T for R = R123 (and R123 Ry(q4)); in {W}: (0_W R)^T omega = [0,0,r_s S2].
    """
    d = derived()
    R_list = [d["R123_q"], d["R123_q"] * Ry(q[3])]
    expected = JBAR_OMEGA_EQ21[:, 3]  # printed: [0, 0, r_s S2]
    for R_q in R_list:
        Rdot = sum((R_q.diff(q[i]).subs(TO_SC) * NSM_EQ8[i] for i in range(4)), sp.zeros(3, 3))
        Rs = R_q.subs(TO_SC)
        Omega = Rdot * Rs.T
        assert_matrix_zero(Omega + Omega.T)  # skew
        assert_matrix_zero(d["RW"].T * vee(Omega) - expected)
    # negative control: the sign matters
    assert normal_form((d["RW"].T * vee(Omega))[2] + rs * S2) != 0
    # numeric, central differences of R123 along n_sm
    worst = mp.mpf(0)
    with mp.workdps(DPS + 10):
        h = mp.mpf("1e-15")
        for qq, a3, a5 in _random_points(6):
            n = _eval_printed(NSM_EQ8, qq, a3, a5)
            qp = [qq[i] + h * n[i] for i in range(4)]
            qm = [qq[i] - h * n[i] for i in range(4)]
            Om = (_mR123(qp) - _mR123(qm)) / (2 * h) * _mR123(qq).T
            w0 = mp.matrix([Om[2, 1], Om[0, 2], Om[1, 0]])
            alpha, _, r = _alpha_beta_paper(qq[3], a3, a5)
            wW = (_mR123(qq) * _mRy(alpha)).T * w0
            worst = max(worst, _maxabs(wW - _eval_printed(expected, qq, a3, a5)))
    assert worst < TOL, worst


def test_07_wrist_angular_jacobian_eq21():
    """Eq. (21), first three columns of J-bar_omega: joint 5-7 axes expressed in {W}.

    Axes in the base frame: z5 = R1234 e_z, z6 = R1234 Rz5 e_y, z7 = R1234 Rz5 Ry6 e_z;
    (0_W R)^T R1234 = Ry(beta), so ^W z_j = Ry(beta) [e_z, Rz5 e_y, Rz5 Ry6 e_z].
    """
    d = derived()
    R1234 = d["R123"] * Ry_sc(S4, C4)
    R5 = Rz_sc(S5, C5)
    axes0 = sp.Matrix.hstack(R1234 * EZ, R1234 * R5 * EY, R1234 * R5 * Ry_sc(S6, C6) * EZ)
    axesW = d["RW"].T * axes0
    assert_matrix_zero(axesW - JBAR_OMEGA_EQ21[:, :3])
    assert_matrix_zero(d["RW"].T * R1234 - Ry_sc(Sb, Cb))  # the Ry(beta) of eq. (21)
    # det of the wrist block is -S6 (wrist singularity S6 = 0 of Sec. II-B)
    assert_zero(JBAR_OMEGA_EQ21[:, :3].det() + S6)


def test_08_rank_of_jbar_omega():
    """Eq. (22) text, derivation section 9: with S6 = 0, J-bar_omega (3x4) loses rank iff
    S2 = 0 or C5 = 0 or S_beta = 0 (S_beta = d3 S4 / r_s, i.e. S4 = 0)."""
    J6 = JBAR_OMEGA_EQ21.subs(S6, 0)
    minors = {
        cols: sp.factor(J6[:, list(cols)].det()) for cols in itertools.combinations(range(4), 3)
    }
    # with S6 = 0, C6^2 = 1: columns 1 and 3 are parallel, row 2 of columns 1,3,4 vanishes
    assert_zero(minors[(0, 1, 2)])
    assert_zero(minors[(0, 2, 3)])
    assert_zero(minors[(0, 1, 3)] - rs * S2 * Sb * C5)
    assert_zero(minors[(1, 2, 3)] + C6 * rs * S2 * Sb * C5)
    # C6 = +-1 and r_s > 0, so all minors vanish iff S2 * S_beta * C5 = 0
    assert set(sp.factor_list(minors[(0, 1, 3)])[1]) == {(rs, 1), (S2, 1), (Sb, 1), (C5, 1)}
    assert_zero(Sb.subs(ALPHA_BETA) * rs - d3 * S4)

    # numerical ranks (singular values) of J-bar_omega and of the full 6x7 Jacobian
    def jbar(qq, a3, a5):
        return _eval_printed(JBAR_OMEGA_EQ21, qq, a3, a5)

    def full_jacobian(qq, a3, a5):  # geometric Jacobian at the wrist centre
        R123, R4 = _mR123(qq), _mRy(qq[3])
        Rs = [_mRz(qq[0]), _mRz(qq[0]) * _mRy(qq[1]), R123]
        z = [_mez(), Rs[0] * mp.matrix([0, 1, 0]), Rs[1] * _mez(), R123 * mp.matrix([0, 1, 0])]
        R1234 = R123 * R4
        R5 = R1234 * _mRz(qq[4])
        z += [R1234 * _mez(), R5 * mp.matrix([0, 1, 0]), R5 * _mRy(qq[5]) * _mez()]
        pW = _mpW(qq, a3, a5)
        pE = R123 * (a3 * _mez())
        origins = [mp.matrix(3, 1)] * 3 + [pE] + [pW] * 3
        J = mp.matrix(6, 7)
        for j in range(7):
            v = pW - origins[j]
            lin = mp.matrix(
                [
                    z[j][1] * v[2] - z[j][2] * v[1],
                    z[j][2] * v[0] - z[j][0] * v[2],
                    z[j][0] * v[1] - z[j][1] * v[0],
                ]
            )
            for k in range(3):
                J[k, j], J[k + 3, j] = lin[k], z[j][k]
        return J

    def rank(M):
        sv = mp.svd_r(M, compute_uv=False)
        return sum(1 for s in sv if s > mp.mpf("1e-25"))

    with mp.workdps(DPS):
        for g, a3, a5 in _random_points(8, n=5):
            g = list(g)
            assert rank(jbar(g, a3, a5)) == 3  # generic: full rank
            assert rank(full_jacobian(g, a3, a5)) == 6
            g[5] = mp.mpf(0)  # S6 = 0
            assert rank(jbar(g, a3, a5)) == 3  # S6 = 0 alone is harmless for J-bar_omega
            assert rank(full_jacobian(g, a3, a5)) == 6  # ... and for the redundant arm
            for i, v in ((1, mp.mpf(0)), (4, mp.pi / 2), (3, mp.mpf(0))):  # S2, C5, S4 = 0
                p = list(g)
                p[i] = v
                assert rank(jbar(p, a3, a5)) == 2, i
            # each of the three sets is a genuine singularity of the whole 6x7 arm as well
            for i, v in ((1, mp.mpf(0)), (4, -mp.pi / 2), (3, mp.mpf(0))):
                p = list(g)
                p[i] = v
                assert rank(full_jacobian(p, a3, a5)) == 5, i


def test_09_sc_factor_eq17_eq18():
    """Eqs. (17)-(18), derivation section 7: b_z = sin(2^n q4) meets sgn(S4) = +-1 with zero
    slope first at |q4| = pi / 2^(n+1), i.e. eps = sin(pi / 2^(n+1)); the printed
    eps = sin(pi / (4 n)) agrees only for n = 1, 2.  Also sin(2^n x) / sin x =
    prod_{j<n} 2 cos(2^j x)."""
    x = sp.symbols("x", real=True)
    for n in range(1, 6):
        bz = sp.sin(2**n * x)
        hits = sp.solveset(bz - 1, x, sp.Interval(0, sp.pi / 2))
        q_star = min(hits)
        assert q_star == sp.pi / 2 ** (n + 1)
        assert sp.sin(q_star) == sp.sin(sp.pi / 2 ** (n + 1))
        assert bz.subs(x, q_star) == 1 and bz.subs(x, -q_star) == -1  # = sgn(S4)
        assert sp.diff(bz, x).subs(x, q_star) == 0 and sp.diff(bz, x).subs(x, -q_star) == 0
        # no zero of b_z in (0, q_star]: the first positive zero is pi / 2^n
        assert min(sp.solveset(bz, x, sp.Interval.Lopen(0, sp.pi / 2))) == sp.pi / 2**n
        # printed eq. (18)
        eps_printed_angle = sp.pi / (4 * n)
        mismatch = sp.nsimplify(1 - bz.subs(x, eps_printed_angle))
        if n in (1, 2):
            assert mismatch == 0
        else:
            assert mismatch != 0 and abs(float(mismatch)) > 0.1
        # product identity, proved as a Laurent-polynomial identity in z = exp(i x)
        prod = sp.Mul(*[2 * sp.cos(2**j * x) for j in range(n)])
        ident = (sp.sin(2**n * x) - sp.sin(x) * prod).rewrite(sp.exp)
        assert sp.expand(ident) == 0
    assert abs(float(sp.sin(sp.pi / 8)) - 0.38268) < 1e-5  # paper's n = 2 value
    # Section 7: near q4 = pi (folded arm) sin(2^n q4) has the sign opposite to sgn(S4)
    for n in range(1, 6):
        assert sp.expand(sp.sin(2**n * (sp.pi - x)) + sp.sin(2**n * x)) == 0
