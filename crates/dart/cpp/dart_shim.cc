// quadgait's DART shim: owns a World (gravity -9.81 m/s^2 along z, a static
// ground box with its top face at z = 0, and, only once add_ground_boxes is
// called, immobile terrain skeletons of boxes) and the robot Skeleton parsed
// from URDF text (changed only by apply_plant and set_joint_damping).
// Everything fallible throws std::runtime_error with a message.
#include "quadgait-dart/cpp/dart_shim.h"

#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <time.h>

#include <dart/collision/CollisionFilter.hpp>
#include <dart/collision/CollisionObject.hpp>
#include <dart/collision/CollisionOption.hpp>
#include <dart/collision/CollisionResult.hpp>
#include <dart/collision/bullet/BulletCollisionDetector.hpp>
#include <dart/collision/dart/DARTCollisionDetector.hpp>
#include <dart/collision/fcl/FCLCollisionDetector.hpp>
#include <dart/collision/ode/OdeCollisionDetector.hpp>
#include <dart/constraint/ConstraintSolver.hpp>
#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/BoxShape.hpp>
#include <dart/dynamics/DegreeOfFreedom.hpp>
#include <dart/dynamics/FreeJoint.hpp>
#include <dart/dynamics/GenericJoint.hpp>
#include <dart/dynamics/Inertia.hpp>
#include <dart/dynamics/Joint.hpp>
#include <dart/dynamics/ShapeNode.hpp>
#include <dart/dynamics/Skeleton.hpp>
#include <dart/dynamics/WeldJoint.hpp>
#include <dart/simulation/World.hpp>
#include <dart/utils/urdf/DartLoader.hpp>

#include "quadgait-dart/src/lib.rs.h"

