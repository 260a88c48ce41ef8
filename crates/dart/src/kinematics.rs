//! The robot's kinematics in Rust from its URDF: the world poses of the links, the whole-body
//! CoM, the foot sphere centres, the IK's task Jacobian and the Coriolis + gravity forces, in the
//! conventions of [`Sim::kinematics`](crate::Sim::kinematics) and [`Sim::control_terms`](crate::Sim::control_terms) (the same numbers to rounding;
//! tests/kinematics.rs).
//!
//! The IK ([`crate::ik`]) reads the kinematics three or four times per controller tick, and the
//! IK + PD torque law reads `h` and the foot Jacobians every physics step
//! ([`KinematicModel::control_terms`]). On a DART world each read first updates every body's
//! transform after the configuration changed; here a read is one pass over the links.
//!
//! Conventions (DART's, see the crate doc): generalized positions `q = [r, p, θ]` with the base
//! rotation `R = exp([r]×)` and origin `p`; generalized velocities `[ω_b, v_b, θ̇]` with `ω_b`
//! and `v_b` the base's angular and linear velocity in the base frame. A URDF joint with origin
//! `(xyz, rpy)` and axis `a` places its child at `T_child = T_parent · T(xyz, rpy) · Rot(a, θ)`
//! (fixed joints: `θ = 0`).

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Unit, Vector3};

use crate::error::DartError;
use crate::{joint_names, ControlTerms, Jac, Kinematics, Robot, RobotState, SimState, TaskJacobian, NDOF};

/// One link of the tree, after its parent in [`KinematicModel::links`].
#[derive(Debug, Clone)]
struct Link {
    /// Index of the parent link (`None` for the base).
    parent: Option<usize>,
    /// The joint origin in the parent's frame: rotation and offset.
    origin_r: Matrix3<f64>,
    origin_p: Vector3<f64>,
    /// The revolute joint: its generalized-coordinate index among the 12 (quadgait order) and
    /// its unit axis in the child frame. `None` for a fixed joint or the base.
    joint: Option<(usize, Vector3<f64>)>,
    /// Mass, kg, and centre of mass in the link frame, m.
    mass: f64,
    com: Vector3<f64>,
    /// Rotational inertia about the link frame's origin, link frame, kg m²
    /// (`I_c + m ([c]×)ᵀ [c]×`).
    inertia: Matrix3<f64>,
}

/// The links' world poses at one configuration ([`KinematicModel::poses`]).
struct Poses {
    /// Each link's rotation relative to its parent (the joint origin's times the joint's).
    rel: Vec<Matrix3<f64>>,
    rot: Vec<Matrix3<f64>>,
    pos: Vec<Vector3<f64>>,
    /// World axis and origin of each revolute joint, by generalized index.
    axis: [Vector3<f64>; 12],
    origin: [Vector3<f64>; 12],
}

/// The robot's kinematic tree ([`KinematicModel::from_robot`]): read once, evaluated at any
/// configuration ([`KinematicModel::kinematics`]).
#[derive(Debug, Clone)]
pub struct KinematicModel {
    /// Root (the base) first, every link after its parent.
    links: Vec<Link>,
    /// Per leg ([`LEGS`](crate::LEGS) order): the FOOT link and the sphere centre in its frame, m.
    feet: [(usize, Vector3<f64>); 4],
    /// For each link, the 12-bit set of the revolute joints on its path from the base.
    ancestors: Vec<u16>,
    total_mass: f64,
}

/// Where a URDF link's frame sits in a link of [`merge_fixed`]'s tree: that link's index and
/// the frame's rotation and origin in it (`x_merged = R x + t`).
type FrameIn = (usize, Matrix3<f64>, Vector3<f64>);

