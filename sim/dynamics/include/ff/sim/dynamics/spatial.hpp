#pragma once
// Spatial vector algebra by 3x3 blocks (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2).
// Motion vectors are [angular; linear], force vectors are [moment; force]. A spatial inertia is kept
// as its blocks [A B; B^T C] (A, C symmetric), a rigid body's as (m, h = m c, I about the origin),
// so that no general 6x6 product is formed. Private to sim/.
#include <cmath>

#include <Eigen/Core>

namespace ff::sim::spatial {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// A symmetric 3x3 matrix by its upper triangle.
struct Sym3 {
  double xx = 0.0, xy = 0.0, xz = 0.0, yy = 0.0, yz = 0.0, zz = 0.0;
};

inline Vector3d mul(const Sym3& s, const Vector3d& x) {
  return {s.xx * x.x() + s.xy * x.y() + s.xz * x.z(), s.xy * x.x() + s.yy * x.y() + s.yz * x.z(),
          s.xz * x.x() + s.yz * x.y() + s.zz * x.z()};
}

inline Sym3 sym_from(const Matrix3d& m) {  // the symmetric part of m
  return {m(0, 0), 0.5 * (m(0, 1) + m(1, 0)), 0.5 * (m(0, 2) + m(2, 0)),
          m(1, 1), 0.5 * (m(1, 2) + m(2, 1)), m(2, 2)};
}

// The rotation of a child frame in its parent's frame, R = F Rz(q): a constant F (often exactly
// the identity, the fast path) times the joint's rotation about z. c2, s2: cos 2q, sin 2q.
struct JointRotation {
  double c = 1.0, s = 0.0, c2 = 1.0, s2 = 0.0;
  bool fixed_identity = true;
  Matrix3d r = Matrix3d::Identity();  // F Rz(q), kept only when F is not the identity

  void set(double q, const Matrix3d& fixed, bool identity) {
    c = std::cos(q);
    s = std::sin(q);
    c2 = c * c - s * s;
    s2 = 2.0 * c * s;
    fixed_identity = identity;
    if (!identity) {
      r.col(0) = c * fixed.col(0) + s * fixed.col(1);
      r.col(1) = c * fixed.col(1) - s * fixed.col(0);
      r.col(2) = fixed.col(2);
    }
  }
  [[nodiscard]] Matrix3d matrix() const {
    if (!fixed_identity) return r;
    Matrix3d m;
    m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
    return m;
  }
  // R x.
  [[nodiscard]] Vector3d to_parent(const Vector3d& x) const {
    if (!fixed_identity) return r * x;
    return {c * x.x() - s * x.y(), s * x.x() + c * x.y(), x.z()};
  }
  // R^T x.
  [[nodiscard]] Vector3d to_child(const Vector3d& x) const {
    if (!fixed_identity) return r.transpose() * x;
    return {c * x.x() + s * x.y(), c * x.y() - s * x.x(), x.z()};
  }
  // R S R^T.
  [[nodiscard]] Sym3 rotate(const Sym3& m) const {
    if (fixed_identity) {
      const double mean = 0.5 * (m.xx + m.yy);
      const double dif = 0.5 * (m.xx - m.yy);
      return {mean + dif * c2 - m.xy * s2, dif * s2 + m.xy * c2, c * m.xz - s * m.yz,
              mean - dif * c2 + m.xy * s2, s * m.xz + c * m.yz, m.zz};
    }
    // t = R S, then the upper triangle of t R^T.
    double t[3][3];
    for (int i = 0; i < 3; ++i) {
      const double r0 = r(i, 0), r1 = r(i, 1), r2 = r(i, 2);
      t[i][0] = r0 * m.xx + r1 * m.xy + r2 * m.xz;
      t[i][1] = r0 * m.xy + r1 * m.yy + r2 * m.yz;
      t[i][2] = r0 * m.xz + r1 * m.yz + r2 * m.zz;
    }
    const auto e = [&](int i, int j) { return t[i][0] * r(j, 0) + t[i][1] * r(j, 1) + t[i][2] * r(j, 2); };
    return {e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2)};
  }
  // R B R^T.
  [[nodiscard]] Matrix3d rotate(const Matrix3d& b) const {
    if (!fixed_identity) return r * b * r.transpose();
    Matrix3d p;  // Rz B
    for (int j = 0; j < 3; ++j) {
      p(0, j) = c * b(0, j) - s * b(1, j);
      p(1, j) = s * b(0, j) + c * b(1, j);
      p(2, j) = b(2, j);
    }
    Matrix3d out;  // p Rz^T
    for (int i = 0; i < 3; ++i) {
      out(i, 0) = c * p(i, 0) - s * p(i, 1);
      out(i, 1) = s * p(i, 0) + c * p(i, 1);
      out(i, 2) = p(i, 2);
    }
    return out;
  }
};

