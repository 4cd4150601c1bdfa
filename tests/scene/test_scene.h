// Scenes for the tests: the published Spectra Shield scene built in code (so
// the rules are tested apart from the example files), and example loading.
#ifndef LAMINATE_TESTS_SCENE_TEST_SCENE_H_
#define LAMINATE_TESTS_SCENE_TEST_SCENE_H_

#include <fstream>
#include <sstream>
#include <string>

#include "laminate/v1/scene.pb.h"

namespace laminate::testing {

inline v1::Scene SpectraScene() {
  v1::Scene s;
  s.set_name("spectra shield");
  v1::Material* fibre = s.add_materials();
  fibre->set_name("spectra1000");
  fibre->set_law(v1::ZENER);
  fibre->set_k1_pa(37.6 * 8.73e9);
  fibre->set_k2_pa(16.8 * 8.73e9);
  fibre->set_mu2_pa_s(0.565 * 8.73e9);
  fibre->set_strength_pa(7.5e9);
  fibre->set_density_kg_m3(970);
  v1::Material* resin = s.add_materials();
  resin->set_name("kraton_d1107");
  resin->set_law(v1::ELASTIC);
  resin->set_elastic_modulus_pa(21.4e6);
  resin->set_density_kg_m3(920);
  for (double direction : {0.0, 90.0}) {
    v1::Ply* p = s.add_plies();
    p->set_kind(v1::UNIDIRECTIONAL);
    p->set_fibre_direction_deg(direction);
    p->set_fibre_material(0);
    p->set_resin_material(1);
    p->set_element_length_m(1e-3);
    p->set_areal_density_kg_m2(0.073);
    p->set_fibre_mass_fraction(0.75);
  }
  v1::Interface* bond = s.add_interfaces();
  bond->set_kind(v1::BONDED);
  bond->set_bond_strength_pa(84e6);
  s.mutable_target()->set_size_x_m(0.110);
  s.mutable_target()->set_size_y_m(0.120);
  s.mutable_target()->add_clamped_edges(v1::X_MIN);
  s.mutable_target()->add_clamped_edges(v1::X_MAX);
  s.set_symmetry(v1::QUARTER);
  s.mutable_projectile()->set_diameter_m(9.5e-3);
  s.mutable_projectile()->set_mass_kg(3.5e-3);
  s.mutable_projectile()->set_velocity_m_s(100);
  return s;
}

inline std::string ExamplePath(const std::string& file) {
  return std::string(LAMINATE_EXAMPLES_DIR) + "/" + file;
}

// The file's text, or "" if it cannot be read.
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace laminate::testing

#endif  // LAMINATE_TESTS_SCENE_TEST_SCENE_H_