/// The tree `links` (root first, parents before children) with every fixed link merged into the
/// moving link it is welded to: its mass and rotational inertia added to that link's (moved to
/// its frame), its children re-attached to it. Rigidly joined bodies move as one, so the poses,
/// Jacobians and `h` are the same, to rounding, with 13 links per pass instead of ANYmal B's 23.
/// Also returns, for every input link, where its frame sits ([`FrameIn`]).
fn merge_fixed(links: Vec<Link>) -> (Vec<Link>, Vec<FrameIn>) {
    let mut out: Vec<Link> = Vec::with_capacity(links.len());
    let mut frame_of: Vec<FrameIn> = Vec::with_capacity(links.len());
    for l in links {
        // The link's frame in the merged tree: its parent's, moved by the joint origin.
        let (k, r, t) = match l.parent {
            None => (None, Matrix3::identity(), Vector3::zeros()),
            Some(p) => {
                let (kp, rp, tp) = &frame_of[p];
                (Some(*kp), rp * l.origin_r, rp * l.origin_p + tp)
            }
        };
        match (k, l.joint) {
            (Some(k), None) => {
                // Welded to link k: m, c and I about the link origin into k's frame.
                let parent = &mut out[k];
                let c = t + r * l.com;
                let (cx, cxl) = (skew(&c), skew(&l.com));
                let about_com = l.inertia - cxl.transpose() * cxl * l.mass;
                let total = parent.mass + l.mass;
                if total > 0.0 {
                    parent.com = (parent.com * parent.mass + c * l.mass) / total;
                }
                parent.inertia += r * about_com * r.transpose() + cx.transpose() * cx * l.mass;
                parent.mass = total;
                frame_of.push((k, r, t));
            }
            (parent, joint) => {
                frame_of.push((out.len(), Matrix3::identity(), Vector3::zeros()));
                out.push(Link { parent, origin_r: r, origin_p: t, joint, ..l });
            }
        }
    }
    (out, frame_of)
}

/// Rotation of a URDF `rpy` (fixed axes: `R = Rz(y) Ry(p) Rx(r)`).
fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

