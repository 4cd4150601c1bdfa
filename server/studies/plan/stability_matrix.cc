#include "server/studies/plan/stability_matrix.h"

#include <set>

#include "absl/strings/str_format.h"

namespace laminate::studies {
namespace {

v1::StabilityCase Case(const char* name, const char* description, v1::StabilityExpectation e) {
  v1::StabilityCase c;
  c.set_name(name);
  c.set_description(description);
  c.set_expected(e);
  return c;
}

void Scale(v1::StabilityCase* c, const std::string& path, double factor) {
  v1::FieldSetting* s = c->add_settings();
  s->set_path(path);
  s->set_value(factor);
  s->set_relative(true);
}

void Set(v1::StabilityCase* c, const std::string& path, double value) {
  v1::FieldSetting* s = c->add_settings();
  s->set_path(path);
  s->set_value(value);
}

// Every modulus of material i scaled by f (Zener: K1, K2 and mu2, so the
// relaxation time is kept; elastic: E).
void ScaleMaterial(v1::StabilityCase* c, const v1::Scene& scene, int i, double f) {
  const std::string m = absl::StrFormat("materials[%d].", i);
  if (scene.materials(i).law() == v1::ZENER) {
    Scale(c, m + "k1_pa", f);
    Scale(c, m + "k2_pa", f);
    Scale(c, m + "mu2_pa_s", f);
  } else {
    Scale(c, m + "elastic_modulus_pa", f);
  }
}

}  // namespace

std::vector<v1::StabilityCase> DefaultStabilityMatrix(const v1::Scene& scene) {
  std::set<int> fibres, resins;
  for (const v1::Ply& p : scene.plies()) {
    fibres.insert(static_cast<int>(p.fibre_material()));
    if (p.kind() == v1::UNIDIRECTIONAL) resins.insert(static_cast<int>(p.resin_material()));
  }
  for (int f : fibres) resins.erase(f);
  bool any_zener = false;
  for (const v1::Material& m : scene.materials()) any_zener |= m.law() == v1::ZENER;
  std::vector<v1::StabilityCase> out;

  for (double r : {1e-3, 1e-6}) {
    v1::StabilityCase c = Case(r == 1e-3 ? "dashpot_tau_1e-3_dt" : "dashpot_tau_1e-6_dt",
                               "Zener relaxation time mu2/K2 far below the step (backward Euler "
                               "is unconditionally stable)",
                               v1::EXPECT_STABLE);
    if (any_zener) {
      c.set_relaxation_time_over_step(r);
    } else {
      c.set_not_applicable("no Zener material in the scene");
    }
    out.push_back(c);
  }
  {
    v1::StabilityCase c = Case("instantaneous_modulus_x100",
                               "fibre instantaneous modulus (Zener K1, or E) x 100: the stable "
                               "step shrinks 10x and the run follows it",
                               v1::EXPECT_STABLE);
    for (int f : fibres) {
      const std::string m = absl::StrFormat("materials[%d].", f);
      Scale(&c, m + (scene.materials(f).law() == v1::ZENER ? "k1_pa" : "elastic_modulus_pa"), 100);
    }
    out.push_back(c);
  }
  for (double f : {1e3, 1e-3}) {
    v1::StabilityCase c = Case(f > 1 ? "resin_x1e3" : "resin_x1e-3",
                               f > 1 ? "every resin modulus x 1000 (stiffer than the fibre)"
                                     : "every resin modulus x 0.001 (nearly void)",
                               v1::EXPECT_STABLE);
    for (int r : resins) ScaleMaterial(&c, scene, r, f);
    if (resins.empty()) c.set_not_applicable("no resin in the scene");
    out.push_back(c);
  }
  for (double v : {1000.0, 2000.0, 5000.0}) {
    v1::StabilityCase c = Case(v == 1000 ? "impact_1000_m_s" : v == 2000 ? "impact_2000_m_s" : "impact_5000_m_s",
                               "impact far above the ballistic limit", v1::EXPECT_STABLE);
    Set(&c, "projectile.velocity_m_s", v);
    out.push_back(c);
  }
  {
    v1::StabilityCase c = Case("elements_0.25_mm", "0.25 mm elements (target and areal density kept)",
                               v1::EXPECT_STABLE);
    for (int p = 0; p < scene.plies_size(); ++p) Set(&c, absl::StrFormat("plies[%d].element_length_m", p), 0.25e-3);
    out.push_back(c);
  }
  for (double ratio : {1.0, 1000.0}) {
    v1::StabilityCase c = Case(ratio == 1 ? "mass_ratio_1" : "mass_ratio_1000",
                               "projectile mass / target mass", v1::EXPECT_STABLE);
    c.set_projectile_to_target_mass_ratio(ratio);
    out.push_back(c);
  }
  struct StepCase {
    const char* name;
    double factor;
    v1::StabilityExpectation e;
    bool refuse;
    const char* description;
  };
  for (const StepCase& s : {
           StepCase{"step_0.5_limit", 0.5, v1::EXPECT_STABLE, false, "user step 0.5 x the stable limit"},
           StepCase{"step_1.0_limit", 1.0, v1::EXPECT_STABLE_OR_CAUGHT, false,
                    "user step at the stable limit: a clean run or a caught blow-up"},
           StepCase{"step_1.1_limit", 1.1, v1::EXPECT_STABLE_OR_CAUGHT, false,
                    "user step 1.1 x the limit (allow_unstable_step): a clean run or a caught "
                    "blow-up, never a wrong SUCCEEDED"},
           StepCase{"step_2_limit", 2.0, v1::EXPECT_UNSTABLE, false,
                    "user step 2 x the limit (allow_unstable_step): must end UNSTABLE"},
           StepCase{"step_1.1_limit_refused", 1.1, v1::EXPECT_REJECTED, true,
                    "user step 1.1 x the limit without allow_unstable_step: refused at submission"},
       }) {
    v1::StabilityCase c = Case(s.name, s.description, s.e);
    c.set_step_factor_of_stable_limit(s.factor);
    c.set_refuse_unsafe_step(s.refuse);
    out.push_back(c);
  }
  return out;
}

}  // namespace laminate::studies
