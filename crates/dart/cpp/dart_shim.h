// quadgait's C++ side of the DART bridge: one opaque class, pimpl, no DART
// types in this header. Every call that can fail throws std::runtime_error,
// which cxx turns into Err on the Rust side. All vectors are in DART's DOF
// order; the Rust wrapper permutes to quadgait's layout.
#pragma once

#include <cstdint>
#include <memory>

#include "rust/cxx.h"

namespace quadgait {

struct RawState;
struct RawDynamics;
struct RawControl;
struct RawKinematics;
struct RawPositions;

class DartSim {
 public:
  DartSim(rust::Str urdf_xml, rust::Str base_uri, double timestep,
          std::uint8_t collision, double friction);
  ~DartSim();
  DartSim(const DartSim&) = delete;
  DartSim& operator=(const DartSim&) = delete;

  rust::Vec<rust::String> dof_names() const;
  rust::Vec<rust::String> body_names() const;
  std::size_t add_point(rust::Str body, rust::Slice<const double> offset);
  void set_positions(rust::Slice<const double> q);
  void set_velocities(rust::Slice<const double> dq);
  void set_base(rust::Slice<const double> rot_row_major,
                rust::Slice<const double> pos,
                rust::Slice<const double> lin_vel_world,
                rust::Slice<const double> ang_vel_world);
  void integrate_positions(rust::Slice<const double> dq);
  void set_joint_forces(rust::Slice<const double> tau);
  void set_ext_force(rust::Str body, rust::Slice<const double> force);
  void add_ground_boxes(rust::Slice<const double> boxes);
  void set_ground_height(double z);
  void apply_plant(double payload_mass, rust::Slice<const double> payload_offset,
                   double mass_scale);
  void set_joint_damping(rust::Str joint, double damping);
  void step(std::uint32_t n);
  RawState read_state(bool with_com) const;
  RawDynamics read_dynamics() const;
  rust::Vec<double> dart_mass_matrix() const;
  rust::Vec<double> dart_bias_terms() const;
  rust::Vec<double> dart_com() const;
  RawControl read_control() const;
  RawKinematics read_kinematics() const;
  RawPositions read_positions() const;
  rust::Vec<double> body_transforms() const;
  double time() const;
  double timestep() const;
  std::uint64_t physics_wall_ns() const;
  std::uint64_t physics_cpu_ns() const;
  std::uint64_t step_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::unique_ptr<DartSim> new_dart_sim(rust::Str urdf_xml, rust::Str base_uri,
                                      double timestep, std::uint8_t collision,
                                      double friction);

}  // namespace quadgait