/// `[a]×`: `[a]× b = a × b`.
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl KinematicModel {
    /// The tree of `robot`'s URDF: one root link (the floating base), every other link the child
    /// of one joint, revolute joints only among the 12 leg joints, the rest fixed. Anything else
    /// is [`DartError::Input`] naming the URDF.
    pub fn from_robot(robot: &Robot) -> Result<KinematicModel, DartError> {
        let bad = |reason: String| DartError::Input { key: robot.path.display().to_string(), reason };
        let urdf = &robot.urdf;
        let names = joint_names();
        let root = urdf
            .links
            .iter()
            .find(|l| !urdf.joints.iter().any(|j| j.child.link == l.name))
            .ok_or_else(|| bad("no root link".into()))?;
        let mut links: Vec<Link> = Vec::with_capacity(urdf.links.len());
        let mut link_names: Vec<String> = Vec::with_capacity(urdf.links.len());
        // (mass, CoM, rotational inertia about the link origin) of a link, link frame.
        let inertial = |name: &str| {
            urdf.links.iter().find(|l| l.name == name).map(|l| {
                let (m, c) = (l.inertial.mass.value, v3(l.inertial.origin.xyz.0));
                let i = &l.inertial.inertia;
                let ic = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
                let r = rpy_matrix(l.inertial.origin.rpy.0);
                let cx = skew(&c);
                (m, c, r * ic * r.transpose() + cx.transpose() * cx * m)
            })
        };
        let (mass, com, inertia) = inertial(&root.name).ok_or_else(|| bad("root link".into()))?;
        links.push(Link {
            parent: None,
            origin_r: Matrix3::identity(),
            origin_p: Vector3::zeros(),
            joint: None,
            mass,
            com,
            inertia,
        });
        link_names.push(root.name.clone());
        // Breadth-first from the root: every link after its parent.
        let mut next = 0;
        while next < links.len() {
            let parent_name = link_names[next].clone();
            for j in urdf.joints.iter().filter(|j| j.parent.link == parent_name) {
                let joint = match j.joint_type {
                    urdf_rs::JointType::Fixed => None,
                    urdf_rs::JointType::Revolute => {
                        let dof = names
                            .iter()
                            .position(|n| *n == j.name)
                            .ok_or_else(|| bad(format!("revolute joint {} is not a leg joint", j.name)))?;
                        let axis = Unit::try_new(v3(j.axis.xyz.0), 1e-9)
                            .ok_or_else(|| bad(format!("joint {} has a zero axis", j.name)))?;
                        Some((dof, axis.into_inner()))
                    }
                    ref other => return Err(bad(format!("joint {}: unsupported type {other:?}", j.name))),
                };
                let (mass, com, inertia) =
                    inertial(&j.child.link).ok_or_else(|| bad(format!("link {} is missing", j.child.link)))?;
                links.push(Link {
                    parent: Some(next),
                    origin_r: rpy_matrix(j.origin.rpy.0),
                    origin_p: v3(j.origin.xyz.0),
                    joint,
                    mass,
                    com,
                    inertia,
                });
                link_names.push(j.child.link.clone());
            }
            next += 1;
        }
        if links.len() != urdf.links.len() {
            return Err(bad("links not connected to the root".into()));
        }
        let (links, frame_of) = merge_fixed(links);
        let mut seen = [false; 12];
        for (dof, _) in links.iter().filter_map(|l| l.joint) {
            seen[dof] = true;
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            return Err(bad(format!("joint {} is missing", names[i])));
        }
        let mut ancestors = vec![0u16; links.len()];
        for i in 1..links.len() {
            let p = links[i].parent.unwrap_or(0);
            ancestors[i] = ancestors[p] | links[i].joint.map_or(0, |(dof, _)| 1 << dof);
        }
        let foot = |leg: usize| -> Result<(usize, Vector3<f64>), DartError> {
            let name = crate::foot_link(leg);
            let i = link_names.iter().position(|n| *n == name).ok_or_else(|| bad(format!("link {name} is missing")))?;
            let (k, r, t) = &frame_of[i];
            Ok((*k, r * v3(robot.foot_offsets[leg]) + t))
        };
        let feet = [foot(0)?, foot(1)?, foot(2)?, foot(3)?];
        let total_mass = links.iter().map(|l| l.mass).sum();
        Ok(KinematicModel { links, feet, ancestors, total_mass })
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// The links' world poses at `s`'s configuration and the revolute joints' world axes and
    /// origins.
    fn poses(&self, rotation: &[[f64; 3]; 3], position: &[f64; 3], joint_q: &[f64; 12]) -> Poses {
        let n = self.links.len();
        let mut rel = vec![Matrix3::identity(); n];
        let mut rot = vec![Matrix3::identity(); n];
        let mut pos = vec![Vector3::zeros(); n];
        let mut axis = [Vector3::zeros(); 12];
        let mut origin = [Vector3::zeros(); 12];
        rot[0] = Matrix3::from_fn(|i, j| rotation[i][j]);
        pos[0] = v3(*position);
        for i in 1..n {
            let l = &self.links[i];
            let p = l.parent.unwrap_or(0);
            pos[i] = pos[p] + rot[p] * l.origin_p;
            rel[i] = match l.joint {
                Some((dof, a)) => {
                    axis[dof] = rot[p] * (l.origin_r * a);
                    origin[dof] = pos[i];
                    l.origin_r * Rotation3::from_axis_angle(&Unit::new_unchecked(a), joint_q[dof]).into_inner()
                }
                None => l.origin_r,
            };
            rot[i] = rot[p] * rel[i];
        }
        Poses { rel, rot, pos, axis, origin }
    }

    /// Adds `w` times the Jacobian of the world point `x` on link `i` to rows `row..row + 3` of
    /// `jac` (`ẋ = J [ω_b, v_b, θ̇]`).
    fn point_rows<const R: usize>(
        &self,
        ps: &Poses,
        jac: &mut SMatrix<f64, R, NDOF>,
        row: usize,
        i: usize,
        x: &Vector3<f64>,
        w: f64,
    ) {
        let (rb, pb) = (ps.rot[0], ps.pos[0]);
        // v = ω × d + R v_b with ω = R ω_b: the ω_b columns are -[d]× R.
        let ang = -(skew(&(x - pb)) * rb) * w;
        let lin = rb * w;
        for r in 0..3 {
            for c in 0..3 {
                jac[(row + r, c)] += ang[(r, c)];
                jac[(row + r, 3 + c)] += lin[(r, c)];
            }
        }
        let set = self.ancestors[i];
        for dof in 0..12 {
            if set & (1 << dof) != 0 {
                let col = ps.axis[dof].cross(&(x - ps.origin[dof])) * w;
                for r in 0..3 {
                    jac[(row + r, 6 + dof)] += col[r];
                }
            }
        }
    }

    /// What the torque law reads every physics step ([`Sim::control_terms`](crate::Sim::control_terms)): `h(q, v)`
    /// ([`KinematicModel::bias_forces`]) and the foot sphere centres' Jacobians, at the state
    /// `st` (its base pose, joint angles and generalized velocities `v`).
    pub fn control_terms(&self, st: &SimState) -> ControlTerms {
        let joint_q = st.joint_q();
        let ps = self.poses(&st.base.rotation, &st.base.position, &joint_q);
        let foot_jacobians = std::array::from_fn(|leg| {
            let (i, offset) = self.feet[leg];
            let x = ps.pos[i] + ps.rot[i] * offset;
            let mut j = Jac::zeros();
            self.point_rows(&ps, &mut j, 0, i, &x, 1.0);
            j
        });
        ControlTerms { coriolis_gravity: self.bias_forces_v(&ps, &st.v), foot_jacobians }
    }

    /// The kinematics at `s`'s configuration (base pose and joint angles; rates unused), the
    /// fields of [`Sim::kinematics`](crate::Sim::kinematics): `q`, the base pose, the CoM, the foot sphere centres and
    /// `[J_com; J_ω; J_feet]` over `[ω_b, v_b, θ̇]`.
    pub fn kinematics(&self, s: &RobotState) -> Kinematics {
        let ps = self.poses(&s.base.rotation, &s.base.position, &s.joint_q);
        let rb = ps.rot[0];
        let mut jac = TaskJacobian::zeros();
        let (rot, pos) = (&ps.rot, &ps.pos);
        let point_rows = |jac: &mut TaskJacobian, row: usize, i: usize, x: &Vector3<f64>, w: f64| {
            self.point_rows(&ps, jac, row, i, x, w);
        };
        let mut moment = Vector3::zeros();
        for (i, l) in self.links.iter().enumerate() {
            if l.mass > 0.0 {
                let c = pos[i] + rot[i] * l.com;
                moment += c * l.mass;
                point_rows(&mut jac, 0, i, &c, l.mass / self.total_mass);
            }
        }
        let com = moment / self.total_mass;
        for r in 0..3 {
            for c in 0..3 {
                jac[(3 + r, c)] = rb[(r, c)];
            }
        }
        let mut feet = [[0.0; 3]; 4];
        for (leg, &(i, offset)) in self.feet.iter().enumerate() {
            let x = pos[i] + rot[i] * offset;
            point_rows(&mut jac, 6 + 3 * leg, i, &x, 1.0);
            feet[leg] = [x.x, x.y, x.z];
        }
        let r = Rotation3::from_matrix_unchecked(rb).scaled_axis();
        let mut q = [0.0; NDOF];
        q[..3].copy_from_slice(r.as_slice());
        q[3..6].copy_from_slice(&s.base.position);
        q[6..].copy_from_slice(&s.joint_q);
        Kinematics {
            q,
            base_position: s.base.position,
            base_rotation: s.base.rotation,
            com: [com.x, com.y, com.z],
            feet,
            task_jacobian: jac,
        }
    }

    /// Coriolis, centrifugal and gravity forces `h(q, v)` at `s` (N m and N per generalized
    /// coordinate, `M v̇ + h = τ + Σ Jᵀ f`), gravity `-9.81` m/s² along z, by the recursive
    /// Newton-Euler algorithm in body frames at zero generalized acceleration, the operations of
    /// DART's `getCoriolisAndGravityForces`: per link the spatial velocity `V = (ω, v)` and bias
    /// acceleration `dV = Ad(T⁻¹) dV_parent + ad(V, S θ̇)`, the force
    /// `F = G dV - G g_b + V ×* (G V) + Σ_children Ad(T_c⁻¹)ᵀ F_c` (`g_b` gravity in the link's
    /// frame, `G` its spatial inertia), `h_θ = Sᵀ F` and the base's `h = F_base`. `s`'s base
    /// velocities are world-frame, as [`RobotState`] keeps them.
    pub fn bias_forces(&self, s: &RobotState) -> SVector<f64, NDOF> {
        let rb = Matrix3::from_fn(|i, j| s.base.rotation[i][j]);
        let (w, v) = (rb.transpose() * v3(s.base.ang_vel), rb.transpose() * v3(s.base.lin_vel));
        let mut gv = [0.0; NDOF];
        gv[..3].copy_from_slice(w.as_slice());
        gv[3..6].copy_from_slice(v.as_slice());
        gv[6..].copy_from_slice(&s.joint_dq);
        let ps = self.poses(&s.base.rotation, &s.base.position, &s.joint_q);
        self.bias_forces_v(&ps, &gv)
    }

    /// [`KinematicModel::bias_forces`] at the poses `ps`, with the generalized velocities `gv`
    /// (`[ω_b, v_b, θ̇]`, base frame).
    fn bias_forces_v(&self, ps: &Poses, gv: &[f64; NDOF]) -> SVector<f64, NDOF> {
        let n = self.links.len();
        // Per link: the relative rotation and offset from the parent, the world rotation (for
        // gravity), the body velocity (ω, v) and bias acceleration (α, a).
        let mut rel = vec![(Matrix3::identity(), Vector3::zeros()); n];
        let mut vel = vec![(Vector3::new(gv[0], gv[1], gv[2]), Vector3::new(gv[3], gv[4], gv[5])); n];
        let mut acc = vec![(Vector3::zeros(), Vector3::zeros()); n];
        for i in 1..n {
            let l = &self.links[i];
            let p = l.parent.unwrap_or(0);
            let r = ps.rel[i];
            let sq = l.joint.map_or(Vector3::zeros(), |(dof, a)| a * gv[6 + dof]);
            let rt = r.transpose();
            let (w, v) = vel[p];
            let (wi, vi) = (rt * w + sq, rt * (v + w.cross(&l.origin_p)));
            let (al, a) = acc[p];
            // ad(V_i, S θ̇) with S θ̇ = (a θ̇, 0).
            acc[i] = (rt * al + wi.cross(&sq), rt * (a + al.cross(&l.origin_p)) + vi.cross(&sq));
            vel[i] = (wi, vi);
            rel[i] = (r, l.origin_p);
        }
        let g = Vector3::new(0.0, 0.0, -9.81);
        let mut force = vec![(Vector3::zeros(), Vector3::zeros()); n];
        let mut h = SVector::<f64, NDOF>::zeros();
        for i in (0..n).rev() {
            let l = &self.links[i];
            // G (α, a) for the spatial inertia about the link origin: (I α + m c × a, m (a + α × c)).
            let gmul = |w: &Vector3<f64>, v: &Vector3<f64>| {
                (l.inertia * w + l.com.cross(v) * l.mass, (v + w.cross(&l.com)) * l.mass)
            };
            let (w, v) = vel[i];
            let (al, a) = acc[i];
            let gb = ps.rot[i].transpose() * g;
            let (na, fa) = gmul(&al, &(a - gb));
            let (nv, fv) = gmul(&w, &v);
            // V ×* (G V) = (ω × n + v × f, ω × f), plus the children's forces (added below
            // as each child finished: children come after their parent in `links`).
            let (nc, fc) = force[i];
            let (nt, ft) = (na + w.cross(&nv) + v.cross(&fv) + nc, fa + w.cross(&fv) + fc);
            if let Some(p) = l.parent {
                let (r, o) = rel[i];
                let rf = r * ft;
                force[p].0 += r * nt + o.cross(&rf);
                force[p].1 += rf;
            }
            match l.joint {
                Some((dof, axis)) => h[6 + dof] = axis.dot(&nt),
                None if i == 0 => {
                    h.fixed_rows_mut::<3>(0).copy_from(&nt);
                    h.fixed_rows_mut::<3>(3).copy_from(&ft);
                }
                None => {}
            }
        }
        h
    }

    /// `s` moved by the generalized displacement `dq` (`[ω_b, v_b, θ̇]` times one second) as
    /// DART's free joint integrates it: `R ← R exp([dω]×)`, `p ← p + R dv`, `θ ← θ + dθ`.
    pub fn integrate(s: &RobotState, dq: &[f64; NDOF]) -> RobotState {
        let rb = Matrix3::from_fn(|i, j| s.base.rotation[i][j]);
        let r = rb * Rotation3::new(Vector3::new(dq[0], dq[1], dq[2])).into_inner();
        let p = v3(s.base.position) + rb * Vector3::new(dq[3], dq[4], dq[5]);
        let mut out = *s;
        out.base.rotation = rows(&r);
        out.base.position = [p.x, p.y, p.z];
        for (q, d) in out.joint_q.iter_mut().zip(&dq[6..]) {
            *q += d;
        }
        out
    }
}