namespace quadgait {

namespace {

using dart::dynamics::BodyNode;
using dart::dynamics::SkeletonPtr;

constexpr double kGroundSize = 200.0;  // m, edge of the ground box
constexpr double kGroundThickness = 1.0;  // m
// One terrain box in add_ground_boxes' slice: centre (3, m, world), half
// extents (3, m), rotation box -> world (9, row-major).
constexpr std::size_t kBoxValues = 15;
// The payload of apply_plant: a solid cube of this edge (m) for its inertia.
constexpr double kPayloadEdge = 0.1;
// Fixed sizes of the per-step reads (RawState, RawControl, RawKinematics):
// 18 DOFs (free base + 12 joints), 4 tracked points (the feet), contact
// bodies as bits of a 64-bit mask.
constexpr std::size_t kDofs = 18;
constexpr std::size_t kPoints = 4;
constexpr std::size_t kMaxBodies = 64;

struct TrackedPoint {
  BodyNode* body;
  Eigen::Vector3d offset;  // m, in the body frame
};

// A joint's relative Jacobian, 6 x (its DOFs, at most 6: the free joint), child body
// coordinates [angular; linear]: fixed capacity, no heap.
using JointJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, 6>;
using OneDofJoint = dart::dynamics::GenericJoint<dart::math::RealVectorSpace<1>>;

// One body of the skeleton as the per-step reads walk it.
struct Link {
  const BodyNode* body = nullptr;
  const dart::dynamics::Joint* joint = nullptr;  // the body's parent joint
  const OneDofJoint* one_dof = nullptr;          // the same joint when it has one DOF
  std::size_t parent = kMaxBodies;               // the parent body's index; kMaxBodies: the root
  std::size_t first = 0;                         // the joint's first DOF index in the skeleton
  JointJacobian s;                               // the joint's relative Jacobian
};

// The skeleton's bodies in DART's order (parents before children) with their joints' relative
// Jacobians, read once per per-step read: Joint::getRelativeJacobian returns a heap copy per
// call, and the four functions below read each joint's several times. The typed joint of a
// one-DOF joint (found once per joint, kept across reads) returns a reference instead.
struct Links {
  std::size_t count = 0;
  std::array<Link, kMaxBodies> at;
};

void gather_links(const dart::dynamics::Skeleton& skel, Links& links) {
  const std::size_t nb = skel.getNumBodyNodes();
  if (nb > kMaxBodies) throw std::runtime_error("links: too many bodies");
  links.count = nb;
  for (std::size_t i = 0; i < nb; ++i) {
    Link& l = links.at[i];
    l.body = skel.getBodyNode(i);
    const auto* joint = l.body->getParentJoint();
    if (l.joint != joint) {
      l.joint = joint;
      l.one_dof = joint->getNumDofs() == 1 ? dynamic_cast<const OneDofJoint*>(joint) : nullptr;
    }
    const BodyNode* p = l.body->getParentBodyNode();
    l.parent = p == nullptr ? kMaxBodies : p->getIndexInSkeleton();
    if (p != nullptr && l.parent >= i) throw std::runtime_error("links: a parent indexed after its child");
    const std::size_t n = joint->getNumDofs();
    if (n == 0) {
      l.s.resize(6, 0);
      continue;
    }
    if (l.one_dof != nullptr) {
      l.s = l.one_dof->getRelativeJacobianStatic();
    } else {
      l.s = joint->getRelativeJacobian();
    }
    l.first = joint->getIndexInSkeleton(0);
    if (l.first + n > kDofs || joint->getIndexInSkeleton(n - 1) != l.first + n - 1) {
      throw std::runtime_error("links: a joint's DOFs are not consecutive in the skeleton");
    }
  }
}

// Writes, for every DOF of link `l`'s joint (child body world transform `tc`, s its relative
// Jacobian column [angular; linear] in the child frame), the world vector
// R_c (w s_lin + s_ang x r) / div into that DOF's column of the 3 x kDofs row-major block at
// out[at..]: the velocity per DOF of a point (w = div = 1) or of a subtree's mass-weighted
// centre (point_jacobian, com_jacobian).
template <std::size_t N>
void joint_columns(const Link& l, const Eigen::Isometry3d& tc, const Eigen::Vector3d& r, double w, double div,
                   std::array<double, N>& out, std::size_t at) {
  for (Eigen::Index d = 0; d < l.s.cols(); ++d) {
    const std::size_t col = l.first + static_cast<std::size_t>(d);
    const auto sc = l.s.col(d);
    const Eigen::Vector3d v = tc.linear() * (w * sc.tail<3>() + sc.head<3>().cross(r)) / div;
    for (std::size_t row = 0; row < 3; ++row) out[at + row * kDofs + col] = v[static_cast<Eigen::Index>(row)];
  }
}

// Linear Jacobian (world frame, 3 x kDofs, row-major from `at` in `out`) of a
// tracked point, by walking its body's chain to the root: a joint with
// relative Jacobian S (6 x n, child body coordinates [angular; linear]) moves
// the point at p by R_c (S_v + S_w x r) per DOF, r = R_c^T (p - p_c) and
// (R_c, p_c) the child body's world transform. Columns of DOFs off the chain
// are zero. This is Skeleton::getLinearJacobian's result at about a fifth of
// its cost (it builds the body's full 6 x n spatial Jacobian first); a test
// compares the two.
template <std::size_t N>
void point_jacobian(const Links& links, const TrackedPoint& p, std::array<double, N>& out, std::size_t at) {
  for (std::size_t i = 0; i < 3 * kDofs; ++i) out[at + i] = 0.0;
  const Eigen::Vector3d pw = p.body->getWorldTransform() * p.offset;
  for (std::size_t i = p.body->getIndexInSkeleton(); i != kMaxBodies; i = links.at[i].parent) {
    const Link& l = links.at[i];
    if (l.s.cols() == 0) continue;
    const Eigen::Isometry3d& tc = l.body->getWorldTransform();
    const Eigen::Vector3d r = tc.linear().transpose() * (pw - tc.translation());
    joint_columns(l, tc, r, 1.0, 1.0, out, at);
  }
}

// CoM (world, m) and its linear Jacobian (3 x kDofs, row-major at out[at..])
// in one pass over the bodies; DART's getCOMLinearJacobian builds every body's
// 6 x n Jacobian (90k instructions a call here). A DOF of body c's parent joint
// moves c's subtree: with m_s its mass, h_s = sum m_b c_b its first moment
// (world), R_c, o_c c's world rotation and origin and s the joint's relative
// Jacobian column (angular; linear) in c's frame,
//   J_com[:, dof] = R_c (m_s s_lin + s_ang x R_c^T (h_s - m_s o_c)) / M.
template <std::size_t N>
Eigen::Vector3d com_jacobian(const Links& links, std::array<double, N>& out, std::size_t at) {
  for (std::size_t i = 0; i < 3 * kDofs; ++i) out[at + i] = 0.0;
  const std::size_t nb = links.count;
  std::array<double, kMaxBodies> mass{};
  std::array<Eigen::Vector3d, kMaxBodies> moment;
  for (std::size_t i = 0; i < nb; ++i) moment[i].setZero();
  double total = 0.0;
  for (std::size_t i = 0; i < nb; ++i) {
    const BodyNode* b = links.at[i].body;
    const double m = b->getMass();
    // BodyNode::getCOM()'s own product (world transform times the local CoM), without its
    // virtual frame lookup.
    const Eigen::Vector3d mc = m * (b->getWorldTransform() * b->getLocalCOM());
    total += m;
    for (std::size_t k = i; k != kMaxBodies; k = links.at[k].parent) {
      mass[k] += m;
      moment[k] += mc;
    }
  }
  if (!(total > 0.0)) throw std::runtime_error("CoM Jacobian: the robot has no mass");
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < nb; ++i) {
    const Link& l = links.at[i];
    if (l.parent == kMaxBodies) com += moment[i];
    if (l.s.cols() == 0) continue;
    const Eigen::Isometry3d& tc = l.body->getWorldTransform();
    const Eigen::Vector3d r = tc.linear().transpose() * (moment[i] - mass[i] * tc.translation());
    joint_columns(l, tc, r, mass[i], total, out, at);
  }
  return com / total;
}

// Joint-space mass matrix M (kDofs x kDofs, row-major into `out`) by the composite-rigid-body
// algorithm (Featherstone, Rigid Body Dynamics Algorithms, ch. 6). A body's inertia about its
// frame's origin is kept as (m, h = m c, J): mass, first moment and rotational inertia about
// the origin, in the body's frame; its spatial inertia ([angular; linear], DART's order) is
//   G = [J, [h]x; -[h]x, m I].
// The composite of a body's subtree moves to its parent's frame (child pose R, p there) as
//   m' = m,  h' = R h + m p,  J' = R J R^T - [R h]x [p]x - [p]x [R h]x - m [p]x [p]x
// (the shifted-origin form of the parallel-axis theorem; with [a]x [b]x = b a^T - (a . b) I the
// last three terms are (2 p . R h + m |p|^2) I - p (R h + m p)^T - R h p^T, outer products
// instead of three 3 x 3 matrix products). With S_b the relative Jacobian of
// body b's parent joint (b's frame) and C_b its subtree's composite,
//   M[dofs b, dofs b] = S_b^T C_b S_b,  M[dofs a, dofs b] = S_a^T F_a,
// F_b = C_b S_b carried up the chain to each ancestor a as a wrench (f' = R f,
// n' = R n + p x f'). Skeleton::getMassMatrix gives the same matrix to rounding (a test
// compares them, 1e-12 relative) through one inverse-dynamics pass per DOF, about 700k
// instructions a call here against some 33k. Needs parents indexed before their children
// (DART's skeleton order, checked by gather_links).
template <std::size_t N>
void mass_matrix(const Links& links, std::array<double, N>& out) {
  static_assert(N == kDofs * kDofs, "mass matrix array");
  const std::size_t nb = links.count;
  std::array<double, kMaxBodies> mass;
  std::array<Eigen::Vector3d, kMaxBodies> moment;
  std::array<Eigen::Matrix3d, kMaxBodies> rot;
  for (std::size_t i = 0; i < nb; ++i) {
    const BodyNode* b = links.at[i].body;
    const double m = b->getMass();
    const Eigen::Vector3d c = b->getLocalCOM();
    mass[i] = m;
    moment[i] = m * c;
    // About the origin: the moment about the CoM plus m (|c|^2 I - c c^T).
    rot[i] = b->getInertia().getMoment() + m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
  for (std::size_t i = nb; i-- > 0;) {
    const std::size_t p = links.at[i].parent;
    if (p == kMaxBodies) continue;
    const Eigen::Isometry3d& t = links.at[i].body->getRelativeTransform();
    const Eigen::Matrix3d& r = t.linear();
    const Eigen::Vector3d& d = t.translation();
    const Eigen::Vector3d rh = r * moment[i];
    // -[Rh]x [p]x - [p]x [Rh]x - m [p]x [p]x by [a]x [b]x = b a^T - (a . b) I.
    const Eigen::Vector3d w = rh + mass[i] * d;
    rot[p].noalias() += r * rot[i] * r.transpose();
    rot[p] += (2.0 * d.dot(rh) + mass[i] * d.squaredNorm()) * Eigen::Matrix3d::Identity() - d * w.transpose() -
              rh * d.transpose();
    mass[p] += mass[i];
    moment[p] += w;
  }
  out.fill(0.0);
  for (std::size_t i = 0; i < nb; ++i) {
    const Link& li = links.at[i];
    const JointJacobian& s = li.s;
    const Eigen::Index n = s.cols();
    if (n == 0) continue;
    // F = C S column by column: C (w; v) = (J w + h x v; m v - h x w).
    JointJacobian f(6, n);
    for (Eigen::Index c = 0; c < n; ++c) {
      const Eigen::Vector3d sw = s.col(c).head<3>();
      const Eigen::Vector3d sv = s.col(c).tail<3>();
      f.col(c) << rot[i] * sw + moment[i].cross(sv), mass[i] * sv - moment[i].cross(sw);
    }
    for (std::size_t a = i;;) {
      const Link& la = links.at[a];
      const JointJacobian& sa = la.s;
      for (Eigen::Index r = 0; r < sa.cols(); ++r) {
        for (Eigen::Index c = 0; c < n; ++c) {
          const std::size_t row = la.first + static_cast<std::size_t>(r);
          const std::size_t col = li.first + static_cast<std::size_t>(c);
          const double v = sa.col(r).dot(f.col(c));
          out[row * kDofs + col] = v;
          out[col * kDofs + row] = v;
        }
      }
      if (la.parent == kMaxBodies) break;
      const Eigen::Isometry3d& t = la.body->getRelativeTransform();
      for (Eigen::Index c = 0; c < n; ++c) {
        const Eigen::Vector3d force = t.linear() * f.col(c).tail<3>();
        const Eigen::Vector3d torque = t.linear() * f.col(c).head<3>() + t.translation().cross(force);
        f.col(c) << torque, force;
      }
      a = la.parent;
    }
  }
}

// Coriolis + gravity h (kDofs, into `h`) and the Jacobians' rates J-dot v (into `bias`: CoM
// linear (3), root angular (3), each tracked point's linear (3 each); world frame) in one
// recursion over the bodies. Forward: each body's spatial acceleration at zero generalized
// acceleration, dV_b = AdInvT(T_b, dV_parent) + (its joint's partial acceleration, DART's
// cached ad(V, S q-dot) + S-dot q-dot), body frame. Backward: DART's inverse dynamics of
// Skeleton::getCoriolisAndGravityForces with the same operations in the same order,
//   F_b = G_b dV_b - G_b g_b - dad(V_b, G_b V_b) + sum over children dAdInvT(T_c, F_c),
//   h[dofs b] = S_b^T F_b
// (g_b gravity in b's frame), so h is DART's bit for bit (a test checks). The rates are the
// classical accelerations at zero generalized acceleration of the points (offset o on body b:
// R_b (a + alpha x o + w x (v + w x o)) with V_b = (w, v), dV_b = (alpha, a)), of the bodies'
// CoMs (mass-weighted, for the CoM's) and of the root (R alpha): DART's getLinearAcceleration
// and getCOMLinearAcceleration at zero accelerations to rounding (tested), without setting
// the accelerations (two passes through every DOF) and reading them back per point.
template <std::size_t N, std::size_t B>
void bias_terms(const dart::dynamics::Skeleton& skel, const Links& links, const std::vector<TrackedPoint>& points,
                std::array<double, N>& h, std::array<double, B>& bias) {
  static_assert(N == kDofs && B == 6 + 3 * kPoints, "bias arrays");
  const std::size_t nb = links.count;
  if (points.size() != kPoints) throw std::runtime_error("bias terms: needs the tracked points");
  std::array<Eigen::Vector6d, kMaxBodies> dv;
  std::array<Eigen::Vector6d, kMaxBodies> force;
  for (std::size_t i = 0; i < nb; ++i) {
    const Link& l = links.at[i];
    const BodyNode* b = l.body;
    if (l.parent != kMaxBodies) {
      dv[i] = dart::math::AdInvT(l.joint->getRelativeTransform(), dv[l.parent]) + b->getPartialAcceleration();
    } else {
      dv[i] = b->getPartialAcceleration();
    }
  }
  const Eigen::Vector3d& gravity = skel.getGravity();
  h.fill(0.0);
  for (std::size_t i = nb; i-- > 0;) {
    const Link& l = links.at[i];
    const BodyNode* b = l.body;
    const Eigen::Matrix6d& inertia = b->getSpatialInertia();
    Eigen::Vector6d fgravity;
    if (b->getGravityMode()) {
      fgravity = inertia * dart::math::AdInvRLinear(b->getWorldTransform(), gravity);
    } else {
      fgravity.setZero();
    }
    const Eigen::Vector6d& v = b->getSpatialVelocity();
    force[i] = inertia * dv[i];
    force[i] -= fgravity;
    force[i] -= dart::math::dad(v, inertia * v);
    for (std::size_t k = 0; k < b->getNumChildBodyNodes(); ++k) {
      const BodyNode* child = b->getChildBodyNode(k);
      force[i] += dart::math::dAdInvT(child->getParentJoint()->getRelativeTransform(),
                                      force[child->getIndexInSkeleton()]);
    }
    for (Eigen::Index d = 0; d < l.s.cols(); ++d) {
      h[l.first + static_cast<std::size_t>(d)] = l.s.col(d).dot(force[i]);
    }
  }
  // Classical acceleration (world) of the point at offset o of body i.
  const auto point_acc = [&](const BodyNode* b, const Eigen::Vector3d& o) -> Eigen::Vector3d {
    const Eigen::Vector6d& v = b->getSpatialVelocity();
    const Eigen::Vector6d& a = dv[b->getIndexInSkeleton()];
    const Eigen::Vector3d w = v.head<3>();
    const Eigen::Vector3d local = a.tail<3>() + a.head<3>().cross(o) + w.cross(v.tail<3>() + w.cross(o));
    return b->getWorldTransform().linear() * local;
  };
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < nb; ++i) {
    const BodyNode* b = links.at[i].body;
    com += b->getMass() * point_acc(b, b->getLocalCOM());
    total += b->getMass();
  }
  if (!(total > 0.0)) throw std::runtime_error("bias terms: the robot has no mass");
  com /= total;
  const BodyNode* root = skel.getRootBodyNode();
  const Eigen::Vector3d root_w = root->getWorldTransform().linear() * dv[root->getIndexInSkeleton()].head<3>();
  for (std::size_t r = 0; r < 3; ++r) {
    bias[r] = com[static_cast<Eigen::Index>(r)];
    bias[3 + r] = root_w[static_cast<Eigen::Index>(r)];
  }
  for (std::size_t k = 0; k < kPoints; ++k) {
    const Eigen::Vector3d a = point_acc(points[k].body, points[k].offset);
    for (std::size_t r = 0; r < 3; ++r) bias[6 + 3 * k + r] = a[static_cast<Eigen::Index>(r)];
  }
}

// The whole-body CoM (world, m) and its velocity (world, m/s) with the operations of DART's
// Skeleton::getCOM and getCOMLinearVelocity in their order, so the same numbers bit for bit (a
// test checks): sum over bodies of m_b (T_b c_b) and of m_b R_b (v_b + w_b x c_b) (c_b the
// body's local CoM, (w_b, v_b) its spatial velocity), each over the total mass. DART reaches
// each body's pose and velocity through its Frame API per body (about 40k instructions a call
// of the two here, against some 4k).
void com_and_velocity(const dart::dynamics::Skeleton& skel, Eigen::Vector3d& com, Eigen::Vector3d& vel) {
  com.setZero();
  vel.setZero();
  for (std::size_t i = 0; i < skel.getNumBodyNodes(); ++i) {
    const BodyNode* b = skel.getBodyNode(i);
    const Eigen::Isometry3d t = b->getWorldTransform();
    com += b->getMass() * (t * b->getLocalCOM());
    Eigen::Vector6d v = b->getSpatialVelocity();
    v.tail<3>().noalias() += v.head<3>().cross(b->getLocalCOM());
    vel += b->getMass() * dart::math::AdR(t, v).tail<3>();
  }
  const double total = skel.getMass();
  if (!(total > 0.0)) throw std::runtime_error("CoM: the robot has no mass");
  com = com / total;
  vel = vel / total;
}

void require_len(rust::Slice<const double> s, std::size_t n, const char* what) {
  if (s.size() != n) {
    throw std::runtime_error(std::string(what) + ": expected " +
                             std::to_string(n) + " values, got " +
                             std::to_string(s.size()));
  }
  for (double v : s) {
    if (!std::isfinite(v)) {
      throw std::runtime_error(std::string(what) + ": non-finite value");
    }
  }
}

Eigen::VectorXd to_eigen(rust::Slice<const double> s) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(s.size()));
  for (std::size_t i = 0; i < s.size(); ++i) v[static_cast<Eigen::Index>(i)] = s[i];
  return v;
}

