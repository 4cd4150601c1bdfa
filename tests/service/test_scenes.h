// Small scenes shared by the service tests and bench/service_bench: a
// 20 x 20 mm elastic woven ply, quarter model, clamped all round, struck at
// `velocity_m_s` for `end_time_s` (milliseconds of solver work at 20 us).
#ifndef LAMINATE_TESTS_SERVICE_TEST_SCENES_H_
#define LAMINATE_TESTS_SERVICE_TEST_SCENES_H_

#include "laminate/v1/scene.pb.h"

namespace laminate::testing {

inline laminate::v1::Scene SmallScene(double velocity_m_s = 100, double end_time_s = 20e-6) {
  namespace v1 = laminate::v1;
  v1::Scene s;
  s.set_name("service-test small");
  v1::Material* m = s.add_materials();
  m->set_name("yarn");
  m->set_law(v1::ELASTIC);
  m->set_elastic_modulus_pa(74e9);
  m->set_strength_pa(0);
  m->set_density_kg_m3(1440);
  v1::Ply* p = s.add_plies();
  p->set_kind(v1::WOVEN);
  p->set_fibre_material(0);
  p->set_element_length_m(1e-3);
  p->set_areal_density_kg_m2(0.2);
  p->set_fibre_mass_fraction(1.0);
  s.mutable_target()->set_size_x_m(0.02);
  s.mutable_target()->set_size_y_m(0.02);
  for (v1::Edge e : {v1::X_MIN, v1::X_MAX, v1::Y_MIN, v1::Y_MAX}) s.mutable_target()->add_clamped_edges(e);
  s.set_symmetry(v1::QUARTER);
  s.mutable_projectile()->set_diameter_m(5e-3);
  s.mutable_projectile()->set_mass_kg(3.5e-3);
  s.mutable_projectile()->set_velocity_m_s(velocity_m_s);
  s.mutable_controls()->set_end_time_s(end_time_s);
  return s;
}

// A run of seconds (cancel, kill and restart tests): a 60 x 60 mm target
// pushed slowly by a prescribed-velocity sphere, ~6 ms of simulated time per
// second of solver work. The tests are about the service, not the physics: a
// safe step and no stop on the energy ledger. `name` keeps the scenes of
// different test programs apart (it is part of the result-cache key).
inline laminate::v1::Scene LongScene(double end_time_s, const char* name = "service-test long") {
  laminate::v1::Scene s = SmallScene(0.1, end_time_s);
  s.set_name(name);
  s.mutable_target()->set_size_x_m(0.06);
  s.mutable_target()->set_size_y_m(0.06);
  s.mutable_projectile()->set_prescribed_velocity(true);
  s.mutable_controls()->set_progress_interval_s(end_time_s / 200);
  s.mutable_controls()->set_time_step_safety(0.5);
  s.mutable_controls()->set_max_energy_residual(1e30);
  return s;
}

}  // namespace laminate::testing

#endif  // LAMINATE_TESTS_SERVICE_TEST_SCENES_H_
