#!/usr/bin/python3
"""Lightest laminate that stops a threat: an Optuna search against a live
laminate-server.

The design parameter is the areal density of every ply (kg/m2, within
bounds; the ply thickness follows). Each trial runs the scene at the threat
velocity through the server and scores

    objective = total areal density                      if the sphere is stopped
              = total areal density + penalty x V_r      if it perforates

so the search is pushed to the lightest design that still stops it. A
NumericalFailure (the run ended UNSTABLE) is a failed trial (Optuna marks it
FAIL and carries on); a RetryableError (server or worker lost, after the
client's own retries) stops the search: the point was not judged.

Run with Debian's interpreter (python3-optuna, python3-grpcio,
python3-protobuf) and the generated modules on the path:

    PYTHONPATH=build/python:client/python /usr/bin/python3 examples/optuna_search.py \
        --server 127.0.0.1:50051 --scene examples/spectra_shield.json --velocity 150 --trials 20
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from typing import Any, Dict, Optional

import optuna

from laminate_client import Client, NumericalFailure

# kg/m2 per ply; the published plies are 0.073.
DEFAULT_BOUNDS = (0.03, 0.30)
# Objective penalty per m/s of residual velocity, in kg/m2.
PENALTY_PER_M_S = 0.01


def design_scene(base: Dict[str, Any], areal_density_kg_m2: float) -> Dict[str, Any]:
    scene = copy.deepcopy(base)
    for ply in scene["plies"]:
        ply["areal_density_kg_m2"] = areal_density_kg_m2
    return scene


def search(client: Client, base_scene: Dict[str, Any], velocity_m_s: float, trials: int,
           bounds=DEFAULT_BOUNDS, seed: int = 0,
           storage: Optional[str] = None) -> optuna.Study:
    """Runs `trials` trials; returns the Optuna study (best_trial, trials)."""
    plies = len(base_scene["plies"])

    def objective(trial: optuna.Trial) -> float:
        rho = trial.suggest_float("areal_density_kg_m2", bounds[0], bounds[1])
        r = client.run(design_scene(base_scene, rho), velocity_m_s=velocity_m_s,
                       labels={"optuna_trial": str(trial.number)})
        trial.set_user_attr("job_id", r.job_id)
        trial.set_user_attr("outcome", r.outcome)
        trial.set_user_attr("residual_velocity_m_s", r.residual_velocity_m_s)
        total = plies * rho
        return total + (PENALTY_PER_M_S * r.residual_velocity_m_s if r.perforated else 0.0)

    study = optuna.create_study(direction="minimize", storage=storage,
                                sampler=optuna.samplers.TPESampler(seed=seed))
    study.optimize(objective, n_trials=trials, catch=(NumericalFailure,))
    return study


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--server", default="127.0.0.1:50051")
    p.add_argument("--scene", required=True, help="scene JSON (laminate.v1.Scene)")
    p.add_argument("--velocity", type=float, required=True, help="threat velocity, m/s")
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--low", type=float, default=DEFAULT_BOUNDS[0], help="kg/m2 per ply")
    p.add_argument("--high", type=float, default=DEFAULT_BOUNDS[1], help="kg/m2 per ply")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    with open(args.scene, encoding="utf-8") as f:
        base = json.load(f)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with Client(args.server) as client:
        study = search(client, base, args.velocity, args.trials, (args.low, args.high), args.seed)
    for t in study.trials:
        print(f"trial {t.number:3d} {t.state.name:8s} areal density/ply "
              f"{t.params.get('areal_density_kg_m2', float('nan')):.4f} kg/m2  "
              f"{t.user_attrs.get('outcome', '-'):10s} V_r {t.user_attrs.get('residual_velocity_m_s', float('nan')):7.1f} m/s  "
              f"objective {t.value if t.value is not None else float('nan'):.4f}")
    best = study.best_trial
    print(f"best: {best.params['areal_density_kg_m2']:.4f} kg/m2 per ply "
          f"({best.user_attrs['outcome']}, job {best.user_attrs['job_id']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
