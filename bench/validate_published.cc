// The published-data comparison (SPEC §9): residual velocity of the Spectra
// Shield scene against eq. (12) at 100-400 m/s and a bisection ballistic
// limit, for one "reading" of what the paper leaves unstated. Prints a table
// and PASS/FAIL against the targets of issue 2 (within 10 m/s or 10 % of
// eq. (12) at 120-400 m/s; ballistic limit in 85-115 m/s). A research tool
// run by hand; its output is quoted in the README.
//
//   validate_published examples/spectra_shield.json [--reading NAME]
//       [--velocities 100,120,...] [--no-limit] [--threads N]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "proto_convert/scene_convert.h"
#include "proto_convert/scene_json.h"
#include "solver/simulation.h"

namespace {

using laminate::solver::Outcome;
using laminate::solver::Scene;

// eq. (12): E_abs/E_imp = k E_imp^c, V_r = V_i sqrt(1 - E_abs/E_imp).
double PublishedResidual(double v, double mass) {
  const double e = 0.5 * mass * v * v;
  const double f = 26.637 * std::pow(e, -1.177);
  return f >= 1.0 ? 0.0 : v * std::sqrt(1.0 - f);
}

struct Reading {
  const char* name;
  const char* what;
  void (*apply)(Scene&);
};

void Literal(Scene& s) {
  s.model.bond_break_factor = 1;
  s.controls.artificial_viscosity = 0;
  for (auto& m : s.materials)
    if (m.law == laminate::solver::Law::kElastic) m.strength_pa = 0;
}
void ResinBreaks(Scene& s) {
  for (auto& m : s.materials)
    if (m.law == laminate::solver::Law::kElastic) m.strength_pa = m.elastic_modulus_pa * 13;
}

// Each lever is applied alone to the literal paper, or to the example (the
// README default) where it says so.
const Reading kReadings[] = {
    {"example", "the scene file as it is (README default: resin breaks at 1300 %, f = 2, AV 0.06)",
     [](Scene&) {}},
    {"literal", "paper as written: eq. (8) f = 1, resin never fails, no artificial viscosity",
     [](Scene& s) { Literal(s); }},
    {"literal_av", "literal + artificial viscosity 0.06", [](Scene& s) {
       Literal(s);
       s.controls.artificial_viscosity = 0.06;
     }},
    {"resin_breaks", "literal + AV + resin fails at its 1300 % elongation at break", [](Scene& s) {
       Literal(s);
       s.controls.artificial_viscosity = 0.06;
       ResinBreaks(s);
     }},
    {"bond_f2", "literal + AV + eq. (8) with f = 2", [](Scene& s) {
       Literal(s);
       s.controls.artificial_viscosity = 0.06;
       s.model.bond_break_factor = 2;
     }},
    {"example_no_av", "example without artificial viscosity",
     [](Scene& s) { s.controls.artificial_viscosity = 0; }},
    {"example_bond_both_ways", "example, bonds tested whichever way the pair separates",
     [](Scene& s) { s.model.bond_break_both_directions = true; }},
    {"example_impact_ply_contact_only", "example, the sphere touches the impact ply only",
     [](Scene& s) { s.model.sphere_contacts_impact_ply_only = true; }},
    {"example_bond_x2", "example, bond strength x2 (168 MPa)",
     [](Scene& s) { for (auto& i : s.interfaces) i.bond_strength_pa *= 2; }},
    {"example_long_stop",
     "example with the drag stop rule off (perforation_force_fraction 0): the run ends when no "
     "node has touched the sphere for 20 us",
     [](Scene& s) { s.controls.perforation_force_fraction = 0; }},
    {"example_strength_x1.25", "example, fibre strength x1.25 (9.4 GPa)", [](Scene& s) {
       s.materials[s.plies[0].fibre_material].strength_pa *= 1.25;
     }},
};

struct RunOut {
  Outcome outcome;
  double vr, eabs, first_fail_us, defl_mm, delam_mm2, resid, wall;
  long steps;
};

RunOut RunAt(const Scene& base, double v, int threads) {
  Scene s = base;
  s.projectile.velocity_m_s = v;
  laminate::solver::SimulationOptions options;
  options.threads = threads;
  auto sim = laminate::solver::Simulation::Create(s, options);
  if (!sim.ok()) {
    std::fprintf(stderr, "%s\n", std::string(sim.status().message()).c_str());
    std::exit(2);
  }
  auto r = (*sim)->Run(nullptr);
  const auto& m = r.summary;
  return {m.outcome, m.residual_velocity_m_s, m.energy_absorbed_j, m.first_failure_time_s * 1e6,
          m.deflection_at_first_failure_m * 1e3, m.delaminated_area_m2 * 1e6,
          m.max_energy_residual, m.wall_time_s, static_cast<long>(m.steps)};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENE.json [--reading NAME] [--velocities a,b,...] [--no-limit] [--threads N] [--safety F]\n", argv[0]);
    for (const auto& r : kReadings) std::fprintf(stderr, "  %-24s %s\n", r.name, r.what);
    return 2;
  }
  std::string reading = "example";
  std::vector<double> velocities = {100, 120, 150, 200, 250, 300, 400};
  bool limit = true;
  int threads = 1;
  double safety = 0;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reading") && i + 1 < argc) reading = argv[++i];
    else if (!std::strcmp(argv[i], "--no-limit")) limit = false;
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--safety") && i + 1 < argc) safety = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--velocities") && i + 1 < argc) {
      velocities.clear();
      std::stringstream ss(argv[++i]);
      for (std::string t; std::getline(ss, t, ',');) velocities.push_back(std::stod(t));
    }
  }
  std::ifstream f(argv[1]);
  std::stringstream buf;
  buf << f.rdbuf();
  auto proto = laminate::convert::SceneFromJson(buf.str(), argv[1]);
  if (!proto.ok()) { std::fprintf(stderr, "%s\n", std::string(proto.status().message()).c_str()); return 2; }
  auto scene = laminate::convert::SceneFromProto(*proto);
  if (!scene.ok()) { std::fprintf(stderr, "%s\n", std::string(scene.status().message()).c_str()); return 2; }
  const Reading* rd = nullptr;
  for (const auto& r : kReadings) if (reading == r.name) rd = &r;
  if (!rd) { std::fprintf(stderr, "unknown reading %s\n", reading.c_str()); return 2; }
  rd->apply(*scene);
  if (safety > 0) scene->controls.time_step_safety = safety;
  const double mass = scene->projectile.mass_kg;

  std::printf("reading: %s (%s); dt = %.2f x stable\n", rd->name, rd->what, scene->controls.time_step_safety);
  std::printf("| V_i m/s | V_r m/s | eq.(12) V_r | diff | E_abs J | outcome | 1st failure us | defl mm | delam mm2 | max ledger | steps | wall s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  bool pass = true;
  for (double v : velocities) {
    RunOut o = RunAt(*scene, v, threads);
    const double pub = PublishedResidual(v, mass);
    const double tol = std::max(10.0, 0.1 * pub);
    const bool checked = v >= 120;
    const bool ok = !checked || std::abs(o.vr - pub) <= tol;
    pass &= ok;
    std::printf("| %.0f | %.1f | %.1f | %+.1f%s | %.2f | %s | %.1f | %.2f | %.0f | %.2g | %ld | %.2f |\n", v, o.vr, pub,
                o.vr - pub, checked ? (ok ? "" : " FAIL") : "", o.eabs, laminate::solver::OutcomeName(o.outcome),
                o.first_fail_us, o.defl_mm, o.delam_mm2, o.resid, o.steps, o.wall);
    std::fflush(stdout);
  }
  if (limit) {
    // Bisection on "perforated" (residual > 0): bracket [lo defeated, hi perforated].
    double lo = 40, hi = 160;
    int runs = 0;
    auto perforates = [&](double v) { ++runs; RunOut o = RunAt(*scene, v, threads); return o.outcome == Outcome::kPerforated || o.vr > 0; };
    while (perforates(lo) && lo > 5) { hi = lo; lo *= 0.5; }
    while (!perforates(hi) && hi < 2000) { lo = hi; hi *= 1.5; }
    while (hi - lo > 1.0) {
      const double mid = 0.5 * (lo + hi);
      (perforates(mid) ? hi : lo) = mid;
    }
    const bool ok = hi >= 85 && hi <= 115;
    pass &= ok;
    std::printf("ballistic limit: %.1f m/s (bracket %.1f-%.1f, %d runs; eq. (12): ~96.5 m/s; target 85-115) %s\n",
                hi, lo, hi, runs, ok ? "ok" : "FAIL");
  }
  std::printf("%s\n", pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}