void push_vec(rust::Vec<double>& out, const Eigen::MatrixXd& m) {
  // row-major
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) out.push_back(m(r, c));
}

// Copy a vector into a fixed array, no allocation.
template <std::size_t N>
void copy_into(std::array<double, N>& out, std::size_t at, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) out[at + static_cast<std::size_t>(i)] = v[i];
}

// Copy a matrix row-major into a fixed array from index `at` with `stride`
// entries per row (the rows' length in the array).
template <std::size_t N, typename M>
void copy_rows(std::array<double, N>& out, std::size_t at, std::size_t stride, const M& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      out[at + static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(c)] = m(r, c);
}

template <std::size_t N>
void require_finite(const std::array<double, N>& a, const char* what) {
  for (double v : a) {
    if (!std::isfinite(v)) throw std::runtime_error(std::string(what) + ": non-finite value");
  }
}

// The calling thread's CPU time, ns (CLOCK_THREAD_CPUTIME_ID): what a step costs in CPU, which
// wall time overstates while the thread waits for a core. A read is a system call (about 1 us
// here, a 20 s trot's step about 150 us), so DartSim::step reads it around every
// kCpuSampleStride-th step only; the stride is prime to the MPC's 10 steps a tick, so the samples
// fall at every step of a tick alike.
constexpr std::uint64_t kCpuSampleStride = 7;
std::uint64_t thread_cpu_ns() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000u + static_cast<std::uint64_t>(ts.tv_nsec);
}

