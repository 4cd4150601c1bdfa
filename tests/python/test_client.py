"""The Python client (client/python/laminate_client) against a real
laminate-server on loopback with a temporary SQLite database: submit, wait,
result and series equal the server's own REST answers; the three failure
kinds; a ballistic limit as a study and by client bisection; a 3-trial
Optuna search (examples/optuna_search.py)."""

import csv
import io
import json
import os
import subprocess
import tempfile
import time
import unittest
import urllib.request

import grpc

import optuna_search
from laminate_client import Client, InvalidRequest, NumericalFailure, RetryableError

# The published laminate (SPEC §3) on a 40 x 40 mm target: ~0.1 s a run.
SCENE = {
    "name": "python client",
    "materials": [
        {"name": "spectra1000", "law": "ZENER", "k1_pa": 328248000000, "k2_pa": 146664000000,
         "mu2_pa_s": 4932450000, "strength_pa": 7.5e9, "density_kg_m3": 970},
        {"name": "kraton_d1107", "law": "ELASTIC", "elastic_modulus_pa": 21.4e6,
         "strength_pa": 278.2e6, "density_kg_m3": 920}],
    "plies": [
        {"kind": "UNIDIRECTIONAL", "fibre_direction_deg": 0, "fibre_material": 0, "resin_material": 1,
         "element_length_m": 1e-3, "areal_density_kg_m2": 0.073, "fibre_mass_fraction": 0.75},
        {"kind": "UNIDIRECTIONAL", "fibre_direction_deg": 90, "fibre_material": 0, "resin_material": 1,
         "element_length_m": 1e-3, "areal_density_kg_m2": 0.073, "fibre_mass_fraction": 0.75}],
    "interfaces": [{"kind": "BONDED", "bond_strength_pa": 84e6}],
    "target": {"size_x_m": 0.04, "size_y_m": 0.04, "clamped_edges": ["X_MIN", "X_MAX", "Y_MIN", "Y_MAX"]},
    "symmetry": "QUARTER",
    "projectile": {"diameter_m": 9.5e-3, "mass_kg": 3.5e-3, "velocity_m_s": 300},
    "model": {"bond_break_factor": 2},
}


# An elastic woven sheet pushed at 1 m/s for 15 ms: runs for seconds, so
# that its worker can be killed mid-run.
LONG_SCENE = {
    "name": "python client long",
    "materials": [{"name": "yarn", "law": "ELASTIC", "elastic_modulus_pa": 74e9, "density_kg_m3": 1440}],
    "plies": [{"kind": "WOVEN", "fibre_material": 0, "element_length_m": 1e-3,
               "areal_density_kg_m2": 0.2, "fibre_mass_fraction": 1.0}],
    "target": {"size_x_m": 0.06, "size_y_m": 0.06,
               "clamped_edges": ["X_MIN", "X_MAX", "Y_MIN", "Y_MAX"]},
    "symmetry": "QUARTER",
    "projectile": {"diameter_m": 5e-3, "mass_kg": 3.5e-3, "velocity_m_s": 1,
                   "prescribed_velocity": True},
    "controls": {"end_time_s": 15e-3, "max_energy_residual": 1e30},
}


class Server:
    """laminate-server on 127.0.0.1 (ports chosen by the kernel), temp DB."""

    def __init__(self, extra_args=(), workers=2):
        self.dir = tempfile.TemporaryDirectory(prefix="laminate-py-")
        self.log = open(os.path.join(self.dir.name, "server.log"), "w")
        self.proc = subprocess.Popen(
            [os.environ["LAMINATE_SERVER_PATH"], "--db", os.path.join(self.dir.name, "l.db"),
             "--grpc", "127.0.0.1:0", "--http", "127.0.0.1:0", "--workers", str(workers),
             "--worker-path", os.environ["LAMINATE_WORKER_PATH"], *extra_args],
            stdout=subprocess.PIPE, stderr=self.log, text=True)
        self.grpc = self.http = None
        deadline = time.monotonic() + 20
        while (self.grpc is None or self.http is None) and time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            if line.startswith("grpc listening on "):
                self.grpc = line.split()[-1]
            if line.startswith("http listening on "):
                self.http = line.split()[-1]
        if self.grpc is None or self.http is None:
            self.stop()
            raise RuntimeError("laminate-server did not start")

    def rest(self, path, accept="application/json"):
        req = urllib.request.Request(f"http://{self.http}{path}", headers={"Accept": accept})
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.read().decode()

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()
        self.dir.cleanup()


class ClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server()
        cls.client = Client(cls.server.grpc, retries=3, backoff_s=0.05)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.stop()

    def test_run_equals_the_servers_own_result_and_series(self):
        job_id = self.client.submit(SCENE, velocity_m_s=400, labels={"suite": "python"})
        job = self.client.wait(job_id, timeout_s=120)
        self.assertEqual(job.state, job.SUCCEEDED)
        r = self.client.result(job_id)
        rest = json.loads(self.server.rest(f"/v1/jobs/{job_id}/result"))["summary"]
        self.assertEqual(r.outcome, rest["outcome"])
        self.assertEqual(r.impact_velocity_m_s, 400.0)
        self.assertEqual(r.residual_velocity_m_s, rest["residual_velocity_m_s"])
        self.assertEqual(r.energy_absorbed_j, rest["energy_absorbed_j"])
        self.assertEqual(r.energy_residual, rest["energy_residual"])
        self.assertEqual(r.perforated, rest["outcome"] == "PERFORATED")
        self.assertTrue(r.perforated)
        self.assertLess(r.residual_velocity_m_s, 400.0)
        # Series: the same numbers as the REST CSV, column by column.
        cols = ["projectile_velocity_m_s", "residual_j"]
        s = self.client.series(job_id, cols)
        rows = list(csv.reader(io.StringIO(self.server.rest(
            f"/v1/jobs/{job_id}/timeseries?columns={','.join(cols)}", "text/csv"))))
        self.assertEqual(rows[0], ["time_s"] + cols)
        self.assertEqual(len(s["time_s"]), len(rows) - 1)
        for i, c in enumerate(["time_s"] + cols):
            self.assertEqual(s[c], [float(row[i]) for row in rows[1:]], c)
        self.assertAlmostEqual(s["projectile_velocity_m_s"][-1], r.residual_velocity_m_s, places=9)

    def test_unstable_run_is_a_numerical_failure(self):
        scene = json.loads(json.dumps(SCENE))
        scene["controls"] = {"time_step_safety": 2.0, "allow_unstable_step": True}
        with self.assertRaises(NumericalFailure) as e:
            self.client.run(scene)
        self.assertEqual(e.exception.outcome, "UNSTABLE")
        self.assertIn("dt = ", e.exception.reason)
        self.assertIn("energy residual", e.exception.reason)

    def test_refused_scene_is_an_invalid_request_naming_the_field(self):
        scene = json.loads(json.dumps(SCENE))
        scene["materials"][0]["strength_normal_cov"] = 0.9
        with self.assertRaises(InvalidRequest) as e:
            self.client.submit(scene)
        self.assertEqual(e.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("materials[0].strength_normal_cov", str(e.exception))

    def test_no_server_is_retryable_after_the_retries(self):
        with socket_closed_port() as port:
            c = Client(f"127.0.0.1:{port}", retries=2, backoff_s=0.01, rpc_timeout_s=2)
            t0 = time.monotonic()
            with self.assertRaises(RetryableError) as e:
                c.submit(SCENE)
            c.close()
        self.assertEqual(e.exception.code, grpc.StatusCode.UNAVAILABLE)
        self.assertEqual(e.exception.attempts, 3)
        self.assertLess(time.monotonic() - t0, 30)

    def test_ballistic_limit_as_a_study_and_by_bisection(self):
        study = self.client.ballistic_limit(SCENE, 50, 400, tolerance_m_s=4.0, max_runs=30,
                                            timeout_s=240)
        self.assertEqual(study.method, "study")
        self.assertTrue(study.converged)
        self.assertLessEqual(study.high_m_s - study.low_m_s, 4.0)
        bis = self.client.ballistic_limit(SCENE, 50, 400, tolerance_m_s=4.0, max_runs=30,
                                          use_study=False, timeout_s=240)
        self.assertEqual(bis.method, "client bisection")
        self.assertTrue(bis.converged)
        self.assertLessEqual(bis.high_m_s - bis.low_m_s, 4.0)
        # The two brackets hold the same limit (they overlap), and the
        # bracket's ends do what they claim.
        self.assertLess(max(study.low_m_s, bis.low_m_s), min(study.high_m_s, bis.high_m_s))
        self.assertFalse(self.client.run(SCENE, velocity_m_s=bis.low_m_s).perforated)
        self.assertTrue(self.client.run(SCENE, velocity_m_s=bis.high_m_s).perforated)
        print(f"\n[python] ballistic limit: study [{study.low_m_s:.2f}, {study.high_m_s:.2f}] in "
              f"{study.runs} runs; bisection [{bis.low_m_s:.2f}, {bis.high_m_s:.2f}] in {bis.runs} runs")

    def test_optuna_search_three_trials(self):
        import optuna
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study = optuna_search.search(self.client, SCENE, 300.0, trials=3, bounds=(0.05, 0.3), seed=1)
        self.assertEqual(len(study.trials), 3)
        for t in study.trials:
            self.assertEqual(t.state, optuna.trial.TrialState.COMPLETE)
            rho = t.params["areal_density_kg_m2"]
            self.assertGreaterEqual(rho, 0.05)
            self.assertLessEqual(rho, 0.3)
            # The objective is what the server's result says.
            r = self.client.result(t.user_attrs["job_id"])
            expected = 2 * rho + (optuna_search.PENALTY_PER_M_S * r.residual_velocity_m_s
                                  if r.perforated else 0.0)
            self.assertAlmostEqual(t.value, expected, places=12)
        self.assertEqual(study.best_value, min(t.value for t in study.trials))


class WorkerLostTest(unittest.TestCase):
    """A worker killed mid-run with no attempt left: the job FAILS as
    INFRASTRUCTURE, which the client reports as RetryableError."""

    def test_lost_worker_is_retryable(self):
        server = Server(["--max-attempts", "1", "--lease-seconds", "2"], workers=1)
        try:
            client = Client(server.grpc, retries=2, backoff_s=0.05)
            job_id = client.submit(LONG_SCENE)
            # The RUNNING state change says "attempt 1 on worker HOST:PID:RANDOM".
            from laminate.v1 import jobs_pb2, jobs_pb2_grpc
            channel = grpc.insecure_channel(server.grpc)
            stub = jobs_pb2_grpc.JobServiceStub(channel)
            worker = ""
            for event in stub.WatchJob(jobs_pb2.WatchJobRequest(id=job_id), timeout=60):
                if event.WhichOneof("kind") == "state_change" and "on worker " in event.state_change.message:
                    worker = event.state_change.message.split("on worker ")[-1]
                    break
            channel.close()
            self.assertTrue(worker, "the job never ran")
            pid = int(worker.split(":")[-2])
            os.kill(pid, 9)
            job = client.wait(job_id, timeout_s=60)
            self.assertEqual(job.state, job.FAILED)
            with self.assertRaises(RetryableError) as e:
                client.result(job_id)
            self.assertIn("INFRASTRUCTURE", str(e.exception))
            self.assertNotIsInstance(e.exception, NumericalFailure)
            client.close()
        finally:
            server.stop()


class socket_closed_port:
    """A loopback port nobody listens on (bound, then closed)."""

    def __enter__(self):
        import socket
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        self.port = s.getsockname()[1]
        s.close()
        return self.port

    def __exit__(self, *exc):
        return False


if __name__ == "__main__":
    unittest.main()
