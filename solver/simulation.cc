// The step loop (SPEC §2): plies (element forces, free updates) -> projectile
// free flight -> sphere push-out (§5) -> bonds (§6) -> inter-ply contact (§7)
// -> failure bookkeeping -> ledger, series, snapshots, progress, stop rules.
#include "solver/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "absl/strings/str_format.h"
#include "solver/bonds.h"
#include "solver/builder.h"
#include "solver/energy_ledger.h"
#include "solver/flush_denormals.h"
#include "solver/ply_contact.h"
#include "solver/ply_update.h"
#include "solver/series_recorder.h"
#include "solver/sphere_contact.h"
#include "solver/thread_pool.h"
#include "solver/time_step.h"

namespace laminate::solver {

namespace {

using internal::Model;

const std::vector<std::string>& SeriesColumns() {
  static const std::vector<std::string> cols = {
      "time_s", "projectile_z_m", "projectile_velocity_m_s", "contact_force_n",
      "centre_deflection_m", "projectile_kinetic_j", "target_kinetic_j", "elastic_stored_j",
      "viscous_dissipated_j", "failure_released_j", "bond_merge_lost_j", "sphere_contact_lost_j",
      "ply_contact_lost_j", "artificial_viscous_j", "external_work_j", "residual_j", "failed_elements",
      "delaminated_area_m2"};
  return cols;
}

class SimulationImpl : public Simulation {
 public:
  SimulationImpl(const Scene& scene, Model model, const SimulationOptions& opt)
      : scene_(scene), m_(std::move(model)), flush_denormals_(opt.flush_denormals),
        pool_(std::max(1, opt.threads), opt.flush_denormals),
        bonds_(scene.model.bond_break_both_directions, 8) {
    // Four row blocks per thread: the threads take blocks as they come free,
    // which evens out a thread the host slows (measured: 1.71-1.81x at 2
    // threads with one block each, 1.86-1.94x with four; BENCHMARKS.md).
    updater_.Init(&m_.plies, &m_.interfaces, opt.merge_bonds_in_update,
                  scene.model.bond_break_both_directions,
                  pool_.threads() == 1 ? 1 : 4 * pool_.threads(), opt.fixed_force_stride);
    if (!opt.intact_row_kernels)
      for (internal::PlyState& p : m_.plies)
        for (internal::ElementSet* s : {&p.ex, &p.ey})
          std::fill(s->rows.intact.begin(), s->rows.intact.end(), internal::kRowWorn);
    if (opt.without_projectile) {
      m_.contact_plies.clear();
      m_.projectile.mass_kg = 0;
      m_.projectile.vz_m_s = 0;
      m_.projectile.prescribed = true;
      m_.projectile.z_m = -1e3;
    }
    contact_.Init(m_.plies, m_.contact_plies, m_.projectile.radius_m);
    if (opt.initial_velocity) {
      for (size_t k = 0; k < m_.plies.size(); ++k) {
        auto& p = m_.plies[k];
        for (int n = 0; n < p.nodes(); ++n) {
          if (p.DtOverM(n) == 0.0) continue;  // clamped
          opt.initial_velocity(static_cast<int>(k), p.x0[n], p.y0[n], &p.vx[n], &p.vy[n], &p.vz[n]);
          if (p.sym_x && n % p.nx == 0) p.vx[n] = 0;
          if (p.sym_y && n < p.nx) p.vy[n] = 0;
        }
      }
    }
    contacts_.resize(m_.interfaces.size());
    // Corrections since the last merge: this step's sphere push-out and the
    // inter-ply pushes of the step before (the lists live as long as this).
    correction_lists_.push_back(&contact_.corrections());
    for (const auto& pc : contacts_) {
      correction_lists_.push_back(&pc.applied());
      ply_push_lists_.push_back(&pc.applied());
    }
  }

  RunResult Run(Observer* observer) override;

 private:
  void TakeSnapshot(double t, RunResult& r) const;
  double FailedWeight() const;
  double DelaminatedArea() const;
  bool ScanNewFailures(double t);
  // Why the watchdog stopped the run: the residual, the step, and the ledger
  // terms that hold the spurious energy (full target).
  std::string UnstableLedgerReason(const internal::LedgerRow& row, double limit, double t,
                                   int64_t step, double dt) const;