// Called in a catch block: rethrows the exception in flight as a std::runtime_error naming the
// call (`what` failed: reason); a std::runtime_error already names it and passes unchanged.
[[noreturn]] void rethrow_named(const char* what) {
  try {
    throw;
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(what) + " failed: " + e.what());
  } catch (...) {
    throw std::runtime_error(std::string(what) + " failed with an unknown exception");
  }
}

void set_friction(const SkeletonPtr& skel, double mu) {
  for (std::size_t i = 0; i < skel->getNumBodyNodes(); ++i) {
    BodyNode* b = skel->getBodyNode(i);
    for (std::size_t k = 0; k < b->getNumShapeNodes(); ++k) {
      auto* aspect = b->getShapeNode(k)->getDynamicsAspect();
      if (aspect != nullptr) aspect->setFrictionCoeff(mu);
    }
  }
}

// ODE (and DART's collision detectors around it) keep process-wide state:
// two worlds created, stepped or destroyed in parallel threads corrupt it
// (seen as ODE's aabbBound assertion). One mutex serializes those calls.
std::mutex& dart_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

struct DartSim::Impl {
  dart::simulation::WorldPtr world;
  SkeletonPtr robot;
  SkeletonPtr ground;
  double friction = 0.0;  // the Coulomb coefficient of every shape
  // add_ground_boxes: one immobile skeleton per call, one body holding its
  // boxes as shape nodes. Empty unless called (the default world).
  std::vector<SkeletonPtr> terrain;
  std::vector<const BodyNode*> terrain_bodies;
  // apply_plant / set_joint_damping: the URDF's inertias (one per URDF body,
  // the payload comes after them) and DOF damping, saved on the first call.
  std::vector<dart::dynamics::Inertia> urdf_inertia;
  std::vector<double> urdf_damping;
  BodyNode* payload = nullptr;
  std::vector<TrackedPoint> points;
  // The per-step reads' walk of the robot's bodies, refreshed by each read (gather_links).
  mutable Links links;
  std::vector<std::pair<BodyNode*, Eigen::Vector3d>> ext_forces;
  Eigen::VectorXd joint_forces;
  std::uint64_t wall_ns = 0;
  // The stepping thread's CPU time inside the sampled steps (every kCpuSampleStride-th) and
  // their number.
  std::uint64_t cpu_ns = 0;
  std::uint64_t cpu_steps = 0;
  std::uint64_t steps = 0;

  BodyNode* body(rust::Str name) const {
    BodyNode* b = robot->getBodyNode(std::string(name));
    if (b == nullptr) {
      throw std::runtime_error("no body named '" + std::string(name) +
                               "' in the robot");
    }
    return b;
  }

  // The fixed-size reads need 18 DOFs and the 4 foot points.
  void require_sizes(const char* what) const {
    if (robot->getNumDofs() != kDofs || points.size() != kPoints) {
      throw std::runtime_error(std::string(what) + ": needs " + std::to_string(kDofs) +
                               " DOFs and " + std::to_string(kPoints) +
                               " tracked points, the robot has " +
                               std::to_string(robot->getNumDofs()) + " and " +
                               std::to_string(points.size()));
    }
  }

  dart::dynamics::FreeJoint* free_joint() const {
    auto* fj = dynamic_cast<dart::dynamics::FreeJoint*>(
        robot->getRootBodyNode()->getParentJoint());
    if (fj == nullptr) {
      throw std::runtime_error("robot root joint is not a free joint");
    }
    return fj;
  }

  // A terrain box's body (the contact read counts it as ground). False at
  // once in the default world (no terrain).
  bool on_terrain(const BodyNode* b) const {
    for (const BodyNode* t : terrain_bodies) {
      if (t == b) return true;
    }
    return false;
  }

  // Whether b is the ground's or a terrain box's body, and whether it is the robot's: by pointer
  // (BodyNode::getSkeleton returns a shared pointer, two atomic counts a call).
  bool is_ground(const BodyNode* b) const { return b == ground->getBodyNode(0) || on_terrain(b); }
  bool is_robot(const BodyNode* b) const {
    const std::size_t i = b->getIndexInSkeleton();
    return i < robot->getNumBodyNodes() && robot->getBodyNode(i) == b;
  }

  // The world's collision filter, where pairs of static bodies are
  // blacklisted (DART's default: a BodyNodeCollisionFilter).
  dart::collision::BodyNodeCollisionFilter& body_filter() const {
    auto filter = std::dynamic_pointer_cast<dart::collision::BodyNodeCollisionFilter>(
        world->getConstraintSolver()->getCollisionOption().collisionFilter);
    if (!filter) {
      throw std::runtime_error("the world's collision filter is not DART's BodyNodeCollisionFilter");
    }
    return *filter;
  }
};