// Adds to a parent's spatial inertia [pa pb; pb^T pc] (about its origin) a child's one whose blocks
// a, b, c are already in the parent's axes but about the child's origin, at t in the parent:
// X^T I X for the shift X = [1 0; -t~ 1] is [a - b' t~ - (b t~)^T, b'; b'^T, c] with b' = b + t~ c.
inline void add_shifted_inertia(const Sym3& a, const Matrix3d& b, const Sym3& c, const Vector3d& t, Sym3& pa,
                                Matrix3d& pb, Sym3& pc) {
  const double tx = t.x(), ty = t.y(), tz = t.z();
  // b' = b + t~ c, column j: t x c_j.
  Matrix3d b2;
  const double cc[3][3] = {{c.xx, c.xy, c.xz}, {c.xy, c.yy, c.yz}, {c.xz, c.yz, c.zz}};
  for (int j = 0; j < 3; ++j) {
    b2(0, j) = b(0, j) + (ty * cc[2][j] - tz * cc[1][j]);
    b2(1, j) = b(1, j) + (tz * cc[0][j] - tx * cc[2][j]);
    b2(2, j) = b(2, j) + (tx * cc[1][j] - ty * cc[0][j]);
  }
  // Row i of m t~ is (row i of m) x t: p = b' t~ (upper triangle), q = b t~ (the transposed entries).
  const auto rx = [&](const Matrix3d& m, int i, int k) {
    switch (k) {
      case 0: return m(i, 1) * tz - m(i, 2) * ty;
      case 1: return m(i, 2) * tx - m(i, 0) * tz;
      default: return m(i, 0) * ty - m(i, 1) * tx;
    }
  };
  pa.xx += a.xx - rx(b2, 0, 0) - rx(b, 0, 0);
  pa.xy += a.xy - rx(b2, 0, 1) - rx(b, 1, 0);
  pa.xz += a.xz - rx(b2, 0, 2) - rx(b, 2, 0);
  pa.yy += a.yy - rx(b2, 1, 1) - rx(b, 1, 1);
  pa.yz += a.yz - rx(b2, 1, 2) - rx(b, 2, 1);
  pa.zz += a.zz - rx(b2, 2, 2) - rx(b, 2, 2);
  pb += b2;
  pc.xx += c.xx;
  pc.xy += c.xy;
  pc.xz += c.xz;
  pc.yy += c.yy;
  pc.yz += c.yz;
  pc.zz += c.zz;
}

// Adds to a parent's rigid-body inertia (first moment ph, rotational inertia pi about its origin)
// a child's (mass m, first moment h, rotational inertia i about the child origin, child axes),
// for the child frame at t in the parent with rotation jr (the masses add separately).
inline void add_rigid_to_parent(const JointRotation& jr, const Vector3d& t, double m, const Vector3d& h,
                                const Sym3& i, Vector3d& ph, Sym3& pi) {
  const Vector3d hr = jr.to_parent(h);
  const Sym3 ir = jr.rotate(i);
  // About the parent origin: ir + (2 hr.t + m t.t) 1 - (hr t^T + t hr^T + m t t^T).
  const double d = 2.0 * hr.dot(t) + m * t.dot(t);
  const Vector3d g = hr + 0.5 * m * t;  // hr t^T + t hr^T + m t t^T = g t^T + t g^T
  pi.xx += ir.xx + d - 2.0 * g.x() * t.x();
  pi.yy += ir.yy + d - 2.0 * g.y() * t.y();
  pi.zz += ir.zz + d - 2.0 * g.z() * t.z();
  pi.xy += ir.xy - (g.x() * t.y() + t.x() * g.y());
  pi.xz += ir.xz - (g.x() * t.z() + t.x() * g.z());
  pi.yz += ir.yz - (g.y() * t.z() + t.y() * g.z());
  ph += hr + m * t;
}

// LDL^T factorisation without pivoting of a symmetric positive definite N x N matrix (reads its
// lower triangle): `ld` gets L below the diagonal and D on it, `dinv` the reciprocals of D.
template <int N>
void factor_spd(const double (&m)[N][N], double (&ld)[N][N], double (&dinv)[N]) {
#pragma GCC unroll 6
  for (int j = 0; j < N; ++j) {
    double w[N];  // L(j, k) D(k)
    double dj = m[j][j];
#pragma GCC unroll 6
    for (int k = 0; k < j; ++k) {
      w[k] = ld[j][k] * ld[k][k];
      dj -= ld[j][k] * w[k];
    }
    ld[j][j] = dj;
    dinv[j] = 1.0 / dj;
#pragma GCC unroll 6
    for (int i = j + 1; i < N; ++i) {
      double lij = m[i][j];
#pragma GCC unroll 6
      for (int k = 0; k < j; ++k) lij -= ld[i][k] * w[k];
      ld[i][j] = lij * dinv[j];
    }
  }
}

// Solves m x = rhs with the factors of factor_spd() (x may be rhs).
template <int N>
void solve_factored_spd(const double (&ld)[N][N], const double (&dinv)[N], const double (&rhs)[N], double (&x)[N]) {
  double y[N];
#pragma GCC unroll 6
  for (int i = 0; i < N; ++i) {
    double yi = rhs[i];
#pragma GCC unroll 6
    for (int k = 0; k < i; ++k) yi -= ld[i][k] * y[k];
    y[i] = yi;
  }
#pragma GCC unroll 6
  for (int i = N - 1; i >= 0; --i) {
    double xi = y[i] * dinv[i];
#pragma GCC unroll 6
    for (int k = i + 1; k < N; ++k) xi -= ld[k][i] * x[k];
    x[i] = xi;
  }
}

}  // namespace ff::sim::spatial