  Scene scene_;
  Model m_;
  bool flush_denormals_;
  internal::ThreadPool pool_;
  internal::PlyUpdater updater_;
  internal::SphereContact contact_;
  internal::BondStage bonds_;
  std::vector<internal::PlyContact> contacts_;
  std::vector<const std::vector<internal::VelocityCorrection>*> correction_lists_, ply_push_lists_;
  internal::LossTotals losses_;
  // First failure.
  double first_failure_t_ = -1, first_failure_defl_ = 0, first_x_ = 0, first_y_ = 0;
};

std::string SimulationImpl::UnstableLedgerReason(const internal::LedgerRow& row, double limit,
                                                 double t, int64_t step, double dt) const {
  const double k = m_.symmetry_multiplier;
  return absl::StrFormat(
      "energy residual %.3g of the energy put in exceeds %.3g at t = %.6g s (step %d, dt = %.4g s, "
      "stable limit %.4g s; residual %.4g J, target kinetic %.4g J, stored elastic %.4g J, "
      "projectile kinetic %.4g J, energy in %.4g J)",
      row.RelativeResidual(), limit, t, step, dt, m_.stable_dt_s, k * row.residual_j,
      k * row.target_kinetic_j, k * row.elastic_j, k * row.projectile_kinetic_j,
      k * (row.initial_j + row.external_j));
}

double SimulationImpl::FailedWeight() const {
  double w = 0;
  for (const auto& p : m_.plies)
    for (const auto* s : {&p.ex, &p.ey})
      for (double v : s->rows.failed_weight) w += v;
  return w * m_.symmetry_multiplier;
}

double SimulationImpl::DelaminatedArea() const {
  double a = 0;
  for (const auto& bi : m_.interfaces)
    if (bi.has_bonds) a += bi.debonded_area_m2;
  return a * m_.symmetry_multiplier;
}

bool SimulationImpl::ScanNewFailures(double t) {
  bool any = false;
  for (auto& p : m_.plies) {
    for (auto* s : {&p.ex, &p.ey}) {
      if (!s->can_fail) continue;
      for (int j = 0; j < s->nj; ++j) {
        if (s->rows.new_failures[j] == 0) continue;
        s->rows.new_failures[j] = 0;
        s->rows.released_new_j[j] = 0;
        any = true;
        if (first_failure_t_ >= 0) continue;
        first_failure_t_ = t;
        first_failure_defl_ = m_.plies[0].z[m_.centre_node];
        for (int i = 0; i < s->ni; ++i) {
          if (s->factor[j * s->ni + i] != 0.0) continue;
          const int a = j * p.nx + i;
          const int b = s->along_x ? a + 1 : a + p.nx;
          first_x_ = 0.5 * (p.x0[a] + p.x0[b]);
          first_y_ = 0.5 * (p.y0[a] + p.y0[b]);
          break;
        }
      }
    }
  }
  return any;
}

void SimulationImpl::TakeSnapshot(double t, RunResult& r) const {
  Snapshot s;
  s.time_s = t;
  for (size_t k = 0; k < m_.plies.size(); ++k) {
    const auto& p = m_.plies[k];
    PlySnapshot ps;
    ps.nx = p.nx, ps.ny = p.ny;
    ps.x_m = p.x0, ps.y_m = p.y0;
    ps.ux_m.resize(p.nodes()), ps.uy_m.resize(p.nodes()), ps.uz_m = p.z;
    for (int n = 0; n < p.nodes(); ++n) {
      ps.ux_m[n] = p.x[n] - p.x0[n];
      ps.uy_m[n] = p.y[n] - p.y0[n];
    }
    if (k < m_.interfaces.size() && m_.interfaces[k].has_bonds) {
      const auto& b = m_.interfaces[k].bonded;
      ps.bonded.resize(b.size());
      for (size_t n = 0; n < b.size(); ++n) ps.bonded[n] = b[n] != 0.0;
    }
    s.plies.push_back(std::move(ps));
  }
  r.snapshots.push_back(std::move(s));
}

RunResult SimulationImpl::Run(Observer* observer) {
  const auto wall0 = std::chrono::steady_clock::now();
  const internal::ScopedFlushDenormals flush(flush_denormals_);
  RunResult result;
  Summary& sum = result.summary;
  const Controls& ctl = scene_.controls;
  const double dt = m_.dt_s;
  const double mult = m_.symmetry_multiplier;
  auto& proj = m_.projectile;
  const double v0 = proj.vz_m_s;
  const double k0 = 0.5 * proj.mass_kg * v0 * v0;
  losses_.projectile_initial_j = k0;
  std::vector<double> kinetic_rows;
  losses_.initial_kinetic_j = k0 + internal::TargetKinetic(m_.plies, &pool_, &kinetic_rows);

  // Ledger samples: every `stride` steps; energy on that step and the next
  // (stored energy is averaged over t_n, t_n+1 around the half-step kinetic).
  const int rows = std::max(2, ctl.series_rows);
  const int64_t stride0 = std::max<int64_t>(1, std::min<int64_t>(m_.max_steps / rows, 50));
  internal::SeriesRecorder recorder(SeriesColumns(), rows, stride0);
  internal::LedgerSampler sampler;
  std::vector<double> row(SeriesColumns().size());

  std::vector<double> snap_times = ctl.snapshot_times_s;
  std::sort(snap_times.begin(), snap_times.end());
  size_t next_snap = 0;
  const double progress_dt = ctl.progress_interval_s > 0 ? ctl.progress_interval_s
                                                         : 0.01 * m_.end_time_s;
  double next_progress = progress_dt;
  const int64_t quiet_steps = std::max<int64_t>(1, std::llround(ctl.perforation_quiet_time_s / dt));
  const int64_t settle_steps = std::max<int64_t>(1, std::llround(ctl.settle_window_s / dt));
  int64_t last_touch = 0;
  // The drag rule (Controls::perforation_force_fraction): the contact impulse
  // in blocks of a quarter of the quiet time, the largest block mean so far,
  // and how many blocks in a row stayed below the fraction of it.
  const int64_t block_steps = std::max<int64_t>(1, (quiet_steps + 3) / 4);
  double block_impulse = 0, peak_block_impulse = 0;
  int64_t low_blocks = 0;
  int64_t next_settle_check = settle_steps;
  double settle_v = v0;
  double impulse_acc = 0, impulse_t0 = 0;
  double max_defl = 0, max_resid = 0;
  internal::LedgerRow last;
  Outcome outcome = Outcome::kTimeLimit;
  std::string reason = absl::StrFormat("end time %.6g s reached", m_.end_time_s);
  int64_t step = 0;
  bool stop = false;
  auto last_report = wall0;

  // The kinematic columns of a row are taken at the row's time: a sampled
  // row's ledger completes one step later (Finish), when the state has moved on.
  struct Kinematics {
    double z_m, vz_m_s, centre_z_m;
  };
  auto kinematics_now = [&] { return Kinematics{proj.z_m, proj.vz_m_s, m_.plies[0].z[m_.centre_node]}; };
  Kinematics sampled{};
  auto record = [&](const internal::LedgerRow& L, double t, const Kinematics& kin) {
    row = {t,
           kin.z_m,
           kin.vz_m_s,
           mult * impulse_acc / std::max(t - impulse_t0, dt),
           kin.centre_z_m,
           mult * L.projectile_kinetic_j,
           mult * L.target_kinetic_j,
           mult * L.elastic_j,
           mult * L.viscous_j,
           mult * L.released_j,
           mult * L.merge_j,
           mult * L.sphere_j,
           mult * L.ply_contact_j,
           mult * L.artificial_j,
           mult * L.external_j,
           mult * L.residual_j,
           FailedWeight(),
           DelaminatedArea()};
    impulse_acc = 0, impulse_t0 = t;
  };

  for (step = 0; step < m_.max_steps && !stop; ++step) {
    const double t1 = (step + 1) * dt;  // time after this step
    const bool sample = step % recorder.stride() == 0;
    const bool energy = sample || sampler.pending();
    contact_.BeforeStep(m_.plies, proj, dt, first_failure_t_ >= 0);
    for (size_t k = 0; k < m_.interfaces.size(); ++k)
      if (!m_.interfaces[k].debonded_nodes.empty()) contacts_[k].BeforeStep(m_.plies, m_.interfaces[k]);
    // Pairs the sphere's search window or last step's inter-ply pushes may
    // have touched when the merge is due are merged after the push-out.
    for (size_t k = 0; k < m_.interfaces.size(); ++k)
      if (m_.interfaces[k].has_bonds)
        bonds_.Defer(m_.plies, m_.interfaces[k], contact_.windows(), ply_push_lists_,
                     k > 0 ? &m_.interfaces[k - 1] : nullptr);
    // 1. Plies: element forces at t, free updates to t + dt; the bonded pairs
    // of a fused interface are merged row by row as they move.
    updater_.Step(pool_, dt, energy);
    if (energy) sampler.OnForces(internal::SumForceTallies(m_.plies));  // at t
    // 2. Projectile free flight, 3. sphere push-out.
    proj.z_m += proj.vz_m_s * dt;
    const auto c = contact_.Apply(m_.plies, proj, dt);
    losses_.sphere_j += c.lost_j;
    losses_.external_j += c.external_work_j;
    impulse_acc += c.impulse_n_s;
    if (c.touching > 0) last_touch = step;
    block_impulse += std::abs(c.impulse_n_s);
    // 4. Bonds (the deferred pairs, see bonds.h), then 5. inter-ply contact.
    for (auto& bi : m_.interfaces)
      if (bi.has_bonds) bonds_.Apply(pool_, m_.plies, bi, correction_lists_);
    for (size_t k = 0; k < m_.interfaces.size(); ++k) {
      auto& bi = m_.interfaces[k];
      if (bi.debonded_nodes.empty()) continue;
      const auto pc = contacts_[k].Apply(m_.plies, bi, dt, contact_);
      losses_.ply_contact_j += pc.lost_j;
      if (pc.sphere_momentum_n_s != 0.0) {
        // Pushes against a node the sphere holds: the sphere's reaction.
        const auto r = internal::ReactOnProjectile(proj, pc.sphere_momentum_n_s, dt);
        losses_.ply_contact_j += r.lost_j;
        losses_.external_j += r.external_work_j;
        impulse_acc += r.impulse_n_s;
        block_impulse += std::abs(r.impulse_n_s);
      }
    }
    // 6. Failures flagged by this step's element pass.
    ScanNewFailures(step * dt);

    // Ledger, series, stop rules.
    if (sampler.pending()) {
      last = sampler.Finish();
      max_resid = std::max(max_resid, last.RelativeResidual());
      record(last, sampler.time_s(), sampled);
      recorder.Add(row);
      if (!last.Finite()) {
        outcome = Outcome::kUnstable;
        reason = absl::StrFormat("non-finite %s at t = %.6g s (step %d, dt = %.4g s)",
                                 last.FirstNonFinite(), sampler.time_s(), step, dt);
        stop = true;
      } else if (last.RelativeResidual() > ctl.max_energy_residual) {
        outcome = Outcome::kUnstable;
        reason = UnstableLedgerReason(last, ctl.max_energy_residual, sampler.time_s(), step, dt);
        stop = true;
      }
    }
    // Kinetic at t + dt/2 and the losses so far; stored energy completes next step.
    if (sample && !stop) {
      sampler.Begin(pool_, m_.plies, m_.interfaces, proj, losses_, t1);
      sampled = kinematics_now();
    }

    if (!std::isfinite(proj.vz_m_s) || !std::isfinite(proj.z_m)) {
      outcome = Outcome::kUnstable;
      reason = absl::StrFormat("non-finite projectile velocity at step %d (dt = %.4g s)", step, dt);
      stop = true;
    }
    max_defl = std::max(max_defl, m_.plies[0].z[m_.centre_node]);
    if (!stop && !proj.prescribed && proj.vz_m_s <= 0.0) {
      outcome = Outcome::kDefeated;
      reason = absl::StrFormat("projectile velocity changed sign at t = %.6g s", t1);
      stop = true;
    }
    const double failed = (first_failure_t_ >= 0) ? 1.0 : 0.0;
    if (!stop && failed > 0 && step - last_touch >= quiet_steps) {
      outcome = Outcome::kPerforated;
      reason = absl::StrFormat("perforated: no node touched the projectile for %.3g s", quiet_steps * dt);
      stop = true;
    }
    if ((step + 1) % block_steps == 0) {
      peak_block_impulse = std::max(peak_block_impulse, block_impulse);
      const bool low = block_impulse < ctl.perforation_force_fraction * peak_block_impulse;
      low_blocks = low ? low_blocks + 1 : 0;
      block_impulse = 0;
      if (!stop && failed > 0 && low_blocks * block_steps >= quiet_steps &&
          proj.z_m > m_.projectile.radius_m) {
        outcome = Outcome::kPerforated;
        reason = absl::StrFormat(
            "perforated: contact force below %.3g of its peak for %.3g s (only loose material "
            "dragged)",
            ctl.perforation_force_fraction, low_blocks * block_steps * dt);
        stop = true;
      }
    }
    if (!stop && step + 1 >= next_settle_check) {
      if (failed > 0 && std::abs(proj.vz_m_s - settle_v) < ctl.settle_tolerance_m_s &&
          proj.z_m > m_.projectile.radius_m) {
        outcome = Outcome::kPerforated;
        reason = absl::StrFormat(
            "perforated: speed changed %.3g m/s over the last %.3g s (settled below %.3g m/s)",
            std::abs(proj.vz_m_s - settle_v), settle_steps * dt, ctl.settle_tolerance_m_s);
        stop = true;
      }
      settle_v = proj.vz_m_s;
      next_settle_check += settle_steps;
    }
    while (next_snap < snap_times.size() && snap_times[next_snap] <= t1) {
      TakeSnapshot(t1, result);
      ++next_snap;
    }
    // Progress every progress interval of simulated time, and at least every
    // quarter second of wall time (checked every 64 steps), so that a cancel
    // or Ctrl-C is seen promptly also in slow runs. Observers only read: the
    // physics does not depend on when they are called.
    bool report = observer && t1 >= next_progress;
    if (observer && !report && (step & 63) == 63) {
      const auto now = std::chrono::steady_clock::now();
      report = now - last_report >= std::chrono::milliseconds(250);
    }
    if (report) {
      last_report = std::chrono::steady_clock::now();
      while (next_progress <= t1) next_progress += progress_dt;
      ProgressFrame f;
      f.time_s = t1;
      f.end_time_s = m_.end_time_s;
      f.fraction_done = std::min(1.0, t1 / m_.end_time_s);
      f.step = step + 1;
      f.projectile_velocity_m_s = proj.vz_m_s;
      f.energy_residual = last.RelativeResidual();
      f.failed_elements = FailedWeight();
      f.delaminated_area_m2 = DelaminatedArea();
      if (observer->OnProgress(f) == ObserverAction::kStop && !stop) {
        outcome = Outcome::kCancelled;
        reason = absl::StrFormat("cancelled at t = %.6g s", t1);
        stop = true;
      }
    }
  }
  // The final state, as the last series row, with its ledger evaluated
  // directly (kinetic at the last half step, stored energy at t_end).
  const double t_end = step * dt;
  internal::LedgerRow fin =
      internal::LedgerSampler::Direct(pool_, m_.plies, m_.interfaces, proj, losses_, dt);
  record(fin, t_end, kinematics_now());
  TimeSeries series = std::move(recorder).Finish();
  series.values.insert(series.values.end(), row.begin(), row.end());
  result.series = std::move(series);
  max_resid = std::max(max_resid, fin.RelativeResidual());
  // The final state is checked like every sample: a run whose last rows blew
  // up between two samples must not end as if it had succeeded.
  if (outcome != Outcome::kUnstable && outcome != Outcome::kCancelled) {
    if (!fin.Finite()) {
      outcome = Outcome::kUnstable;
      reason = absl::StrFormat("non-finite %s at the end, t = %.6g s (step %d, dt = %.4g s)",
                               fin.FirstNonFinite(), t_end, step, dt);
    } else if (fin.RelativeResidual() > ctl.max_energy_residual) {
      outcome = Outcome::kUnstable;
      reason = UnstableLedgerReason(fin, ctl.max_energy_residual, t_end, step, dt);
    }
  }

  sum.outcome = outcome;
  sum.stop_reason = reason;
  sum.impact_velocity_m_s = v0;
  const double vr = proj.vz_m_s;
  sum.residual_velocity_m_s = std::isfinite(vr) ? std::max(0.0, vr) : vr;
  sum.energy_absorbed_j = proj.prescribed ? mult * losses_.external_j
                                          : mult * (k0 - 0.5 * proj.mass_kg * vr * vr);
  sum.first_failure_time_s = first_failure_t_;
  sum.deflection_at_first_failure_m = first_failure_defl_;
  sum.first_failure_x_m = first_x_;
  sum.first_failure_y_m = first_y_;
  sum.delaminated_area_m2 = DelaminatedArea();
  sum.failed_elements = FailedWeight();
  sum.time_step_s = dt;
  sum.stable_time_step_s = m_.stable_dt_s;
  sum.steps = step;
  sum.nodes = m_.nodes;
  sum.elements = m_.elements;
  sum.end_time_s = t_end;
  sum.max_deflection_m = max_defl;
  sum.ledger = fin.ToLedger(mult);
  sum.energy_residual = fin.RelativeResidual();
  sum.max_energy_residual = max_resid;
  sum.modules = m_.modules;
  sum.threads = pool_.threads();
  sum.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Simulation>> Simulation::Create(const Scene& scene,
                                                               const SimulationOptions& options) {
  auto model = internal::BuildModel(scene);
  if (!model.ok()) return model.status();
  return std::unique_ptr<Simulation>(new SimulationImpl(scene, std::move(*model), options));
}

}  // namespace laminate::solver