DartSim::DartSim(rust::Str urdf_xml, rust::Str base_uri, double timestep,
                 std::uint8_t collision, double friction)
    : impl_(std::make_unique<Impl>()) {
  std::lock_guard<std::mutex> lock(dart_mutex());
  if (!(timestep > 0.0) || !std::isfinite(timestep)) {
    throw std::runtime_error("timestep must be positive and finite");
  }
  if (!(friction >= 0.0) || !std::isfinite(friction)) {
    throw std::runtime_error("friction must be non-negative and finite");
  }
  dart::utils::DartLoader loader;
  SkeletonPtr robot = loader.parseSkeletonString(
      std::string(urdf_xml), dart::common::Uri(std::string(base_uri)));
  if (!robot) {
    throw std::runtime_error("DART could not parse the URDF text");
  }
  if (robot->getNumBodyNodes() == 0 || robot->getNumDofs() < 6) {
    throw std::runtime_error("URDF has no floating base");
  }
  if (robot->getNumBodyNodes() > kMaxBodies) {
    throw std::runtime_error("robot has " + std::to_string(robot->getNumBodyNodes()) +
                             " bodies; the contact mask holds " + std::to_string(kMaxBodies));
  }
  auto* fj = dynamic_cast<dart::dynamics::FreeJoint*>(
      robot->getRootBodyNode()->getParentJoint());
  if (fj == nullptr) {
    throw std::runtime_error("robot root joint is not a free joint");
  }
  impl_->robot = robot;

  // Ground: static box whose top face is the plane z = 0.
  SkeletonPtr ground = dart::dynamics::Skeleton::create("ground");
  auto pair = ground->createJointAndBodyNodePair<dart::dynamics::WeldJoint>();
  auto box = std::make_shared<dart::dynamics::BoxShape>(
      Eigen::Vector3d(kGroundSize, kGroundSize, kGroundThickness));
  pair.second->createShapeNodeWith<dart::dynamics::CollisionAspect,
                                   dart::dynamics::DynamicsAspect>(box);
  pair.second->setName("ground");
  Eigen::Isometry3d tf = Eigen::Isometry3d::Identity();
  tf.translation() = Eigen::Vector3d(0.0, 0.0, -0.5 * kGroundThickness);
  pair.first->setTransformFromParentBodyNode(tf);
  impl_->ground = ground;

  set_friction(robot, friction);
  set_friction(ground, friction);
  impl_->friction = friction;

  auto world = dart::simulation::World::create("quadgait");
  world->setGravity(Eigen::Vector3d(0.0, 0.0, -9.81));
  world->setTimeStep(timestep);
  switch (collision) {
    case 0:
      world->getConstraintSolver()->setCollisionDetector(
          dart::collision::OdeCollisionDetector::create());
      break;
    case 1:
      world->getConstraintSolver()->setCollisionDetector(
          dart::collision::BulletCollisionDetector::create());
      break;
    case 2:
      world->getConstraintSolver()->setCollisionDetector(
          dart::collision::FCLCollisionDetector::create());
      break;
    case 3:
      world->getConstraintSolver()->setCollisionDetector(
          dart::collision::DARTCollisionDetector::create());
      break;
    default:
      throw std::runtime_error("unknown collision detector code " +
                               std::to_string(collision));
  }
  world->addSkeleton(robot);
  world->addSkeleton(ground);
  impl_->world = world;
  impl_->joint_forces = Eigen::VectorXd::Zero(
      static_cast<Eigen::Index>(robot->getNumDofs()));
}

DartSim::~DartSim() {
  std::lock_guard<std::mutex> lock(dart_mutex());
  impl_.reset();
}

rust::Vec<rust::String> DartSim::dof_names() const {
  rust::Vec<rust::String> out;
  for (std::size_t i = 0; i < impl_->robot->getNumDofs(); ++i) {
    out.push_back(rust::String(impl_->robot->getDof(i)->getName()));
  }
  return out;
}

rust::Vec<rust::String> DartSim::body_names() const {
  rust::Vec<rust::String> out;
  for (std::size_t i = 0; i < impl_->robot->getNumBodyNodes(); ++i) {
    out.push_back(rust::String(impl_->robot->getBodyNode(i)->getName()));
  }
  return out;
}

std::size_t DartSim::add_point(rust::Str body, rust::Slice<const double> offset) {
  require_len(offset, 3, "add_point offset");
  BodyNode* b = impl_->body(body);
  impl_->points.push_back({b, Eigen::Vector3d(offset[0], offset[1], offset[2])});
  return impl_->points.size() - 1;
}

void DartSim::set_positions(rust::Slice<const double> q) {
  require_len(q, impl_->robot->getNumDofs(), "set_positions");
  impl_->robot->setPositions(to_eigen(q));
}

void DartSim::set_velocities(rust::Slice<const double> dq) {
  require_len(dq, impl_->robot->getNumDofs(), "set_velocities");
  impl_->robot->setVelocities(to_eigen(dq));
}

void DartSim::set_base(rust::Slice<const double> rot_row_major,
                       rust::Slice<const double> pos,
                       rust::Slice<const double> lin_vel_world,
                       rust::Slice<const double> ang_vel_world) {
  require_len(rot_row_major, 9, "set_base rotation");
  require_len(pos, 3, "set_base position");
  require_len(lin_vel_world, 3, "set_base linear velocity");
  require_len(ang_vel_world, 3, "set_base angular velocity");
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = rot_row_major[3 * i + j];
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      r.determinant() < 0.0) {
    throw std::runtime_error("set_base: rotation matrix is not orthonormal");
  }
  Eigen::Isometry3d tf = Eigen::Isometry3d::Identity();
  tf.linear() = r;
  tf.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  auto* fj = impl_->free_joint();
  fj->setTransform(tf);
  fj->setAngularVelocity(
      Eigen::Vector3d(ang_vel_world[0], ang_vel_world[1], ang_vel_world[2]));
  fj->setLinearVelocity(
      Eigen::Vector3d(lin_vel_world[0], lin_vel_world[1], lin_vel_world[2]));
}

void DartSim::integrate_positions(rust::Slice<const double> dq) {
  require_len(dq, impl_->robot->getNumDofs(), "integrate_positions");
  Eigen::VectorXd saved = impl_->robot->getVelocities();
  impl_->robot->setVelocities(to_eigen(dq));
  impl_->robot->integratePositions(1.0);
  impl_->robot->setVelocities(saved);
}

void DartSim::set_joint_forces(rust::Slice<const double> tau) {
  require_len(tau, impl_->robot->getNumDofs(), "set_joint_forces");
  for (std::size_t i = 0; i < tau.size(); ++i) {
    impl_->joint_forces[static_cast<Eigen::Index>(i)] = tau[i];
  }
}

void DartSim::set_ext_force(rust::Str body, rust::Slice<const double> force) {
  require_len(force, 3, "set_ext_force");
  BodyNode* b = impl_->body(body);
  Eigen::Vector3d f(force[0], force[1], force[2]);
  for (auto& entry : impl_->ext_forces) {
    if (entry.first == b) {
      entry.second = f;
      return;
    }
  }
  impl_->ext_forces.emplace_back(b, f);
}

// Static terrain: every kBoxValues values of `boxes` are one box (centre,
// half extents, rotation box -> world row-major). All are checked before any
// is added; the boxes of one call become the shape nodes of one body welded
// to the world in one immobile skeleton, with the ground's friction. The
// pairs terrain-ground and terrain-terrain are blacklisted in the world's
// collision filter: their overlap is by design (a box sunk into the ground)
// and no contact of interest; the blacklist keeps it out of the collision
// result (the solver's 1000-contact list) and the constraint solver.
void DartSim::add_ground_boxes(rust::Slice<const double> boxes) {
  try {
    if (boxes.size() % kBoxValues != 0) {
      throw std::runtime_error("expected " + std::to_string(kBoxValues) + " values per box, got " +
                               std::to_string(boxes.size()));
    }
    const std::size_t n = boxes.size() / kBoxValues;
    std::vector<std::pair<Eigen::Vector3d, Eigen::Isometry3d>> parsed;
    for (std::size_t k = 0; k < n; ++k) {
      const double* v = boxes.data() + kBoxValues * k;
      const std::string which = "box " + std::to_string(k);
      for (std::size_t i = 0; i < kBoxValues; ++i) {
        if (!std::isfinite(v[i])) throw std::runtime_error(which + ": non-finite value");
      }
      const Eigen::Vector3d half(v[3], v[4], v[5]);
      if (!(half.minCoeff() > 0.0)) throw std::runtime_error(which + ": half extents must be > 0");
      Eigen::Matrix3d r;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = v[6 + 3 * i + j];
      if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
          r.determinant() < 0.0) {
        throw std::runtime_error(which + ": rotation is not a rotation matrix");
      }
      Eigen::Isometry3d tf = Eigen::Isometry3d::Identity();
      tf.linear() = r;
      tf.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
      parsed.emplace_back(half, tf);
    }
    if (n == 0) return;
    std::lock_guard<std::mutex> lock(dart_mutex());
    auto& filter = impl_->body_filter();
    SkeletonPtr skel = dart::dynamics::Skeleton::create("terrain_" + std::to_string(impl_->terrain.size()));
    auto pair = skel->createJointAndBodyNodePair<dart::dynamics::WeldJoint>();
    BodyNode* body = pair.second;
    body->setName("terrain");
    for (const auto& [half, tf] : parsed) {
      auto shape = std::make_shared<dart::dynamics::BoxShape>(2.0 * half);
      auto* node = body->createShapeNodeWith<dart::dynamics::CollisionAspect, dart::dynamics::DynamicsAspect>(shape);
      node->setRelativeTransform(tf);
      node->getDynamicsAspect()->setFrictionCoeff(impl_->friction);
    }
    skel->setMobile(false);
    for (std::size_t i = 0; i < impl_->ground->getNumBodyNodes(); ++i) {
      filter.addBodyNodePairToBlackList(impl_->ground->getBodyNode(i), body);
    }
    for (const BodyNode* t : impl_->terrain_bodies) filter.addBodyNodePairToBlackList(t, body);
    impl_->world->addSkeleton(skel);
    impl_->terrain.push_back(skel);
    impl_->terrain_bodies.push_back(body);
  } catch (...) {
    rethrow_named("add_ground_boxes");
  }
}

// Moves the ground box so that its top face is the plane z (m): terrain that
// reaches below z = 0 (a slope going down, blocks) stands on a lower plane.
void DartSim::set_ground_height(double z) {
  try {
    if (!std::isfinite(z)) throw std::runtime_error("non-finite height");
    std::lock_guard<std::mutex> lock(dart_mutex());
    auto* joint = dynamic_cast<dart::dynamics::WeldJoint*>(impl_->ground->getRootJoint());
    if (joint == nullptr) throw std::runtime_error("the ground has no weld joint");
    Eigen::Isometry3d tf = Eigen::Isometry3d::Identity();
    tf.translation() = Eigen::Vector3d(0.0, 0.0, z - 0.5 * kGroundThickness);
    joint->setTransformFromParentBodyNode(tf);
  } catch (...) {
    rethrow_named("set_ground_height");
  }
}

// The simulated plant differs from the URDF: every URDF body's mass and
// rotational inertia times mass_scale (centres of mass kept), and, if
// payload_mass > 0, a body welded to the root body at payload_offset (m, root
// frame) with payload_mass at its origin and a kPayloadEdge cube's inertia,
// without shapes. Each call replaces the previous one (from the URDF's
// inertias, saved on the first call). The payload body, once created, stays
// (a later payload_mass of 0 leaves it massless): DART 6.12's
// BodyNode::remove() leaves the skeleton's Jacobians all zero afterwards
// (getCOMLinearJacobian, getLinearJacobian), so it is never removed.
void DartSim::apply_plant(double payload_mass, rust::Slice<const double> payload_offset, double mass_scale) {
  try {
    require_len(payload_offset, 3, "apply_plant payload offset");
    if (!(std::isfinite(payload_mass) && payload_mass >= 0.0)) {
      throw std::runtime_error("payload mass must be finite and >= 0");
    }
    if (!(std::isfinite(mass_scale) && mass_scale > 0.0)) {
      throw std::runtime_error("mass scale must be finite and > 0");
    }
    std::lock_guard<std::mutex> lock(dart_mutex());
    auto& skel = impl_->robot;
    if (impl_->urdf_inertia.empty()) {
      for (std::size_t i = 0; i < skel->getNumBodyNodes(); ++i) {
        impl_->urdf_inertia.push_back(skel->getBodyNode(i)->getInertia());
      }
    }
    const std::size_t nb = impl_->urdf_inertia.size();
    if (skel->getNumBodyNodes() != nb + (impl_->payload != nullptr ? 1 : 0)) {
      throw std::runtime_error("the robot has " + std::to_string(skel->getNumBodyNodes()) +
                               " bodies, the URDF " + std::to_string(nb));
    }
    for (std::size_t i = 0; i < nb; ++i) {
      dart::dynamics::Inertia in = impl_->urdf_inertia[i];
      const Eigen::Matrix3d moment = in.getMoment() * mass_scale;
      in.setMass(in.getMass() * mass_scale);
      // The six-value setMoment: the matrix one warns on (and only warns on) a zero moment.
      in.setMoment(moment(0, 0), moment(1, 1), moment(2, 2), moment(0, 1), moment(0, 2), moment(1, 2));
      skel->getBodyNode(i)->setInertia(in);
    }
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = Eigen::Vector3d(payload_offset[0], payload_offset[1], payload_offset[2]);
    const double i_cube = payload_mass * kPayloadEdge * kPayloadEdge / 6.0;  // m (a^2 + a^2) / 12
    // The parameter constructor: the matrix one warns on the zero moment of a massless payload.
    const dart::dynamics::Inertia payload(payload_mass, 0.0, 0.0, 0.0, i_cube, i_cube, i_cube, 0.0, 0.0, 0.0);
    if (impl_->payload != nullptr) {
      impl_->payload->getParentJoint()->setTransformFromParentBodyNode(at);
      impl_->payload->setInertia(payload);
    } else if (payload_mass > 0.0) {
      if (nb + 1 > kMaxBodies) {
        throw std::runtime_error("no room for the payload in the contact mask of " +
                                 std::to_string(kMaxBodies) + " bodies");
      }
      dart::dynamics::WeldJoint::Properties joint;
      joint.mName = "quadgait_payload_weld";
      joint.mT_ParentBodyToJoint = at;
      dart::dynamics::BodyNode::Properties body;
      body.mName = "quadgait_payload";
      body.mInertia = payload;
      auto pair = skel->createJointAndBodyNodePair<dart::dynamics::WeldJoint>(skel->getRootBodyNode(), joint, body);
      if (pair.second->getIndexInSkeleton() != nb) {
        throw std::runtime_error("DART put the payload at body index " +
                                 std::to_string(pair.second->getIndexInSkeleton()) + ", not last");
      }
      impl_->payload = pair.second;
    }
  } catch (...) {
    rethrow_named("apply_plant");
  }
}

// Viscous damping (N m s / rad) of the joint named `joint`, added to the
// URDF's own (saved on the first call): each call replaces the previous.
void DartSim::set_joint_damping(rust::Str joint, double damping) {
  try {
    if (!(std::isfinite(damping) && damping >= 0.0)) {
      throw std::runtime_error("damping must be finite and >= 0");
    }
    auto& skel = impl_->robot;
    dart::dynamics::Joint* j = skel->getJoint(std::string(joint));
    if (j == nullptr) throw std::runtime_error("no joint named '" + std::string(joint) + "' in the robot");
    if (j->getNumDofs() == 0) throw std::runtime_error("joint '" + std::string(joint) + "' has no DOF");
    if (impl_->urdf_damping.empty()) {
      for (std::size_t i = 0; i < skel->getNumDofs(); ++i) {
        impl_->urdf_damping.push_back(skel->getDof(i)->getDampingCoefficient());
      }
    }
    for (std::size_t d = 0; d < j->getNumDofs(); ++d) {
      j->setDampingCoefficient(d, impl_->urdf_damping.at(j->getIndexInSkeleton(d)) + damping);
    }
  } catch (...) {
    rethrow_named("set_joint_damping");
  }
}

void DartSim::step(std::uint32_t n) {
  try {
    for (std::uint32_t k = 0; k < n; ++k) {
      impl_->robot->setForces(impl_->joint_forces);
      for (const auto& entry : impl_->ext_forces) {
        // world-frame force at the body's centre of mass
        entry.first->addExtForce(entry.second, entry.first->getLocalCOM(),
                                 false, true);
      }
      std::unique_lock<std::mutex> lock(dart_mutex());
      auto t0 = std::chrono::steady_clock::now();
      const bool sampled = impl_->steps % kCpuSampleStride == 0;
      const std::uint64_t c0 = sampled ? thread_cpu_ns() : 0;
      impl_->world->step();
      // The bodies' world poses and velocities at the new state. DART updates them lazily:
      // at the first read after the step, else at the start of the next step's forward
      // dynamics, which needs them. Updated here, they count as the step's own work, and the
      // reads after it find them current (the same values either way).
      for (std::size_t i = 0; i < impl_->robot->getNumBodyNodes(); ++i) {
        const auto* bn = impl_->robot->getBodyNode(i);
        bn->getWorldTransform();
        bn->getSpatialVelocity();
      }
      const std::uint64_t c1 = sampled ? thread_cpu_ns() : 0;
      auto t1 = std::chrono::steady_clock::now();
      lock.unlock();
      impl_->wall_ns += static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0)
              .count());
      if (sampled) {
        impl_->cpu_ns += c1 - c0;
        impl_->cpu_steps += 1;
      }
      impl_->steps += 1;
      // Two copies cost less than a virtual DOF lookup per position and velocity.
      if (!impl_->robot->getPositions().allFinite() || !impl_->robot->getVelocities().allFinite()) {
        throw std::runtime_error("DART state became non-finite at t = " +
                                 std::to_string(impl_->world->getTime()) +
                                 " s");
      }
    }
  } catch (...) {
    rethrow_named("DART step");
  }
}

// One snapshot into fixed arrays: no heap allocation per physics step.
RawState DartSim::read_state(bool with_com) const {
  try {
    impl_->require_sizes("read_state");
    const auto& skel = impl_->robot;
    RawState s{};
    s.time = impl_->world->getTime();
    copy_into(s.q, 0, skel->getPositions());
    copy_into(s.dq, 0, skel->getVelocities());
    BodyNode* root = skel->getRootBodyNode();
    copy_rows(s.base_tf, 0, 4, root->getWorldTransform().matrix());
    copy_rows(s.base_lin_vel, 0, 1, root->getLinearVelocity());
    copy_rows(s.base_ang_vel, 0, 1, root->getAngularVelocity());
    if (with_com) {
      Eigen::Vector3d com, vel;
      com_and_velocity(*skel, com, vel);
      copy_rows(s.com, 0, 1, com);
      copy_rows(s.com_vel, 0, 1, vel);
    } else {
      s.com.fill(std::nan(""));
      s.com_vel.fill(std::nan(""));
    }
    for (std::size_t k = 0; k < kPoints; ++k) {
      const auto& p = impl_->points[k];
      copy_rows(s.points_pos, 3 * k, 1, p.body->getWorldTransform() * p.offset);
      // World velocities from the body's spatial velocity (w, v) (body frame): R (v + w x o)
      // and R w, the products of DART's getLinearVelocity(o) and getAngularVelocity without
      // their frame lookups (a test checks the first against J v).
      const Eigen::Isometry3d& t = p.body->getWorldTransform();
      const Eigen::Vector6d& v = p.body->getSpatialVelocity();
      copy_rows(s.points_vel, 3 * k, 1, t.linear() * (v.tail<3>() + v.head<3>().cross(p.offset)));
      copy_rows(s.points_ang_vel, 3 * k, 1, t.linear() * v.head<3>());
    }
    s.contact_bodies = 0;
    const auto& result = impl_->world->getLastCollisionResult();
    for (std::size_t i = 0; i < result.getNumContacts(); ++i) {
      const auto& c = result.getContact(i);
      const auto* f1 = c.collisionObject1 ? c.collisionObject1->getShapeFrame() : nullptr;
      const auto* f2 = c.collisionObject2 ? c.collisionObject2->getShapeFrame() : nullptr;
      if (f1 == nullptr || f2 == nullptr) continue;
      const auto* s1 = f1->asShapeNode();
      const auto* s2 = f2->asShapeNode();
      if (s1 == nullptr || s2 == nullptr) continue;
      const BodyNode* b1 = s1->getBodyNodePtr();
      const BodyNode* b2 = s2->getBodyNodePtr();
      if (b1 == nullptr || b2 == nullptr) continue;
      // The ground plane and the terrain boxes count alike.
      bool g1 = impl_->is_ground(b1);
      bool g2 = impl_->is_ground(b2);
      // getIndexInSkeleton() < kMaxBodies: the constructor refuses bigger robots.
      if (g1 && impl_->is_robot(b2)) s.contact_bodies |= std::uint64_t{1} << b2->getIndexInSkeleton();
      if (g2 && impl_->is_robot(b1)) s.contact_bodies |= std::uint64_t{1} << b1->getIndexInSkeleton();
    }
    return s;
  } catch (...) {
    rethrow_named("read_state");
  }
}

// Everything the whole-body controller reads per physics step, into fixed arrays (no heap
// allocation but DART's own temporaries): M by mass_matrix (DART's getMassMatrix to rounding),
// h and J-dot v by bias_terms (one recursion), the CoM and point Jacobians by the one-pass
// functions above (DART's build every body's spatial Jacobian first), the root's angular
// Jacobian by DART.
RawDynamics DartSim::read_dynamics() const {
  try {
    impl_->require_sizes("read_dynamics");
    const auto& skel = impl_->robot;
    RawDynamics d{};
    Links& links = impl_->links;
    gather_links(*skel, links);
    mass_matrix(links, d.mass_matrix);
    bias_terms(*skel, links, impl_->points, d.coriolis_gravity, d.bias);
    com_jacobian(links, d.com_jacobian, 0);
    copy_rows(d.base_angular_jacobian, 0, kDofs, skel->getAngularJacobian(skel->getRootBodyNode()));
    for (std::size_t k = 0; k < kPoints; ++k) {
      point_jacobian(links, impl_->points[k], d.point_jacobians, 3 * kDofs * k);
    }
    return d;
  } catch (...) {
    rethrow_named("read_dynamics");
  }
}

// DART's own Skeleton::getMassMatrix, row-major: the reference the shim's mass_matrix is tested
// against (not for the loop: about 700k instructions a call).
rust::Vec<double> DartSim::dart_mass_matrix() const {
  rust::Vec<double> out;
  push_vec(out, impl_->robot->getMassMatrix());
  return out;
}

// DART's own getCOM and getCOMLinearVelocity (6 values), the reference of com_and_velocity.
rust::Vec<double> DartSim::dart_com() const {
  rust::Vec<double> out;
  push_vec(out, impl_->robot->getCOM());
  push_vec(out, impl_->robot->getCOMLinearVelocity());
  return out;
}

// DART's own h (getCoriolisAndGravityForces, 18) and J-dot v (classical accelerations at zero
// generalized accelerations, set and put back: CoM linear, root angular, the points' linear),
// the references bias_terms is tested against.
rust::Vec<double> DartSim::dart_bias_terms() const {
  const auto& skel = impl_->robot;
  rust::Vec<double> out;
  push_vec(out, skel->getCoriolisAndGravityForces());
  const Eigen::VectorXd saved = skel->getAccelerations();
  skel->setAccelerations(Eigen::VectorXd::Zero(saved.size()));
  push_vec(out, skel->getCOMLinearAcceleration());
  push_vec(out, skel->getRootBodyNode()->getAngularAcceleration());
  for (const auto& p : impl_->points) push_vec(out, p.body->getLinearAcceleration(p.offset));
  skel->setAccelerations(saved);
  return out;
}

// Only what the per-step feedforward needs: h (Coriolis + gravity) and the
// tracked points' linear Jacobians; no mass matrix, no CoM Jacobian.
RawControl DartSim::read_control() const {
  try {
    impl_->require_sizes("read_control");
    const auto& skel = impl_->robot;
    RawControl c{};
    copy_into(c.coriolis_gravity, 0, skel->getCoriolisAndGravityForces());
    gather_links(*skel, impl_->links);
    for (std::size_t k = 0; k < kPoints; ++k) {
      point_jacobian(impl_->links, impl_->points[k], c.point_jacobians, 3 * kDofs * k);
    }
    require_finite(c.coriolis_gravity, "read_control h");
    require_finite(c.point_jacobians, "read_control Jacobian");
    return c;
  } catch (...) {
    rethrow_named("read_control");
  }
}

// What the IK needs, kinematics only (no mass matrix, no Coriolis + gravity):
// positions, base transform, CoM, foot points, and the 18 x 18 task Jacobian
// (rows: CoM linear 3, base angular 3, points' linear 4 x 3; DART columns).
// CoM, its Jacobian and the points' Jacobians come from com_jacobian and
// point_jacobian (a test compares them with DART's to 1e-12).
RawKinematics DartSim::read_kinematics() const {
  try {
    impl_->require_sizes("read_kinematics");
    const auto& skel = impl_->robot;
    RawKinematics k{};
    copy_into(k.q, 0, skel->getPositions());
    copy_rows(k.base_tf, 0, 4, skel->getRootBodyNode()->getWorldTransform().matrix());
    gather_links(*skel, impl_->links);
    copy_rows(k.com, 0, 1, com_jacobian(impl_->links, k.task_jacobian, 0));
    copy_rows(k.task_jacobian, 3 * kDofs, kDofs, skel->getAngularJacobian(skel->getRootBodyNode()));
    for (std::size_t i = 0; i < kPoints; ++i) {
      const auto& p = impl_->points[i];
      copy_rows(k.points_pos, 3 * i, 1, p.body->getWorldTransform() * p.offset);
      point_jacobian(impl_->links, p, k.task_jacobian, (6 + 3 * i) * kDofs);
    }
    require_finite(k.q, "read_kinematics q");
    require_finite(k.base_tf, "read_kinematics base transform");
    require_finite(k.com, "read_kinematics CoM");
    require_finite(k.points_pos, "read_kinematics points");
    require_finite(k.task_jacobian, "read_kinematics Jacobian");
    return k;
  } catch (...) {
    rethrow_named("read_kinematics");
  }
}

RawPositions DartSim::read_positions() const {
  try {
    impl_->require_sizes("read_positions");
    RawPositions p{};
    copy_into(p.q, 0, impl_->robot->getPositions());
    return p;
  } catch (...) {
    rethrow_named("read_positions");
  }
}

rust::Vec<double> DartSim::body_transforms() const {
  rust::Vec<double> out;
  for (std::size_t i = 0; i < impl_->robot->getNumBodyNodes(); ++i) {
    push_vec(out, impl_->robot->getBodyNode(i)->getWorldTransform().matrix());
  }
  return out;
}

double DartSim::time() const { return impl_->world->getTime(); }
double DartSim::timestep() const { return impl_->world->getTimeStep(); }
std::uint64_t DartSim::physics_wall_ns() const { return impl_->wall_ns; }
// The sampled steps' CPU time scaled to all steps (0 before the first).
std::uint64_t DartSim::physics_cpu_ns() const {
  if (impl_->cpu_steps == 0) return 0;
  return static_cast<std::uint64_t>(static_cast<double>(impl_->cpu_ns) * static_cast<double>(impl_->steps) /
                                    static_cast<double>(impl_->cpu_steps));
}
std::uint64_t DartSim::step_count() const { return impl_->steps; }

std::unique_ptr<DartSim> new_dart_sim(rust::Str urdf_xml, rust::Str base_uri,
                                      double timestep, std::uint8_t collision,
                                      double friction) {
  try {
    return std::make_unique<DartSim>(urdf_xml, base_uri, timestep, collision,
                                     friction);
  } catch (...) {
    rethrow_named("DART setup");
  }
}

}  // namespace quadgait
